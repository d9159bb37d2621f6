// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
// The space-time search's constants and index arithmetic, shared by spacetime.cpp (the search)
// and spacetime_field.cpp (the cost field it searches). Private to the library.

#include <algorithm>
#include <cmath>
#include <limits>

namespace emonav::spacetime {
constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kSlack = 1e-9;
constexpr double kMaxLatticeCells = 1e8;  // cells × layers (0.4 GB of costs)
// [m] a pedestrian this much farther than every one of its distances costs nothing: the culls
// below skip it without changing a sum (rounding errors are some 1e-15 m).
constexpr double kCullSlack = 1e-6;
constexpr long kSquaresPerBucket = 4;  // the last layer's squares per bucket side (list_near)

// std::floor(x) as a long, for finite x within long's range, without libm's call.
inline long floor_index(double x) {
  const auto i = static_cast<long>(x);
  return x < static_cast<double>(i) ? i - 1 : i;
}

// floor(a / h) as a long, given inv_h = 1 / h: a·inv_h is within 4e-16 (relative) of a / h, so
// unless it lies within 1e-9 (relative) of an integer both floor alike; there, the division.
inline long floor_quotient(double a, double h, double inv_h) {
  const double t = a * inv_h;
  const long i = floor_index(t);
  const double frac = t - static_cast<double>(i), margin = 1e-9 * std::max(1.0, std::abs(t));
  return frac > margin && frac < 1 - margin ? i : floor_index(a / h);
}
}  // namespace emonav::spacetime
