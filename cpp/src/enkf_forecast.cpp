// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The estimator's forecast of one track: the transition f of every member (ORCA among the
// neighbours' means) and the random walk x̂ⁱ = f(xⁱ) + qⁱ, redone with re-aimed members after a
// manoeuvre, then the multiplicative inflation.
#include "emonav/enkf.hpp"

#include <Eigen/Dense>
#include <chrono>
#include <cmath>

#include "emonav/orca.hpp"
#include "enkf_internal.hpp"

namespace emonav {

namespace {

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

}  // namespace

void EnkfEstimator::predict(Track& track, const Vec2& z, double dt) {
  const EnkfParams& p = params_;
  const Bounds b = widened(p);
  Scratch& s = *scratch_;
  const std::size_t m = track.members.size();

  // Predict: ORCA among the neighbours' means, then the random walk x̂ⁱ = f(xⁱ) + qⁱ.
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
  const Eigen::Vector2d zv(z.x, z.y);
  const double r2 = p.measurement_sigma * p.measurement_sigma;
  if (p.maneuver_nis > 0) s.before = track.members;
  forecast_members(track, dt);
  if (p.maneuver_nis > 0 && forecast_nis(track.members, zv, r2, p.inflation) > p.maneuver_nis) {
    // A manoeuvre: the forecast is redone with re-aimed members.
    track.members = s.before;
    reaim_members(track, z);
    forecast_members(track, dt);
  }
  if (p.inflation != 1.0) inflate(track);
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

// The transition of every member among the selected neighbours (timed as one block: the ORCA
// queries the filter cannot avoid), then the random walk x̂ⁱ = f(xⁱ) + qⁱ.
void EnkfEstimator::forecast_members(Track& track, double dt) {
  const EnkfParams& p = params_;
  const Bounds b = widened(p);
  Scratch& s = *scratch_;
  const std::size_t m = track.members.size();
  const Matrix8 L = noise_factor(track.Q);
  const ObstacleMap* obstacles = obstacles_.empty() ? nullptr : &obstacles_;
  AgentParams ap;
  ap.max_speed = p.max_speed;
  ap.neighbor_dist = p.neighbor_dist;
  ap.max_neighbors = p.max_neighbors;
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
}

// A manoeuvre: every other member takes the heading of the displacement observed since the last
// posterior mean (keeping its preferred speed).
void EnkfEstimator::reaim_members(Track& track, const Vec2& z) {
  const EnkfParams& p = params_;
  const std::size_t m = track.members.size();
  const Eigen::Vector2d zv(z.x, z.y);
  const Eigen::Vector2d seen = zv - track.mean.head<2>();
  const double heading = std::atan2(seen.y(), seen.x());
  for (std::size_t i = 1; i < m; i += 2) {
    State& x = track.members[i];
    const double speed = std::hypot(x[kPrefX], x[kPrefY]);
    const double th = heading + p.maneuver_heading_sigma * track.rng.normal();
    x[kPrefX] = speed * std::cos(th);
    x[kPrefY] = speed * std::sin(th);
  }
}

// Multiplicative inflation of the prior ensemble's spread, then the bounds.
void EnkfEstimator::inflate(Track& track) {
  const EnkfParams& p = params_;
  const Bounds b = widened(p);
  const std::size_t m = track.members.size();
  State mean = State::Zero();
  for (const State& x : track.members) mean += x;
  mean /= static_cast<double>(m);
  for (State& x : track.members) {
    x = mean + p.inflation * (x - mean);
    clamp(x, b);
  }
}

}  // namespace emonav
