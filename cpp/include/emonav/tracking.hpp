// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Multi-person tracking by detection: ByteTrack's two-stage association (Zhang et al., "ByteTrack:
/// multi-object tracking by associating every detection box", ECCV 2022) over a constant-velocity
/// Kalman filter of each box in the image, and a second constant-velocity Kalman filter per track
/// on the ground plane, fed with the box's bottom centre through the camera's homography.
///
/// One update, in order: (1) predict every track to t; (2) match confirmed tracks (tracked and
/// coasting) to the high-score detections by score-weighted IoU, pairs whose ground positions
/// are beyond the ground filter's gate forbidden (here and in stage 3); (3) match the tracks still
/// unmatched that were tracked last frame to the low-score detections by IoU, then coasting
/// tracks to the high-score detections left by the Mahalanobis distance of their Kalman
/// prediction (re-acquisition after an occlusion, when the predicted box has drifted off the
/// person so far that IoU no longer overlaps); (4) match tentative
/// tracks to the high-score detections left; (5) start tentative tracks from the high-score
/// detections left above new_track_score; (6) end tentative tracks that missed, confirmed ones
/// coasting longer than max_coast, and the younger of two tracks that cover the same person;
/// (7) re-identify: a track confirmed this frame that lies within the ground-plane gate of a
/// lost track (a confirmed track that coasted past max_coast, kept for reid_memory more seconds
/// and predicted on, never reported) takes that track's id back instead of a new one.
/// Times are seconds; the filters step by the elapsed time, so any (even varying) frame rate works.

#include <array>
#include <optional>
#include <vector>

#include "emonav/camera.hpp"
#include "emonav/detection_types.hpp"
#include "emonav/vec2.hpp"

namespace emonav {

/// Parameters of the tracker. Defaults are ByteTrack's (MOT17 settings), with its frame counts
/// turned into seconds at MOT17's 30 fps.
struct TrackerParams {
  double high_score = 0.5;  ///< detections scoring ≥ this enter the first stage, in [0, 1]
  double low_score = 0.1;   ///< detections in [low_score, high_score) enter the second, [0, high]
  double new_track_score = 0.6;  ///< a left-over high detection starts a track when ≥ this, [0, 1]
  double match_iou_high = 0.2;  ///< stage 1 (and 4) gate: least IoU·score (IoU without fuse_score)
                                ///< of a predicted box and a high detection, (0, 1]
  double match_iou_low = 0.5;   ///< stage 2 gate: least IoU with a low-score detection, (0, 1]
  double match_iou_tentative =
      0.3;                         ///< stage 4 gate: least IoU·score for a tentative track, (0, 1]
  double reacquire_gate = 9.4877;  ///< stage 3: coasting tracks re-take left-over high detections
                                   ///< within this squared Mahalanobis distance of their box
                                   ///< (χ²₄ at 95 %, DeepSORT's gate); 0: no stage 3, ≥ 0
  /// Stages 2–3: a detection whose ground position lies beyond this squared Mahalanobis distance
  /// of a track's predicted ground position (its covariance plus the detection's) cannot update
  /// it: a person does not jump (χ²₂ at 95 %, DeepSORT's gating level). Needs a homography and
  /// two ground measurements of the track; 0: no gate, ≥ 0.
  double ground_gate = 5.9915;
  /// Stage 1: weight of OC-SORT's velocity-direction consistency (Cao et al., "Observation-
  /// centric SORT", CVPR 2023, Eq. 9; 0.2 there), on the ground plane: the similarity of a track
  /// and a detection gains direction_weight · score · (π/2 − Δθ) / π, Δθ the angle between the
  /// track's ground velocity and the direction from its last measured ground position to the
  /// detection's. Only for tracks whose speed exceeds its own standard deviation; the gate stays
  /// on IoU (and the ground gate). Needs a homography. Off by default: at 0.2 it changed no
  /// figure on PETS09 at 7 fps, 3.5 fps or ×0.75 (docs/experiments/tracking.md). 0: IoU alone, ≥ 0.
  double direction_weight = 0;
  bool fuse_score = true;       ///< weight the IoU of stages 1 and 4 by the detection's score
  double duplicate_iou = 0.85;  ///< a tracked and a coasting track overlapping by more than this
                                ///< IoU are one person: the younger is dropped, (0, 1]
  int min_hits = 2;             ///< consecutive detections that confirm a track, ≥ 1
  double max_coast = 1.0;       ///< a confirmed track without detections ends after this [s], ≥ 0
  double reid_memory = 3.0;     ///< an ended (lost) track is remembered this long more [s], its
                                ///< id given back to a new track confirmed within reid_gate of it;
                                ///< 0: ids are never revived, ≥ 0
  double reid_gate = 9.4877;    ///< squared Mahalanobis distance of a new track's ground position
                                ///< and velocity from a lost track's prediction (both tracks'
                                ///< covariances) that revives its id (χ²₄ at 95 %), > 0
  double std_weight_position = 1.0 / 20;   ///< box position noise per frame / box height, > 0
  double std_weight_velocity = 1.0 / 160;  ///< box velocity noise per frame / box height, > 0
  double noise_frame_interval = 1.0 / 30;  ///< the frame [s] of the two weights above (MOT17's);
                                           ///< process variance grows as elapsed time / this, > 0
  double ground_accel_psd = 0.25;  ///< ground filter's white-acceleration density [m²/s³], > 0
  double ground_init_speed_sigma =
      1.5;  ///< ground velocity std of a one-detection track [m/s], > 0

