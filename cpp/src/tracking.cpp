// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "emonav/assignment.hpp"
#include "emonav/error.hpp"
#include "tracking_internal.hpp"

namespace emonav {

using namespace tracking;  // the filter states' Eigen views

namespace {

constexpr double kPi = 3.14159265358979323846;

void check_fraction(double v, const char* what, bool allow_zero) {
  EMONAV_CHECK(std::isfinite(v) && (allow_zero ? v >= 0 : v > 0) && v <= 1,
               what << " must be in " << (allow_zero ? "[0, 1]" : "(0, 1]") << ", got " << v);
}

// Image pixel noise of a detection's bottom centre, (wp h)² per axis, through the homography's
// Jacobian J: R = J diag(σ², σ²) Jᵀ = σ² J Jᵀ.
std::array<double, 4> ground_noise(const Homography& H, const Detection& d, double wp) {
  const std::array<double, 4> j = H.jacobian(d.bottom_centre());
  const double s2 = (wp * d.h) * (wp * d.h);
  const double a = j[0] * j[0] + j[1] * j[1], b = j[0] * j[2] + j[1] * j[3],
               c = j[2] * j[2] + j[3] * j[3];
  return {s2 * a, s2 * b, s2 * b, s2 * c};
}

}  // namespace

// ---- parameters
// ----------------------------------------------------------------------------------

void TrackerParams::validate() const {
  check_fraction(high_score, "high_score", true);
  EMONAV_CHECK(std::isfinite(low_score) && low_score >= 0 && low_score <= high_score,
               "low_score must be in [0, high_score = " << high_score << "], got " << low_score);
  check_fraction(new_track_score, "new_track_score", true);
  check_fraction(match_iou_high, "match_iou_high", false);
  check_fraction(match_iou_low, "match_iou_low", false);
  check_fraction(match_iou_tentative, "match_iou_tentative", false);
  check_fraction(duplicate_iou, "duplicate_iou", false);
  check_non_negative(reacquire_gate, "reacquire_gate");
  check_non_negative(ground_gate, "ground_gate");
  check_non_negative(direction_weight, "direction_weight");
  EMONAV_CHECK(min_hits >= 1, "min_hits must be >= 1, got " << min_hits);
  check_non_negative(max_coast, "max_coast");
  check_non_negative(reid_memory, "reid_memory");
  check_positive(reid_gate, "reid_gate");
  check_positive(std_weight_position, "std_weight_position");
  check_positive(std_weight_velocity, "std_weight_velocity");
  check_positive(noise_frame_interval, "noise_frame_interval");
  check_positive(ground_accel_psd, "ground_accel_psd");
  check_positive(ground_init_speed_sigma, "ground_init_speed_sigma");
}

double direction_consistency(const Vec2& velocity, const Vec2& from, const Vec2& to) {
  const double ux = to.x - from.x, uy = to.y - from.y;
  const double norm =
      std::sqrt((velocity.x * velocity.x + velocity.y * velocity.y) * (ux * ux + uy * uy));
  if (!(norm > 0)) return 0;
  const double cos_angle = std::clamp((velocity.x * ux + velocity.y * uy) / norm, -1.0, 1.0);
  return (kPi / 2 - std::acos(cos_angle)) / kPi;
}

// ---- the tracker
// ---------------------------------------------------------------------------------

Tracker::Tracker(const TrackerParams& params, std::optional<Homography> homography)
    : params_(params), homography_(std::move(homography)) {
  params_.validate();
}

void Tracker::reset() {
  tracks_.clear();
  lost_.clear();
  states_.clear();
  last_t_.reset();
  next_id_ = 1;
}

void Tracker::set_image_size(double width, double height) {
  EMONAV_CHECK(std::isfinite(width) && std::isfinite(height),
               "tracker: image size must be finite, got " << width << " x " << height);
  image_w_ = width;
  image_h_ = height;
}

bool Tracker::ground_measurement(const Detection& d, Vec2& z, std::array<double, 4>& R) const {
  if (!homography_) return false;
  try {
    z = homography_->to_ground(d.bottom_centre());
    R = ground_noise(*homography_, d, params_.std_weight_position);
    return true;
  } catch (const invalid_argument&) {
    return false;  // the bottom centre lies on the horizon line (a false detection in the sky)
  }
}

void Tracker::start_track(const Detection& d, double t) {
  Track tr{next_id_++, BoxFilter(d, params_), std::nullopt, d.score, 1, t, params_.min_hits <= 1,
           true,       params_.min_hits <= 1};
  Vec2 z;
  std::array<double, 4> R{};
  if (ground_measurement(d, z, R))
    tr.ground.emplace(z, R, params_.ground_accel_psd, params_.ground_init_speed_sigma);
  tracks_.push_back(std::move(tr));
}

void Tracker::match_detection(Track& track, const Detection& d, double t) {
  track.box.update(d);
  track.score = d.score;
  ++track.hits;
  Vec2 z;
  std::array<double, 4> R{};
  if (ground_measurement(d, z, R)) {
    if (track.ground)
      track.ground->update(z, R, t - track.last_update);
    else
      track.ground.emplace(z, R, params_.ground_accel_psd, params_.ground_init_speed_sigma);
  }
  track.last_update = t;
  track.tracked = true;
  if (track.hits >= params_.min_hits && !track.confirmed) track.confirmed = track.fresh = true;
}

Vec2 Tracker::ground_position(const Track& track) const {
  if (homography_ && track.ground) return track.ground->position();
  const auto& m = track.box.mean();
  return {m[0], m[1] + m[3] / 2};
}

Vec2 Tracker::ground_velocity(const Track& track) const {
  if (homography_ && track.ground) return track.ground->velocity();
  if (homography_) return {0, 0};
  const auto& m = track.box.mean();
  return {m[4], m[5] + m[7] / 2};
}

TrackState Tracker::state_of(const Track& track, double t) const {
  TrackState s;
  s.id = track.id;
  s.box = track.box.box();
  s.box.score = track.score;
  s.position = ground_position(track);
  s.velocity = ground_velocity(track);
  s.hits = track.hits;
  s.time_since_update = t - track.last_update;
  s.confirmed = track.confirmed;
  return s;
}

namespace {

void check_frame(double t, const std::optional<double>& last_t,
                 const std::vector<Detection>& detections) {
  EMONAV_CHECK(std::isfinite(t), "tracker: time must be finite, got " << t);
  EMONAV_CHECK(!last_t || t > *last_t,
               "tracker: time must increase strictly: got t = " << t << " after t = " << *last_t);
  for (std::size_t i = 0; i < detections.size(); ++i) {
    const Detection& d = detections[i];
    EMONAV_CHECK(std::isfinite(d.x) && std::isfinite(d.y) && std::isfinite(d.w) &&
                     std::isfinite(d.h) && std::isfinite(d.score),
                 "tracker: detection " << i << " is not finite: (" << d.x << ", " << d.y << ", "
                                       << d.w << ", " << d.h << ", score " << d.score << ")");
    EMONAV_CHECK(d.w > 0 && d.h > 0,
                 "tracker: detection " << i << " has an empty box: w = " << d.w << ", h = " << d.h);
    EMONAV_CHECK(d.score >= 0 && d.score <= 1,
                 "tracker: detection " << i << " has a score outside [0, 1]: " << d.score);
  }
}

}  // namespace

// One update's detections, split by score (high enter stages 2, 3b and 4, low stage 3a only, the
// rest none), which of them are used, their ground positions, and the tracks' predicted boxes.
struct Tracker::Frame {
  Frame(double time, const std::vector<Detection>& dets, const TrackerParams& p,
        const std::vector<Track>& tracks)
      : t(time),
        detections(dets),
        used(dets.size(), 0),
        on_ground(dets.size(), 0),
        ground_z(dets.size()),
        ground_R(dets.size()),
        predicted(tracks.size()) {
    for (std::size_t i = 0; i < dets.size(); ++i) {
      const double s = dets[i].score;
      if (s >= p.high_score)
        high.push_back(static_cast<int>(i));
      else if (s >= p.low_score)
        low.push_back(static_cast<int>(i));
    }
    for (std::size_t k = 0; k < tracks.size(); ++k) predicted[k] = tracks[k].box.box();
  }
  // Those of `dets` not used yet.
  std::vector<int> unused(const std::vector<int>& dets) const {
    std::vector<int> out;
    for (int i : dets)
      if (!used[i]) out.push_back(i);
    return out;
  }

