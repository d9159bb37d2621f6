// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The estimator's frames: checking them, starting and ending tracks, running the forecast and the
// update of every track (enkf_forecast.cpp, enkf_update.cpp), and reporting the estimates.
#include "emonav/enkf.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "emonav/error.hpp"
#include "emonav/limits.hpp"
#include "emonav/orca.hpp"
#include "emonav/params.hpp"
#include "enkf_internal.hpp"
#include "rng.hpp"

namespace emonav {

namespace {

std::ostream& operator<<(std::ostream& os, const Vec2& v) {
  return os << '(' << v.x << ", " << v.y << ')';
}

// The ids of `frame`, after checking everything (before the estimator changes anything): a
// finite time after the previous frame's, finite positions, no id twice.
std::set<long> checked_ids(double time, const std::vector<Observation>& frame, bool has_time,
                           double last_time) {
  limits::check_time(time, "frame time");
  EMONAV_CHECK(!has_time || time > last_time,
               "frame time " << time << " is not after the previous frame's " << last_time);
  std::set<long> seen;
  for (const Observation& o : frame) {
    EMONAV_CHECK(is_finite(o.position), "pedestrian " << o.id << " at time " << time
                                                      << " has a non-finite position "
                                                      << o.position);
    EMONAV_CHECK(limits::in_world(o.position),
                 "pedestrian " << o.id << " at time " << time << " has position " << o.position
                               << " outside +-" << limits::kMaxCoordinate << " m");
    EMONAV_CHECK(seen.insert(o.id).second,
                 "pedestrian " << o.id << " appears twice in the frame at time " << time);
  }
  return seen;
}

}  // namespace

// ----------------------------------------------------------------------------------------------

void validate(const EnkfParams& p) {
  check_magnitudes(p, "");
  EMONAV_CHECK(p.members >= 2 && p.members <= limits::kMaxMembers,
               "members must be in [2, " << limits::kMaxMembers << "], got " << p.members);
  const std::pair<const char*, int> counts[] = {{"em_window", p.em_window},
                                                {"converged_frames", p.converged_frames},
                                                {"max_neighbors", p.max_neighbors},
                                                {"neighbor_observations", p.neighbor_observations}};
  for (const auto& [name, value] : counts)
    EMONAV_CHECK(value <= limits::kMaxCount,
                 name << " must be <= " << limits::kMaxCount << ", got " << value);
  EMONAV_CHECK(std::isfinite(p.measurement_sigma) && p.measurement_sigma >= 0,
               "measurement_sigma must be finite and >= 0, got " << p.measurement_sigma);
  EMONAV_CHECK(p.em_window >= 1, "em_window must be >= 1, got " << p.em_window);
  EMONAV_CHECK(p.converged_frames >= 1,
               "converged_frames must be >= 1, got " << p.converged_frames);
  const std::pair<const char*, double> nonneg[] = {
      {"floor_position", p.floor_position}, {"floor_velocity", p.floor_velocity},
      {"floor_pref", p.floor_pref},         {"floor_tau", p.floor_tau},
      {"floor_radius", p.floor_radius},     {"init_pref_sigma", p.init_pref_sigma},
      {"maneuver_nis", p.maneuver_nis},     {"maneuver_heading_sigma", p.maneuver_heading_sigma},
      {"bound_margin", p.bound_margin},     {"speed_min", p.speed_min},
      {"neighbor_dist", p.neighbor_dist}};
  for (const auto& [name, value] : nonneg)
    limits::check_range(value, 0, limits::kMaxDistance, name);
  EMONAV_CHECK(std::isfinite(p.tau_min) && p.tau_min > 0, "tau_min must be > 0, got " << p.tau_min);
  EMONAV_CHECK(std::isfinite(p.tau_max) && p.tau_max > p.tau_min,
               "tau_max must be > tau_min (" << p.tau_min << "), got " << p.tau_max);
  EMONAV_CHECK(std::isfinite(p.radius_min) && p.radius_min > 0,
               "radius_min must be > 0, got " << p.radius_min);
  EMONAV_CHECK(std::isfinite(p.radius_max) && p.radius_max > p.radius_min,
               "radius_max must be > radius_min (" << p.radius_min << "), got " << p.radius_max);
  EMONAV_CHECK(std::isfinite(p.speed_max) && p.speed_max > p.speed_min,
               "speed_max must be > speed_min (" << p.speed_min << "), got " << p.speed_max);
  EMONAV_CHECK(std::isfinite(p.max_speed) && p.max_speed > 0,
               "max_speed must be finite and > 0, got " << p.max_speed);
  EMONAV_CHECK(p.max_neighbors >= 0, "max_neighbors must be >= 0, got " << p.max_neighbors);
  EMONAV_CHECK(std::isfinite(p.inflation) && p.inflation >= 1.0 && p.inflation <= 2.0,
               "inflation must be in [1, 2], got " << p.inflation);
  EMONAV_CHECK(std::isfinite(p.pref_speed_noise_ratio) && p.pref_speed_noise_ratio >= 0 &&
                   p.pref_speed_noise_ratio <= 1,
               "pref_speed_noise_ratio must be in [0, 1], got " << p.pref_speed_noise_ratio);
  EMONAV_CHECK(std::isfinite(p.neighbor_radius) && p.neighbor_radius > 0,
               "neighbor_radius must be finite and > 0, got " << p.neighbor_radius);
  EMONAV_CHECK(p.neighbor_observations >= 0,
               "neighbor_observations must be >= 0, got " << p.neighbor_observations);
  EMONAV_CHECK(std::isfinite(p.neighbor_gain) && p.neighbor_gain >= 0 && p.neighbor_gain <= 1,
               "neighbor_gain must be in [0, 1], got " << p.neighbor_gain);
  limits::check_range(p.tau_max, 0, limits::kMaxDuration, "tau_max");
  limits::check_range(p.radius_max, 0, limits::kMaxRadius, "radius_max");
  limits::check_range(p.speed_max, 0, limits::kMaxSpeed, "speed_max");
  limits::check_range(p.max_speed, 0, limits::kMaxSpeed, "max_speed");
  limits::check_range(p.neighbor_dist, 0, limits::kMaxDistance, "neighbor_dist");
  limits::check_range(p.neighbor_radius, 0, limits::kMaxDistance, "neighbor_radius");
  limits::check_range(p.measurement_sigma, 0, limits::kMaxDistance, "measurement_sigma");
}

EnkfEstimator::EnkfEstimator(const EnkfParams& params, ObstacleMap obstacles)
    : params_(params), obstacles_(std::move(obstacles)), scratch_(std::make_unique<Scratch>()) {
  validate(params_);
}
EnkfEstimator::~EnkfEstimator() = default;
EnkfEstimator::EnkfEstimator(EnkfEstimator&& other) noexcept = default;
EnkfEstimator& EnkfEstimator::operator=(EnkfEstimator&& other) noexcept = default;

std::array<double, 6> EnkfEstimator::bounds() const {
  const Bounds b = widened(params_);
  return {b.tau_lo, b.tau_hi, b.r_lo, b.r_hi, b.s_lo, b.s_hi};
}

void EnkfEstimator::update(double time, const std::vector<Observation>& frame) {
  const Clock::time_point started = Clock::now();
  // Check everything before changing anything.
  const std::set<long> seen = checked_ids(time, frame, has_time_, last_time_);
  dropped_.clear();
  // After a gap longer than any model step (the stream stopped), everyone starts afresh.
  if (has_time_ && time - last_time_ > limits::kMaxDuration) {
    for (const auto& [id, t] : tracks_) finished_.push_back(estimate_of(*t));
    tracks_.clear();
    pending_.clear();
  }

  // End the tracks that are absent from this frame (and forget unconfirmed ones).
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    if (seen.count(it->first) == 0) {
      finished_.push_back(estimate_of(*it->second));
      it = tracks_.erase(it);
    } else {
      ++it;
    }
  }
  for (auto it = pending_.begin(); it != pending_.end();)
    it = seen.count(it->first) == 0 ? pending_.erase(it) : std::next(it);

