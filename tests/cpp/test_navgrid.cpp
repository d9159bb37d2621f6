// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// NavigationGrid on its own (navgrid.hpp): the cost-to-go round a wall against the geometry's
// shortest path, the direction that follows it, a walled-off goal, and its errors.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "emonav/navgrid.hpp"
#include "emonav/obstacles.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

using testing::error_of;

// A wall across the way from (2, −2) to (2, 2); the robot at the origin, the goal at (4, 0).
const ObstacleMap& wall() {
  static const ObstacleMap map({ObstacleMap::Segment{Vec2{2.0, -2.0}, Vec2{2.0, 2.0}}}, {});
  return map;
}

TEST(NavigationGrid, CostRoundAWallIsTheShortestPathWithinTheGridsDetour) {
  const NavGridParams p;  // resolution 0.1, clearance 0.35
  NavigationGrid grid(wall(), p);
  grid.set_goal({4, 0}, {0, 0});
  ASSERT_TRUE(grid.has_path({0, 0}));
  // The shortest way that keeps the clearance passes the wall's end at a distance of 0.35:
  // two tangent lines to the circle of radius c round (2, 2) and the arc between them.
  const double c = p.clearance, d = std::hypot(2.0, 2.0);  // origin to the wall's end
  const double tangent = std::sqrt(d * d - c * c);
  const double arc = c * 2 * (3 * M_PI / 4 - std::acos(c / d));  // heading turns 2 × 52.1°
  const double shortest = 2 * tangent + arc;                     // ≈ 6.25 m
  const double cost = grid.cost_to_go({0, 0});
  // An 8-connected grid's path is at most cos 22.5° + (√2 − 1) sin 22.5° ≈ 8.24 % longer than
  // the straight line it follows, plus a cell at each end; never shorter than the shortest way
  // less the cell centres' offsets.
  EXPECT_GE(cost, shortest - 2 * p.resolution) << "shortest " << shortest;
  EXPECT_LE(cost, 1.0824 * shortest + 2 * p.resolution) << "shortest " << shortest;
  EXPECT_GT(cost, 4.0 + 1.0) << "the straight line through the wall is 4 m";
  // At the goal's cell the cost is 0; in view of the goal it is about the straight distance.
  EXPECT_EQ(grid.cost_to_go({4.0, 0.0}), 0.0);
  EXPECT_NEAR(grid.cost_to_go({4.0, 1.0}), 1.0, 1.5 * p.resolution);
}

TEST(NavigationGrid, FollowingTheDirectionGoesRoundTheWallToTheGoal) {
  const NavGridParams p;
  NavigationGrid grid(wall(), p);
  const Vec2 goal{4, 0};
  grid.set_goal(goal, {0, 0});
  Vec2 q{0, 0};
  double walked = 0, closest = 1e9;
  int k = 0;
  for (; k < 2000 && norm(goal - q) > 0.05; ++k) {
    const Vec2 d = grid.direction(q);
    ASSERT_NEAR(norm(d), 1.0, 1e-12) << "step " << k;
    const Vec2 next = q + d * 0.02;
    ASSERT_FALSE(wall().intersects(q, next))
        << "step " << k << " at (" << q.x << ", " << q.y << ")";
    closest = std::min(closest, wall().distance(next));
    walked += 0.02;
    q = next;
  }
  EXPECT_LE(norm(goal - q), 0.05) << "stuck at (" << q.x << ", " << q.y << ") after " << k;
  // The wall's end is passed at about the clearance (the direction aims at path points in view
  // with half the clearance), and the walk is not much longer than the shortest way (≈ 5.8 m).
  EXPECT_GE(closest, 0.5 * p.clearance - 0.02);
  EXPECT_LT(walked, 6.3);
  // From the origin the direction turns towards an end of the wall, not straight through it.
  const Vec2 d0 = grid.direction({0, 0});
  EXPECT_GT(std::abs(d0.y), 0.5) << "(" << d0.x << ", " << d0.y << ")";
}