  double t;
  const std::vector<Detection>& detections;
  std::vector<int> high, low;
  std::vector<char> used;
  std::vector<char> on_ground;  // the bottom centre has a ground position (ground_z, ground_R)
  std::vector<Vec2> ground_z;
  std::vector<std::array<double, 4>> ground_R;
  std::vector<Detection> predicted;
  std::vector<double> cost;  // the assignment's cost matrix, reused
};

bool Tracker::ground_reachable(const Track& track, const Frame& f, int det) const {
  if (!(params_.ground_gate > 0) || !track.ground || track.ground->measurements() < 2) return true;
  if (!f.on_ground[det]) return true;
  return track.ground->mahalanobis_sq(f.ground_z[det], f.ground_R[det]) <= params_.ground_gate;
}

double Tracker::direction_term(const Track& track, const Frame& f, int det) const {
  // 0 where the track's direction is unknown: its ground speed within one standard deviation
  // of 0 (a person standing, or a track too young to have a velocity).
  if (!track.ground || track.ground->measurements() < 2 || !f.on_ground[det]) return 0;
  const Vec2 v = track.ground->velocity();
  const auto& P = track.ground->covariance();  // row-major 4 × 4: P_vx,vx = [10], P_vy,vy = [15]
  if (!(v.x * v.x + v.y * v.y > P[10] + P[15])) return 0;
  return direction_consistency(v, track.ground->last_measurement(), f.ground_z[det]);
}

void Tracker::predict(double dt) {
  for (Track& tr : tracks_) {
    tr.box.predict(dt, !tr.tracked);
    if (tr.ground) tr.ground->predict(dt);
  }
  for (Track& tr : lost_) {
    tr.box.predict(dt, true);
    if (tr.ground) tr.ground->predict(dt);
  }
}

std::vector<int> Tracker::associate(Frame& f, const std::vector<int>& rows,
                                    const std::vector<int>& cols, double min_similarity, bool fuse,
                                    double direction_weight) {
  std::vector<int> left;
  if (rows.empty()) return left;
  // Cost 1 − similarity; a pair at or below min_similarity by IoU, or beyond the ground gate,
  // costs the limit (never matched). The direction term moves a gated pair's cost, never its
  // gate (OC-SORT gates on IoU alone): kept just below the limit.
  const double limit = 1.0 - min_similarity;
  f.cost.assign(rows.size() * cols.size(), limit);
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t c = 0; c < cols.size(); ++c) {
      const Detection& d = f.detections[cols[c]];
      const double sim = iou(f.predicted[rows[r]], d) * (fuse ? d.score : 1.0);
      if (!(1.0 - sim < limit) || !ground_reachable(tracks_[rows[r]], f, cols[c])) continue;
      double cost = 1.0 - sim;
      if (direction_weight > 0)
        cost -= direction_weight * d.score * direction_term(tracks_[rows[r]], f, cols[c]);
      f.cost[r * cols.size() + c] = std::min(cost, std::nextafter(limit, 0.0));
    }
  const Assignment a = solve_assignment_limited(f.cost, static_cast<int>(rows.size()),
                                                static_cast<int>(cols.size()), limit);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const int c = a.row_to_col[r];
    if (c < 0) {
      left.push_back(rows[r]);
      continue;
    }
    match_detection(tracks_[rows[r]], f.detections[cols[c]], f.t);
    f.used[cols[c]] = 1;
  }
  return left;
}

