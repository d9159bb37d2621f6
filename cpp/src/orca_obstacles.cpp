// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// ORCA's half-planes of static obstacle edges (van den Berg 2011, §6; the same case analysis as
// RVO2's Agent::computeNewVelocity), in double and in float.
#include <cmath>
#include <limits>

#include "orca_internal.hpp"

namespace emonav::detail {

namespace {

// A vertex's position and edge direction in precision T (float mode uses RVO2's float values).
inline Vec2T<double> point_of(const ObstacleVertex& v, double /*tag*/) { return v.point; }
inline Vec2T<float> point_of(const ObstacleVertex& v, float /*tag*/) { return v.point_f; }
inline Vec2T<double> direction_of(const ObstacleVertex& v, double /*tag*/) { return v.direction; }
inline Vec2T<float> direction_of(const ObstacleVertex& v, float /*tag*/) { return v.direction_f; }

// Whether the velocity obstacle of the edge from rel1 to rel2 (relative to the agent) is already
// covered by an earlier obstacle line.
template <class T>
bool covered_by_earlier_line(const std::vector<Line<T>>& lines, const Vec2T<T>& rel1,
                             const Vec2T<T>& rel2, T inv_tau, T radius) {
  for (const Line<T>& l : lines) {
    if (det(inv_tau * rel1 - l.point, l.direction) - inv_tau * radius >= T(-kEpsilon) &&
        det(inv_tau * rel2 - l.point, l.direction) - inv_tau * radius >= T(-kEpsilon)) {
      return true;
    }
  }
  return false;
}

// When the agent already collides with the edge o1 → o2 (s: the agent's projection onto it, 0 at
// o1, 1 at o2): the line of the left vertex, the right vertex or the edge, and true.
template <class T>
bool add_collision_line(const ObstacleVertex& o1, const ObstacleVertex& o2, const Vec2T<T>& rel1,
                        const Vec2T<T>& rel2, T s, T dist_sq1, T dist_sq2, T dist_sq_line,
                        T radius_sq, std::vector<Line<T>>& lines) {
  using V = Vec2T<T>;
  const V dir1 = direction_of(o1, T());
  const V fallback = -dir1;  // used only when the agent sits exactly on a vertex

  if (s < T(0) && dist_sq1 <= radius_sq) {  // colliding with the left vertex
    if (o1.convex) lines.push_back({{0, 0}, unit_or(V{-rel1.y, rel1.x}, fallback)});
    return true;
  }
  if (s > T(1) && dist_sq2 <= radius_sq) {  // colliding with the right vertex
    if (o2.convex && det(rel2, direction_of(o2, T())) >= T(0))
      lines.push_back({{0, 0}, unit_or(V{-rel2.y, rel2.x}, fallback)});
    return true;
  }
  if (s >= T(0) && s <= T(1) && dist_sq_line <= radius_sq) {  // colliding with the edge
    lines.push_back({{0, 0}, -dir1});
    return true;
  }
  return false;
}

// The legs of the truncated velocity obstacle of a vertex at `rel` (squared distance dist_sq).
template <class T>
Vec2T<T> left_leg_of(const Vec2T<T>& rel, T dist_sq, T radius, T radius_sq) {
  const T leg = std::sqrt(dist_sq - radius_sq);
  return Vec2T<T>{rel.x * leg - rel.y * radius, rel.x * radius + rel.y * leg} / dist_sq;
}
template <class T>
Vec2T<T> right_leg_of(const Vec2T<T>& rel, T dist_sq, T radius, T radius_sq) {
  const T leg = std::sqrt(dist_sq - radius_sq);
  return Vec2T<T>{rel.x * leg + rel.y * radius, -rel.x * radius + rel.y * leg} / dist_sq;
}

// No collision: the legs of the edge's truncated velocity obstacle. Seen obliquely, one vertex
// defines both (o1 and o2 then both point to it). False: the edge adds no constraint.
template <class T>
bool edge_legs(const ObstacleVertex*& o1, const ObstacleVertex*& o2, const Vec2T<T>& rel1,
               const Vec2T<T>& rel2, T s, T dist_sq1, T dist_sq2, T dist_sq_line, T radius,
               T radius_sq, Vec2T<T>& left_leg, Vec2T<T>& right_leg) {
  const Vec2T<T> dir1 = direction_of(*o1, T());
  if (s < T(0) && dist_sq_line <= radius_sq) {  // seen obliquely: the left vertex defines it
    if (!o1->convex) return false;
    o2 = o1;
    left_leg = left_leg_of(rel1, dist_sq1, radius, radius_sq);
    right_leg = right_leg_of(rel1, dist_sq1, radius, radius_sq);
  } else if (s > T(1) && dist_sq_line <= radius_sq) {  // seen obliquely: the right vertex
    if (!o2->convex) return false;
    o1 = o2;
    left_leg = left_leg_of(rel2, dist_sq2, radius, radius_sq);
    right_leg = right_leg_of(rel2, dist_sq2, radius, radius_sq);
  } else {
    left_leg = o1->convex ? left_leg_of(rel1, dist_sq1, radius, radius_sq) : -dir1;
    right_leg = o2->convex ? right_leg_of(rel2, dist_sq2, radius, radius_sq) : dir1;
  }
  return true;
}

// The half-plane of the truncated velocity obstacle with legs `left_leg`, `right_leg` from o1
// and o2: the cut-off line or the leg nearest the velocity.
template <class T>
void add_leg_or_cutoff_line(const Vec2T<T>& position, const Vec2T<T>& velocity, T radius, T inv_tau,
                            const ObstacleMap& obstacles, const ObstacleVertex* o1,
                            const ObstacleVertex* o2, Vec2T<T> left_leg, Vec2T<T> right_leg,
                            std::vector<Line<T>>& lines) {
  using V = Vec2T<T>;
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
    return;
  }
  if (t > T(1) && t_right < T(0)) {
    const V unit_w = unit_or(velocity - right_cutoff, -o1_dir);
    lines.push_back({right_cutoff + radius * inv_tau * unit_w, {unit_w.y, -unit_w.x}});
    return;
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

}  // namespace

// Half-planes induced by the obstacle edges near the agent (van den Berg 2011, §6; the same case
// analysis as RVO2's Agent::computeNewVelocity), appended to `lines`: per edge, in order, skip it
// when an earlier line covers it, else the line of a collision, else the leg or cut-off line.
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
    if (covered_by_earlier_line(lines, rel1, rel2, inv_tau, radius)) continue;

