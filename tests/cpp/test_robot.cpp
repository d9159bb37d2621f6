// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// One suite every robot model passes: limits, no NaN, tracking, body geometry, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "emonav/robot.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

using testing::error_of;

class EveryRobot : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryRobot, StepsRespectLimitsUnderRandomAndAbsurdControls) {
  const auto robot = make_robot(GetParam());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-5, 5);
  RobotState s;
  double fastest = 0;
  for (int k = 0; k < 2000; ++k) {
    Control c{u(rng), u(rng)};
    if (k % 97 == 0) c = {1e9, -1e9};
    if (k % 89 == 0) c = {std::nan(""), 0.0};
    const RobotState n = robot->step(s, c, 0.1);
    ASSERT_TRUE(is_finite(n.position) && is_finite(n.velocity) && std::isfinite(n.heading) &&
                std::isfinite(n.turn));
    ASSERT_TRUE(robot->respects_limits(s, n, 0.1, 1e-9)) << GetParam() << " step " << k;
    ASSERT_LE(norm(n.velocity), robot->max_speed() + 1e-12);
    fastest = std::max(fastest, norm(n.velocity));
    s = n;
  }
  // The absurd controls did push the robot to its limit (so the limits above were exercised).
  EXPECT_GT(fastest, 0.99 * robot->max_speed()) << GetParam();
}

TEST_P(EveryRobot, NaNCommandsStopTheRobot) {
  const auto robot = make_robot(GetParam());
  RobotState s;
  for (int k = 0; k < 30; ++k) s = robot->step(s, robot->track(s, {0.8, 0.0}), 0.1);
  ASSERT_GT(norm(s.velocity), 0.5);
  for (int k = 0; k < 30; ++k) s = robot->step(s, {std::nan(""), std::nan("")}, 0.1);
  EXPECT_LT(norm(s.velocity), 1e-12) << "a robot never acts on NaN: it stops";
}

TEST_P(EveryRobot, TrackingReachesADesiredVelocity) {
  const auto robot = make_robot(GetParam());
  RobotState s;
  const Vec2 desired{0.0, 0.6};  // a quarter turn from the initial heading (+x)
  for (int k = 0; k < 100; ++k) s = robot->step(s, robot->track(s, desired), 0.1);
  EXPECT_NEAR(s.velocity.x, desired.x, 0.02) << GetParam();
  EXPECT_NEAR(s.velocity.y, desired.y, 0.02) << GetParam();
}

TEST_P(EveryRobot, SamplesAreFiniteAndIncludeStopping) {
  const auto robot = make_robot(GetParam());
  RobotState s;
  s.velocity = {0.5, 0.0};
  std::vector<Control> out;
  robot->sample_controls(s, 0.1, 8, out);
  ASSERT_GT(out.size(), 20u);
  bool stop = false;
  for (const Control& c : out) {
    ASSERT_TRUE(std::isfinite(c.u1) && std::isfinite(c.u2));
    RobotState t = s;
    for (int k = 0; k < 20; ++k) t = robot->step(t, c, 0.1);
    stop = stop || norm(t.velocity) < 1e-9;
  }
  EXPECT_TRUE(stop) << "some sample brings the robot to a stop";
}

INSTANTIATE_TEST_SUITE_P(Models, EveryRobot, ::testing::Values("holonomic", "unicycle", "bicycle"));

TEST(Robot, BodyDistancesAreExact) {
  const auto disc = make_holonomic();
  RobotState s;
  s.position = {1, 2};
  EXPECT_DOUBLE_EQ(disc->distance_to_body(s, {2, 2}), 0.7);
  EXPECT_DOUBLE_EQ(disc->distance_to_body(s, {1, 2}), -0.3);
  const auto car = make_bicycle();                               // 0.8 × 0.5 box
  s.heading = std::acos(-1.0) / 2;                               // facing +y
  EXPECT_NEAR(car->distance_to_body(s, {1, 2.6}), 0.2, 1e-12);   // 0.4 ahead + 0.2
  EXPECT_NEAR(car->distance_to_body(s, {1.45, 2}), 0.2, 1e-12);  // 0.25 aside + 0.2
  EXPECT_NEAR(car->distance_to_body(s, {1.6, 2.7}), std::hypot(0.35, 0.3), 1e-12);  // corner
  EXPECT_NEAR(car->distance_to_body(s, {1, 2}), -0.25, 1e-12);
  EXPECT_NEAR(car->bounding_radius(), std::hypot(0.4, 0.25), 1e-15);
}

TEST(Robot, TheCarAtFullLockCirclesItsTurningCentre) {
  const auto car = make_bicycle();  // wheelbase 0.5, max_steer 0.6
  RobotState s;
  for (int k = 0; k < 10; ++k) s = car->step(s, {0.5, 0.6}, 0.1);  // at full lock and speed
  ASSERT_NEAR(s.turn, 0.6, 1e-12);
  const TurningCircles tc = car->turning_circles(s);
  const double beta = std::atan(0.5 * std::tan(0.6));
  EXPECT_NEAR(tc.radius, 0.5 / (std::cos(beta) * std::tan(0.6)), 1e-12);  // 0.773 m
  EXPECT_NEAR(norm(tc.left - s.position), tc.radius, 1e-12);
  EXPECT_NEAR(norm(tc.right - s.position), tc.radius, 1e-12);
  double worst = 0;
  for (int k = 0; k < 100; ++k) {  // five turns round the left centre
    s = car->step(s, {0.5, 0.6}, 0.1);
    worst = std::max(worst, std::fabs(norm(s.position - tc.left) - tc.radius));
  }
  EXPECT_LT(worst, 2e-3);
  for (const char* name : {"holonomic", "unicycle"}) {  // they turn on the spot
    EXPECT_EQ(make_robot(name)->turning_circles(s).radius, 0.0) << name;
  }
}

TEST(Robot, UnicycleTurnsOnTheSpotAndBicycleCannot) {
  const auto uni = make_unicycle();
  const auto car = make_bicycle();
  RobotState a, b;
  for (int k = 0; k < 20; ++k) {
    a = uni->step(a, {0.0, 1.0}, 0.1);
    b = car->step(b, {0.0, 0.5}, 0.1);
  }
  EXPECT_GT(a.heading, 1.0);
  EXPECT_NEAR(norm(a.position), 0.0, 1e-12);
  EXPECT_NEAR(b.heading, 0.0, 1e-12) << "a car does not turn without moving";
  EXPECT_NEAR(b.turn, 0.5, 1e-12);
}

TEST(Robot, BadLimitsAreRejectedNamingThem) {
  EXPECT_EQ(error_of([] { make_holonomic({0.3, -1.0, 1.0}); }),
            "robot max_speed must be > 0, got -1");
  UnicycleLimits u;
  u.max_yaw_rate = 0;
  EXPECT_EQ(error_of([&] { make_unicycle(u); }), "robot max_yaw_rate must be > 0, got 0");
  BicycleLimits b;
  b.max_steer = 2.0;
  EXPECT_EQ(error_of([&] { make_bicycle(b); }), "robot max_steer must be in (0, pi/2), got 2");
  EXPECT_EQ(error_of([] { make_robot("hovercraft"); }),
            "unknown robot model 'hovercraft': known models are holonomic, unicycle, bicycle");
}

}  // namespace
}  // namespace emonav