  /// Throws invalid_argument quoting the first field out of range.
  void validate() const;
};

/// One track as the tracker reports it.
struct TrackState {
  long id = 0;    ///< stable id, 1, 2, … in order of birth, never given to another track
                  ///< (a lost track's id revived by reid_memory is that track's)
  Detection box;  ///< the filtered box [px] at the last update's time; score: the last
                  ///< matched detection's
  Vec2 position;  ///< ground-plane position [m] (ground filter); without a homography the
                  ///< filtered box's bottom-centre pixel [px]
  Vec2 velocity;  ///< ground-plane velocity [m/s]; without a homography that pixel's [px/s]
  int hits = 0;   ///< detections matched so far
  double time_since_update = 0;  ///< seconds since the last matched detection (0: this frame)
  bool confirmed = false;        ///< min_hits consecutive detections reached
};

/// Constant-velocity Kalman filter of a box, ByteTrack's: state (cx, cy, a, h) — centre [px],
/// aspect w/h, height [px] — and their rates per second; measurement (cx, cy, a, h). Noise stds
/// are fractions of the height: measurement (wp h, wp h, 0.1, wp h), process per
/// noise_frame_interval (wp h, wp h, 0.01, wp h; wv h, wv h, 1e-5, wv h per frame), the process
/// variance scaled by dt / noise_frame_interval (a random walk in continuous time).
class BoxFilter {
 public:
  /// Starts at `first` with zero velocity and ByteTrack's initial stds (2 wp h; 10 wv h per frame).
  BoxFilter(const Detection& first, const TrackerParams& params);
  /// Moves the state dt ≥ 0 seconds ahead. `freeze_height` zeroes the height rate first (what
  /// ByteTrack does for coasting tracks, so their box does not grow or shrink unchecked).
  void predict(double dt, bool freeze_height = false);
  /// Kalman update with detection `d`.
  void update(const Detection& d);
  /// The state as a box (score 0).
  Detection box() const;
  /// Squared Mahalanobis distance of detection `d` from the predicted measurement (4 dof).
  double mahalanobis_sq(const Detection& d) const;
  /// (cx, cy, a, h, vcx, vcy, va, vh); velocities per second.
  const std::array<double, 8>& mean() const { return mean_; }
  /// Row-major 8 × 8 covariance of mean().
  const std::array<double, 64>& covariance() const { return cov_; }

 private:
  std::array<double, 8> mean_{};
  std::array<double, 64> cov_{};
  double wp_, wv_, t_ref_;
};

/// Constant-velocity Kalman filter on the ground plane: state (x, y, vx, vy) [m, m/s], measured
/// position z with covariance R. Process noise: continuous white acceleration of density q
/// (Q = q [dt³/3, dt²/2; dt²/2, dt] per axis). The first measurement sets the position (velocity
/// 0, std init_speed_sigma); the second re-initialises from the two (two-point differencing), so
/// a constant-velocity walker measured exactly is tracked exactly from the second frame on.
class GroundFilter {
 public:
  GroundFilter(const Vec2& z, const std::array<double, 4>& R, double q, double init_speed_sigma);
  /// Moves the state dt ≥ 0 seconds ahead.
  void predict(double dt);
  /// Squared Mahalanobis distance of a measurement z with covariance R from the predicted
  /// position (S = P_pos + R).
  double mahalanobis_sq(const Vec2& z, const std::array<double, 4>& R) const;
  /// Measurements so far (1 after construction).
  int measurements() const { return measurements_; }
  /// The last measured position [m].
  const Vec2& last_measurement() const { return last_z_; }
  /// Update with position z [m] and its row-major 2 × 2 covariance R [m²], measured dt_since_last
  /// seconds after the previous measurement (used by the two-point start).
  void update(const Vec2& z, const std::array<double, 4>& R, double dt_since_last);
  Vec2 position() const { return {mean_[0], mean_[1]}; }
  Vec2 velocity() const { return {mean_[2], mean_[3]}; }
  /// (x, y, vx, vy).
  const std::array<double, 4>& mean() const { return mean_; }
  /// Row-major 4 × 4 covariance of mean().
  const std::array<double, 16>& covariance() const { return cov_; }

