// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// Predictor::predict: the roll-out (prediction.hpp "Local model"), the simpler components beside
// it and their online blend (forecast_adapter.hpp).
#include <algorithm>
#include <cmath>
#include <ostream>

#include "emonav/error.hpp"
#include "emonav/limits.hpp"
#include "emonav/params.hpp"
#include "emonav/prediction.hpp"

namespace emonav {

namespace {

std::ostream& operator<<(std::ostream& os, const Vec2& v) {
  return os << '(' << v.x << ", " << v.y << ')';
}

std::size_t steps_of(double horizon, double dt) {
  return static_cast<std::size_t>(std::max(1.0, std::round(horizon / dt)));
}

constexpr std::size_t component(ForecastComponent c) { return static_cast<std::size_t>(c); }

}  // namespace

Prediction Predictor::predict(const std::vector<PredictionAgent>& agents) {
  return predict(agents, params_.horizon, params_.dt);
}

void Predictor::check_agents(const std::vector<PredictionAgent>& agents) {
  sorted_ids_.clear();
  for (const PredictionAgent& a : agents) {
    EMONAV_CHECK(is_finite(a.position) && is_finite(a.velocity) && is_finite(a.pref_velocity),
                 "agent " << a.id << " is not finite: position " << a.position << ", velocity "
                          << a.velocity << ", pref_velocity " << a.pref_velocity);
    EMONAV_CHECK(std::isfinite(a.tau) && a.tau > 0.0,
                 "agent " << a.id << ": tau must be finite and > 0, got " << a.tau);
    EMONAV_CHECK(std::isfinite(a.radius) && a.radius > 0.0,
                 "agent " << a.id << ": radius must be finite and > 0, got " << a.radius);
    EMONAV_CHECK(
        std::isfinite(a.position_sigma) && a.position_sigma >= 0.0,
        "agent " << a.id << ": position_sigma must be finite and >= 0, got " << a.position_sigma);
    EMONAV_CHECK(limits::in_world(a.position) && limits::plausible_velocity(a.velocity) &&
                     limits::plausible_velocity(a.pref_velocity),
                 "agent " << a.id << " out of range: position " << a.position << " (within +-"
                          << limits::kMaxCoordinate << " m), velocity " << a.velocity
                          << ", pref_velocity " << a.pref_velocity << " (within +-"
                          << limits::kMaxSpeed << " m/s)");
    limits::check_range(a.tau, 0, limits::kMaxDuration, "agent tau");
    limits::check_range(a.radius, 0, limits::kMaxRadius, "agent radius");
    limits::check_range(a.position_sigma, 0, limits::kMaxDistance, "agent position_sigma");
    sorted_ids_.push_back(a.id);
  }
  std::sort(sorted_ids_.begin(), sorted_ids_.end());
  const auto dup = std::adjacent_find(sorted_ids_.begin(), sorted_ids_.end());
  EMONAV_CHECK(dup == sorted_ids_.end(), "id " << *dup << " appears twice among the agents");
}

void Predictor::start_roll_out(const std::vector<PredictionAgent>& agents) {
  const std::size_t n = agents.size();
  states_.resize(n);
  agent_params_.resize(n);
  pref_speed_.resize(n);
  positions_.resize(n);
  new_velocities_.resize(n);
  const double b = params_.pref_blend;
  for (std::size_t i = 0; i < n; ++i) {
    const PredictionAgent& a = agents[i];
    const Vec2 pref = (1.0 - b) * a.velocity + b * a.pref_velocity;
    states_[i] = {a.position, a.velocity, pref};
    pref_speed_[i] = norm(pref);
    AgentParams& p = agent_params_[i];
    p.radius = a.radius;
    p.time_horizon = p.obstacle_time_horizon = a.tau;
    p.max_speed = params_.max_speed;
    p.neighbor_dist = params_.neighbor_dist;
    p.max_neighbors = params_.max_neighbors;
  }
}

// One decision's velocities: ORCA per agent (RVO2 semantics) or, without half-planes, v_pref
// clipped to the speed disc (what ORCA's program returns then).
void Predictor::orca_velocities(bool interact, double decision_dt) {
  const std::size_t n = states_.size();
  const bool has_obstacles = !obstacles_.empty();
  const std::size_t k_max = static_cast<std::size_t>(params_.max_neighbors);
  const double range_sq = params_.neighbor_dist * params_.neighbor_dist;
  const double max_speed_sq = params_.max_speed * params_.max_speed;
  const double group_sq = params_.group_speed * params_.group_speed;
  interact = interact && n > 1 && k_max > 0 && range_sq > 0.0;
  if (interact) {
    for (std::size_t i = 0; i < n; ++i) positions_[i] = states_[i].position;
    tree_.build(positions_);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const AgentState& s = states_[i];
    const AgentParams& p = agent_params_[i];
    neighbors_.clear();
    if (interact) {
      tree_.nearest(s.position, range_sq, k_max, i, nearest_);
      const double clearance = p.radius + params_.neighbor_radius;
      for (const auto& e : nearest_) {
        const AgentState& o = states_[e.second];
        if (e.first < clearance * clearance && abs_sq(o.velocity - s.velocity) < group_sq)
          continue;  // a companion (see the header)
        neighbors_.push_back({o.position, o.velocity, params_.neighbor_radius});
      }
    }
    obstacle_edges_.clear();
    if (has_obstacles) {
      const double range = p.obstacle_time_horizon * p.max_speed + p.radius;
      obstacles_.query(s.position, range * range, obstacle_edges_);
    }
    if (neighbors_.empty() && obstacle_edges_.empty()) {
      const double sq = abs_sq(s.pref_velocity);
      new_velocities_[i] = sq > max_speed_sq ? s.pref_velocity * (params_.max_speed / std::sqrt(sq))
                                             : s.pref_velocity;
      continue;
    }
    new_velocities_[i] =
        solver_
            .solve(s, p, neighbors_.data(), neighbors_.size(),
                   has_obstacles ? &obstacles_ : nullptr, obstacle_edges_, decision_dt)
            .velocity;
  }
}

// The roll-out from start_roll_out's states, positions into out (agents × steps); `interact`
// false: nobody reacts to anybody (the heading field and obstacles still act).
void Predictor::roll_out(std::size_t steps, double dt, bool interact, Vec2* out) {
  const std::size_t n = states_.size();
  const bool use_field = params_.use_patterns && !cells_.empty();
  const bool use_exits = params_.use_exits && !exits_.empty();
  const std::size_t every =
      static_cast<std::size_t>(std::max(1.0, std::round(params_.orca_interval / dt)));
  for (std::size_t k = 0; k < steps; ++k) {
    if (k % every == 0) {
      const double decision_dt = dt * static_cast<double>(std::min(every, steps - k));
      const double w = 1.0 - std::exp(-decision_dt / params_.pattern_time);
      // Global patterns: turn each moving agent's preferred heading into the learnt field.
      for (std::size_t i = 0; (use_field || use_exits) && i < n; ++i) {
        const double s = pref_speed_[i];
        if (s < params_.pattern_min_speed || !(s > 0.0)) continue;
        AgentState& st = states_[i];
        Vec2 m;
        if (!(use_field && pattern_heading(st.position, st.pref_velocity, m)) &&
            !(use_exits && exit_direction(st.position, st.pref_velocity, m)))
          continue;
        const Vec2 d = (1.0 - w) * (st.pref_velocity / s) + w * m;
        const double dn = norm(d);
        if (dn > 1e-9) st.pref_velocity = d * (s / dn);
      }
      orca_velocities(interact, decision_dt);
      for (std::size_t i = 0; i < n; ++i) states_[i].velocity = new_velocities_[i];
    }
    for (std::size_t i = 0; i < n; ++i) {  // between decisions: keep walking
      states_[i].position += states_[i].velocity * dt;
      out[i * steps + k] = states_[i].position;
    }
  }
}

// The track's last observed step as a velocity; the agent's own velocity when the track was not
// in the last observed frame or has one observation only.
Vec2 Predictor::last_step_velocity(const PredictionAgent& a) const {
  const auto it = tracks_.find(a.id);
  if (it == tracks_.end()) return a.velocity;
  const TrackSample& t = it->second;
  if (t.last_time != last_time_ || !(t.last_time > t.prev_time)) return a.velocity;
  return (t.last - t.prev) / (t.last_time - t.prev_time);
}

// Output = Σ_j w_j(t) component_j(t), σ = scale(t) · g · σ_prior (forecast_adapter.hpp).
void Predictor::blend(const std::vector<PredictionAgent>& agents, Prediction& out) {
  const std::size_t n = agents.size();
  const std::size_t steps = out.steps;
  const std::size_t m = n * steps;
  factors_.resize(n);
  for (std::size_t i = 0; i < n; ++i) factors_[i] = adapter_.agent_factor(agents[i].id);
  for (std::size_t k = 0; k < steps; ++k) {
    const double lead = out.dt * static_cast<double>(k + 1);
    const BlendWeights w = adapter_.weights(lead);
    const double scale = adapter_.spread_scale(lead);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t e = i * steps + k;
      Vec2 p;
      for (std::size_t j = 0; j < kForecastComponents; ++j) p += w[j] * components_[j * m + e];
      out.positions[e] = p;
      out.sigma[e] = scale * factors_[i] * sigma_prior_[e];
    }
  }
}