TEST(NavigationGrid, AWalledOffGoalHasNoPathAndTheStraightLine) {
  // A closed square of walls round the goal; the robot outside.
  const ObstacleMap box(
      {ObstacleMap::Segment{Vec2{3, -1}, Vec2{5, -1}},
       ObstacleMap::Segment{Vec2{5, -1}, Vec2{5, 1}}, ObstacleMap::Segment{Vec2{5, 1}, Vec2{3, 1}},
       ObstacleMap::Segment{Vec2{3, 1}, Vec2{3, -1}}},
      {});
  NavigationGrid grid(box, {});
  const Vec2 goal{4, 0}, robot{0, 0.5};
  grid.set_goal(goal, robot);
  EXPECT_FALSE(grid.has_path(robot));
  EXPECT_TRUE(grid.has_path({4.2, 0.1})) << "inside the box the goal is reachable";
  EXPECT_DOUBLE_EQ(grid.cost_to_go(robot), norm(goal - robot));
  const Vec2 d = grid.direction(robot);
  EXPECT_NEAR(d.x, (goal - robot).x / norm(goal - robot), 1e-12);
  EXPECT_NEAR(d.y, (goal - robot).y / norm(goal - robot), 1e-12);
  // A goal inside an inflated wall (0.2 m from it, clearance 0.35): no cell reaches it.
  grid.set_goal({3.0, 1.2}, robot);
  EXPECT_FALSE(grid.has_path(robot));
  EXPECT_FALSE(grid.has_path({1.0, 3.0}));
}

TEST(NavigationGrid, WithoutObstaclesEverythingIsTheStraightLine) {
  NavigationGrid grid(ObstacleMap{}, {});
  grid.set_goal({3, 4}, {0, 0});
  EXPECT_EQ(grid.cols(), 0u);
  EXPECT_TRUE(grid.has_path({-100, 7}));
  EXPECT_DOUBLE_EQ(grid.cost_to_go({0, 0}), 5.0);
  const Vec2 d = grid.direction({0, 0});
  EXPECT_DOUBLE_EQ(d.x, 0.6);
  EXPECT_DOUBLE_EQ(d.y, 0.8);
  EXPECT_EQ(grid.direction({3, 4}), (Vec2{0, 0})) << "zero at the goal";
}

TEST(NavigationGrid, GridCoversObstaclesGoalAndRobotPlusTheBorder) {
  NavGridParams p;
  p.resolution = 0.5;
  p.border = 1.0;
  NavigationGrid grid(wall(), p);
  grid.set_goal({4, 0}, {-3, 0});
  // x from −3 − 1 to 4 + 1 (9 m), y from −2 − 1 to 2 + 1 (6 m): ceil(size / 0.5) + 1 cells.
  EXPECT_EQ(grid.cols(), 19u);
  EXPECT_EQ(grid.rows(), 13u);
  EXPECT_DOUBLE_EQ(grid.cost_to_go({-10, 0}), 14.0) << "off the grid: the straight distance";
}

// The message starts with the parameter's name and quotes its value (the range may be worded
// differently as validation grows).
void expect_refused(const NavGridParams& p, const std::string& what, const std::string& value) {
  const std::string e = error_of([&] { NavigationGrid(wall(), p); });
  EXPECT_EQ(e.rfind(what + " must be", 0), 0u) << e;
  EXPECT_NE(e.find("got " + value), std::string::npos) << e;
}

TEST(NavigationGrid, BadParametersAndInputsAreRefusedNamingThem) {
  NavGridParams p;
  p.resolution = 0;
  expect_refused(p, "navigation grid resolution", "0");
  p = {};
  p.resolution = NAN;
  expect_refused(p, "navigation grid resolution", "nan");
  p = {};
  p.clearance = -0.1;
  expect_refused(p, "navigation grid clearance", "-0.1");
  p = {};
  p.border = -1;
  expect_refused(p, "navigation grid border", "-1");
  p = {};
  p.lookahead = 0;
  expect_refused(p, "navigation grid lookahead", "0");
  p = {};
  p.max_cells = 0;
  expect_refused(p, "navigation grid max_cells", "0");

  NavigationGrid grid(wall(), {});
  EXPECT_EQ(error_of([&] { grid.set_goal({NAN, 0}, {0, 0}); }),
            "navigation grid goal (nan, 0) and robot (0, 0) must be finite");
  EXPECT_EQ(error_of([&] { grid.set_goal({0, 0}, {0, INFINITY}); }),
            "navigation grid goal (0, 0) and robot (0, inf) must be finite");
  p = {};
  p.max_cells = 1000;
  NavigationGrid small(wall(), p);
  // x from −3 to 7 (10 m), y from −5 to 5: 101 × 101 cells at 0.1 m.
  EXPECT_EQ(error_of([&] { small.set_goal({4, 0}, {0, 0}); }),
            "navigation grid of 101 x 101 cells exceeds max_cells 1000; raise the resolution");
}

}  // namespace
}  // namespace emonav