  // Neighbours during the transition are the tracks as they stood at the previous frame.
  scratch_->take_snapshot(tracks_, params_, neighbor_observations_used());
  for (const Observation& o : frame) {
    auto it = tracks_.find(o.id);
    if (it != tracks_.end()) {
      Track& track = *it->second;
      predict(track, o.position, time - track.last_time);
      track.last_time = time;
      if (!neighbor_observations_used()) {  // nobody else's observation concerns it
        update_track(track);
        track.predicted = false;
      }
      continue;
    }
    auto pend = pending_.find(o.id);
    if (pend == pending_.end()) {
      pending_[o.id] = {time, o.position};
      continue;
    }
    // Second observation: start the filter.
    const std::pair<double, Vec2> first = pend->second;
    pending_.erase(pend);
    start_track(o, time, first);
  }

  // With the neighbours' observations: the updates, once every forecast is known.
  if (neighbor_observations_used()) update_predicted_tracks();
  drop_non_finite_tracks();

  // One more step ahead for every track, among everyone's posterior means: the predicted next
  // position, and f(x̄_k) for the next EM residual.
  scratch_->take_snapshot(tracks_, params_, false);
  for (auto& [id, track] : tracks_) refresh_prediction(*track);
  drop_non_finite_tracks();
  std::sort(dropped_.begin(), dropped_.end());
  last_time_ = time;
  has_time_ = true;
  timing_.update_seconds += seconds_since(started);
}

