// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The Navigator (whole pipeline) and the C++ TEM, fusion, labels and bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "emonav/emotion.hpp"
#include "emonav/navigator.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

using testing::error_of;

TEST(Emotion, TemLabelFuseAndBoundsAgreeWithThePaper) {
  const Tem tem;
  // E = clip(M·P): P = (1, 0.5, 1.5) → h = −0.15 − 0.18 < 0 → 0; a = 0.24 − 0.305 + 0.3 = 0.235;
  // s = −0.02 + 0.395 + 0.165 = 0.54.
  const EmotionVector e = tem({1.0, 0.5, 1.5});
  EXPECT_DOUBLE_EQ(e[0], 0.0);
  EXPECT_NEAR(e[1], 0.235, 1e-12);
  EXPECT_NEAR(e[2], 0.54, 1e-12);
  const MotionParams back = tem.inverse({-0.33, 0.235, 0.54});
  EXPECT_NEAR(back[0], 1.0, 1e-12);
  EXPECT_NEAR(back[1], 0.5, 1e-12);
  EXPECT_NEAR(back[2], 1.5, 1e-12);
  EXPECT_EQ(label({0.2, 0.1, 0.6}), Emotion::kSad);
  EXPECT_EQ(label({0.6, 0.6, 0.1}), Emotion::kNeutral) << "ties are neutral";
  EXPECT_EQ(label({0.1, 0.5, 0.2}), Emotion::kNeutral) << "below θ";
  const EmotionVector face{0.9, 0.05, 0.05};
  const EmotionVector f = fuse({0.0, 0.2, 0.6}, 1.0, &face);
  EXPECT_NEAR(f[0], 0.45, 1e-12);
  EXPECT_NEAR(f[2], 0.325, 1e-12);
  const EmotionVector weak{0.4, 0.3, 0.3};  // top class < 0.5: w_f = 0
  EXPECT_EQ(fuse({0.0, 0.2, 0.6}, 1.0, &weak), (EmotionVector{0.0, 0.2, 0.6}));
  EXPECT_EQ(fuse({0.0, 0.2, 0.6}, 0.0, &weak), (EmotionVector{0.0, 0.2, 0.6}));
  const auto b = bounds({0.1, 0.2, 0.6}, Emotion::kSad);
  for (int i = 0; i < 3; ++i) EXPECT_LT(b[0][i], b[1][i]);
  const MotionParams c = clamp({-100.0, 10.0, 1.0}, b[0], b[1]);
  EXPECT_EQ(c[0], b[0][0]);
  EXPECT_EQ(c[1], b[1][1]);
  Tem singular;
  singular.matrix = {1, 2, 3, 2, 4, 6, 0, 0, 1};
  EXPECT_EQ(error_of([&] { validate(singular); }), "TEM matrix is singular (determinant 0)");
}

// A pedestrian walks along the robot's line, towards it; the navigator must pass with room.
TEST(Navigator, PassesAnOncomingPedestrianOutsideItsComfortDisc) {
  std::shared_ptr<const RobotModel> robot(make_holonomic());
  for (Proxemics mode : {Proxemics::kEmotion, Proxemics::kNeutral, Proxemics::kOff}) {
    NavigatorParams params;
    params.proxemics = mode;
    Navigator nav(robot, params, {});
    nav.set_goal({10, 0});
    RobotState s;
    double min_d = 1e9, required = 0;
    bool reached = false;
    for (int k = 0; k < 300 && !reached; ++k) {
      const double t = 0.1 * k;
      const Vec2 ped{12.0 - 1.0 * t, 0.05};
      const NavigatorCommand c = nav.step(t, {{7, ped}}, {}, s);
      ASSERT_TRUE(std::isfinite(c.control.u1) && std::isfinite(c.control.u2));
      ASSERT_EQ(c.pedestrians.size(), 1u);
      required = c.pedestrians[0].hard;
      s = robot->step(s, c.control, 0.1);
      min_d = std::min(min_d, robot->distance_to_body(s, {12.0 - 1.0 * (t + 0.1), 0.05}));
      reached = c.at_goal;
    }
    EXPECT_TRUE(reached) << static_cast<int>(mode);
    if (mode == Proxemics::kOff) {
      EXPECT_EQ(required, 0.25);
      EXPECT_GE(min_d, 0.25);
    } else {
      EXPECT_GE(min_d, required - 0.05) << static_cast<int>(mode);  // forecast error allowance
    }
  }
}

TEST(Navigator, AFaceDecidesTheLabelOfAnUnconvergedTrack) {
  std::shared_ptr<const RobotModel> robot(make_holonomic());
  Navigator nav(robot);
  nav.set_goal({5, 0});
  const std::vector<Observation> frame{{1, {3, 3}}, {2, {-3, 3}}};
  const NavigatorCommand c = nav.step(0.0, frame, {{2, {0.05, 0.05, 0.9}}}, RobotState{});
  EXPECT_EQ(c.pedestrians[0].label, Emotion::kSad) << "unknown: the cautious default";
  EXPECT_EQ(c.pedestrians[1].label, Emotion::kSad);
  EXPECT_TRUE(c.pedestrians[1].face);
  EXPECT_DOUBLE_EQ(c.pedestrians[1].hard, proxemic_distances(Emotion::kSad).comfort);
}

