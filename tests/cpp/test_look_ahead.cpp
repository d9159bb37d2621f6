// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The Navigator's look-ahead: tracking the search's path, stalls and their recovery, the caution
// knob's extremes.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "emonav/gvo.hpp"
#include "emonav/look_ahead.hpp"
#include "emonav/navigator.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

using testing::error_of;

TEST(LookAhead, TheRouteIsKeptUnlessTheSearchFindsAMuchCheaperWay) {
  LookAhead look({}, {});
  EXPECT_TRUE(look.due(0.0));
  SpaceTimeProblem pb;
  pb.start = {0, 0};
  pb.goal = {4, 0};
  pb.max_speed = 1.0;
  const Vec2 route{1.0, 0.0};
  for (int k = 0; k <= 20; ++k) pb.reference.push_back({std::min(4.0, 0.4 * k), 0.0});
  look.replan(0.0, pb, {});
  EXPECT_FALSE(look.due(0.3));
  EXPECT_TRUE(look.due(0.5));
  // Free space: the route's line is the search's path, so the route is kept.
  EXPECT_FALSE(look.following());
  EXPECT_EQ(look.preferred_velocity(0.0, {0, 0}, 1.0, route), route);
  // Someone standing on the line: the search goes round, and the robot follows it, towards
  // where its path is track_lead from now, no faster than top speed.
  for (std::size_t k = 0; k < look.steps(); ++k) pb.forecast.push_back({2.0, 0.0});
  pb.comfort = {0.8};
  pb.reach = {0.0};
  look.replan(0.5, pb, {7});
  ASSERT_TRUE(look.following());
  EXPECT_GT(look.path().reference_cost, look.path().cost + 2.0);
  const Vec2 v = look.preferred_velocity(0.5, {0, 0}, 1.0, route);
  const Vec2 want = look.path().at(1.0) - Vec2{0, 0};
  EXPECT_NEAR(v.x, want.x, 1e-12);
  EXPECT_NEAR(v.y, want.y, 1e-12);
  EXPECT_GE(look.clearance(7), 0.8 - 1e-9);  // the way round keeps the disc
  EXPECT_LE(norm(look.preferred_velocity(1.5, {-2.0, 0}, 1.0, route)), 1.0 + 1e-12);
}

TEST(LookAhead, NoProgressForStallTimeStartsARecoveryOfRecoveryTime) {
  LookAheadParams p;
  p.stall_time = 4.0;
  p.stall_progress = 0.5;
  p.recovery_time = 3.0;
  LookAhead look(p, {});
  double t = 0;
  for (; t < 3.95; t += 0.1) EXPECT_FALSE(look.recovering(t, 10.0 - 0.05 * t)) << t;
  // At 4 s the robot has made 0.2 m of progress in 4 s: a stall.
  EXPECT_TRUE(look.recovering(4.0, 9.8));
  EXPECT_TRUE(look.recovering(6.9, 9.8));
  EXPECT_FALSE(look.recovering(7.0, 9.8));  // over; progress is measured afresh
  EXPECT_FALSE(look.recovering(10.9, 9.8));
  EXPECT_TRUE(look.recovering(11.0, 9.8));
  // Moving on at 0.5 m/s is progress: no stall.
  LookAhead moving(p, {});
  for (double s = 0; s < 20; s += 0.1) EXPECT_FALSE(moving.recovering(s, 20.0 - 0.5 * s)) << s;
}

TEST(LookAhead, BadSettingsAreNamed) {
  LookAheadParams p;
  p.replan_period = 0;
  EXPECT_EQ(error_of([&] { LookAhead bad(p, {}); }), "look-ahead replan_period must be > 0, got 0");
  NavigatorParams n;
  n.caution = 1.5;
  EXPECT_EQ(error_of([&] { validate(n); }), "navigator caution must be in [0, 1], got 1.5");
  n.caution = 0.5;
  n.search.beam = 0;
  EXPECT_EQ(error_of([&] { validate(n); }), "space-time beam must be in [1, 100000], got 0");
}

