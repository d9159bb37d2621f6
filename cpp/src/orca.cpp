// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// ORCA's velocity query: the half-planes of the neighbouring agents and of the obstacle edges
// (orca_obstacles.cpp), then the linear programs (orca_lp.cpp); OrcaSolver. The crowd: crowd.cpp.
#include "emonav/orca.hpp"

#include <cmath>
#include <memory>

#include "emonav/error.hpp"
#include "emonav/limits.hpp"
#include "orca_internal.hpp"

namespace emonav {

namespace {

using detail::add_obstacle_lines;
using detail::Line;
using detail::linear_program2;
using detail::linear_program3;
using detail::unit_or;

std::ostream& operator<<(std::ostream& os, const Vec2& v) {
  return os << '(' << v.x << ", " << v.y << ')';
}

// The reciprocal half-plane of one neighbouring agent (van den Berg 2011, §4), appended.
template <class T>
void add_agent_line(const Vec2T<T>& position, const Vec2T<T>& velocity, T radius, T inv_tau,
                    T time_step, const Vec2T<T>& other_position, const Vec2T<T>& other_velocity,
                    T other_radius, std::vector<Line<T>>& lines) {
  using V = Vec2T<T>;
  const V rel_position = other_position - position;
  const V rel_velocity = velocity - other_velocity;
  const T dist_sq = abs_sq(rel_position);
  const T combined_radius = radius + other_radius;
  const T combined_radius_sq = combined_radius * combined_radius;

  Line<T> line;
  V u;
  if (dist_sq > combined_radius_sq) {
    const V w = rel_velocity - inv_tau * rel_position;  // from the cut-off centre
    const T w_length_sq = abs_sq(w);
    const T dot_product = dot(w, rel_position);
    if (dot_product < T(0) && dot_product * dot_product > combined_radius_sq * w_length_sq) {
      // Project on the cut-off circle.
      const T w_length = std::sqrt(w_length_sq);
      const V unit_w = w / w_length;
      line.direction = {unit_w.y, -unit_w.x};
      u = (combined_radius * inv_tau - w_length) * unit_w;
    } else {
      // Project on the nearer leg.
      const T leg = std::sqrt(dist_sq - combined_radius_sq);
      if (det(rel_position, w) > T(0)) {
        line.direction = V{rel_position.x * leg - rel_position.y * combined_radius,
                           rel_position.x * combined_radius + rel_position.y * leg} /
                         dist_sq;
      } else {
        line.direction = -V{rel_position.x * leg + rel_position.y * combined_radius,
                            -rel_position.x * combined_radius + rel_position.y * leg} /
                         dist_sq;
      }
      u = dot(rel_velocity, line.direction) * line.direction - rel_velocity;
    }
  } else {
    // Already overlapping: resolve within one time step (cut-off circle of radius r/Δt).
    const T inv_dt = T(1) / time_step;
    const V w = rel_velocity - inv_dt * rel_position;
    const T w_length = norm(w);
    // Degenerate w = 0 (same point, same velocity): push away along the offset, else along +x.
    const V unit_w = w_length > T(1e-12) ? w / w_length : unit_or(-rel_position, V{1, 0});
    line.direction = {unit_w.y, -unit_w.x};
    u = (combined_radius * inv_dt - w_length) * unit_w;
  }
  // Each agent takes half of the responsibility for avoiding the collision (reciprocity).
  line.point = velocity + T(0.5) * u;
  lines.push_back(line);
}

// The whole query in precision T: lines (obstacles first), then the linear programs.
template <class T>
OrcaResult solve_in(const AgentState& agent, const AgentParams& params, const Neighbor* selected,
                    std::size_t num_selected, const ObstacleMap* obstacles,
                    const std::vector<std::pair<double, std::size_t>>& obstacle_edges,
                    double time_step, std::vector<Line<T>>& lines,
                    std::vector<Line<T>>& projected) {
  using V = Vec2T<T>;
  const V position(agent.position);
  const V velocity(agent.velocity);
  const T radius = static_cast<T>(params.radius);
  lines.clear();
  if (obstacles != nullptr && !obstacle_edges.empty())
    add_obstacle_lines(position, velocity, radius, static_cast<T>(params.obstacle_time_horizon),
                       *obstacles, obstacle_edges, lines);
  const std::size_t num_obstacle_lines = lines.size();
  const T inv_tau = T(1) / static_cast<T>(params.time_horizon);
  for (std::size_t i = 0; i < num_selected; ++i)
    add_agent_line(position, velocity, radius, inv_tau, static_cast<T>(time_step),
                   V(selected[i].position), V(selected[i].velocity),
                   static_cast<T>(selected[i].radius), lines);

  OrcaResult result;
  result.num_obstacle_lines = num_obstacle_lines;
  result.num_agent_lines = lines.size() - num_obstacle_lines;
  const T max_speed = static_cast<T>(params.max_speed);
  V velocity_out;
  const std::size_t fail =
      linear_program2(lines, max_speed, V(agent.pref_velocity), false, velocity_out);
  if (fail < lines.size()) {
    result.feasible = false;
    linear_program3(lines, num_obstacle_lines, fail, max_speed, velocity_out, projected);
  }
  result.velocity = Vec2(velocity_out);
  return result;
}

}  // namespace

struct OrcaSolver::Buffers {
  std::vector<Line<double>> lines_d, projected_d;
  std::vector<Line<float>> lines_f, projected_f;
};

OrcaSolver::OrcaSolver(Precision precision)
    : precision_(precision), impl_(std::make_unique<Buffers>()) {}
OrcaSolver::OrcaSolver(const OrcaSolver& other)
    : precision_(other.precision_), impl_(std::make_unique<Buffers>()) {}
OrcaSolver& OrcaSolver::operator=(const OrcaSolver& other) {
  precision_ = other.precision_;
  return *this;
}
OrcaSolver::OrcaSolver(OrcaSolver&&) noexcept = default;
OrcaSolver& OrcaSolver::operator=(OrcaSolver&&) noexcept = default;
OrcaSolver::~OrcaSolver() = default;

void validate(const AgentParams& p) {
  EMONAV_CHECK(std::isfinite(p.radius) && p.radius > 0.0,
               "radius must be finite and > 0, got " << p.radius);
  EMONAV_CHECK(std::isfinite(p.time_horizon) && p.time_horizon > 0.0,
               "time_horizon must be finite and > 0, got " << p.time_horizon);
  EMONAV_CHECK(std::isfinite(p.obstacle_time_horizon) && p.obstacle_time_horizon > 0.0,
               "obstacle_time_horizon must be finite and > 0, got " << p.obstacle_time_horizon);
  EMONAV_CHECK(std::isfinite(p.max_speed) && p.max_speed >= 0.0,
               "max_speed must be finite and >= 0, got " << p.max_speed);
  EMONAV_CHECK(std::isfinite(p.neighbor_dist) && p.neighbor_dist >= 0.0,
               "neighbor_dist must be finite and >= 0, got " << p.neighbor_dist);
  EMONAV_CHECK(p.max_neighbors >= 0, "max_neighbors must be >= 0, got " << p.max_neighbors);
  limits::check_range(p.radius, 0, limits::kMaxRadius, "radius");
  limits::check_range(p.time_horizon, 0, limits::kMaxDuration, "time_horizon");
  limits::check_range(p.obstacle_time_horizon, 0, limits::kMaxDuration, "obstacle_time_horizon");
  limits::check_range(p.max_speed, 0, limits::kMaxSpeed, "max_speed");
  limits::check_range(p.neighbor_dist, 0, limits::kMaxDistance, "neighbor_dist");
}

void validate(const AgentState& s) {
  EMONAV_CHECK(is_finite(s.position), "position must be finite, got " << s.position);
  EMONAV_CHECK(is_finite(s.velocity), "velocity must be finite, got " << s.velocity);
  EMONAV_CHECK(is_finite(s.pref_velocity), "pref_velocity must be finite, got " << s.pref_velocity);
  EMONAV_CHECK(limits::in_model(s.position), "position must be within +-"
                                                 << limits::kMaxModelCoordinate << " m, got "
                                                 << s.position);
  EMONAV_CHECK(limits::plausible_velocity(s.velocity),
               "velocity must be within +-" << limits::kMaxSpeed << " m/s, got " << s.velocity);
  EMONAV_CHECK(limits::plausible_velocity(s.pref_velocity), "pref_velocity must be within +-"
                                                                << limits::kMaxSpeed << " m/s, got "
                                                                << s.pref_velocity);
}

OrcaResult OrcaSolver::velocity(const AgentState& agent, const AgentParams& params,
                                const Neighbor* neighbors, std::size_t num_neighbors,
                                const ObstacleMap* obstacles, double time_step) {
  validate(params);
  validate(agent);
  EMONAV_CHECK(std::isfinite(time_step) && time_step > 0.0,
               "time_step must be finite and > 0, got " << time_step);
  limits::check_range(time_step, 0, limits::kMaxDuration, "time_step");
  EMONAV_CHECK(num_neighbors == 0 || neighbors != nullptr,
               "neighbors is null but num_neighbors is " << num_neighbors);

  // Neighbour selection as in a crowd step: the max_neighbors nearest within neighbor_dist,
  // sorted by distance (insertion keeps the first-seen of equals first).
  const std::size_t k = static_cast<std::size_t>(params.max_neighbors);
  double range_sq = params.neighbor_dist * params.neighbor_dist;
  nearest_.clear();
  for (std::size_t i = 0; i < num_neighbors && k > 0; ++i) {
    const Neighbor& n = neighbors[i];
    EMONAV_CHECK(limits::in_model(n.position) && limits::plausible_velocity(n.velocity),
                 "neighbor " << i << " is not finite or out of range: position " << n.position
                             << ", velocity " << n.velocity);
    EMONAV_CHECK(std::isfinite(n.radius) && n.radius > 0.0 && n.radius <= limits::kMaxRadius,
                 "neighbor " << i << " radius must be finite and in (0, " << limits::kMaxRadius
                             << "], got " << n.radius);
    const double d = abs_sq(n.position - agent.position);
    if (!(d < range_sq)) continue;
    if (nearest_.size() < k) nearest_.emplace_back(d, i);
    std::size_t j = nearest_.size() - 1;
    while (j > 0 && d < nearest_[j - 1].first) {
      nearest_[j] = nearest_[j - 1];
      --j;
    }
    nearest_[j] = {d, i};
    if (nearest_.size() == k) range_sq = nearest_.back().first;
  }
  selected_.clear();
  for (const auto& e : nearest_) selected_.push_back(neighbors[e.second]);

  obstacle_edges_.clear();
  if (obstacles != nullptr && !obstacles->empty()) {
    const double range = params.obstacle_time_horizon * params.max_speed + params.radius;
    obstacles->query(agent.position, range * range, obstacle_edges_);
  }
  return solve(agent, params, selected_.data(), selected_.size(), obstacles, obstacle_edges_,
               time_step);
}

OrcaResult OrcaSolver::solve(const AgentState& agent, const AgentParams& params,
                             const Neighbor* selected, std::size_t num_selected,
                             const ObstacleMap* obstacles,
                             const std::vector<std::pair<double, std::size_t>>& obstacle_edges,
                             double time_step) {
  if (precision_ == Precision::kDouble)
    return solve_in<double>(agent, params, selected, num_selected, obstacles, obstacle_edges,
                            time_step, impl_->lines_d, impl_->projected_d);
  return solve_in<float>(agent, params, selected, num_selected, obstacles, obstacle_edges,
                         time_step, impl_->lines_f, impl_->projected_f);
}

std::vector<OrcaLine> OrcaSolver::lines() const {
  std::vector<OrcaLine> out;
  if (precision_ == Precision::kDouble) {
    for (const auto& l : impl_->lines_d) out.push_back({l.point, l.direction});
  } else {
    for (const auto& l : impl_->lines_f) out.push_back({Vec2(l.point), Vec2(l.direction)});
  }
  return out;
}

}  // namespace emonav
