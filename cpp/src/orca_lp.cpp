// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// ORCA's linear programs (van den Berg 2011, §5.3; RVO2's linearProgram1, 2 and 3), in double
// and in float.
#include <algorithm>
#include <cmath>

#include "orca_internal.hpp"

namespace emonav::detail {

namespace {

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

}  // namespace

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

template std::size_t linear_program2(const std::vector<Line<double>>&, double, const Vec2&, bool,
                                     Vec2&);
template std::size_t linear_program2(const std::vector<Line<float>>&, float, const Vec2f&, bool,
                                     Vec2f&);
template void linear_program3(const std::vector<Line<double>>&, std::size_t, std::size_t, double,
                              Vec2&, std::vector<Line<double>>&);
template void linear_program3(const std::vector<Line<float>>&, std::size_t, std::size_t, float,
                              Vec2f&, std::vector<Line<float>>&);

}  // namespace emonav::detail
