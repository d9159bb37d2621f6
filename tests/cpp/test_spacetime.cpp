// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The space-time search on its own: free space, a gap that opens later, walls, warm starts, bad
// input.
#include <gtest/gtest.h>

#include <cmath>

#include "emonav/navgrid.hpp"
#include "emonav/spacetime.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

SpaceTimeProblem open_problem(const Vec2& goal) {
  SpaceTimeProblem pb;
  pb.start = {0, 0};
  pb.goal = goal;
  pb.goal_tolerance = 0.1;
  pb.max_speed = 1.0;
  pb.robot_radius = 0.3;
  return pb;
}

// Adds one pedestrian whose centre at lead time t is where(t).
template <typename F>
void add_pedestrian(SpaceTimeProblem& pb, const SpaceTimePlanner& planner, double comfort,
                    F where) {
  for (std::size_t k = 1; k <= planner.steps(); ++k)
    pb.forecast.push_back(where(static_cast<double>(k) * planner.params().dt));
  pb.comfort.push_back(comfort);
  pb.reach.push_back(0);
}

// Distance from the body (centre − radius) to the nearest pedestrian at layer k of the path.
double clearance_at(const SpaceTimeProblem& pb, const SpaceTimePath& path, std::size_t k,
                    std::size_t steps) {
  double d = 1e9;
  for (std::size_t i = 0; i < pb.comfort.size(); ++i)
    d = std::min(d, norm(path.positions[k] - pb.forecast[i * steps + k - 1]) - pb.robot_radius);
  return d;
}

TEST(SpaceTime, FreeSpaceIsTheStraightLineAtTopSpeed) {
  SpaceTimePlanner planner;  // dt 0.4, horizon 8
  const SpaceTimePath path = planner.plan(open_problem({2.0, 0.0}));
  ASSERT_TRUE(path.reaches_goal);
  ASSERT_EQ(path.positions.size(), 6u);  // 0.4 m a layer: at the goal after 5
  for (std::size_t k = 0; k < path.positions.size(); ++k) {
    EXPECT_NEAR(path.positions[k].x, 0.4 * static_cast<double>(k), 1e-12);
    EXPECT_NEAR(path.positions[k].y, 0.0, 1e-12);
  }
  EXPECT_NEAR(path.cost, 2.0, 1e-12);
  EXPECT_EQ(path.contact_s, 0.0);
  EXPECT_EQ(path.comfort_ms, 0.0);
  EXPECT_NEAR(path.at(0.6).x, 0.6, 1e-12);
  EXPECT_NEAR(path.at(99).x, 2.0, 1e-12);
}

TEST(SpaceTime, BeyondTheHorizonTheTimeToGoCounts) {
  SpaceTimePlanner planner;
  const SpaceTimePath path = planner.plan(open_problem({20.0, 0.0}));
  EXPECT_FALSE(path.reaches_goal);
  ASSERT_EQ(path.positions.size(), planner.steps() + 1);
  EXPECT_NEAR(path.positions.back().x, 8.0, 1e-9);
  EXPECT_NEAR(path.cost, 8.0 + (20.0 - 8.0 - 0.1), 1e-9);
}

// A line of people standing across the way at x = 3, spaced 0.4 m; the five in the middle step
// aside 4 s from now. The search waits for the gap and goes through it without entering anyone's
// comfort disc.
TEST(SpaceTime, WaitsForAGapThatOpensLaterAndKeepsEveryDisc) {
  SpaceTimePlanner planner;
  SpaceTimeProblem pb = open_problem({6.0, 0.0});
  for (int j = -25; j <= 25; ++j) {
    const double y = 0.4 * j;
    const bool middle = std::abs(j) <= 4;
    add_pedestrian(pb, planner, 0.5, [=](double t) {
      if (!middle || t < 4.0) return Vec2{3.0, y};
      return Vec2{3.0, y + (y >= 0 ? 3.0 : -3.0)};  // out of the way
    });
  }
  const SpaceTimePath path = planner.plan(pb);
  ASSERT_TRUE(path.reaches_goal);
  EXPECT_EQ(path.contact_s, 0.0);
  EXPECT_EQ(path.comfort_ms, 0.0);
  for (std::size_t k = 1; k < path.positions.size(); ++k) {
    EXPECT_GE(clearance_at(pb, path, k, planner.steps()), 0.5 - 1e-9) << "layer " << k;
    if (path.positions[k].x >= 3.0) {
      EXPECT_GE(static_cast<double>(k) * 0.4, 4.0 - 1e-9);
    }
  }
  // As soon as possible after the gap opens: through at 4 s, 3 m on at 1 m/s.
  EXPECT_LE(static_cast<double>(path.positions.size() - 1) * 0.4, 4.0 + 3.0 + 0.8 + 1e-9);
}