TEST(Navigator, BadInputIsRejectedChangingNothing) {
  std::shared_ptr<const RobotModel> robot(make_holonomic());
  Navigator nav(robot);
  nav.set_goal({5, 0});
  EXPECT_EQ(error_of([&] { nav.step(0.0, {{1, {0, 1}}, {1, {0, 2}}}, {}, {}); }),
            "track 1 appears twice in one frame");
  EXPECT_EQ(error_of([&] { nav.step(0.0, {{1, {NAN, 1}}}, {}, {}); }),
            "track 1 has a non-finite position (nan, 1)");
  EXPECT_EQ(error_of([&] { nav.step(0.0, {{1, {0, 1}}}, {{3, {0, 0, 1}}}, {}); }),
            "face given for track 3, which is not in the frame");
  EXPECT_EQ(error_of([&] { nav.step(0.0, {{1, {0, 1}}}, {{1, {0, 0, 1.5}}}, {}); }),
            "face of track 1 has E_f component 1.5 outside [0, 1]");
  nav.step(0.0, {{1, {0, 3}}}, {}, {});  // nothing above changed the navigator
  EXPECT_EQ(error_of([&] { nav.step(0.0, {{1, {0, 3}}}, {}, {}); }),
            "navigator time 0 must be finite and after the last call's 0");
  EXPECT_EQ(error_of([&] { nav.set_goal({INFINITY, 0}); }),
            "navigator goal must be finite, got (inf, 0)");
}

TEST(Navigator, PlansWithAGivenForecastAndRejectsABadOneNamingIt) {
  // Someone stands 5 m to the side; the caller's predictor says they will walk across the
  // robot's way. Planned with that forecast, the robot keeps the comfort distance from it
  // (the sad default of an unconverged track), which it has no reason to do otherwise.
  std::shared_ptr<const RobotModel> robot(make_holonomic());
  Navigator own(robot), told(robot);
  own.set_goal({6, 0});
  told.set_goal({6, 0});
  const std::size_t K = 30;  // 3 s at 0.1 s
  Prediction f;
  f.dt = 0.1;
  f.steps = K;
  f.ids = {9, 5};  // any order, extra rows ignored
  for (std::size_t k = 1; k <= K; ++k)
    f.positions.push_back({2.0, 3.0 - 0.2 * static_cast<double>(k)});
  for (std::size_t k = 1; k <= K; ++k) f.positions.push_back({0.0, 0.0});
  const std::vector<Observation> frame{{9, {2.0, 5.0}}};
  const NavigatorCommand a = own.step(0.0, frame, {}, {});
  const NavigatorCommand b = told.step(0.0, frame, {}, {}, &f);
  // Its own forecast keeps the pedestrian, seen once, standing 5.4 m away: out of reach.
  EXPECT_FALSE(a.plan.min_pedestrian_distance.has_value());
  ASSERT_EQ(b.prediction.ids, std::vector<long>{9});
  EXPECT_EQ(b.prediction.positions[K - 1], (Vec2{2.0, 3.0 - 0.2 * static_cast<double>(K)}));
  ASSERT_TRUE(b.plan.min_pedestrian_distance.has_value());
  EXPECT_GE(*b.plan.min_pedestrian_distance, proxemic_distances(Emotion::kSad).comfort - 1e-9);
  EXPECT_LT(*b.plan.min_pedestrian_distance, 2.0);
  Prediction bad = f;
  bad.dt = 0.4;
  EXPECT_EQ(error_of([&] { told.step(0.1, frame, {}, {}, &bad); }),
            "navigator forecast must have dt 0.1 and 30 steps (the planner's), got dt 0.4 and 30");
  bad = f;
  bad.ids = {5, 7};
  EXPECT_EQ(error_of([&] { told.step(0.1, frame, {}, {}, &bad); }),
            "navigator forecast has no row for track 9");
  bad = f;
  bad.positions[3].x = NAN;
  EXPECT_EQ(error_of([&] { told.step(0.1, frame, {}, {}, &bad); }),
            "navigator forecast of track 9 is not finite at step 4");
  told.step(0.1, frame, {}, {}, &f);  // the errors changed nothing
}

// A goal inside the car's tightest turning circle: turning in would orbit it for ever (as it did
// in the replay benchmark); the car drives on until the goal is outside the circle, then turns in.
TEST(Navigator, ACarReachesAGoalInsideItsTurningCircle) {
  std::shared_ptr<const RobotModel> car(make_bicycle());
  for (double side : {1.0, -1.0}) {
    Navigator nav(car);
    const Vec2 goal{0.2, 0.45 * side};  // 0.33 m from the centre of the 0.77 m circle
    nav.set_goal(goal, 0.1);
    RobotState s;
    double path = 0, time = -1;
    for (int k = 0; k < 300; ++k) {
      const NavigatorCommand c = nav.step(0.1 * k, {}, {}, s);
      if (c.at_goal) {
        time = 0.1 * k;
        break;
      }
      const RobotState next = car->step(s, c.control, 0.1);
      path += norm(next.position - s.position);
      s = next;
    }
    EXPECT_GT(time, 0) << "side " << side << ": still " << norm(s.position - goal) << " m away";
    EXPECT_LT(path, 8.0) << side;
  }
}

TEST(Navigator, WithoutAGoalTheRobotStops) {
  std::shared_ptr<const RobotModel> robot(make_holonomic());
  Navigator nav(robot);
  RobotState s;
  s.velocity = {0.5, 0};
  const NavigatorCommand c = nav.step(0.0, {}, {}, s);
  EXPECT_EQ(c.control.u1, 0.0);
  EXPECT_EQ(c.control.u2, 0.0);
  EXPECT_LT(norm(c.velocity), 0.5);
}

}  // namespace
}  // namespace emonav
