// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/obstacles.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "emonav/error.hpp"

namespace emonav {
namespace {

TEST(ObstacleMap, SegmentBecomesTwoConvexDirectedEdges) {
  const ObstacleMap map({{Vec2{0, 0}, Vec2{2, 0}}}, {});
  ASSERT_EQ(map.num_edges(), 2u);
  EXPECT_EQ(map.vertex(0).direction, Vec2(1, 0));
  EXPECT_EQ(map.vertex(1).direction, Vec2(-1, 0));
  EXPECT_EQ(map.vertex(0).next, 1u);
  EXPECT_EQ(map.vertex(1).next, 0u);
  EXPECT_TRUE(map.vertex(0).convex && map.vertex(1).convex);
  EXPECT_DOUBLE_EQ(map.distance({1.0, 3.0}), 3.0);
  EXPECT_DOUBLE_EQ(map.distance({-3.0, 4.0}), 5.0);
  EXPECT_TRUE(map.intersects({1, -1}, {1, 1}));
  EXPECT_TRUE(map.intersects({2, -1}, {2, 0}));  // touching an end counts
  EXPECT_FALSE(map.intersects({3, -1}, {3, 1}));
}

TEST(ObstacleMap, PolygonConvexityFollowsTheTurn) {
  // An L-shaped (non-convex) polygon, counter-clockwise; the vertex at (1, 1) is reflex.
  const ObstacleMap map({}, {{{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}}});
  // The partition may split edges (appending vertices flagged convex); the input vertices come
  // first.
  ASSERT_GE(map.num_edges(), 6u);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(map.vertex(i).convex, i != 3) << "vertex " << i;
  // Following `next` from vertex 0 visits the polygon's outline, split pieces included.
  std::size_t v = 0;
  std::size_t count = 0;
  do {
    const ObstacleVertex& cur = map.vertex(v);
    EXPECT_EQ(map.vertex(cur.next).previous, v);
    EXPECT_NEAR(det(cur.direction, map.vertex(cur.next).point - cur.point), 0.0, 1e-12);
    v = cur.next;
  } while (v != 0 && ++count < 100);
  EXPECT_EQ(count + 1, map.num_edges());
}

TEST(ObstacleMap, QueryAgreesWithBruteForce) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  std::vector<ObstacleMap::Segment> segments;
  for (int s = 0; s < 200; ++s) {
    const Vec2 a{u(rng), u(rng)};
    segments.push_back({a, a + Vec2{u(rng), u(rng)} * 0.2});
  }
  const ObstacleMap map(segments, {{{30, 30}, {34, 30}, {32, 33}}});
  std::vector<std::pair<double, std::size_t>> got;
  for (int q = 0; q < 300; ++q) {
    const Vec2 p{u(rng) * 1.2, u(rng) * 1.2};
    const double range_sq = 0.2 + std::fabs(u(rng));
    map.query(p, range_sq, got);
    std::vector<std::pair<double, std::size_t>> want;
    for (std::size_t e = 0; e < map.num_edges(); ++e) {
      const Vec2& a = map.vertex(e).point;
      const Vec2& b = map.vertex(map.vertex(e).next).point;
      const double d = dist_sq_point_segment(a, b, p);
      if (left_of(a, b, p) < 0.0 && d < range_sq) want.emplace_back(d, e);
    }
    std::stable_sort(want.begin(), want.end(),
                     [](const auto& x, const auto& y) { return x.first < y.first; });
    ASSERT_EQ(got.size(), want.size()) << "query " << q;
    for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].first, want[i].first);
  }
}

// distance() prunes the partition by its boxes: the minimum over every edge (split pieces
// included) must come out to the bit, on points far off, near, on an edge and on a vertex.
TEST(ObstacleMap, DistanceIsTheBruteForceMinimumToTheBit) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  std::vector<ObstacleMap::Segment> segments;
  for (int s = 0; s < 120; ++s) {  // long ones too, so that the partition splits some
    const Vec2 a{u(rng), u(rng)};
    segments.push_back({a, a + Vec2{u(rng), u(rng)} * (s % 4 == 0 ? 1.0 : 0.15)});
  }
  const ObstacleMap map(segments,
                        {{{30, 30}, {34, 30}, {32, 33}}, {{-30, -30}, {-28, -30}, {-29, -27}}});
  ASSERT_GT(map.num_edges(), 2 * segments.size() + 6) << "the partition split no edge";
  auto brute = [&](const Vec2& p) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t e = 0; e < map.num_edges(); ++e)
      best = std::min(best, dist_sq_point_segment(map.vertex(e).point,
                                                  map.vertex(map.vertex(e).next).point, p));
    return std::sqrt(best);
  };
  std::vector<Vec2> points;
  for (int q = 0; q < 2000; ++q) points.push_back({u(rng) * 2.0, u(rng) * 2.0});
  for (std::size_t e = 0; e < map.num_edges(); e += 7) {
    const Vec2& a = map.vertex(e).point;
    const Vec2& b = map.vertex(map.vertex(e).next).point;
    points.push_back(a);                      // on a vertex
    points.push_back(a + (b - a) * 0.37);     // on an edge
    points.push_back(a + Vec2{1e-9, -1e-9});  // next to one
  }
  for (const Vec2& p : points) ASSERT_EQ(map.distance(p), brute(p)) << p.x << ", " << p.y;
  EXPECT_EQ(ObstacleMap().distance({1, 2}), std::numeric_limits<double>::infinity());
}

TEST(ObstacleMap, VisibilityIsBlockedByEdgesAndClearance) {
  const ObstacleMap map({{Vec2{0, -1}, Vec2{0, 1}}}, {{{3, 3}, {4, 3}, {4, 4}, {3, 4}}});
  EXPECT_FALSE(map.visible({-1, 0}, {1, 0}));
  EXPECT_TRUE(map.visible({-1, 2}, {1, 2}));
  EXPECT_FALSE(map.visible({-1, 1.2}, {1, 1.2}, 0.5)) << "passes within 0.5 m of the end";
  EXPECT_FALSE(map.visible({2, 3.5}, {5, 3.5}));
  EXPECT_TRUE(map.visible({2, 2}, {5, 2}));
}

TEST(ObstacleMap, BadObstaclesAreRejectedNamingThem) {
  auto error_of = [](const std::vector<ObstacleMap::Segment>& s,
                     const std::vector<std::vector<Vec2>>& p) -> std::string {
    try {
      ObstacleMap m(s, p);
    } catch (const invalid_argument& e) {
      return e.what();
    }
    return "<no error>";
  };
  EXPECT_EQ(error_of({{Vec2{0, 0}, Vec2{1, 0}}, {Vec2{2, 2}, Vec2{2, 2}}}, {}),
            "obstacle segment 1 has zero length: (2, 2) - (2, 2)");
  EXPECT_EQ(error_of({}, {{{0, 0}, {1, 0}}}),
            "obstacle polygon 0 needs at least 3 vertices, got 2");
  EXPECT_EQ(error_of({}, {{{0, 0}, {0, 1}, {1, 0}}}),
            "obstacle polygon 0 must be listed counter-clockwise (signed area -0.5 ≤ 0)");
  EXPECT_EQ(error_of({{Vec2{0, std::nan("")}, Vec2{1, 0}}}, {}),
            "obstacle segment 0 has a non-finite coordinate: (0, nan) - (1, 0)");
}

}  // namespace
}  // namespace emonav
