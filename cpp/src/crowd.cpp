// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// A crowd of ORCA agents advanced in lock-step (orca.hpp's Crowd); each agent's query is
// OrcaSolver::solve (orca.cpp).
#include "emonav/orca.hpp"

#include <cmath>
#include <utility>

#include "emonav/error.hpp"
#include "emonav/kdtree.hpp"
#include "emonav/limits.hpp"

namespace emonav {

namespace {

std::ostream& operator<<(std::ostream& os, const Vec2& v) {
  return os << '(' << v.x << ", " << v.y << ')';
}

}  // namespace

Crowd::Crowd(const CrowdParams& params, ObstacleMap obstacles)
    : params_(params), obstacles_(std::move(obstacles)), solver_(params.precision) {
  EMONAV_CHECK(std::isfinite(params.time_step) && params.time_step > 0.0,
               "time_step must be finite and > 0, got " << params.time_step);
  limits::check_range(params.time_step, 0, limits::kMaxDuration, "time_step");
}

std::size_t Crowd::add_agent(const AgentState& state, const AgentParams& params) {
  validate(state);
  validate(params);
  states_.push_back(state);
  agent_params_.push_back(params);
  results_.emplace_back();
  return states_.size() - 1;
}

void Crowd::clear() {
  states_.clear();
  agent_params_.clear();
  results_.clear();
}

void Crowd::check_index(std::size_t i) const {
  EMONAV_CHECK(i < states_.size(),
               "agent index " << i << " out of range for a crowd of " << states_.size());
}

const AgentState& Crowd::state(std::size_t i) const {
  check_index(i);
  return states_[i];
}
const AgentParams& Crowd::agent_params(std::size_t i) const {
  check_index(i);
  return agent_params_[i];
}
const OrcaResult& Crowd::result(std::size_t i) const {
  check_index(i);
  return results_[i];
}

void Crowd::set_state(std::size_t i, const AgentState& state) {
  check_index(i);
  validate(state);
  states_[i] = state;
}
void Crowd::set_agent_params(std::size_t i, const AgentParams& params) {
  check_index(i);
  validate(params);
  agent_params_[i] = params;
}
void Crowd::set_position(std::size_t i, const Vec2& position) {
  check_index(i);
  EMONAV_CHECK(is_finite(position),
               "position of agent " << i << " must be finite, got " << position);
  EMONAV_CHECK(limits::in_model(position), "position of agent " << i << " must be within +-"
                                                                << limits::kMaxModelCoordinate
                                                                << " m, got " << position);
  states_[i].position = position;
}
void Crowd::set_velocity(std::size_t i, const Vec2& velocity) {
  check_index(i);
  EMONAV_CHECK(is_finite(velocity),
               "velocity of agent " << i << " must be finite, got " << velocity);
  EMONAV_CHECK(limits::plausible_velocity(velocity),
               "velocity of agent " << i << " must be within +-" << limits::kMaxSpeed
                                    << " m/s, got " << velocity);
  states_[i].velocity = velocity;
}
void Crowd::set_pref_velocity(std::size_t i, const Vec2& pref_velocity) {
  check_index(i);
  EMONAV_CHECK(is_finite(pref_velocity),
               "pref_velocity of agent " << i << " must be finite, got " << pref_velocity);
  EMONAV_CHECK(limits::plausible_velocity(pref_velocity),
               "pref_velocity of agent " << i << " must be within +-" << limits::kMaxSpeed
                                         << " m/s, got " << pref_velocity);
  states_[i].pref_velocity = pref_velocity;
}

void Crowd::build_tree() {
  positions_.resize(states_.size());
  for (std::size_t i = 0; i < states_.size(); ++i) positions_[i] = states_[i].position;
  tree_.build(positions_);
}

OrcaResult Crowd::solve_agent(std::size_t i) {
  const AgentState& s = states_[i];
  const AgentParams& p = agent_params_[i];
  neighbor_buffer_.clear();
  if (p.max_neighbors > 0) {
    tree_.nearest(s.position, p.neighbor_dist * p.neighbor_dist,
                  static_cast<std::size_t>(p.max_neighbors), i, nearest_);
    for (const auto& e : nearest_) {
      const AgentState& o = states_[e.second];
      neighbor_buffer_.push_back({o.position, o.velocity, agent_params_[e.second].radius});
    }
  }
  obstacle_edges_.clear();
  const bool has_obstacles = !obstacles_.empty();
  if (has_obstacles) {
    const double range = p.obstacle_time_horizon * p.max_speed + p.radius;
    obstacles_.query(s.position, range * range, obstacle_edges_);
  }
  return solver_.solve(s, p, neighbor_buffer_.data(), neighbor_buffer_.size(),
                       has_obstacles ? &obstacles_ : nullptr, obstacle_edges_, params_.time_step);
}

OrcaResult Crowd::query(std::size_t i, std::vector<OrcaLine>& lines) {
  check_index(i);
  build_tree();
  const OrcaResult r = solve_agent(i);
  lines = solver_.lines();
  return r;
}

void Crowd::step() {
  const std::size_t n = states_.size();
  build_tree();
  new_velocities_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    results_[i] = solve_agent(i);
    new_velocities_[i] = results_[i].velocity;
  }
  if (params_.precision == Precision::kDouble) {
    for (std::size_t i = 0; i < n; ++i) {
      states_[i].velocity = new_velocities_[i];
      states_[i].position += new_velocities_[i] * params_.time_step;
    }
  } else {  // RVO2's update, in float: p += v·Δt
    const float dt = static_cast<float>(params_.time_step);
    for (std::size_t i = 0; i < n; ++i) {
      states_[i].velocity = new_velocities_[i];
      states_[i].position = Vec2(Vec2f(states_[i].position) + Vec2f(new_velocities_[i]) * dt);
    }
  }
  time_ += params_.time_step;
}

}  // namespace emonav
