// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// Negotiating a stall in the final approach (negotiation.hpp, NavigatorParams::negotiate_*).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "emonav/navigator.hpp"
#include "emonav/negotiation.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

using testing::error_of;

TEST(Negotiation, TheCautionFallsWhileStalledAndHoldsWhileTheRobotGetsOn) {
  Negotiation n({4.0, 0.5, 2.0, 20.0});  // after 4 s without 0.5 m, 1/2 of the caution a second
  EXPECT_EQ(n.update(0.0, 10.0), 1.0);
  EXPECT_EQ(n.update(3.9, 9.7), 1.0);  // 0.3 m of progress is not enough to reset the clock
  EXPECT_EQ(n.update(4.0, 9.7), 1.0);
  EXPECT_DOUBLE_EQ(n.update(5.0, 9.7), 0.5);
  EXPECT_DOUBLE_EQ(n.update(5.5, 11.0), 0.25);  // pushed back: still stalled
  EXPECT_DOUBLE_EQ(n.update(5.6, 9.5), 0.25);   // 0.5 m of progress: a new clock, the share held
  EXPECT_DOUBLE_EQ(n.update(9.6, 9.4), 0.25);   // not stalled for more than 4 s yet
  EXPECT_NEAR(n.update(9.8, 9.4), 0.15, 1e-12);
  EXPECT_EQ(n.update(20.0, 9.4), 0.0);   // never below 0
  EXPECT_EQ(n.update(20.1, 25.0), 1.0);  // beyond `within` (20 m): full caution, clock forgotten
  EXPECT_EQ(n.update(20.2, 9.4), 1.0);
  n.clear();
  EXPECT_EQ(n.update(21.0, 3.0), 1.0);  // a new goal, or out of the final approach and back
  Negotiation never({4.0, 0.5, 0.0, 20.0});
  EXPECT_EQ(never.update(0.0, 5.0), 1.0);
  EXPECT_EQ(never.update(100.0, 5.0), 1.0);
  EXPECT_EQ(error_of([] { Negotiation({0.0, 0.5, 1.0}); }),
            "navigator negotiate_after must be > 0, got 0");
  EXPECT_EQ(error_of([] { Negotiation({4.0, 0.5, -1.0}); }),
            "navigator negotiate_ramp must be >= 0, got -1");
  NavigatorParams p;
  p.negotiate_within = 0;
  EXPECT_EQ(error_of([&] { validate(p); }), "navigator negotiate_within must be > 0, got 0");
}

// A file of people walks past the goal, 0.5 m from it, 1.8 m apart at 0.8 m/s, for as long as
// the test runs: the goal is always inside someone's comfort disc, and no way keeps them all.
// Without negotiation the robot waits outside their discs for good; with it, it steps in between
// two of them, slowly, without touching anyone.
struct Approach {
  bool reached = false;
  double min_body_distance = 1e9;
  double hard = 0;  // the comfort distance the planner keeps when not negotiating
};

std::vector<Observation> file_of_people(double t) {
  std::vector<Observation> out;
  for (int i = 0; i < 60; ++i) out.push_back({i + 1, {0.5, -50.0 + 1.8 * i + 0.8 * t}});
  return out;
}

Approach approach(double ramp) {
  std::shared_ptr<const RobotModel> robot(make_holonomic());
  NavigatorParams params;
  params.negotiate_ramp = ramp;
  Navigator nav(robot, params, {});
  nav.set_goal({0, 0});
  RobotState s;
  s.position = {-4.0, 0.0};
  Approach a;
  for (int k = 0; k < 400 && !a.reached; ++k) {
    const double t = 0.1 * k;
    const NavigatorCommand cmd = nav.step(t, file_of_people(t), {}, s);
    EXPECT_TRUE(std::isfinite(cmd.control.u1) && std::isfinite(cmd.control.u2));
    if (k == 0) a.hard = cmd.pedestrians[0].hard;
    s = robot->step(s, cmd.control, 0.1);
    for (const Observation& o : file_of_people(t + 0.1))
      a.min_body_distance = std::min(a.min_body_distance, robot->distance_to_body(s, o.position));
    a.reached = cmd.at_goal;
  }
  return a;
}

TEST(Navigator, NegotiatesAGoalBesideAFileOfPeopleWithoutTouchingThem) {
  const Approach waits = approach(0.0);
  EXPECT_FALSE(waits.reached) << "the comfort discs never leave a way: it waits for good";
  EXPECT_GT(waits.min_body_distance, waits.hard - 0.05);
  const Approach gets_in = approach(4.0);
  EXPECT_TRUE(gets_in.reached);
  EXPECT_GT(gets_in.min_body_distance, 0.3) << "closer than contact_distance";
}

}  // namespace
}  // namespace emonav