void Tracker::reacquire(Frame& f, const std::vector<int>& left) {
  std::vector<int> rows;
  for (int k : left)
    if (tracks_[k].last_update != f.t) rows.push_back(k);
  const std::vector<int> cols = f.unused(f.high);
  if (!(params_.reacquire_gate > 0) || rows.empty() || cols.empty()) return;
  const std::size_t nr = rows.size(), nc = cols.size();
  f.cost.assign(nr * nc, 0.0);
  for (std::size_t r = 0; r < nr; ++r)
    for (std::size_t c = 0; c < nc; ++c)
      f.cost[r * nc + c] = ground_reachable(tracks_[rows[r]], f, cols[c])
                               ? tracks_[rows[r]].box.mahalanobis_sq(f.detections[cols[c]])
                               : params_.reacquire_gate;  // beyond the ground gate: never
  const Assignment a = solve_assignment_limited(f.cost, static_cast<int>(nr), static_cast<int>(nc),
                                                params_.reacquire_gate);
  for (std::size_t r = 0; r < nr; ++r) {
    const int c = a.row_to_col[r];
    if (c < 0) continue;
    match_detection(tracks_[rows[r]], f.detections[cols[c]], f.t);
    f.used[cols[c]] = 1;
  }
}

void Tracker::birth(const Frame& f, const std::vector<int>& dets, std::vector<char>& remove) {
  for (int i : dets) {
    const Detection& d = f.detections[i];
    if (d.score < params_.new_track_score) continue;
    start_track(d, f.t);
    remove.push_back(0);
  }
}

