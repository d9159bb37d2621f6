// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The Navigator's stages on their own: the emotion chain and the goal router.
#include <gtest/gtest.h>

#include <cmath>

#include "emonav/emotion.hpp"
#include "emonav/goal_router.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

const MotionParams kLower{0.1, 0.1, 0.0}, kUpper{10.0, 2.0, 3.0};

EmotionInput converged(long id, const MotionParams& p, int updates) {
  EmotionInput in;
  in.id = id;
  in.p = p;
  in.converged = true;
  in.alpha = 1.0;
  in.updates = updates;
  return in;
}

TEST(EmotionStage, FaceWeightIsOneFromAProbabilityOfOneHalf) {
  const EmotionVector weak{0.49, 0.2, 0.1}, strong{0.1, 0.5, 0.2};
  EXPECT_EQ(face_weight(nullptr), 0.0);
  EXPECT_EQ(face_weight(&weak), 0.0);
  EXPECT_EQ(face_weight(&strong), 1.0);
}

TEST(EmotionStage, RunningMeanAddsOneTermPerEstimatorUpdate) {
  EmotionStage stage;
  const Tem tem;
  const MotionParams a{1.0, 0.5, 1.0}, b{3.0, 1.5, 0.5};
  stage.read(converged(7, a, 1), kLower, kUpper);
  stage.read(converged(7, a, 1), kLower, kUpper);  // same update: not counted again
  const EmotionReading r = stage.read(converged(7, b, 2), kLower, kUpper);
  const EmotionVector ea = tem(a), eb = tem(b);
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(r.e[i], (ea[i] + eb[i]) / 2);
  stage.keep_only({});  // the track ended: its mean starts again
  const EmotionReading again = stage.read(converged(7, b, 3), kLower, kUpper);
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(again.e[i], eb[i]);
}

TEST(EmotionStage, UnconvergedWithoutAFaceGetsTheCautiousLabelAndOnlyPhysicalBounds) {
  EmotionStage stage;
  EmotionInput in;
  in.id = 1;
  in.p = {20.0, 1.0, 0.8};  // τ beyond the physical bound
  const EmotionReading r = stage.read(in, kLower, kUpper);
  EXPECT_EQ(r.label, Emotion::kSad);
  EXPECT_FALSE(r.face);
  EXPECT_EQ(r.p[0], kUpper[0]);
  EXPECT_EQ(r.p[1], 1.0);
  EXPECT_EQ(r.p[2], 0.8);
}

TEST(EmotionStage, AConfidentFaceDecidesAnUnconvergedLabelAndClampsPToItsBand) {
  EmotionStage stage;
  const EmotionVector angry{0.05, 0.9, 0.05};
  EmotionInput in;
  in.id = 2;
  in.p = {2.0, 0.4, 1.2};
  in.face = &angry;
  const EmotionReading r = stage.read(in, kLower, kUpper);
  EXPECT_TRUE(r.face);
  EXPECT_EQ(r.label, Emotion::kAngry);
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(r.e[i], angry[i]);  // α = 0: the face alone
  const Tem tem;
  const auto band = bounds(tem.raw(in.p), Emotion::kAngry, tem, kBoundGamma);
  const MotionParams expected = clamp(clamp(in.p, band[0], band[1]), kLower, kUpper);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(r.p[i], expected[i]);
}

TEST(EmotionStage, BadSettingsAreRejectedNamingThem) {
  EmotionStageParams p;
  p.label_threshold = 1.5;
  EXPECT_NE(testing::error_of([&] { EmotionStage s(p); }).find("label_threshold"),
            std::string::npos);
}

GoalRouter router(bool avoid_blocked = true) {
  GoalRouterParams p;
  p.avoid_blocked_goal = avoid_blocked;
  return GoalRouter(make_holonomic(), p, ObstacleMap{});
}

RobotState at(double x, double y) {
  RobotState s;
  s.position = {x, y};
  return s;
}

TEST(GoalRouter, WithoutAGoalTheRobotIsToldToStop) {
  GoalRouter r = router();
  const Route route = r.route(at(0, 0), {});
  EXPECT_EQ(route.preferred_velocity.x, 0.0);
  EXPECT_EQ(route.preferred_velocity.y, 0.0);
  EXPECT_FALSE(route.at_goal);
}

TEST(GoalRouter, TopSpeedInFreeSpaceSlowingWithinTheSlowdownDistance) {
  GoalRouter r = router();
  r.set_goal({5, 0}, 0.3);
  const double top = make_holonomic()->max_speed();
  const Route far = r.route(at(0, 0), {});
  EXPECT_NEAR(far.preferred_velocity.x, top, 1e-9);
  EXPECT_NEAR(far.preferred_velocity.y, 0.0, 1e-9);
  const Route near = r.route(at(4.7, 0), {});  // 0.3 m out: at the goal, told to stop
  EXPECT_TRUE(near.at_goal);
  EXPECT_EQ(near.preferred_velocity.x, 0.0);
  const Route slowing = r.route(at(4.55, 0), {});  // 0.45 of 0.6 m
  EXPECT_FALSE(slowing.at_goal);
  EXPECT_NEAR(slowing.preferred_velocity.x, top * 0.45 / 0.6, 1e-9);
}

TEST(GoalRouter, SomeoneStandingOnTheGoalMovesItOutsideTheirDisc) {
  GoalRouter r = router();
  r.set_goal({5, 0}, 0.3);
  const Bystander standing{{5.2, 0}, {0.1, 0}, 1.1271};
  const Route route = r.route(at(0, 0), {standing});
  ASSERT_TRUE(route.goal_blocked);
  // The stand-in lies on the line from them through the goal, comfort + body + 0.3 m away: (3.5…,
  // 0); more than 3 m off, so along the grid's straight path, at full speed.
  const double need = 1.1271 + make_holonomic()->bounding_radius() + 0.3;
  const double approach = 5.2 - need;
  EXPECT_NEAR(route.preferred_velocity.x, std::min(make_holonomic()->max_speed(), approach / 3.0),
              1e-9);
  const Bystander walking{{5.2, 0}, {0.5, 0}, 1.1271};
  EXPECT_FALSE(r.route(at(0, 0), {walking}).goal_blocked);
  GoalRouter plain = router(false);
  plain.set_goal({5, 0}, 0.3);
  EXPECT_FALSE(plain.route(at(0, 0), {standing}).goal_blocked);
}

TEST(GoalRouter, BadGoalsAreRejectedNamingThem) {
  GoalRouter r = router();
  EXPECT_NE(testing::error_of([&] { r.set_goal({NAN, 0}, 0.3); }).find("goal must be finite"),
            std::string::npos);
  EXPECT_NE(testing::error_of([&] { r.set_goal({1, 0}, 0.0); }).find("goal tolerance"),
            std::string::npos);
}

}  // namespace
}  // namespace emonav
