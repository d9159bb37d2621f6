// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/orca.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "emonav/error.hpp"
#include "emonav/kdtree.hpp"

namespace emonav {

namespace {

// Tolerance of the linear programs, as in RVO2, so degenerate cases resolve the same way.
constexpr double kEpsilon = 1e-5;

std::ostream& operator<<(std::ostream& os, const Vec2& v) {
  return os << '(' << v.x << ", " << v.y << ')';
}

template <class T>
struct Line {
  Vec2T<T> point;
  Vec2T<T> direction;
};

// A vertex's position and edge direction in precision T (float mode uses RVO2's float values).
inline Vec2T<double> point_of(const ObstacleVertex& v, double /*tag*/) { return v.point; }
inline Vec2T<float> point_of(const ObstacleVertex& v, float /*tag*/) { return v.point_f; }
inline Vec2T<double> direction_of(const ObstacleVertex& v, double /*tag*/) { return v.direction; }
inline Vec2T<float> direction_of(const ObstacleVertex& v, float /*tag*/) { return v.direction_f; }

// Unit vector along v, or `fallback` when v is (numerically) zero: keeps degenerate inputs (two
// agents at one point, an agent on an obstacle vertex) from producing NaN.
template <class T>
Vec2T<T> unit_or(const Vec2T<T>& v, const Vec2T<T>& fallback) {
  const T n = norm(v);
  return n > T(1e-12) ? v / n : fallback;
}

// 1-D linear program on line `line_no` subject to lines [0, line_no) and the speed disc
// (van den Berg 2011, §5.3, as in RVO2's linearProgram1).
template <class T>
bool linear_program1(const std::vector<Line<T>>& lines, std::size_t line_no, T radius,
                     const Vec2T<T>& opt_velocity, bool direction_opt, Vec2T<T>& result) {
  const Line<T>& line = lines[line_no];
  const T dot_product = dot(line.point, line.direction);
  const T discriminant = dot_product * dot_product + radius * radius - abs_sq(line.point);
  if (discriminant < T(0)) return false;  // the speed disc lies entirely outside this half-plane

  const T sqrt_discriminant = std::sqrt(discriminant);
  T t_left = -dot_product - sqrt_discriminant;
  T t_right = -dot_product + sqrt_discriminant;

  for (std::size_t i = 0; i < line_no; ++i) {
    const T denominator = det(line.direction, lines[i].direction);
    const T numerator = det(lines[i].direction, line.point - lines[i].point);
    if (std::fabs(denominator) <= T(kEpsilon)) {  // (almost) parallel lines
      if (numerator < T(0)) return false;
      continue;
    }
    const T t = numerator / denominator;
    if (denominator >= T(0)) {
      t_right = std::min(t_right, t);  // line i bounds this line on the right
    } else {
      t_left = std::max(t_left, t);  // line i bounds this line on the left
    }
    if (t_left > t_right) return false;
  }

  if (direction_opt) {
    result =
        line.point + (dot(opt_velocity, line.direction) > T(0) ? t_right : t_left) * line.direction;
  } else {
    const T t = dot(line.direction, opt_velocity - line.point);
    result = line.point + std::clamp(t, t_left, t_right) * line.direction;
  }
  return true;
}

// 2-D linear program: the velocity closest to opt_velocity (or furthest along it when
// direction_opt) inside the speed disc and every half-plane. Returns the index of the first line
// that could not be satisfied, or lines.size() on success (RVO2's linearProgram2).
template <class T>
std::size_t linear_program2(const std::vector<Line<T>>& lines, T radius,
                            const Vec2T<T>& opt_velocity, bool direction_opt, Vec2T<T>& result) {
  if (direction_opt) {
    result = opt_velocity * radius;  // opt_velocity is a unit vector here
  } else if (abs_sq(opt_velocity) > radius * radius) {
    result = normalized(opt_velocity) * radius;
  } else {
    result = opt_velocity;
  }
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (det(lines[i].direction, lines[i].point - result) > T(0)) {
      const Vec2T<T> previous = result;
      if (!linear_program1(lines, i, radius, opt_velocity, direction_opt, result)) {
        result = previous;
        return i;
      }
    }
  }
  return lines.size();
}

// 3-D linear program for infeasible agent constraints: minimise the largest violation of the
// agent half-planes while keeping obstacle half-planes [0, num_obstacle_lines) hard
// (van den Berg 2011, §5.3; RVO2's linearProgram3).
template <class T>
void linear_program3(const std::vector<Line<T>>& lines, std::size_t num_obstacle_lines,
                     std::size_t begin_line, T radius, Vec2T<T>& result,
                     std::vector<Line<T>>& projected) {
  T distance = 0;
  for (std::size_t i = begin_line; i < lines.size(); ++i) {
    if (det(lines[i].direction, lines[i].point - result) <= distance) continue;
    projected.assign(lines.begin(),
                     lines.begin() + static_cast<std::ptrdiff_t>(num_obstacle_lines));
    for (std::size_t j = num_obstacle_lines; j < i; ++j) {
      Line<T> line;
      const T determinant = det(lines[i].direction, lines[j].direction);
      if (std::fabs(determinant) <= T(kEpsilon)) {
        if (dot(lines[i].direction, lines[j].direction) > T(0)) continue;  // same direction
        line.point = T(0.5) * (lines[i].point + lines[j].point);           // opposite directions
      } else {
        line.point = lines[i].point +
                     (det(lines[j].direction, lines[i].point - lines[j].point) / determinant) *
                         lines[i].direction;
      }
      line.direction = normalized(lines[j].direction - lines[i].direction);
      projected.push_back(line);
    }
    const Vec2T<T> previous = result;
    const Vec2T<T> opt{-lines[i].direction.y, lines[i].direction.x};
    if (linear_program2(projected, radius, opt, true, result) < projected.size()) {
      // In exact arithmetic this cannot fail (the result is feasible by construction); on a
      // rounding failure keep the previous result, as RVO2 does.
      result = previous;
    }
    distance = det(lines[i].direction, lines[i].point - result);
  }
}

// Half-planes induced by the obstacle edges near the agent (van den Berg 2011, §6; the same case
// analysis as RVO2's Agent::computeNewVelocity), appended to `lines`.
template <class T>
void add_obstacle_lines(const Vec2T<T>& position, const Vec2T<T>& velocity, T radius, T tau,
                        const ObstacleMap& obstacles,
                        const std::vector<std::pair<double, std::size_t>>& edges,
                        std::vector<Line<T>>& lines) {
  using V = Vec2T<T>;
  const T inv_tau = T(1) / tau;
  const T radius_sq = radius * radius;

  for (const auto& entry : edges) {
    const ObstacleVertex* o1 = &obstacles.vertex(entry.second);
    const ObstacleVertex* o2 = &obstacles.vertex(o1->next);
    const V p1 = point_of(*o1, T());
    const V p2 = point_of(*o2, T());
    const V rel1 = p1 - position;
    const V rel2 = p2 - position;

    // Skip an edge whose velocity obstacle is already covered by an earlier obstacle line.
    bool covered = false;
    for (const Line<T>& l : lines) {
      if (det(inv_tau * rel1 - l.point, l.direction) - inv_tau * radius >= T(-kEpsilon) &&
          det(inv_tau * rel2 - l.point, l.direction) - inv_tau * radius >= T(-kEpsilon)) {
        covered = true;
        break;
      }
    }
    if (covered) continue;

    const T dist_sq1 = abs_sq(rel1);
    const T dist_sq2 = abs_sq(rel2);
    const V obstacle_vector = p2 - p1;
    const T s = dot(-rel1, obstacle_vector) / abs_sq(obstacle_vector);
    const T dist_sq_line = abs_sq(-rel1 - s * obstacle_vector);
    const V dir1 = direction_of(*o1, T());
    const V fallback = -dir1;  // used only when the agent sits exactly on a vertex

    if (s < T(0) && dist_sq1 <= radius_sq) {  // colliding with the left vertex
      if (o1->convex) lines.push_back({{0, 0}, unit_or(V{-rel1.y, rel1.x}, fallback)});
      continue;
    }
    if (s > T(1) && dist_sq2 <= radius_sq) {  // colliding with the right vertex
      if (o2->convex && det(rel2, direction_of(*o2, T())) >= T(0))
        lines.push_back({{0, 0}, unit_or(V{-rel2.y, rel2.x}, fallback)});
      continue;
    }
    if (s >= T(0) && s <= T(1) && dist_sq_line <= radius_sq) {  // colliding with the edge
      lines.push_back({{0, 0}, -dir1});
      continue;
    }

    // No collision: the legs of the truncated velocity obstacle.
    auto left_leg_of = [&](const V& rel, T dist_sq) {
      const T leg = std::sqrt(dist_sq - radius_sq);
      return V{rel.x * leg - rel.y * radius, rel.x * radius + rel.y * leg} / dist_sq;
    };
    auto right_leg_of = [&](const V& rel, T dist_sq) {
      const T leg = std::sqrt(dist_sq - radius_sq);
      return V{rel.x * leg + rel.y * radius, -rel.x * radius + rel.y * leg} / dist_sq;
    };
    V left_leg;
    V right_leg;
    if (s < T(0) && dist_sq_line <= radius_sq) {  // seen obliquely: the left vertex defines it
      if (!o1->convex) continue;
      o2 = o1;
      left_leg = left_leg_of(rel1, dist_sq1);
      right_leg = right_leg_of(rel1, dist_sq1);
    } else if (s > T(1) && dist_sq_line <= radius_sq) {  // seen obliquely: the right vertex
      if (!o2->convex) continue;
      o1 = o2;
      left_leg = left_leg_of(rel2, dist_sq2);
      right_leg = right_leg_of(rel2, dist_sq2);
    } else {
      left_leg = o1->convex ? left_leg_of(rel1, dist_sq1) : -dir1;
      right_leg = o2->convex ? right_leg_of(rel2, dist_sq2) : dir1;
    }

    // A leg may not point into the neighbouring edge at a convex vertex: use that edge's
    // cut-off line instead, and add no constraint if the velocity projects onto that foreign leg.
    const V left_neighbor_dir = direction_of(obstacles.vertex(o1->previous), T());
    const V o1_dir = direction_of(*o1, T());
    const V o2_dir = direction_of(*o2, T());
    bool left_foreign = false;
    bool right_foreign = false;
    if (o1->convex && det(left_leg, -left_neighbor_dir) >= T(0)) {
      left_leg = -left_neighbor_dir;
      left_foreign = true;
    }
    if (o2->convex && det(right_leg, o2_dir) <= T(0)) {
      right_leg = o2_dir;
      right_foreign = true;
    }

    const V left_cutoff = inv_tau * (point_of(*o1, T()) - position);
    const V right_cutoff = inv_tau * (point_of(*o2, T()) - position);
    const V cutoff_vector = right_cutoff - left_cutoff;
    const bool same_vertex = o1 == o2;
    const T t =
        same_vertex ? T(0.5) : dot(velocity - left_cutoff, cutoff_vector) / abs_sq(cutoff_vector);
    const T t_left = dot(velocity - left_cutoff, left_leg);
    const T t_right = dot(velocity - right_cutoff, right_leg);

    if ((t < T(0) && t_left < T(0)) || (same_vertex && t_left < T(0) && t_right < T(0))) {
      const V unit_w = unit_or(velocity - left_cutoff, -o1_dir);
      lines.push_back({left_cutoff + radius * inv_tau * unit_w, {unit_w.y, -unit_w.x}});
      continue;
    }
    if (t > T(1) && t_right < T(0)) {
      const V unit_w = unit_or(velocity - right_cutoff, -o1_dir);
      lines.push_back({right_cutoff + radius * inv_tau * unit_w, {unit_w.y, -unit_w.x}});
      continue;
    }

    constexpr T kInf = std::numeric_limits<T>::infinity();
    const T dist_sq_cutoff = (t < T(0) || t > T(1) || same_vertex)
                                 ? kInf
                                 : abs_sq(velocity - (left_cutoff + t * cutoff_vector));
    const T dist_sq_left =
        t_left < T(0) ? kInf : abs_sq(velocity - (left_cutoff + t_left * left_leg));
    const T dist_sq_right =
        t_right < T(0) ? kInf : abs_sq(velocity - (right_cutoff + t_right * right_leg));

    auto push_line = [&](const V& cutoff, const V& direction) {
      lines.push_back({cutoff + radius * inv_tau * V{-direction.y, direction.x}, direction});
    };
    if (dist_sq_cutoff <= dist_sq_left && dist_sq_cutoff <= dist_sq_right) {
      push_line(left_cutoff, -o1_dir);
    } else if (dist_sq_left <= dist_sq_right) {
      if (!left_foreign) push_line(left_cutoff, left_leg);
    } else if (!right_foreign) {
      push_line(right_cutoff, -right_leg);
    }
  }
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
}

void validate(const AgentState& s) {
  EMONAV_CHECK(is_finite(s.position), "position must be finite, got " << s.position);
  EMONAV_CHECK(is_finite(s.velocity), "velocity must be finite, got " << s.velocity);
  EMONAV_CHECK(is_finite(s.pref_velocity), "pref_velocity must be finite, got " << s.pref_velocity);
}

OrcaResult OrcaSolver::velocity(const AgentState& agent, const AgentParams& params,
                                const Neighbor* neighbors, std::size_t num_neighbors,
                                const ObstacleMap* obstacles, double time_step) {
  validate(params);
  validate(agent);
  EMONAV_CHECK(std::isfinite(time_step) && time_step > 0.0,
               "time_step must be finite and > 0, got " << time_step);
  EMONAV_CHECK(num_neighbors == 0 || neighbors != nullptr,
               "neighbors is null but num_neighbors is " << num_neighbors);

  // Neighbour selection as in a crowd step: the max_neighbors nearest within neighbor_dist,
  // sorted by distance (insertion keeps the first-seen of equals first).
  const std::size_t k = static_cast<std::size_t>(params.max_neighbors);
  double range_sq = params.neighbor_dist * params.neighbor_dist;
  nearest_.clear();
  for (std::size_t i = 0; i < num_neighbors && k > 0; ++i) {
    const Neighbor& n = neighbors[i];
    EMONAV_CHECK(is_finite(n.position) && is_finite(n.velocity),
                 "neighbor " << i << " is not finite: position " << n.position << ", velocity "
                             << n.velocity);
    EMONAV_CHECK(std::isfinite(n.radius) && n.radius > 0.0,
                 "neighbor " << i << " radius must be finite and > 0, got " << n.radius);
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

// ----------------------------------------------------------------------------------------------

Crowd::Crowd(const CrowdParams& params, ObstacleMap obstacles)
    : params_(params), obstacles_(std::move(obstacles)), solver_(params.precision) {
  EMONAV_CHECK(std::isfinite(params.time_step) && params.time_step > 0.0,
               "time_step must be finite and > 0, got " << params.time_step);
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
  states_[i].position = position;
}
void Crowd::set_velocity(std::size_t i, const Vec2& velocity) {
  check_index(i);
  EMONAV_CHECK(is_finite(velocity),
               "velocity of agent " << i << " must be finite, got " << velocity);
  states_[i].velocity = velocity;
}
void Crowd::set_pref_velocity(std::size_t i, const Vec2& pref_velocity) {
  check_index(i);
  EMONAV_CHECK(is_finite(pref_velocity),
               "pref_velocity of agent " << i << " must be finite, got " << pref_velocity);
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