void Tracker::retire(double t, std::vector<char>& remove) {
  // Lost tracks past their memory are forgotten; confirmed tracks coasting too long become lost.
  const double forget = params_.max_coast + params_.reid_memory;
  const auto gone = [&](const Track& tr) {
    if (t - tr.last_update > forget) return true;
    if (!(image_w_ > 0 && image_h_ > 0)) return false;
    const auto& m = tr.box.mean();  // the predicted bottom centre out of the image: walked out
    const double u = m[0], v = m[1] + m[3] / 2;
    return u < 0 || u > image_w_ || v < 0 || v > image_h_;
  };
  lost_.erase(std::remove_if(lost_.begin(), lost_.end(), gone), lost_.end());
  for (std::size_t k = 0; k < tracks_.size(); ++k)
    if (t - tracks_[k].last_update > params_.max_coast) {
      remove[k] = 1;
      if (tracks_[k].confirmed && params_.reid_memory > 0) lost_.push_back(tracks_[k]);
    }
  std::vector<std::size_t> fresh, coasting;
  for (std::size_t k = 0; k < tracks_.size(); ++k) {
    if (remove[k]) continue;
    if (tracks_[k].last_update == t)
      fresh.push_back(k);
    else if (tracks_[k].confirmed)
      coasting.push_back(k);
  }
  for (std::size_t a : fresh) {
    const Detection box_a = tracks_[a].box.box();
    for (std::size_t b : coasting) {
      if (remove[a]) break;
      if (remove[b] || iou(box_a, tracks_[b].box.box()) <= params_.duplicate_iou) continue;
      remove[tracks_[a].hits < tracks_[b].hits ? a : b] = 1;
    }
  }
  std::size_t kept = 0;
  for (std::size_t k = 0; k < tracks_.size(); ++k)
    if (!remove[k]) tracks_[kept++] = std::move(tracks_[k]);
  tracks_.erase(tracks_.begin() + static_cast<std::ptrdiff_t>(kept), tracks_.end());
}

double Tracker::reid_distance_sq(const Track& lost, const Track& fresh) const {
  // Position and velocity on the ground (or of the bottom-centre pixel without a homography),
  // each track's own covariance: a person must be where the lost track's motion reaches, moving
  // as it moved.
  Vec4 d;
  Mat4 S;
  if (lost.ground && fresh.ground) {
    S = Eigen::Map<const Mat4>(lost.ground->covariance().data()) +
        Eigen::Map<const Mat4>(fresh.ground->covariance().data());
    d = Eigen::Map<const Vec4>(fresh.ground->mean().data()) -
        Eigen::Map<const Vec4>(lost.ground->mean().data());
  } else {
    // (cx, cy + h / 2) and its rate from the box filter's (cx, cy, a, h, vcx, vcy, va, vh).
    Mat48 J = Mat48::Zero();
    J(0, 0) = J(1, 1) = J(2, 4) = J(3, 5) = 1;
    J(1, 3) = J(3, 7) = 0.5;
    S = J *
        (Eigen::Map<const Mat8>(lost.box.covariance().data()) +
         Eigen::Map<const Mat8>(fresh.box.covariance().data())) *
        J.transpose();
    d = J * (Eigen::Map<const Vec8>(fresh.box.mean().data()) -
             Eigen::Map<const Vec8>(lost.box.mean().data()));
  }
  return d.dot(S.llt().solve(d));
}

