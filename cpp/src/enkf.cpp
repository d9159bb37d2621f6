// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/enkf.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <set>

#include "emonav/error.hpp"
#include "emonav/kdtree.hpp"
#include "emonav/orca.hpp"
#include "rng.hpp"

namespace emonav {

namespace {

using State = Eigen::Matrix<double, 8, 1>;
using Matrix8 = Eigen::Matrix<double, 8, 8>;
enum : int { kPx = 0, kPy, kVx, kVy, kPrefX, kPrefY, kTau, kRadius };

std::ostream& operator<<(std::ostream& os, const Vec2& v) {
  return os << '(' << v.x << ", " << v.y << ')';
}

struct Bounds {
  double tau_lo, tau_hi, r_lo, r_hi, s_lo, s_hi;
};

Bounds widened(const EnkfParams& p) {
  const double m = p.bound_margin;
  auto lo = [m](double a, double b, double floor) { return std::max(floor, a - m * (b - a)); };
  auto hi = [m](double a, double b) { return b + m * (b - a); };
  return {lo(p.tau_min, p.tau_max, 1e-3),       hi(p.tau_min, p.tau_max),
          lo(p.radius_min, p.radius_max, 1e-3), hi(p.radius_min, p.radius_max),
          lo(p.speed_min, p.speed_max, 0.0),    hi(p.speed_min, p.speed_max)};
}

// Keeps τ, r and |v_pref| of one member inside the bounds (v_pref rescaled along itself, or set
// along +x at the lower bound when it is zero).
void clamp(State& x, const Bounds& b) {
  x[kTau] = std::clamp(x[kTau], b.tau_lo, b.tau_hi);
  x[kRadius] = std::clamp(x[kRadius], b.r_lo, b.r_hi);
  const double s = std::sqrt(x[kPrefX] * x[kPrefX] + x[kPrefY] * x[kPrefY]);
  if (s < 1e-12) {
    x[kPrefX] = b.s_lo;
    x[kPrefY] = 0.0;
  } else if (s < b.s_lo || s > b.s_hi) {
    const double scale = std::clamp(s, b.s_lo, b.s_hi) / s;
    x[kPrefX] *= scale;
    x[kPrefY] *= scale;
  }
}

// A factor A with A·Aᵀ = Q for a symmetric positive semi-definite Q (a zero floor leaves a zero
// row and column): Cholesky when Q is definite, else LDLᵀ with pivoting and D clipped at 0.
Matrix8 noise_factor(const Matrix8& q) {
  const Eigen::LLT<Matrix8> llt(q);
  if (llt.info() == Eigen::Success) return llt.matrixL();
  const Eigen::LDLT<Matrix8> ldlt(q);
  const Eigen::Matrix<double, 8, 1> d = ldlt.vectorD().cwiseMax(0.0).cwiseSqrt();
  Matrix8 a = Matrix8(ldlt.matrixL()) * d.asDiagonal();
  return ldlt.transpositionsP().transpose() * a;
}

// The normalised innovation squared νᵀS⁻¹ν of observation z against a forecast ensemble, with
// S its position covariance (after the multiplicative inflation the update will apply) + r2·I.
double forecast_nis(const std::vector<State>& members, const Eigen::Vector2d& z, double r2,
                    double inflation) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& x : members) mean += x.head<2>();
  mean /= static_cast<double>(members.size());
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  for (const auto& x : members) {
    const Eigen::Vector2d d = x.head<2>() - mean;
    S += d * d.transpose();
  }
  S *= inflation * inflation / static_cast<double>(members.size() - 1);
  S(0, 0) += r2;
  S(1, 1) += r2;
  if (S.determinant() <= 1e-18) return 0.0;
  const Eigen::Vector2d nu = z - mean;
  return nu.dot(S.inverse() * nu);
}

State floor_std(const EnkfParams& p) {
  State f;
  f << p.floor_position, p.floor_position, p.floor_velocity, p.floor_velocity, p.floor_pref,
      p.floor_pref, p.floor_tau, p.floor_radius;
  return f;
}

}  // namespace

// ----------------------------------------------------------------------------------------------

struct EnkfEstimator::Track {
  long id = 0;
  Rng rng{0};
  std::vector<State> members;
  State mean = State::Zero();
  State propagated = State::Zero();  // f(mean) with dt_last, computed after the last update
  bool has_propagated = false;
  double dt_last = 0;
  double last_time = 0;
  std::deque<State> residuals;  // EM window: x̄_k − f(x̄_{k−1})
  std::deque<double> nis;       // normalised innovation squared of the last updates
  Matrix8 Q = Matrix8::Zero();
  int updates = 0;
  // This frame (between the forecast and the update): the observation, the members' forecast
  // positions, and the ids of the neighbours the forecast used.
  bool predicted = false;
  Vec2 z;
  double dt = 0;
  std::vector<Vec2> forecast;
  std::vector<long> used;
  std::vector<const Track*> used_by;  // the tracks whose forecasts used this one's radii
};

