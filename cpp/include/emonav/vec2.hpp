// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// A two-dimensional vector on the ground plane (metres or metres per second, world frame W unless
/// the name of the variable says otherwise). Small, inline and trivially copyable: the ORCA inner
/// loops use it millions of times per second. `Vec2` (double) is the library's type; `Vec2f`
/// exists for ORCA's float mode, which reproduces RVO2's single-precision arithmetic.

#include <cmath>

namespace emonav {

template <class T>
struct Vec2T {
  T x = 0;  ///< first coordinate
  T y = 0;  ///< second coordinate

  constexpr Vec2T() = default;
  constexpr Vec2T(T x_in, T y_in) : x(x_in), y(y_in) {}
  /// Conversion between precisions (rounds when narrowing).
  template <class U>
  constexpr explicit Vec2T(const Vec2T<U>& o) : x(static_cast<T>(o.x)), y(static_cast<T>(o.y)) {}

  constexpr Vec2T operator-() const { return {-x, -y}; }
  constexpr Vec2T operator+(const Vec2T& o) const { return {x + o.x, y + o.y}; }
  constexpr Vec2T operator-(const Vec2T& o) const { return {x - o.x, y - o.y}; }
  constexpr Vec2T operator*(T s) const { return {x * s, y * s}; }
  /// Division as multiplication by the reciprocal (one division; RVO2 does the same, which keeps
  /// float mode bit-identical to it).
  constexpr Vec2T operator/(T s) const {
    const T inv = T(1) / s;
    return {x * inv, y * inv};
  }
  Vec2T& operator+=(const Vec2T& o) {
    x += o.x;
    y += o.y;
    return *this;
  }
  Vec2T& operator-=(const Vec2T& o) {
    x -= o.x;
    y -= o.y;
    return *this;
  }
  constexpr bool operator==(const Vec2T& o) const { return x == o.x && y == o.y; }
  constexpr bool operator!=(const Vec2T& o) const { return !(*this == o); }
};

using Vec2 = Vec2T<double>;
using Vec2f = Vec2T<float>;

template <class T>
constexpr Vec2T<T> operator*(T s, const Vec2T<T>& v) {
  return {s * v.x, s * v.y};
}

/// Dot product.
template <class T>
constexpr T dot(const Vec2T<T>& a, const Vec2T<T>& b) {
  return a.x * b.x + a.y * b.y;
}
/// 2-D cross product (determinant of the matrix with columns a, b).
template <class T>
constexpr T det(const Vec2T<T>& a, const Vec2T<T>& b) {
  return a.x * b.y - a.y * b.x;
}
/// Squared length.
template <class T>
constexpr T abs_sq(const Vec2T<T>& v) {
  return dot(v, v);
}
/// Length.
template <class T>
T norm(const Vec2T<T>& v) {
  return std::sqrt(abs_sq(v));
}
/// Unit vector along v; v must be non-zero.
template <class T>
Vec2T<T> normalized(const Vec2T<T>& v) {
  return v / norm(v);
}
/// Signed area test: > 0 when c lies to the left of the directed line a → b.
template <class T>
constexpr T left_of(const Vec2T<T>& a, const Vec2T<T>& b, const Vec2T<T>& c) {
  return det(a - c, b - a);
}
/// True when both coordinates are finite.
template <class T>
bool is_finite(const Vec2T<T>& v) {
  return std::isfinite(v.x) && std::isfinite(v.y);
}

/// Squared distance from point p to the segment [a, b].
template <class T>
T dist_sq_point_segment(const Vec2T<T>& a, const Vec2T<T>& b, const Vec2T<T>& p) {
  const Vec2T<T> ab = b - a;
  const T len_sq = abs_sq(ab);
  const T r = len_sq > T(0) ? dot(p - a, ab) / len_sq : T(0);
  if (r < T(0)) return abs_sq(p - a);
  if (r > T(1)) return abs_sq(p - b);
  return abs_sq(p - (a + r * ab));
}

}  // namespace emonav