 private:
  std::array<double, 4> mean_{};
  std::array<double, 16> cov_{};
  Vec2 last_z_;
  std::array<double, 4> last_R_;
  double q_;
  int measurements_ = 1;
};

/// OC-SORT's velocity-direction consistency (Cao et al. 2023, Eq. 9): (π/2 − Δθ) / π, in
/// [−1/2, 1/2], Δθ ∈ [0, π] the angle between `velocity` and the direction from `from` to `to`:
/// 1/2 straight ahead, 0 sideways, −1/2 straight back; 0 when either vector is zero.
double direction_consistency(const Vec2& velocity, const Vec2& from, const Vec2& to);

/// The tracker. Not thread-safe; cheap to move.
class Tracker {
 public:
  /// `homography` maps image pixels to the ground plane; without one, positions are pixels.
  explicit Tracker(const TrackerParams& params = {},
                   std::optional<Homography> homography = std::nullopt);

  /// One frame: the detections at time t [s] (strictly after the previous update's). Returns the
  /// confirmed tracks matched to a detection this frame (the MOT output), in id order. Throws
  /// invalid_argument when t does not increase (quoting both times), or when a detection is
  /// not finite, has w or h ≤ 0, or a score outside [0, 1] (naming its index).
  std::vector<TrackState> update(double t, const std::vector<Detection>& detections);

  /// Every live track (tentative and coasting ones included) at the last update's time, in id
  /// order.
  const std::vector<TrackState>& tracks() const { return states_; }

  /// The lost tracks (ended, still remembered for re-identification) predicted to the last
  /// update's time, in id order.
  std::vector<TrackState> lost() const;

  /// The image size [px] the detections come from (Perception sets it from each frame): a lost
  /// track whose predicted bottom centre leaves the image has walked out of view and is
  /// forgotten. Unset (the default, or width or height ≤ 0): lost tracks are kept reid_memory
  /// wherever they are predicted.
  void set_image_size(double width, double height);

  /// Forgets every track and the time; ids start again at 1.
  void reset();

  const TrackerParams& params() const { return params_; }
  const std::optional<Homography>& homography() const { return homography_; }

 private:
  struct Track {
    long id;
    BoxFilter box;
    std::optional<GroundFilter> ground;
    double score;
    int hits;
    double last_update;  // time of the last matched detection [s]
    bool confirmed;
    bool tracked;  // matched in the previous frame (else coasting)
    bool fresh;    // confirmed in this update (a candidate for re-identification)
  };

  struct Frame;
  bool ground_measurement(const Detection& d, Vec2& z, std::array<double, 4>& R) const;
  bool ground_reachable(const Track& track, const Frame& f, int det) const;
  double direction_term(const Track& track, const Frame& f, int det) const;
  void start_track(const Detection& d, double t);
  void match_detection(Track& track, const Detection& d, double t);
  Vec2 ground_position(const Track& track) const;
  Vec2 ground_velocity(const Track& track) const;
  TrackState state_of(const Track& track, double t) const;

  // The stages of update() (tracking.cpp): predict, associate by IoU, reacquire by Mahalanobis
  // distance, birth, retire (coasting too long, duplicates), publish.
  void predict(double dt);
  std::vector<int> associate(Frame& f, const std::vector<int>& rows, const std::vector<int>& cols,
                             double min_similarity, bool fuse, double direction_weight = 0);
  void reacquire(Frame& f, const std::vector<int>& left);
  void birth(const Frame& f, const std::vector<int>& dets, std::vector<char>& remove);
  void retire(double t, std::vector<char>& remove);
  void reidentify(const std::vector<int>& fresh);
  double reid_distance_sq(const Track& lost, const Track& fresh) const;
  std::vector<TrackState> publish(double t);

  TrackerParams params_;
  std::optional<Homography> homography_;
  std::vector<Track> tracks_;
  std::vector<Track> lost_;  // ended confirmed tracks kept for re-identification, by id
  std::vector<TrackState> states_;
  std::optional<double> last_t_;
  double image_w_ = 0, image_h_ = 0;
  long next_id_ = 1;
};

}  // namespace emonav