// A new filter from a track's first two observations (`first`: the time and position of the
// first one, `o` at `time` the second).
void EnkfEstimator::start_track(const Observation& o, double time,
                                const std::pair<double, Vec2>& first) {
  const Bounds b = widened(params_);
  const double dt = time - first.first;
  const Vec2 z1 = first.second;
  auto track = std::make_unique<Track>();
  track->id = o.id;
  track->rng = Rng(mix_seed(params_.seed, static_cast<std::uint64_t>(o.id)));
  const Vec2 v = (o.position - z1) / dt;
  State init;
  init << o.position.x, o.position.y, v.x, v.y, v.x, v.y, 0.5 * (b.tau_lo + b.tau_hi),
      0.5 * (b.r_lo + b.r_hi);
  clamp(init, b);
  const double sp = params_.measurement_sigma;
  const double sv = std::sqrt(2.0) * sp / dt;
  track->members.resize(static_cast<std::size_t>(params_.members));
  for (State& x : track->members) {
    Rng& g = track->rng;
    x = init;
    x[kPx] += sp * g.normal();
    x[kPy] += sp * g.normal();
    x[kVx] += sv * g.normal();
    x[kVy] += sv * g.normal();
    x[kPrefX] += params_.init_pref_sigma * g.normal();
    x[kPrefY] += params_.init_pref_sigma * g.normal();
    if (params_.init_uniform_tau_radius) {
      x[kTau] = b.tau_lo + (b.tau_hi - b.tau_lo) * g.uniform();
      x[kRadius] = b.r_lo + (b.r_hi - b.r_lo) * g.uniform();
    }
    clamp(x, b);
  }
  State mean = State::Zero();
  for (const State& x : track->members) mean += x;
  track->mean = mean / static_cast<double>(track->members.size());
  track->dt_last = dt;
  track->last_time = time;
  const State f = floor_std(params_);
  track->Q = (2.0 * f).cwiseProduct(2.0 * f).asDiagonal();
  tracks_[o.id] = std::move(track);
}

// The updates with the neighbours' observations, once every forecast is known: a track's r is
// also updated from the observations of the neighbours whose forecasts used it.
void EnkfEstimator::update_predicted_tracks() {
  for (auto& [id, track] : tracks_) track->used_by.clear();
  for (auto& [id, track] : tracks_)
    if (track->predicted)
      for (long u : track->used) {
        const auto it = tracks_.find(u);
        if (it != tracks_.end() && it->second->predicted)
          it->second->used_by.push_back(track.get());
      }
  for (auto& [id, track] : tracks_)
    if (track->predicted) {
      update_track(*track);
      track->predicted = false;
    }
}

