// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
// The estimator's private pieces (enkf.hpp), shared by its three sources: enkf.cpp (frames and
// tracks), enkf_forecast.cpp (the transition, the manoeuvres, the inflation) and enkf_update.cpp
// (the perturbed-observation update, the neighbours' observations, the EM re-estimation of Q).

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <memory>
#include <vector>

#include "emonav/enkf.hpp"
#include "emonav/kdtree.hpp"
#include "emonav/limits.hpp"
#include "emonav/orca.hpp"
#include "rng.hpp"

namespace emonav::detail {

using State = Eigen::Matrix<double, 8, 1>;
using Matrix8 = Eigen::Matrix<double, 8, 8>;
enum : int { kPx = 0, kPy, kVx, kVy, kPrefX, kPrefY, kTau, kRadius };

struct Bounds {
  double tau_lo, tau_hi, r_lo, r_hi, s_lo, s_hi;
};

inline Bounds widened(const EnkfParams& p) {
  const double m = p.bound_margin;
  auto lo = [m](double a, double b, double floor) { return std::max(floor, a - m * (b - a)); };
  auto hi = [m](double a, double b) { return b + m * (b - a); };
  return {lo(p.tau_min, p.tau_max, 1e-3),       hi(p.tau_min, p.tau_max),
          lo(p.radius_min, p.radius_max, 1e-3), hi(p.radius_min, p.radius_max),
          lo(p.speed_min, p.speed_max, 0.0),    hi(p.speed_min, p.speed_max)};
}

// Keeps τ, r and |v_pref| of one member inside the bounds (v_pref rescaled along itself, or set
// along +x at the lower bound when it is zero).
inline void clamp(State& x, const Bounds& b) {
  // No velocity beyond limits.hpp's: a jump the caller let through must not leave the models'
  // ranges (ORCA refuses such a neighbour).
  const double v = std::sqrt(x[kVx] * x[kVx] + x[kVy] * x[kVy]);
  if (v > limits::kMaxSpeed) {
    x[kVx] *= limits::kMaxSpeed / v;
    x[kVy] *= limits::kMaxSpeed / v;
  }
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

inline State floor_std(const EnkfParams& p) {
  State f;
  f << p.floor_position, p.floor_position, p.floor_velocity, p.floor_velocity, p.floor_pref,
      p.floor_pref, p.floor_tau, p.floor_radius;
  return f;
}

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace emonav::detail

namespace emonav {

// The estimator's sources use these unqualified.
using detail::Bounds;
using detail::clamp;
using detail::Clock;
using detail::floor_std;
using detail::kPrefX;
using detail::kPrefY;
using detail::kPx;
using detail::kPy;
using detail::kRadius;
using detail::kTau;
using detail::kVx;
using detail::kVy;
using detail::Matrix8;
using detail::seconds_since;
using detail::State;
using detail::widened;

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

}  // namespace emonav
