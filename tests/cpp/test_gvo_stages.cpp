// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The GVO planner's stages one by one (cpp/src/gvo_stages.hpp), on hand-computed cases, and the
// plan as their composition.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "../../cpp/src/gvo_stages.hpp"
#include "emonav/gvo.hpp"

namespace emonav {
namespace {

using gvo::Evaluation;

// Pedestrians standing still at `p` (every step of the forecast).
GvoProblem standing(const std::vector<Vec2>& p, const std::vector<double>& hard,
                    const std::vector<double>& soft, std::size_t K) {
  GvoProblem pb;
  for (const Vec2& q : p)
    for (std::size_t k = 0; k < K; ++k) pb.forecast.push_back(q);
  pb.hard = hard;
  pb.soft = soft;
  return pb;
}

// Appends a pedestrian walking from `from` (now) at `v`.
void add_walker(GvoProblem& pb, const Vec2& from, const Vec2& v, double hard, double soft,
                std::size_t K, double dt = 0.1) {
  for (std::size_t k = 1; k <= K; ++k) pb.forecast.push_back(from + v * (dt * double(k)));
  pb.hard.push_back(hard);
  pb.soft.push_back(soft);
}

class Stages : public ::testing::Test {
 protected:
  void SetUp() override {
    // Holonomic disc: radius 0.3 m, 0.83 m/s, 1 m/s²; 30 steps of 0.1 s.
    ASSERT_EQ(robot->footprint().radius, 0.3);
    ASSERT_EQ(robot->bounding_radius(), 0.3);
    ASSERT_EQ(robot->max_speed(), 0.83);
  }
  const std::shared_ptr<const RobotModel> robot{make_holonomic()};
  const GvoParams params;
  const std::size_t K = 30;
};

TEST_F(Stages, PrepareSelectsExactlyThePedestriansInReach) {
  // In reach: within max(required, soft) + 0.3 (the body) + 0.83 m/s × 3 s = reach + 2.79 m at
  // the last step. Standing pedestrians 1 cm either side of that, soft 1.3 and soft 0; a walker
  // coming from 8 m; one walking away from 4 m.
  GvoProblem pb = standing({{4.08, 0}, {0, -4.10}, {3.68, 0}, {-3.70, 0}}, {0.9, 0.9, 0.9, 0.9},
                           {1.3, 1.3, 0.0, 0.0}, K);
  add_walker(pb, {8, 0}, {-1.5, 0}, 0.9, 1.3, K);
  add_walker(pb, {0, 4}, {0, 1.0}, 0.9, 1.3, K);
  gvo::Pedestrians peds;
  peds.prepare(pb, *robot, K, params.dt, params.contact_distance);
  EXPECT_EQ(peds.active(), (std::vector<std::size_t>{0, 2, 4}));
  EXPECT_EQ(peds.size(), 6u);
  for (std::size_t j = 0; j < 6; ++j) EXPECT_EQ(peds.required(j), 0.9) << j;
  // far: (max(required, soft, contact 0.3) + radius 0.3 + 1 m)².
  EXPECT_DOUBLE_EQ(peds.far_sq(0), 2.6 * 2.6);
  EXPECT_DOUBLE_EQ(peds.far_sq(2), 2.2 * 2.2);
  EXPECT_EQ(peds.at(4, 0), (Vec2{8, 0} + Vec2{-1.5, 0} * 0.1));
  // The search's per-step rows: the active pedestrians' centres and far_sq, in active() order.
  for (std::size_t k = 0; k < K; ++k)
    for (std::size_t a = 0; a < peds.active().size(); ++a) {
      const std::size_t j = peds.active()[a];
      EXPECT_EQ(peds.active_x(k)[a], peds.at(j, k).x) << k << " " << j;
      EXPECT_EQ(peds.active_y(k)[a], peds.at(j, k).y) << k << " " << j;
      EXPECT_EQ(peds.active_far_sq()[a], peds.far_sq(j)) << j;
    }
}

TEST_F(Stages, APedestrianAlreadyInsideMayComeNoCloserThanNow) {
  // 0.5 m from the centre: 0.2 m from the body, inside 0.9 → required 0.2 − 0.02. Exactly on
  // the robot: 0 (not negative).
  const GvoProblem pb = standing({{0.5, 0}, {0, 0}, {1.5, 0}}, {0.9, 0.9, 0.9}, {1.3, 1.3, 1.3}, K);
  gvo::Pedestrians peds;
  peds.prepare(pb, *robot, K, params.dt, params.contact_distance);
  EXPECT_EQ(peds.active(), (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_DOUBLE_EQ(peds.required(0), 0.18);
  EXPECT_EQ(peds.required(1), 0.0);
  EXPECT_EQ(peds.required(2), 0.9);
}

TEST_F(Stages, RolloutHoldsTheControlThenBrakesOrResumes) {
  // From rest, (0.5, 0) held 1.5 s at 1 m/s²: 0.5 m/s after 5 steps (0.125 m), 10 steps at
  // 0.5 m/s (0.5 m); braking: 5 steps (0.125 m), then standing at 0.75 m.
  GvoParams brake = params;
  brake.resume = false;
  gvo::Rollout rollout(*robot, brake);
  EXPECT_EQ(rollout.hold_steps(), 15u);
  GvoProblem pb;
  pb.preferred_velocity = {0, 0.5};
  rollout.prepare(pb);
  std::vector<RobotState> s = rollout.simulate({0.5, 0}, K);
  ASSERT_EQ(s.size(), K);
  EXPECT_NEAR(s[4].velocity.x, 0.5, 1e-12);
  EXPECT_NEAR(s[4].position.x, 0.125, 1e-12);
  EXPECT_NEAR(s[14].position.x, 0.625, 1e-12);
  EXPECT_NEAR(s[19].position.x, 0.75, 1e-12);
  EXPECT_NEAR(norm(s[19].velocity), 0.0, 1e-12);
  EXPECT_NEAR(norm(s[29].position - s[19].position), 0.0, 1e-12);
  for (const RobotState& r : s) EXPECT_EQ(r.position.y, 0.0);
  // Resuming: after the hold it turns to the preferred (0, 0.5), |Δv| ≤ 0.1 a step: there
  // within 8 steps.
  gvo::Rollout resume(*robot, params);
  resume.prepare(pb);
  s = resume.simulate({0.5, 0}, K);
  EXPECT_NEAR(s[14].velocity.x, 0.5, 1e-12);
  EXPECT_NEAR(s[14].velocity.y, 0.0, 1e-12);
  EXPECT_GT(s[21].velocity.x, 0.0);
  EXPECT_NEAR(s[22].velocity.x, 0.0, 1e-12);
  EXPECT_NEAR(s[22].velocity.y, 0.5, 1e-12);
  EXPECT_EQ(resume.stop().u1, 0.0);
}

TEST(GvoEvaluation, TheFirstOfEqualMarginsStaysBinding) {
  Evaluation e;
  e.margin(0.4, Binding::kPedestrian, 3);
  e.margin(0.4, Binding::kObstacle, 0);
  EXPECT_EQ(e.binding, Binding::kPedestrian);
  EXPECT_EQ(e.who, 3u);
  e.margin(-0.1, Binding::kObstacle, 0);
  EXPECT_EQ(e.worst, -0.1);
  EXPECT_EQ(e.binding, Binding::kObstacle);
}

TEST_F(Stages, ComfortAndContactConstraints) {
  const GvoProblem pb = standing({{2, 0}, {0, 2}}, {0.9, 1.1}, {1.3, 1.5}, K);
  gvo::Pedestrians peds;
  peds.prepare(pb, *robot, K, params.dt, params.contact_distance);
  const gvo::ComfortConstraint comfort(peds, 0.1);
  Evaluation e;
  comfort.observe(0, 0.7, e);  // 0.2 inside 0.9
  comfort.observe(1, 1.0, e);  // 0.1 inside 1.1: not the worst
  comfort.observe(0, 1.0, e);  // outside: no intrusion
  EXPECT_DOUBLE_EQ(e.worst, 0.7 - 0.9);
  EXPECT_EQ(e.binding, Binding::kPedestrian);
  EXPECT_EQ(e.who, 0u);
  EXPECT_DOUBLE_EQ(e.intrusion, (0.2 + 0.1) * 0.1);
  // Contact: 0.3 m within the first 15 steps only.
  const gvo::ContactConstraint contact(0.3, 15);
  contact.observe(14, 0.5, e);
  contact.observe(15, 0.1, e);
  EXPECT_DOUBLE_EQ(e.contact, 0.2);
}

TEST_F(Stages, ObstacleClearanceFromTheAnchorThenTheBroadPhaseThenFcl) {
  // A wall 1 m ahead (y = 1) and one out of reach (y = 10; reach 2.49 + 0.3 + 0.1 m).
  const CollisionWorld world(
      ObstacleMap({{Vec2{-5, 1}, Vec2{5, 1}}, {Vec2{-5, 10}, Vec2{5, 10}}}, {}));
  gvo::ObstacleConstraint obstacle(*robot, world, params);
  obstacle.prepare({0, 0});
  ASSERT_TRUE(obstacle.active());
  ASSERT_EQ(obstacle.walls_in_reach().size(), 1u);
  EXPECT_EQ(obstacle.walls_in_reach()[0][0], (Vec2{-5, 1}));
  gvo::ObstacleConstraint::Anchor a = obstacle.anchor();
  EXPECT_DOUBLE_EQ(a.clearance, 0.7);
  const std::size_t queries = world.queries();
  RobotState s;
  s.position = {0, 0.5};  // the bound 0.7 − 0.5 ≥ obstacle_check: no query, anchor kept
  EXPECT_DOUBLE_EQ(obstacle.clearance(s, a), 0.2);
  EXPECT_EQ(a.at, (Vec2{0, 0}));
  s.position = {0, 0.65};  // bound 0.05: broad phase 0.05 < 0.1, FCL: exact
  Evaluation e;
  obstacle.observe(s, a, e);
  EXPECT_EQ(world.queries(), queries + 1);
  EXPECT_NEAR(e.min_obstacle, 0.05, 1e-6);
  EXPECT_EQ(a.at, s.position);
  EXPECT_EQ(e.binding, Binding::kObstacle);
  EXPECT_NEAR(e.worst, 0.0, 1e-6);
  EXPECT_NEAR(e.intrusion, 0.0, 1e-7);
  s.position = {0, 0.8};  // touching: clearance 0, 0.05 inside the margin, × 10 in intrusion
  obstacle.observe(s, a, e);
  EXPECT_EQ(e.min_obstacle, 0.0);
  EXPECT_DOUBLE_EQ(e.worst, -0.05);
  EXPECT_NEAR(e.intrusion, 10 * 0.05 * 0.1, 1e-7);
  EXPECT_DOUBLE_EQ(obstacle.broad_phase({0, -3}), 4.0 - 0.3);
  // Nothing within reach: inactive.
  obstacle.prepare({0, -5});
  EXPECT_FALSE(obstacle.active());
}

TEST(GvoCritics, VelocityTrackingWeightsTheNearStepsMost) {
  gvo::VelocityCritic critic(3, 0.1, 1.0);
  const std::vector<double>& w = critic.weights();
  ASSERT_EQ(w.size(), 3u);
  EXPECT_NEAR(w[0] + w[1] + w[2], 1.0, 1e-15);
  EXPECT_NEAR(w[1] / w[0], std::exp(-0.1), 1e-15);
  EXPECT_NEAR(w[0], 1.0 / (1 + std::exp(-0.1) + std::exp(-0.2)), 1e-15);
  critic.prepare({1, 0});
  RobotState s;
  s.velocity = {0.7, 0.4};  // |(−0.3, 0.4)| = 0.5
  EXPECT_NEAR(critic.step(2, s), 0.5 * w[2], 1e-15);
  EXPECT_EQ(critic.cost(0.25), 0.25);
}

TEST(GvoCritics, ReachabilityIsDepthTimesTimeWeighted) {
  gvo::ReachabilityCritic reach(1.5, 0.1);
  const std::vector<double> soft{1.2, 0.0};
  reach.prepare(soft);
  double sum = 0;
  reach.observe(0, 1.0, sum);  // 0.2 deep
  reach.observe(0, 1.3, sum);  // outside
  reach.observe(1, 0.5, sum);  // no reachability disc
  EXPECT_DOUBLE_EQ(sum, 0.2 * 0.1);
  EXPECT_DOUBLE_EQ(reach.cost(sum), 1.5 * 0.02);
}

TEST(GvoCritics, SmoothnessIsTheWeightedControlChange) {
  gvo::SmoothnessCritic smooth(0.1);
  smooth.prepare({0.3, 0.4});
  EXPECT_DOUBLE_EQ(smooth.cost({0, 0}), 0.05);
  EXPECT_EQ(smooth.cost({0.3, 0.4}), 0.0);
}

TEST_F(Stages, BeyondTheHorizonCountsTheIntrusionThere) {
  // Walking at 1 m/s at a standing robot, at x = 3 at the horizon: over the next 2 s at
  // 0.1 s it comes to 3 − 0.1 i, 2.7 − 0.1 i from the body, inside 0.9 at i = 19 (0.1) and
  // 20 (0.2): 0.03 m·s, cost × 0.5.
  GvoProblem pb;
  add_walker(pb, {6, 0}, {-1, 0}, 0.9, 1.3, K);
  ASSERT_EQ(pb.forecast[K - 1], (Vec2{3, 0}));
  gvo::Pedestrians peds;
  peds.prepare(pb, *robot, K, params.dt, params.contact_distance);
  ASSERT_EQ(peds.active().size(), 1u);
  const gvo::BodyDistance distance(*robot);
  gvo::BeyondHorizonCritic beyond(peds, distance, params, K);
  beyond.prepare();
  RobotState end;
  EXPECT_NEAR(beyond.intrusion(end), 0.03, 1e-12);
  EXPECT_DOUBLE_EQ(beyond.cost(0.03), 0.015);
  // The robot walking towards them at 0.5 m/s: 2.7 − 0.15 i from the body, inside 0.9 for
  // i = 13…20: 0.1 × Σ (0.15 i − 1.8) = 0.54 m·s.
  end.velocity = {0.5, 0};
  EXPECT_NEAR(beyond.intrusion(end), 0.54, 1e-12);
  // A forecast of one step cannot be extrapolated: off.
  GvoParams one = params;
  one.horizon = 0.1;
  GvoProblem short_pb;
  add_walker(short_pb, {0.5, 0}, {-1, 0}, 0.9, 1.3, 1);
  gvo::Pedestrians near;
  near.prepare(short_pb, *robot, 1, one.dt, one.contact_distance);
  gvo::BeyondHorizonCritic off(near, distance, one, 1);
  off.prepare();
  EXPECT_EQ(off.intrusion(RobotState{}), 0.0);
}

TEST(GvoFallback, RanksNoContactFirstThenIntrusionAndProgressThenTheSlower) {
  auto eval = [](bool touch, double intrusion, double velocity_cost, double first_speed) {
    Evaluation e;
    e.contact = touch ? -0.1 : 0.2;
    e.intrusion = intrusion;
    e.velocity_cost = velocity_cost;
    e.first_speed = first_speed;
    return e;
  };
  gvo::FallbackRanker ranker(0.3);
  EXPECT_TRUE(ranker.touches());
  ranker.consider(0, eval(true, 0.1, 0, 0.5));
  EXPECT_EQ(ranker.best(), 0u);
  EXPECT_TRUE(ranker.touches());
  ranker.consider(1, eval(false, 5.0, 0, 0.5));  // no contact beats any intrusion
  EXPECT_EQ(ranker.best(), 1u);
  EXPECT_FALSE(ranker.touches());
  ranker.consider(2, eval(true, 0.0, 0, 0.0));  // contact never comes back
  EXPECT_EQ(ranker.best(), 1u);
  ranker.consider(3, eval(false, 4.9995, 0, 0.4));  // a tie within 1e-3: the slower
  EXPECT_EQ(ranker.best(), 3u);
  ranker.consider(4, eval(false, 4.9991, 0, 0.6));  // a tie, faster
  EXPECT_EQ(ranker.best(), 3u);
  ranker.consider(5, eval(false, 4.0, 3.0, 0.9));  // 4 + 0.3 × 3 = 4.9: better by 0.0995
  EXPECT_EQ(ranker.best(), 5u);
  ranker.consider(6, eval(false, 4.0, 3.4, 0.0));  // 5.02: worse
  EXPECT_EQ(ranker.best(), 5u);
}

// The composition: what plan() reports, against the critics computed here from its trajectory.
TEST_F(Stages, ThePlanCostIsTheWeightedSumOfTheCritics) {
  GvoPlanner planner(robot);
  GvoProblem pb;
  pb.robot.velocity = {0.5, 0};
  pb.preferred_velocity = {0.83, 0};
  pb.previous_control = {0.4, 0.1};
  add_walker(pb, {4, 0.4}, {-0.5, 0}, 0.9, 1.6, K);
  const PlanResult r = planner.plan(pb);
  ASSERT_TRUE(r.feasible);
  double w_total = 0, velocity = 0, reach = 0, later = 0;
  for (std::size_t k = 0; k < K; ++k) w_total += std::exp(-0.1 * double(k + 1));
  for (std::size_t k = 0; k < K; ++k) {
    const RobotState& s = r.trajectory[k];
    velocity += std::exp(-0.1 * double(k + 1)) / w_total * norm(s.velocity - pb.preferred_velocity);
    const double d = norm(pb.forecast[k] - s.position) - 0.3;
    reach += std::max(0.0, 1.6 - d) * 0.1;
  }
  const RobotState& end = r.trajectory.back();
  for (int i = 1; i <= 20; ++i) {
    const Vec2 at = pb.forecast[K - 1] + Vec2{-0.5, 0} * (0.1 * i);
    later += std::max(0.0, 0.9 - (norm(at - end.position - end.velocity * (0.1 * i)) - 0.3)) * 0.1;
  }
  const double smooth = std::hypot(r.control.u1 - 0.4, r.control.u2 - 0.1);
  EXPECT_GT(reach, 0.0);
  EXPECT_NEAR(r.cost, velocity + 1.5 * reach + 0.1 * smooth + 0.5 * later, 1e-12);
  ASSERT_TRUE(r.min_pedestrian_distance.has_value());
  EXPECT_GE(*r.min_pedestrian_distance, 0.9);
  EXPECT_FALSE(r.min_obstacle_clearance.has_value());
}

TEST_F(Stages, NothingInReachLeavesTheMarginsEmpty) {
  GvoPlanner planner(robot);
  GvoProblem pb = standing({{9, 0}}, {0.9}, {1.3}, K);  // out of reach
  pb.preferred_velocity = {0.83, 0};
  const PlanResult r = planner.plan(pb);
  EXPECT_TRUE(r.feasible);
  EXPECT_EQ(r.binding, Binding::kNone);
  EXPECT_EQ(r.binding_id, -1);
  EXPECT_FALSE(r.min_margin.has_value());
  EXPECT_FALSE(r.min_pedestrian_distance.has_value());
  EXPECT_FALSE(r.min_obstacle_clearance.has_value());
}

TEST_F(Stages, EveryControlTouchingSomeoneOnTheRobotStopsIt) {
  GvoPlanner planner(robot);
  GvoProblem pb = standing({{0, 0}}, {0.9}, {1.3}, K);  // exactly on the robot
  pb.robot.velocity = {0.4, 0};
  pb.preferred_velocity = {0.83, 0};
  pb.ids = {7};
  const PlanResult r = planner.plan(pb);
  EXPECT_TRUE(r.braking);
  EXPECT_EQ(r.control.u1, 0.0);  // the holonomic stop: (0, 0)
  EXPECT_EQ(r.control.u2, 0.0);
  EXPECT_EQ(r.binding, Binding::kPedestrian);
  EXPECT_EQ(r.binding_id, 7);
  ASSERT_TRUE(r.min_margin.has_value());
  // Required 0 (it is on the robot); the body's first step away leaves it inside.
  EXPECT_LT(*r.min_margin, 0.0);
}

}  // namespace
}  // namespace emonav