// A wall of people standing across the way, 1.8 m apart: every way through enters two comfort
// discs (no contact). The GVO alone, keeping the discs hard, cannot pass and the robot waits in
// front of them for good; with the look-ahead it takes the search's way between two of them.
TEST(LookAhead, AWallOfPeopleIsCrossedTheLeastIntrusiveWay) {
  std::shared_ptr<const RobotModel> robot(make_holonomic());
  std::vector<Observation> crowd;
  for (int j = -6; j <= 6; ++j) crowd.push_back({j + 10, {3.0, 1.8 * j + 0.9}});
  for (bool look_ahead : {false, true}) {
    NavigatorParams params;
    params.proxemics = Proxemics::kNeutral;
    params.look_ahead = look_ahead;
    Navigator nav(robot, params, {});
    nav.set_goal({6, 0});
    RobotState s;
    bool reached = false;
    double closest = 1e9;
    for (int k = 0; k < 300 && !reached; ++k) {
      const NavigatorCommand c = nav.step(0.1 * k, crowd, {}, s);
      s = robot->step(s, c.control, 0.1);
      for (const Observation& o : crowd)
        closest = std::min(closest, robot->distance_to_body(s, o.position));
      reached = c.at_goal;
    }
    EXPECT_EQ(reached, look_ahead) << "look_ahead " << look_ahead;
    EXPECT_GE(closest, look_ahead ? 0.5 : 0.9) << "look_ahead " << look_ahead;  // the gap's 0.6
  }
}

// No progress for stall_time (here: a progress no robot makes): the Navigator recovers for
// recovery_time at caution 0 (the physical radius) and half speed, then measures afresh.
TEST(LookAhead, AStallStartsARecoveryAtCautionZeroAndHalfSpeed) {
  std::shared_ptr<const RobotModel> robot(make_holonomic());
  NavigatorParams params;
  params.look_ahead = true;
  params.stall_time = 2.0;
  params.stall_progress = 100.0;
  params.recovery_time = 1.0;
  Navigator nav(robot, params, {});
  nav.set_goal({20, 0});
  RobotState s;
  for (int k = 0; k <= 35; ++k) {
    const double t = 0.1 * k;
    const NavigatorCommand c = nav.step(t, {{1, {5.0, 5.0}}}, {}, s);
    const bool expected = t >= 2.0 - 1e-9 && t < 3.0 - 1e-9;
    EXPECT_EQ(c.recovering, expected) << "t " << t;
    EXPECT_EQ(c.pedestrians[0].hard, expected ? 0.25 : proxemic_distances(Emotion::kSad).comfort)
        << "t " << t;
    if (expected) {
      EXPECT_LE(norm(c.preferred_velocity), 0.5 * robot->max_speed() + 1e-12);
    }
    s = robot->step(s, c.control, 0.1);
  }
}

// One pedestrian crosses the robot's way; at caution 1 the robot never enters the comfort disc
// (a way round exists: the pedestrian is alone), at caution 0 it keeps only the physical radius
// and arrives sooner.
TEST(LookAhead, CautionOneKeepsTheDiscAndCautionZeroIsGvoLike) {
  std::shared_ptr<const RobotModel> robot(make_holonomic());
  double arrival[2] = {0, 0}, closest[2] = {0, 0}, required[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    NavigatorParams params;
    params.proxemics = Proxemics::kNeutral;
    params.look_ahead = true;
    params.caution = i == 0 ? 0.0 : 1.0;
    Navigator nav(robot, params, {});
    nav.set_goal({8, 0});
    RobotState s;
    closest[i] = 1e9;
    for (int k = 0; k < 400; ++k) {
      const double t = 0.1 * k;
      const Vec2 ped{4.0, -4.0 + 0.8 * t};  // crosses the robot's line at t = 5 s
      const NavigatorCommand c = nav.step(t, {{1, ped}}, {}, s);
      required[i] = c.pedestrians[0].hard;
      if (c.at_goal) {
        arrival[i] = t;
        break;
      }
      s = robot->step(s, c.control, 0.1);
      closest[i] = std::min(closest[i], robot->distance_to_body(s, {4.0, -4.0 + 0.8 * (t + 0.1)}));
    }
  }
  EXPECT_EQ(required[0], 0.25);  // caution 0: the physical radius
  EXPECT_NEAR(required[1], proxemic_distances(Emotion::kNeutral).comfort, 1e-12);
  EXPECT_GT(arrival[0], 0.0);
  EXPECT_GT(arrival[1], 0.0);
  EXPECT_GE(closest[0], 0.25 - 0.05);         // the forecast's error allowance
  EXPECT_GE(closest[1], required[1] - 0.05);  // the forecast's error allowance, as elsewhere
  EXPECT_LE(arrival[0], arrival[1]);
}

}  // namespace
}  // namespace emonav
