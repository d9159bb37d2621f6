// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Video → ground-plane tracks in one object (DESIGN.md "Perception"): a detector from the
/// registry (detection.hpp), the tracker (tracking.hpp) and the camera's image → ground
/// homography (camera.hpp). Each frame's confirmed tracks are the `(id, t, x, y)` frames that
/// EnkfEstimator::update, Predictor and Navigator::step take (`frame_of`).

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "emonav/camera.hpp"
#include "emonav/detection.hpp"
#include "emonav/tracking.hpp"
#include "emonav/vec2.hpp"
#include "emonav/video.hpp"

namespace emonav {

struct PerceptionParams {
  std::string detector = "fused";  ///< a name from detector_names()
  DetectorParams detection;        ///< the detectors' parameters
  TrackerParams tracking;          ///< the tracker's parameters
};

/// The tracker's output as the estimator's input: ids and ground positions [m].
struct GroundFrame {
  double time = 0;               ///< [s]
  std::vector<long> ids;         ///< track ids, ascending
  std::vector<Vec2> positions;   ///< ground plane [m]
  std::vector<Vec2> velocities;  ///< ground plane [m/s]
};

/// Timing of the last processed frame [ms].
struct PerceptionTiming {
  double detect_ms = 0;
  double track_ms = 0;
};

class Perception {
 public:
  /// Throws invalid_argument for an unknown detector or invalid parameters. Without `ground`,
  /// tracks carry image positions (see Tracker).
  explicit Perception(const PerceptionParams& params = {},
                      std::optional<Homography> ground = std::nullopt);

  /// Detects and tracks one frame at `time` [s] (strictly increasing); returns the confirmed
  /// tracks updated by a detection in this frame.
  const std::vector<TrackState>& process(const cv::Mat& image_bgr, double time);

  /// The last frame's detections (before tracking), its tracks and timing.
  const std::vector<Detection>& detections() const { return detections_; }
  const std::vector<TrackState>& tracks() const { return tracks_; }
  const PerceptionTiming& timing() const { return timing_; }
  const Tracker& tracker() const { return tracker_; }
  const std::optional<Homography>& ground() const { return ground_; }
  const PerceptionParams& params() const { return params_; }

  /// Forgets every track and the detector's background model.
  void reset();

 private:
  PerceptionParams params_;
  std::optional<Homography> ground_;
  std::unique_ptr<Detector> detector_;
  Tracker tracker_;
  std::vector<Detection> detections_;
  std::vector<TrackState> tracks_;
  PerceptionTiming timing_;
};

/// The estimator's frame of `tracks` at `time`: ids ascending, with their positions.
GroundFrame frame_of(double time, const std::vector<TrackState>& tracks);

/// Runs every frame of `source` through `perception`, calling `on_frame(index, time, image,
/// tracks)` after each (return false to stop); returns the number of frames processed.
long run_perception(FrameSource& source, Perception& perception,
                    const std::function<bool(long, double, const cv::Mat&,
                                             const std::vector<TrackState>&)>& on_frame);

}  // namespace emonav