Prediction Predictor::predict(const std::vector<PredictionAgent>& agents, double horizon,
                              double dt) {
  EMONAV_CHECK(std::isfinite(horizon) && horizon > 0.0,
               "horizon must be finite and > 0, got " << horizon);
  EMONAV_CHECK(std::isfinite(dt) && dt > 0.0, "dt must be finite and > 0, got " << dt);
  limits::check_horizon(horizon, dt, "horizon", "dt");
  check_agents(agents);
  const std::size_t n = agents.size();
  const std::size_t steps = steps_of(horizon, dt);
  Prediction out;
  out.dt = dt;
  out.steps = steps;
  out.ids.resize(n);
  out.positions.resize(n * steps);
  out.sigma.resize(n * steps);
  sigma_prior_.resize(n * steps);
  for (std::size_t i = 0; i < n; ++i) {
    const PredictionAgent& a = agents[i];
    out.ids[i] = a.id;
    // Spread: σ(t) = sqrt(σ₀² + ((a + c·s)·t)²), s the initial preferred speed (see the header).
    const double s =
        norm((1.0 - params_.pref_blend) * a.velocity + params_.pref_blend * a.pref_velocity);
    const double rate = params_.spread_rate + params_.spread_speed_rate * s;
    for (std::size_t k = 0; k < steps; ++k) {
      const double g = rate * dt * static_cast<double>(k + 1);
      sigma_prior_[i * steps + k] = std::sqrt(a.position_sigma * a.position_sigma + g * g);
    }
  }
  start_roll_out(agents);
  if (!params_.adapt) {
    roll_out(steps, dt, true, out.positions.data());
    out.sigma = sigma_prior_;
    return out;
  }
  const std::size_t m = n * steps;
  components_.resize(kForecastComponents * m);
  roll_out(steps, dt, true, components_.data() + component(ForecastComponent::kRollout) * m);
  start_roll_out(agents);
  roll_out(steps, dt, false, components_.data() + component(ForecastComponent::kFreeRollout) * m);
  for (std::size_t i = 0; i < n; ++i) {
    const PredictionAgent& a = agents[i];
    const Vec2 v_last = last_step_velocity(a);
    for (std::size_t k = 0; k < steps; ++k) {
      const double t = dt * static_cast<double>(k + 1);
      const std::size_t e = i * steps + k;
      components_[component(ForecastComponent::kVelocity) * m + e] = a.position + a.velocity * t;
      components_[component(ForecastComponent::kLastStep) * m + e] = a.position + v_last * t;
      components_[component(ForecastComponent::kStationary) * m + e] = a.position;
    }
  }
  blend(agents, out);
  bool has = false;
  const double last = adapter_.last_record(has);
  if (has_time_ && (!has || last_time_ - last >= params_.adapt_interval - 1e-9) &&
      (!has || last_time_ > last))
    adapter_.record(last_time_, dt, steps, out.ids, components_, out.positions, sigma_prior_,
                    factors_);
  return out;
}

}  // namespace emonav
