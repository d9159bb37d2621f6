// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The car's box at any heading: its signed distance to a point (RobotModel::distance_to_body)
// and its clearance to walls through FCL (CollisionWorld::distance) against an independent 2-D
// computation from the box's four corners. At headings 0 and π/2 a box turned the wrong way is
// the same rectangle, so only other headings catch that.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "emonav/collision.hpp"
#include "emonav/obstacles.hpp"
#include "emonav/robot.hpp"

namespace emonav {
namespace {

// The box's corners counter-clockwise: centre ± half length along the heading ± half width across.
std::array<Vec2, 4> corners(const Vec2& centre, double heading, double length, double width) {
  const Vec2 along{std::cos(heading), std::sin(heading)}, across{-along.y, along.x};
  const Vec2 a = along * (0.5 * length), b = across * (0.5 * width);
  return {centre - a - b, centre + a - b, centre + a + b, centre - a + b};
}

double point_segment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double t = std::clamp(dot(p - a, ab) / dot(ab, ab), 0.0, 1.0);
  return norm(p - (a + ab * t));
}

double cross(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

bool segments_cross(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = cross(c, d, a), d2 = cross(c, d, b), d3 = cross(a, b, c), d4 = cross(a, b, d);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

double segment_segment(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  if (segments_cross(a, b, c, d)) return 0.0;
  return std::min({point_segment(a, c, d), point_segment(b, c, d), point_segment(c, a, b),
                   point_segment(d, a, b)});
}

bool inside(const std::array<Vec2, 4>& box, const Vec2& p) {
  for (std::size_t i = 0; i < 4; ++i)
    if (cross(box[i], box[(i + 1) % 4], p) < 0) return false;
  return true;
}

// Signed distance from p to the box: to its outline, negative inside.
double signed_distance(const std::array<Vec2, 4>& box, const Vec2& p) {
  double d = 1e300;
  for (std::size_t i = 0; i < 4; ++i) d = std::min(d, point_segment(p, box[i], box[(i + 1) % 4]));
  return inside(box, p) ? -d : d;
}

// Clearance from the box to a wall segment: 0 when they touch or the wall lies inside.
double box_wall(const std::array<Vec2, 4>& box, const ObstacleMap::Segment& w) {
  if (inside(box, w[0])) return 0.0;
  double d = 1e300;
  for (std::size_t i = 0; i < 4; ++i)
    d = std::min(d, segment_segment(box[i], box[(i + 1) % 4], w[0], w[1]));
  return d;
}

TEST(RobotBox, SignedDistanceToAPointAgreesWithTheCornersAtRandomHeadings) {
  const auto car = make_bicycle();
  const Footprint fp = car->footprint();
  ASSERT_TRUE(fp.is_box);
  std::mt19937 rng(22);
  std::uniform_real_distribution<double> heading(-M_PI, M_PI), u(-1.2, 1.2);
  int inside_count = 0;
  for (int i = 0; i < 2000; ++i) {
    RobotState s;
    s.position = {u(rng) * 3, u(rng) * 3};
    s.heading = heading(rng);
    const Vec2 p = s.position + Vec2{u(rng), u(rng)};
    const double expected = signed_distance(corners(s.position, s.heading, fp.length, fp.width), p);
    inside_count += expected < 0;
    ASSERT_NEAR(car->distance_to_body(s, p), expected, 1e-12)
        << "heading " << s.heading << ", point offset (" << (p - s.position).x << ", "
        << (p - s.position).y << ")";
  }
  EXPECT_GT(inside_count, 100) << "the sample reaches inside the box too";
}

TEST(RobotBox, FclClearanceToWallsAgreesWithTheCornersAtRandomHeadings) {
  const std::vector<ObstacleMap::Segment> walls{
      {Vec2{0, 0}, Vec2{4, 0}}, {Vec2{-1, 1}, Vec2{-1, 4}}, {Vec2{1, 2.5}, Vec2{3, 4.5}}};
  const ObstacleMap map(walls, {});
  const CollisionWorld world(map);
  const Footprint fp = make_bicycle()->footprint();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> heading(-M_PI, M_PI), x(-2, 5), y(-1.5, 5);
  int touching = 0, near = 0;
  for (int i = 0; i < 1500; ++i) {
    const Vec2 p{x(rng), y(rng)};
    const double h = heading(rng);
    const auto box = corners(p, h, fp.length, fp.width);
    double expected = 1e300;
    for (const auto& w : walls) expected = std::min(expected, box_wall(box, w));
    const double d = world.distance(fp, p, h);
    if (expected == 0) {
      EXPECT_EQ(d, 0.0) << "at (" << p.x << ", " << p.y << "), heading " << h;
      ++touching;
    } else {
      EXPECT_NEAR(d, expected, 1e-6) << "at (" << p.x << ", " << p.y << "), heading " << h;
      near += expected < 0.3;
    }
  }
  EXPECT_GT(touching, 20) << "the sample has boxes across walls";
  EXPECT_GT(near, 100) << "and boxes close to them, where the heading decides the clearance";
}

}  // namespace
}  // namespace emonav