struct EnkfEstimator::Scratch {
  OrcaSolver solver;
  PointKdTree tree;
  std::vector<Vec2> positions;     // snapshot of posterior means
  std::vector<Neighbor> snapshot;  // same, as ORCA neighbours
  std::vector<long> snapshot_ids;
  std::vector<std::pair<double, std::size_t>> nearest;
  std::vector<Neighbor> candidates;
  std::vector<Neighbor> selected;
  std::vector<std::size_t> candidate_index, selected_index;  // their snapshot indices
  std::vector<double> member_radii;  // snapshot: each track's members' r (n × M)
  std::vector<Neighbor> paired;      // `selected` with member m's radii
  std::vector<std::pair<double, const Track*>> observers;  // a track's used_by, by distance
  std::vector<Eigen::Vector2d> augmented;  // their forecast positions (n × M), being updated
  std::vector<Eigen::Matrix2d> gains;      // and their gains for the observation in hand
  std::vector<std::pair<double, std::size_t>> obstacle_edges;
  std::vector<State> before;  // a track's members before the forecast

  // `with_members`: also every track's members' radii (the forecasts with the neighbours'
  // observations pair them; the one-step predictions use the means only).
  void take_snapshot(const std::map<long, std::unique_ptr<Track>>& tracks, const EnkfParams& p,
                     bool with_members) {
    positions.clear();
    snapshot.clear();
    snapshot_ids.clear();
    member_radii.clear();
    for (const auto& [id, t] : tracks) {
      if (with_members)
        for (const State& x : t->members) member_radii.push_back(x[kRadius]);
      const State& m = t->mean;
      positions.push_back({m[kPx], m[kPy]});
      snapshot.push_back({{m[kPx], m[kPy]},
                          {m[kVx], m[kVy]},
                          p.neighbors_estimated_radius ? m[kRadius] : p.neighbor_radius});
      snapshot_ids.push_back(id);
    }
    tree.build(positions);
  }

  // The neighbours of track `id` at `p`: the 2·max_neighbors nearest other tracks within
  // neighbor_dist + 1 m, from which each member's ORCA query selects its own nearest.
  void gather(long id, const Vec2& p, const EnkfParams& params) {
    candidates.clear();
    candidate_index.clear();
    if (params.max_neighbors == 0 || snapshot.empty()) return;
    const auto self = std::lower_bound(snapshot_ids.begin(), snapshot_ids.end(), id);
    const std::size_t exclude = (self != snapshot_ids.end() && *self == id)
                                    ? static_cast<std::size_t>(self - snapshot_ids.begin())
                                    : PointKdTree::kNone;
    const double range = params.neighbor_dist + 1.0;
    tree.nearest(p, range * range, 2 * static_cast<std::size_t>(params.max_neighbors), exclude,
                 nearest);
    for (const auto& e : nearest) {
      candidates.push_back(snapshot[e.second]);
      candidate_index.push_back(e.second);
    }
  }

  // `selected`: the max_neighbors nearest others (not track `id`) within neighbor_dist of p,
  // sorted by distance.
  void select(long id, const Vec2& p, const EnkfParams& params) {
    gather(id, p, params);
    selected.clear();
    selected_index.clear();
    const double range_sq = params.neighbor_dist * params.neighbor_dist;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (selected.size() == static_cast<std::size_t>(params.max_neighbors)) break;
      if (abs_sq(candidates[c].position - p) < range_sq) {
        selected.push_back(candidates[c]);
        selected_index.push_back(candidate_index[c]);
      }
    }
  }
};

// ----------------------------------------------------------------------------------------------

void validate(const EnkfParams& p) {
  EMONAV_CHECK(p.members >= 2, "members must be >= 2, got " << p.members);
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
    EMONAV_CHECK(std::isfinite(value) && value >= 0,
                 name << " must be finite and >= 0, got " << value);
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

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
}  // namespace