// A track whose mean or any member is not finite (an overflow the bounds did not foresee) goes
// whole, before anyone's next step reads it as a neighbour.
void EnkfEstimator::drop_non_finite_tracks() {
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    const Track& t = *it->second;
    bool finite = t.mean.allFinite() && (!t.has_propagated || t.propagated.allFinite());
    for (const State& x : t.members) finite = finite && x.allFinite();
    if (finite) {
      ++it;
    } else {
      dropped_.push_back(it->first);
      it = tracks_.erase(it);
    }
  }
}

void EnkfEstimator::refresh_prediction(Track& track) {
  Scratch& s = *scratch_;
  const State& x = track.mean;
  s.gather(track.id, {x[kPx], x[kPy]}, params_);
  AgentParams ap;
  ap.max_speed = params_.max_speed;
  ap.neighbor_dist = params_.neighbor_dist;
  ap.max_neighbors = params_.max_neighbors;
  ap.radius = x[kRadius];
  ap.time_horizon = ap.obstacle_time_horizon = x[kTau];
  const AgentState st{{x[kPx], x[kPy]}, {x[kVx], x[kVy]}, {x[kPrefX], x[kPrefY]}};
  const double dt = track.dt_last;
  const Clock::time_point t0 = Clock::now();
  const Vec2 v =
      s.solver.velocity(st, ap, s.candidates, obstacles_.empty() ? nullptr : &obstacles_, dt)
          .velocity;
  timing_.orca_seconds += seconds_since(t0);
  ++timing_.orca_queries;
  track.propagated = x;
  track.propagated[kVx] = v.x;
  track.propagated[kVy] = v.y;
  track.propagated[kPx] += v.x * dt;
  track.propagated[kPy] += v.y * dt;
  track.has_propagated = true;
}

PedestrianEstimate EnkfEstimator::estimate_of(const Track& t) const {
  PedestrianEstimate e;
  e.id = t.id;
  const State& m = t.mean;
  e.position = {m[kPx], m[kPy]};
  e.velocity = {m[kVx], m[kVy]};
  e.pref_velocity = {m[kPrefX], m[kPrefY]};
  e.predicted_position = {t.propagated[kPx], t.propagated[kPy]};
  // Mean and covariance of P = (τ, r, s) over the members.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> ps;
  ps.reserve(t.members.size());
  for (const State& x : t.members) {
    ps.emplace_back(x[kTau], x[kRadius], std::hypot(x[kPrefX], x[kPrefY]));
    mean += ps.back();
  }
  mean /= static_cast<double>(ps.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& v : ps) cov += (v - mean) * (v - mean).transpose();
  cov /= static_cast<double>(ps.size() - 1);
  e.tau = mean[0];
  e.radius = mean[1];
  e.speed = mean[2];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) e.covariance[static_cast<std::size_t>(3 * i + j)] = cov(i, j);
  if (!t.nis.empty()) {
    double sum = 0;
    for (double v : t.nis) sum += v;
    const double mean_nis = sum / static_cast<double>(t.nis.size());
    e.alpha = mean_nis > 2.0 ? 2.0 / mean_nis : 1.0;
  }
  e.updates = t.updates;
  e.converged = t.updates >= params_.converged_frames;
  e.last_time = t.last_time;
  return e;
}

std::vector<PedestrianEstimate> EnkfEstimator::estimates() const {
  std::vector<PedestrianEstimate> out;
  out.reserve(tracks_.size());
  for (const auto& [id, t] : tracks_) out.push_back(estimate_of(*t));
  return out;
}

void EnkfEstimator::finish_all() {
  for (const auto& [id, t] : tracks_) finished_.push_back(estimate_of(*t));
  tracks_.clear();
  pending_.clear();
}

std::vector<double> EnkfEstimator::members(long id) const {
  const auto it = tracks_.find(id);
  EMONAV_CHECK(it != tracks_.end(), "no initialised track with id " << id);
  std::vector<double> out;
  out.reserve(it->second->members.size() * 8);
  for (const State& x : it->second->members)
    for (int k = 0; k < 8; ++k) out.push_back(x[k]);
  return out;
}

}  // namespace emonav