    const T dist_sq1 = abs_sq(rel1);
    const T dist_sq2 = abs_sq(rel2);
    const V obstacle_vector = p2 - p1;
    const T s = dot(-rel1, obstacle_vector) / abs_sq(obstacle_vector);
    const T dist_sq_line = abs_sq(-rel1 - s * obstacle_vector);
    if (add_collision_line(*o1, *o2, rel1, rel2, s, dist_sq1, dist_sq2, dist_sq_line, radius_sq,
                           lines))
      continue;

    // No collision: the legs of the truncated velocity obstacle.
    V left_leg;
    V right_leg;
    if (!edge_legs(o1, o2, rel1, rel2, s, dist_sq1, dist_sq2, dist_sq_line, radius, radius_sq,
                   left_leg, right_leg))
      continue;
    add_leg_or_cutoff_line(position, velocity, radius, inv_tau, obstacles, o1, o2, left_leg,
                           right_leg, lines);
  }
}

template void add_obstacle_lines(const Vec2&, const Vec2&, double, double, const ObstacleMap&,
                                 const std::vector<std::pair<double, std::size_t>>&,
                                 std::vector<Line<double>>&);
template void add_obstacle_lines(const Vec2f&, const Vec2f&, float, float, const ObstacleMap&,
                                 const std::vector<std::pair<double, std::size_t>>&,
                                 std::vector<Line<float>>&);

}  // namespace emonav::detail