void EnkfEstimator::update(double time, const std::vector<Observation>& frame) {
  const Clock::time_point started = Clock::now();
  // Check everything before changing anything.
  EMONAV_CHECK(std::isfinite(time), "frame time is not finite: " << time);
  EMONAV_CHECK(!has_time_ || time > last_time_,
               "frame time " << time << " is not after the previous frame's " << last_time_);
  std::set<long> seen;
  for (const Observation& o : frame) {
    EMONAV_CHECK(is_finite(o.position), "pedestrian " << o.id << " at time " << time
                                                      << " has a non-finite position "
                                                      << o.position);
    EMONAV_CHECK(seen.insert(o.id).second,
                 "pedestrian " << o.id << " appears twice in the frame at time " << time);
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
  const Bounds b = widened(params_);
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
    const double dt = time - pend->second.first;
    const Vec2 z1 = pend->second.second;
    pending_.erase(pend);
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

  // With the neighbours' observations: the updates, once every forecast is known (a track's r
  // is also updated from the observations of the neighbours whose forecasts used it).
  if (neighbor_observations_used()) {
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

  // One more step ahead for every track, among everyone's posterior means: the predicted next
  // position, and f(x̄_k) for the next EM residual.
  scratch_->take_snapshot(tracks_, params_, false);
  for (auto& [id, track] : tracks_) refresh_prediction(*track);
  last_time_ = time;
  has_time_ = true;
  timing_.update_seconds += seconds_since(started);
}

void EnkfEstimator::predict(Track& track, const Vec2& z, double dt) {
  const EnkfParams& p = params_;
  const Bounds b = widened(p);
  Scratch& s = *scratch_;
  const std::size_t m = track.members.size();

  // Predict: ORCA among the neighbours' means, then the random walk x̂ⁱ = f(xⁱ) + qⁱ.
  const Matrix8 L = noise_factor(track.Q);
  // The neighbours and obstacle edges are selected once, at the pedestrian's mean (the members
  // lie within a few σ of it): its max_neighbors nearest within neighbor_dist, and the edges
  // within the largest obstacle range any member can have (τ_max·max_speed + r_max).
  const Vec2 at{track.mean[kPx], track.mean[kPy]};
  s.select(track.id, at, p);
  const ObstacleMap* obstacles = obstacles_.empty() ? nullptr : &obstacles_;
  s.obstacle_edges.clear();
  if (obstacles != nullptr) {
    const double range = b.tau_hi * p.max_speed + b.r_hi;
    obstacles->query(at, range * range, s.obstacle_edges);
  }
  AgentParams ap;
  ap.max_speed = p.max_speed;
  ap.neighbor_dist = p.neighbor_dist;
  ap.max_neighbors = p.max_neighbors;
  // The transition of every member (timed as one block: the ORCA queries the filter cannot
  // avoid), then the random walk x̂ⁱ = f(xⁱ) + qⁱ.
  auto forecast = [&]() {
    const Clock::time_point t0 = Clock::now();
    const bool paired = neighbor_observations_used();
    if (paired) s.paired = s.selected;
    for (std::size_t i = 0; i < m; ++i) {
      State& x = track.members[i];
      ap.radius = x[kRadius];
      ap.time_horizon = ap.obstacle_time_horizon = x[kTau];
      const AgentState st{{x[kPx], x[kPy]}, {x[kVx], x[kVy]}, {x[kPrefX], x[kPrefY]}};
      if (paired)
        for (std::size_t k = 0; k < s.selected.size(); ++k)
          s.paired[k].radius = s.member_radii[s.selected_index[k] * m + i];
      const Neighbor* nb = paired ? s.paired.data() : s.selected.data();
      const Vec2 v =
          s.solver.solve(st, ap, nb, s.selected.size(), obstacles, s.obstacle_edges, dt).velocity;
      x[kVx] = v.x;
      x[kVy] = v.y;
      x[kPx] += v.x * dt;
      x[kPy] += v.y * dt;
    }
    timing_.orca_seconds += seconds_since(t0);
    timing_.orca_queries += m;
    for (State& x : track.members) {
      State xi;
      for (int k = 0; k < 8; ++k) xi[k] = track.rng.normal();
      State q = L * xi;
      // The preferred speed (a trait) walks slower than the heading: scale the part of v_pref's
      // increment along the member's own preferred direction.
      const double speed_sq = x[kPrefX] * x[kPrefX] + x[kPrefY] * x[kPrefY];
      if (p.pref_speed_noise_ratio != 1.0 && speed_sq > 1e-18) {
        const double along = (1.0 - p.pref_speed_noise_ratio) *
                             (q[kPrefX] * x[kPrefX] + q[kPrefY] * x[kPrefY]) / speed_sq;
        q[kPrefX] -= along * x[kPrefX];
        q[kPrefY] -= along * x[kPrefY];
      }
      x += q;
      if (p.inflation == 1.0) clamp(x, b);  // else clamped once, after inflation
    }
  };
  const Eigen::Vector2d zv(z.x, z.y);
  const double r2 = p.measurement_sigma * p.measurement_sigma;
  if (p.maneuver_nis > 0) s.before = track.members;
  forecast();
  if (p.maneuver_nis > 0 && forecast_nis(track.members, zv, r2, p.inflation) > p.maneuver_nis) {
    // A manoeuvre: every other member takes the heading of the displacement observed since the
    // last posterior mean (keeping its preferred speed), and the forecast is redone.
    track.members = s.before;
    const Eigen::Vector2d seen = zv - track.mean.head<2>();
    const double heading = std::atan2(seen.y(), seen.x());
    for (std::size_t i = 1; i < m; i += 2) {
      State& x = track.members[i];
      const double speed = std::hypot(x[kPrefX], x[kPrefY]);
      const double th = heading + p.maneuver_heading_sigma * track.rng.normal();
      x[kPrefX] = speed * std::cos(th);
      x[kPrefY] = speed * std::sin(th);
    }
    forecast();
  }
  if (p.inflation != 1.0) {  // multiplicative inflation of the prior ensemble's spread
    State mean = State::Zero();
    for (const State& x : track.members) mean += x;
    mean /= static_cast<double>(m);
    for (State& x : track.members) {
      x = mean + p.inflation * (x - mean);
      clamp(x, b);
    }
  }
  track.used.clear();
  track.forecast.clear();
  if (neighbor_observations_used()) {
    for (std::size_t k : s.selected_index) track.used.push_back(s.snapshot_ids[k]);
    track.forecast.resize(m);
    for (std::size_t i = 0; i < m; ++i)
      track.forecast[i] = {track.members[i][kPx], track.members[i][kPy]};
  }
  track.z = z;
  track.dt = dt;
  track.predicted = true;
}

void EnkfEstimator::update_track(Track& track) {
  const EnkfParams& p = params_;
  const Bounds b = widened(p);
  const std::size_t m = track.members.size();
  const Vec2 z = track.z;
  const double dt = track.dt;
  const Eigen::Vector2d zv(z.x, z.y);
  const double r2 = p.measurement_sigma * p.measurement_sigma;

  // The nearest tracks whose forecasts used this track's members' radii, and their forecast
  // positions (augmented state): updated with this track's own observation first, then with
  // each one's observation in turn, so that no observation counts twice (serial assimilation).
  Scratch& s = *scratch_;
  s.observers.clear();
  const Vec2 at{track.mean[kPx], track.mean[kPy]};
  for (const Track* j : track.used_by)
    if (j->forecast.size() == m) s.observers.push_back({abs_sq(j->z - at), j});
  std::sort(s.observers.begin(), s.observers.end(),
            [](const auto& a, const auto& c) { return a.first < c.first; });
  const std::size_t n =
      std::min(s.observers.size(), static_cast<std::size_t>(std::max(0, p.neighbor_observations)));
  s.augmented.resize(n * m);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t i = 0; i < m; ++i) {
      const Vec2& f = s.observers[k].second->forecast[i];
      s.augmented[k * m + i] = {f.x, f.y};
    }
  auto augmented_mean = [&](std::size_t k) {
    Eigen::Vector2d a = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < m; ++i) a += s.augmented[k * m + i];
    return Eigen::Vector2d(a / static_cast<double>(m));
  };

  s.gains.assign(n, Eigen::Matrix2d::Zero());  // whether or not the own update below runs

  // Update with perturbed observations.
  State mean = State::Zero();
  for (const State& x : track.members) mean += x;
  mean /= static_cast<double>(m);
  Eigen::Matrix<double, 8, 2> pht = Eigen::Matrix<double, 8, 2>::Zero();
  for (const State& x : track.members) {
    const State d = x - mean;
    pht.col(0) += d * d[kPx];
    pht.col(1) += d * d[kPy];
  }
  pht /= static_cast<double>(m - 1);
  Eigen::Matrix2d S = pht.topRows<2>();
  S(0, 0) += r2;
  S(1, 1) += r2;
  const double det_s = S.determinant();
  if (det_s > 1e-18) {  // a collapsed ensemble with exact measurements carries no information
    const Eigen::Matrix2d S_inv = S.inverse();
    const Eigen::Matrix<double, 8, 2> K = pht * S_inv;
    // The augmented positions' gains: their covariance with this track's forecast position.
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector2d a = augmented_mean(k);
      Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
      for (std::size_t i = 0; i < m; ++i)
        c += (s.augmented[k * m + i] - a) *
             (track.members[i].head<2>() - mean.head<2>()).transpose();
      s.gains[k] = c / static_cast<double>(m - 1) * S_inv;
    }
    const Eigen::Vector2d innovation = zv - mean.head<2>();
    track.nis.push_back(innovation.dot(S_inv * innovation));
    if (static_cast<int>(track.nis.size()) > p.em_window) track.nis.pop_front();
    for (std::size_t i = 0; i < m; ++i) {
      State& x = track.members[i];
      const Eigen::Vector2d noisy(zv.x() + p.measurement_sigma * track.rng.normal(),
                                  zv.y() + p.measurement_sigma * track.rng.normal());
      const Eigen::Vector2d nu = noisy - x.head<2>();
      x += K * nu;
      clamp(x, b);
      for (std::size_t k = 0; k < n; ++k) s.augmented[k * m + i] += s.gains[k] * nu;
    }
  }
  // Then r from each such neighbour's observation against its forecast, through their
  // covariance (its transition saw this track with each member's radius).
  for (std::size_t k = 0; k < n; ++k) {
    const Track& j = *s.observers[k].second;
    const Eigen::Vector2d yk = augmented_mean(k);
    double rbar = 0;
    for (const State& x : track.members) rbar += x[kRadius];
    rbar /= static_cast<double>(m);
    Eigen::Matrix2d Sj = Eigen::Matrix2d::Zero();
    Eigen::RowVector2d cr = Eigen::RowVector2d::Zero();
    for (std::size_t i = 0; i < m; ++i) {
      const Eigen::Vector2d dy = s.augmented[k * m + i] - yk;
      Sj += dy * dy.transpose();
      cr += (track.members[i][kRadius] - rbar) * dy.transpose();
    }
    Sj /= static_cast<double>(m - 1);
    cr /= static_cast<double>(m - 1);
    Sj(0, 0) += r2;
    Sj(1, 1) += r2;
    if (Sj.determinant() <= 1e-18) continue;
    const Eigen::Matrix2d Sj_inv = Sj.inverse();
    // The later neighbours' augmented positions: their covariance with this one's.
    for (std::size_t l = k + 1; l < n; ++l) {
      const Eigen::Vector2d a = augmented_mean(l);
      Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
      for (std::size_t i = 0; i < m; ++i)
        c += (s.augmented[l * m + i] - a) * (s.augmented[k * m + i] - yk).transpose();
      s.gains[l] = c / static_cast<double>(m - 1) * Sj_inv;
    }
    const Eigen::RowVector2d kr = p.neighbor_gain * cr * Sj_inv;
    for (std::size_t i = 0; i < m; ++i) {
      const Eigen::Vector2d noisy(j.z.x + p.measurement_sigma * track.rng.normal(),
                                  j.z.y + p.measurement_sigma * track.rng.normal());
      const Eigen::Vector2d nu = noisy - s.augmented[k * m + i];
      State& x = track.members[i];
      x[kRadius] += kr.dot(nu);
      clamp(x, b);
      for (std::size_t l = k + 1; l < n; ++l) s.augmented[l * m + i] += s.gains[l] * nu;
    }
  }
  if (det_s > 1e-18 || n > 0) {
    mean.setZero();
    for (const State& x : track.members) mean += x;
    mean /= static_cast<double>(m);
  }
  track.mean = mean;
  ++track.updates;

  // EM: re-estimate Q from the window of residuals x̄_k − f(x̄_{k−1}) (same Δt only).
  if (track.has_propagated && std::fabs(dt - track.dt_last) < 1e-9) {
    track.residuals.push_back(mean - track.propagated);
    if (static_cast<int>(track.residuals.size()) > p.em_window) track.residuals.pop_front();
  }
  const State f = floor_std(p);
  if (track.residuals.size() >= 2) {
    Matrix8 q = Matrix8::Zero();
    for (const State& e : track.residuals) q += e * e.transpose();
    track.Q = q / static_cast<double>(track.residuals.size());
    track.Q.diagonal() += f.cwiseProduct(f);
  } else {
    track.Q = (2.0 * f).cwiseProduct(2.0 * f).asDiagonal();
  }
  // τ, r (and v_pref without em_pref): a fixed random walk of their floors.
  for (int k = p.em_pref ? kTau : kPrefX; k < 8; ++k) {
    track.Q.row(k).setZero();
    track.Q.col(k).setZero();
    track.Q(k, k) = f[k] * f[k];
  }
  track.dt_last = dt;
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
