// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
// ORCA's private pieces (orca.hpp), shared by orca.cpp (the agent half-planes and the solver),
// orca_lp.cpp (the linear programs) and orca_obstacles.cpp (the obstacle half-planes). The
// templates are instantiated for double (emonav's arithmetic) and float (RVO2's), in their
// sources.

#include <cstddef>
#include <utility>
#include <vector>

#include "emonav/obstacles.hpp"
#include "emonav/vec2.hpp"

namespace emonav::detail {

// Tolerance of the linear programs, as in RVO2, so degenerate cases resolve the same way.
constexpr double kEpsilon = 1e-5;

template <class T>
struct Line {
  Vec2T<T> point;
  Vec2T<T> direction;
};

// Unit vector along v, or `fallback` when v is (numerically) zero: keeps degenerate inputs (two
// agents at one point, an agent on an obstacle vertex) from producing NaN.
template <class T>
Vec2T<T> unit_or(const Vec2T<T>& v, const Vec2T<T>& fallback) {
  const T n = norm(v);
  return n > T(1e-12) ? v / n : fallback;
}

// The 2-D linear program (orca_lp.cpp): the index of the first line it could not satisfy, or
// lines.size() on success.
template <class T>
std::size_t linear_program2(const std::vector<Line<T>>& lines, T radius,
                            const Vec2T<T>& opt_velocity, bool direction_opt, Vec2T<T>& result);

// The 3-D linear program for infeasible agent constraints (orca_lp.cpp).
template <class T>
void linear_program3(const std::vector<Line<T>>& lines, std::size_t num_obstacle_lines,
                     std::size_t begin_line, T radius, Vec2T<T>& result,
                     std::vector<Line<T>>& projected);

// The half-planes of the obstacle edges near the agent, appended to `lines`
// (orca_obstacles.cpp).
template <class T>
void add_obstacle_lines(const Vec2T<T>& position, const Vec2T<T>& velocity, T radius, T tau,
                        const ObstacleMap& obstacles,
                        const std::vector<std::pair<double, std::size_t>>& edges,
                        std::vector<Line<T>>& lines);

}  // namespace emonav::detail
