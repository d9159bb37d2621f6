// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
// The space-time search's constants and index arithmetic, shared by spacetime.cpp (the search)
// and spacetime_field.cpp (the cost field it searches). Private to the library.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "emonav/spacetime.hpp"

namespace emonav::spacetime {
constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kSlack = 1e-9;
constexpr double kMaxLatticeCells = 1e8;  // cells × layers (0.4 GB of costs)
// [m] a pedestrian this much farther than every one of its distances costs nothing: the culls
// below skip it without changing a sum (rounding errors are some 1e-15 m).
constexpr double kCullSlack = 1e-6;
constexpr long kSquaresPerBucket = 4;  // the last layer's squares per bucket side (list_near)
// A lattice cell's wall verdict (SpaceTimePlanner::wall_verdict_).
constexpr std::int8_t kCellUnknown = -1, kCellBlocked = 0, kCellClear = 1, kCellSplit = 2;

// std::floor(x) as a long, for finite x within long's range, without libm's call.
inline long floor_index(double x) {
  const auto i = static_cast<long>(x);
  return x < static_cast<double>(i) ? i - 1 : i;
}

// floor(a / h) (of the rounded quotient) as a long, given inv_h = 1 / h: below 2^20, a·inv_h is
// within 4e-10 of a / h, so unless it lies within 1e-9 of an integer both floor alike; there, and
// beyond 2^20, the division. (Any margin above the rounding gives the same answer.)
inline long floor_quotient(double a, double h, double inv_h) {
  const double t = a * inv_h;
  if (!(std::abs(t) < 1048576.0)) return floor_index(a / h);
  const long i = floor_index(t);
  const double frac = t - static_cast<double>(i);
  return frac > 1e-9 && frac < 1 - 1e-9 ? i : floor_index(a / h);
}
}  // namespace emonav::spacetime

namespace emonav {

// Inline here: both sources call them in their innermost loops.
inline long SpaceTimePlanner::cell_of(const Vec2& p) const {
  const long cx = spacetime::floor_quotient(p.x - origin_.x, params_.cell, inv_cell_);
  const long cy = spacetime::floor_quotient(p.y - origin_.y, params_.cell, inv_cell_);
  if (cx < 0 || cy < 0 || cx >= side_ || cy >= side_) return -1;
  return cx * side_ + cy;
}

inline double SpaceTimePlanner::lattice_rate(const SpaceTimeProblem& pb, std::size_t k,
                                             const Vec2& p, long c) const {
  k = std::min(k, steps_);  // beyond the horizon, everyone stays where the forecast ends
  if (c < 0) {
    double contact, comfort, reach;
    return rate(pb, k, p, contact, comfort, reach);
  }
  return 1.0 + static_cast<double>(lattice_cost_[(k - 1) * static_cast<std::size_t>(side_ * side_) +
                                                 static_cast<std::size_t>(c)]);
}

inline bool SpaceTimePlanner::clear_of_walls(const Vec2& p, long c) const {
  if (obstacles_.empty()) return true;
  if (c < 0) return obstacles_.distance(p) >= params_.clearance;
  const std::int8_t verdict = wall_verdict_[static_cast<std::size_t>(c)];
  if (verdict == spacetime::kCellClear) return true;
  if (verdict == spacetime::kCellBlocked) return false;
  return clear_in_cell(p, c);
}

inline bool SpaceTimePlanner::move_ok(const Vec2& a, const Vec2& b, long cell_b,
                                      bool short_move) const {
  if (obstacles_.empty()) return true;
  if (!clear_of_walls(b, cell_b)) return false;
  // Two free ends closer than twice the clearance cannot straddle an edge.
  return short_move || norm(b - a) < 2 * params_.clearance || !obstacles_.intersects(a, b);
}

inline double SpaceTimePlanner::to_go(const SpaceTimeProblem& pb, const Vec2& p) const {
  const double d = pb.cost_to_go ? pb.cost_to_go(p) : norm(pb.goal - p);
  return std::max(0.0, d - pb.goal_tolerance) / pb.max_speed;
}

}  // namespace emonav