void Tracker::reidentify(const std::vector<int>& fresh) {
  if (fresh.empty() || lost_.empty()) return;
  const std::size_t nr = fresh.size(), nc = lost_.size();
  std::vector<double> cost(nr * nc);
  for (std::size_t r = 0; r < nr; ++r)
    for (std::size_t c = 0; c < nc; ++c)
      cost[r * nc + c] = reid_distance_sq(lost_[c], tracks_[fresh[r]]);
  const Assignment a =
      solve_assignment_limited(cost, static_cast<int>(nr), static_cast<int>(nc), params_.reid_gate);
  std::vector<char> revived(nc, 0);
  for (std::size_t r = 0; r < nr; ++r) {
    const int c = a.row_to_col[r];
    if (c < 0) continue;
    Track& tr = tracks_[fresh[r]];
    tr.id = lost_[c].id;
    tr.hits += lost_[c].hits;
    revived[c] = 1;
  }
  std::size_t kept = 0;
  for (std::size_t c = 0; c < nc; ++c)
    if (!revived[c]) lost_[kept++] = std::move(lost_[c]);
  lost_.erase(lost_.begin() + static_cast<std::ptrdiff_t>(kept), lost_.end());
  std::stable_sort(tracks_.begin(), tracks_.end(),
                   [](const Track& x, const Track& y) { return x.id < y.id; });
}

std::vector<TrackState> Tracker::lost() const {
  std::vector<TrackState> out;
  for (const Track& tr : lost_) out.push_back(state_of(tr, last_t_.value_or(tr.last_update)));
  std::sort(out.begin(), out.end(),
            [](const TrackState& x, const TrackState& y) { return x.id < y.id; });
  return out;
}

std::vector<TrackState> Tracker::publish(double t) {
  states_.clear();
  std::vector<TrackState> out;
  for (const Track& tr : tracks_) {
    states_.push_back(state_of(tr, t));
    if (tr.confirmed && tr.last_update == t) out.push_back(states_.back());
  }
  return out;
}

std::vector<TrackState> Tracker::update(double t, const std::vector<Detection>& detections) {
  check_frame(t, last_t_, detections);
  const double dt = last_t_ ? t - *last_t_ : 0.0;
  last_t_ = t;
  predict(dt);  // (1)
  Frame f(t, detections, params_, tracks_);
  for (std::size_t i = 0; i < detections.size(); ++i)
    f.on_ground[i] = ground_measurement(detections[i], f.ground_z[i], f.ground_R[i]);

  // (2) Confirmed tracks, tracked or coasting, against the high-score detections.
  std::vector<int> confirmed, tentative;
  for (std::size_t k = 0; k < tracks_.size(); ++k)
    (tracks_[k].confirmed ? confirmed : tentative).push_back(static_cast<int>(k));
  const std::vector<int> left = associate(f, confirmed, f.high, params_.match_iou_high,
                                          params_.fuse_score, params_.direction_weight);

  // (3a) Those still unmatched that were tracked last frame, against the low-score detections;
  // (3b) then confirmed tracks still unmatched against the high-score detections left, by the
  // squared Mahalanobis distance of the box (the filter's own uncertainty sets the reach).
  std::vector<int> was_tracked;
  for (int k : left)
    if (tracks_[k].tracked) was_tracked.push_back(k);
  for (int k : associate(f, was_tracked, f.low, params_.match_iou_low, false))
    tracks_[k].tracked = false;  // now coasting
  reacquire(f, left);

  // (4) Tentative tracks against the high-score detections left; (5) births from the rest.
  const std::vector<int> high_left = f.unused(f.high);
  std::vector<char> remove(tracks_.size(), 0);
  for (int k : associate(f, tentative, high_left, params_.match_iou_tentative, params_.fuse_score))
    remove[k] = 1;  // a tentative track that misses a frame ends
  birth(f, f.unused(high_left), remove);

  // (6) Confirmed tracks coasting too long end; of a tracked and a coasting track on one person,
  // the younger (fewer hits) ends (ByteTrack's remove_duplicate_stracks).
  retire(t, remove);

  // (7) Tracks confirmed this frame take back the id of a lost track they are within the gate of.
  std::vector<int> fresh;
  for (std::size_t k = 0; k < tracks_.size(); ++k)
    if (tracks_[k].fresh) {
      fresh.push_back(static_cast<int>(k));
      tracks_[k].fresh = false;
    }
  reidentify(fresh);
  return publish(t);
}

}  // namespace emonav