// Nobody can be passed without entering their disc: the least-intrusive way forward, not a stop.
TEST(SpaceTime, WhereEveryWayIntrudesItTakesTheLeastIntrusiveOne) {
  SpaceTimePlanner planner;
  SpaceTimeProblem pb = open_problem({6.0, 0.0});
  // 1.8 m apart: between two, 0.6 m from either body (contact-free), 0.1 m inside both discs.
  for (int j = -10; j <= 10; ++j)
    add_pedestrian(pb, planner, 0.7, [=](double) { return Vec2{3.0, 1.8 * j + 0.9}; });
  const SpaceTimePath path = planner.plan(pb);
  EXPECT_EQ(path.contact_s, 0.0);
  EXPECT_GT(path.comfort_ms, 0.0);
  EXPECT_LE(path.comfort_ms, 0.2 * 1.2 + 1e-9);  // about the gap's depth × the time to cross it
  EXPECT_TRUE(path.reaches_goal);                // through, not waiting for the horizon to end
}

TEST(SpaceTime, NeverCrossesAWall) {
  // A wall across the way from y = −2 to 2 at x = 2: the path goes round an end.
  const ObstacleMap walls({ObstacleMap::Segment{Vec2{2.0, -2.0}, Vec2{2.0, 2.0}}}, {});
  SpaceTimePlanner planner({}, walls);
  SpaceTimeProblem pb = open_problem({4.0, 0.0});
  NavigationGrid grid(walls, {0.1, 0.35, 3.0, 4.0, 4'000'000});
  grid.set_goal(pb.goal, pb.start);
  pb.cost_to_go = [&](const Vec2& p) { return grid.cost_to_go(p); };
  const SpaceTimePath path = planner.plan(pb);
  ASSERT_TRUE(path.reaches_goal);
  for (std::size_t k = 1; k < path.positions.size(); ++k) {
    EXPECT_FALSE(walls.intersects(path.positions[k - 1], path.positions[k])) << "move " << k;
    EXPECT_GE(walls.distance(path.positions[k]), planner.params().clearance - 1e-12);
  }
}

TEST(SpaceTime, AWarmStartOfTheSameProblemIsKeptOrBeaten) {
  SpaceTimePlanner planner;
  SpaceTimeProblem pb = open_problem({6.0, 0.0});
  for (int j = -3; j <= 3; ++j)
    add_pedestrian(pb, planner, 0.8, [=](double t) { return Vec2{3.0 - 0.5 * t, 0.7 * j}; });
  const SpaceTimePath first = planner.plan(pb);
  pb.warm_positions = first.positions;
  pb.warm_age = 0;
  const SpaceTimePath again = planner.plan(pb);
  EXPECT_LE(again.cost, first.cost + 1e-9);
}

TEST(SpaceTime, ABeamOfOneStillFindsTheStraightLine) {
  SpaceTimeParams p;
  p.beam = 1;
  SpaceTimePlanner planner(p);
  const SpaceTimePath path = planner.plan(open_problem({20.0, 0.0}));
  EXPECT_TRUE(path.pruned);
  EXPECT_LE(path.expansions, 2 * planner.steps());  // one node a layer, twice
  ASSERT_EQ(path.positions.size(), planner.steps() + 1);
  EXPECT_NEAR(path.positions.back().x, 8.0, 1e-9);
}

TEST(SpaceTime, BadInputIsNamed) {
  using testing::error_of;
  SpaceTimePlanner planner;
  SpaceTimeProblem pb = open_problem({2.0, 0.0});
  pb.comfort = {1.0};
  pb.reach = {0.0};
  EXPECT_EQ(error_of([&] { planner.plan(pb); }),
            "space-time forecast holds 0 positions, expected 1 pedestrians x 20 steps");
  pb.forecast.assign(20, {1.0, 1.0});
  pb.forecast[7] = {NAN, 0.0};
  EXPECT_EQ(error_of([&] { planner.plan(pb); }),
            "space-time forecast of pedestrian 0 is not finite at step 8");
  pb.forecast[7] = {1.0, 1.0};
  pb.comfort = {-1.0};
  EXPECT_EQ(error_of([&] { planner.plan(pb); }),
            "space-time pedestrian 0 has distances -1, 0 (must be finite and >= 0)");
  SpaceTimeParams p;
  p.dt = 0;
  EXPECT_EQ(error_of([&] { SpaceTimePlanner bad(p); }), "space-time dt must be > 0, got 0");
}

}  // namespace
}  // namespace emonav
