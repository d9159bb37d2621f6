// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The GVO planner, its FCL obstacle world and the navigation grid.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "emonav/collision.hpp"
#include "emonav/gvo.hpp"
#include "emonav/navgrid.hpp"
#include "emonav/proxemics.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

using testing::error_of;

// Constant-velocity forecast of pedestrians at (p, v) for the planner's K steps.
std::vector<Vec2> cv_forecast(const std::vector<Vec2>& p, const std::vector<Vec2>& v, std::size_t K,
                              double dt) {
  std::vector<Vec2> f;
  for (std::size_t j = 0; j < p.size(); ++j)
    for (std::size_t k = 1; k <= K; ++k) f.push_back(p[j] + v[j] * (dt * static_cast<double>(k)));
  return f;
}

// Clearance of the robot's body to the map's segments, independently of FCL: exact for a disc,
// from points 5 mm apart along every segment for a box (an overestimate by under 0.1 mm).
double body_clearance(const RobotModel& robot, const RobotState& s, const ObstacleMap& map) {
  if (!robot.footprint().is_box) return map.distance(s.position) - robot.footprint().radius;
  double d = 1e9;
  for (const auto& seg : map.segments()) {
    const int n = static_cast<int>(norm(seg[1] - seg[0]) / 0.005) + 1;
    for (int i = 0; i <= n; ++i)
      d = std::min(d, robot.distance_to_body(s, seg[0] + (seg[1] - seg[0]) * (double(i) / n)));
  }
  return d;
}

struct LoopRun {
  double min_distance = 1e9;  // pedestrian centre to robot body
  bool reached = false;
  double min_obstacle = 1e9;
  std::vector<Vec2> path;
};

// Closed loop: the robot re-plans every 0.1 s towards `goal` among pedestrians moving at constant
// velocity (the forecast is exact).
LoopRun closed_loop(const std::shared_ptr<RobotModel>& robot, std::vector<Vec2> peds,
                    const std::vector<Vec2>& vel, const std::vector<double>& hard,
                    const std::vector<double>& soft, const Vec2& start, const Vec2& goal,
                    const ObstacleMap& map = {}, double heading = 0) {
  GvoPlanner planner(robot, {}, map);
  NavGridParams gp;
  gp.clearance = robot->bounding_radius() + 0.05;
  NavigationGrid grid(map, gp);
  grid.set_goal(goal, start);
  RobotState s;
  s.position = start;
  s.heading = heading;
  LoopRun run;
  Control prev;
  for (int step = 0; step < 400; ++step) {
    GvoProblem pb;
    pb.robot = s;
    const Vec2 to_goal = goal - s.position;
    pb.preferred_velocity =
        grid.direction(s.position) * std::min(robot->max_speed(), norm(to_goal) / 0.5);
    pb.previous_control = prev;
    pb.forecast = cv_forecast(peds, vel, planner.steps(), 0.1);
    pb.hard = hard;
    pb.soft = soft;
    const PlanResult r = planner.plan(pb);
    EXPECT_TRUE(std::isfinite(r.control.u1) && std::isfinite(r.control.u2));
    prev = r.control;
    s = robot->step(s, r.control, 0.1);
    for (std::size_t j = 0; j < peds.size(); ++j) {
      peds[j] = peds[j] + vel[j] * 0.1;
      run.min_distance = std::min(run.min_distance, robot->distance_to_body(s, peds[j]));
    }
    if (!map.empty()) run.min_obstacle = std::min(run.min_obstacle, body_clearance(*robot, s, map));
    run.path.push_back(s.position);
    if (norm(s.position - goal) < 0.2) {
      run.reached = true;
      break;
    }
  }
  return run;
}

TEST(Collision, FclDistanceAgreesWithTheObstacleMapExactly) {
  const ObstacleMap map({{Vec2{0, 0}, Vec2{4, 0}}, {Vec2{-2, 3}, Vec2{-2, 6}}},
                        {{{5, 5}, {7, 5}, {7, 7}, {5, 7}}});
  const CollisionWorld world(map);
  EXPECT_EQ(world.num_triangles(), 2u * (2 + 4));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-4, 9);
  int compared = 0;
  for (int i = 0; i < 300; ++i) {
    const Vec2 p{u(rng), u(rng)};
    const double reference = map.distance(p) - 0.3;
    const bool inside = p.x > 5 && p.x < 7 && p.y > 5 && p.y < 7;
    const double d = world.distance({false, 0.3, 0, 0}, p);
    if (inside || reference <= 0) {
      EXPECT_EQ(d, 0.0);
    } else {
      EXPECT_NEAR(d, reference, 1e-6) << p.x << ", " << p.y;
      ++compared;
    }
  }
  EXPECT_GT(compared, 200);
  // A 0.8 × 0.5 box 1 m above the wall y = 0: 0.75 facing +x, 0.6 facing +y.
  const Footprint box{true, 0, 0.8, 0.5};
  EXPECT_NEAR(world.distance(box, {2, 1}, 0.0), 0.75, 1e-6);
  EXPECT_NEAR(world.distance(box, {2, 1}, std::acos(-1.0) / 2), 0.6, 1e-6);
  EXPECT_TRUE(std::isinf(CollisionWorld().distance(box, {0, 0})));
}

TEST(Gvo, PedestrianStraightAheadIsPassedOnASideWithComfortClearance) {
  const auto robot = std::shared_ptr<RobotModel>(make_holonomic());
  const double cd = proxemic_distances(Emotion::kNeutral).comfort;
  const double rd = proxemic_distances(Emotion::kNeutral).reachability;
  // Standing pedestrian on the line, and one walking straight at the robot.
  for (const Vec2 v : {Vec2{0, 0}, Vec2{-0.8, 0}}) {
    const LoopRun run = closed_loop(robot, {{4, 0}}, {v}, {cd}, {rd}, {0, 0}, {8, 0});
    EXPECT_TRUE(run.reached);
    EXPECT_GE(run.min_distance, cd - 1e-9) << "walking at " << v.x;
    double side = 0;
    for (const Vec2& p : run.path) side = std::max(side, std::abs(p.y));
    EXPECT_GT(side, 0.5) << "went around, not through";
  }
}

TEST(Gvo, ASadPedestrianGetsMoreRoomThanAHappyOne) {
  const auto robot = std::shared_ptr<RobotModel>(make_holonomic());
  double room[2];
  int i = 0;
  for (Emotion e : {Emotion::kHappy, Emotion::kSad}) {
    const ProxemicDistances px = proxemic_distances(e);
    const LoopRun run =
        closed_loop(robot, {{4, 0.1}}, {{0, 0}}, {px.comfort}, {px.reachability}, {0, 0}, {8, 0});
    ASSERT_TRUE(run.reached);
    EXPECT_GE(run.min_distance, px.comfort - 1e-9);
    room[i++] = run.min_distance;
  }
  EXPECT_GT(room[1], room[0] + 0.1) << "sad " << room[1] << " vs happy " << room[0];
}

class EveryRobotPlans : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryRobotPlans, ReachesTheGoalPastAPedestrianWithoutEnteringTheComfortDisc) {
  const auto robot = std::shared_ptr<RobotModel>(make_robot(GetParam()));
  const double cd = proxemic_distances(Emotion::kAngry).comfort;
  const LoopRun run = closed_loop(robot, {{5, 0.2}}, {{0, 0}}, {cd}, {cd + 0.4}, {0, 0}, {10, 0});
  EXPECT_TRUE(run.reached) << GetParam();
  EXPECT_GE(run.min_distance, cd - 1e-9) << GetParam();
}

TEST_P(EveryRobotPlans, GoesThroughTheGapInAWallWithoutTouchingIt) {
  const auto robot = std::shared_ptr<RobotModel>(make_robot(GetParam()));
  // A wall x = 3 from y = −6 to 6 with a 2 m gap at y ∈ [2, 4].
  const ObstacleMap map({{Vec2{3, -6}, Vec2{3, 2}}, {Vec2{3, 4}, Vec2{3, 6}}}, {});
  const LoopRun run = closed_loop(robot, {}, {}, {}, {}, {0, 0}, {6, 0}, map);
  EXPECT_TRUE(run.reached) << GetParam();
  EXPECT_GT(run.min_obstacle, 0.0) << GetParam();
  for (std::size_t k = 1; k < run.path.size(); ++k)
    ASSERT_FALSE(map.intersects(run.path[k - 1], run.path[k])) << GetParam() << " step " << k;
}

TEST_P(EveryRobotPlans, InvariantsOnRandomScenes) {
  const auto robot = std::shared_ptr<RobotModel>(make_robot(GetParam()));
  const ObstacleMap map({{Vec2{-5, -3}, Vec2{5, -3}}, {Vec2{-5, 3}, Vec2{5, 3}}}, {});
  GvoPlanner planner(robot, {}, map);
  const std::size_t K = planner.steps();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(-4, 4), uy(-2.5, 2.5), uv(-1.2, 1.2);
  int feasible = 0, infeasible = 0;
  for (int scene = 0; scene < 300; ++scene) {
    GvoProblem pb;
    pb.robot.position = {ux(rng) * 0.5, uy(rng) * 0.5};
    pb.robot.heading = uv(rng) * 2.5;
    pb.robot.velocity = robot->name() == "holonomic"
                            ? Vec2{uv(rng) * 0.5, uv(rng) * 0.5}
                            : Vec2{std::cos(pb.robot.heading), std::sin(pb.robot.heading)} *
                                  std::abs(uv(rng) * 0.5);
    pb.preferred_velocity = {0.83, 0};
    std::vector<Vec2> p, v;
    const int n = 1 + scene % 12;
    for (int j = 0; j < n; ++j) {
      p.push_back({ux(rng), uy(rng)});
      v.push_back({uv(rng), uv(rng) * 0.3});
      const Emotion e = static_cast<Emotion>(j % 4);
      pb.hard.push_back(proxemic_distances(e).comfort);
      pb.soft.push_back(proxemic_distances(e).reachability);
    }
    if (scene % 25 == 0) p[0] = pb.robot.position;  // a pedestrian exactly on the robot
    pb.forecast = cv_forecast(p, v, K, 0.1);
    const PlanResult r = planner.plan(pb);
    ASSERT_TRUE(std::isfinite(r.control.u1) && std::isfinite(r.control.u2));
    ASSERT_TRUE((!r.min_margin || std::isfinite(*r.min_margin)) && std::isfinite(r.cost));
    ASSERT_EQ(r.trajectory.size(), K);
    const RobotState next = robot->step(pb.robot, r.control, 0.1);
    ASSERT_TRUE(robot->respects_limits(pb.robot, next, 0.1)) << GetParam() << " scene " << scene;
    if (!r.feasible) {
      ++infeasible;
      EXPECT_TRUE(r.braking);
      continue;
    }
    ++feasible;
    // Independently: the chosen trajectory keeps every comfort disc (of those not already
    // entered) and clears the walls.
    for (std::size_t k = 0; k < K; ++k) {
      const RobotState& s = r.trajectory[k];
      EXPECT_GE(body_clearance(*robot, s, map), 0.05 - 1e-3) << GetParam() << " scene " << scene;
      for (int j = 0; j < n; ++j) {
        const double now =
            robot->distance_to_body(pb.robot, 2.0 * pb.forecast[j * K] - pb.forecast[j * K + 1]);
        if (now < pb.hard[j]) continue;
        ASSERT_GE(robot->distance_to_body(s, pb.forecast[j * K + k]), pb.hard[j] - 1e-9)
            << GetParam() << " scene " << scene << " pedestrian " << j << " step " << k;
      }
    }
  }
  EXPECT_GT(feasible, 60) << GetParam();
  EXPECT_GT(infeasible, 0);
}

INSTANTIATE_TEST_SUITE_P(Models, EveryRobotPlans,
                         ::testing::Values("holonomic", "unicycle", "bicycle"));

// The retreat constraint on random problems (n pedestrians within 6 m walking across at up to
// 1.2 m/s, comfort distances by emotion, the robot already moving somewhere): the chosen plan
// never backs away from the preferred direction, over the hold, faster than max_retreat or than
// the robot already did; without the constraint some plans do.
TEST(Gvo, TheRetreatConstraintBoundsBackingAwayOverTheHold) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-6, 6), uv(-1.2, 1.2), ur(-0.55, 0.55);
  const std::vector<std::shared_ptr<RobotModel>> robots{
      std::shared_ptr<RobotModel>(make_holonomic()), std::shared_ptr<RobotModel>(make_unicycle())};
  int retreated_without = 0;
  for (const auto& robot : robots)
    for (const double max_retreat : {0.0, 0.2}) {
      GvoParams on;
      on.max_retreat = max_retreat;
      GvoParams off = on;
      off.limit_retreat = false;
      GvoPlanner limited(robot, on), free(robot, off);
      const std::size_t K = limited.steps(), hold = std::lround(on.hold / on.dt);
      for (int trial = 0; trial < 60; ++trial) {
        GvoProblem pb;
        pb.robot.velocity = {ur(rng), ur(rng)};
        pb.robot.heading = std::atan2(pb.robot.velocity.y, pb.robot.velocity.x);
        pb.preferred_velocity = {0.83, 0};
        std::vector<Vec2> p, v;
        for (int j = 0; j < 12; ++j) {
          Vec2 q{u(rng), u(rng)};
          while (norm(q) < 1.5) q = {u(rng), u(rng)};
          p.push_back(q);
          v.push_back({uv(rng), uv(rng)});
          pb.hard.push_back(proxemic_distances(static_cast<Emotion>(j % 4)).comfort);
          pb.soft.push_back(proxemic_distances(static_cast<Emotion>(j % 4)).reachability);
        }
        pb.forecast = cv_forecast(p, v, K, on.dt);
        const double floor = std::min(-max_retreat, pb.robot.velocity.x) - 1e-9;
        const PlanResult a = limited.plan(pb), b = free.plan(pb);
        for (std::size_t k = 0; k < hold; ++k)
          ASSERT_GE(a.trajectory[k].velocity.x, floor)
              << robot->name() << " trial " << trial << " step " << k;
        bool backed = false;
        for (std::size_t k = 0; k < hold; ++k) backed |= b.trajectory[k].velocity.x < floor;
        retreated_without += backed;
      }
    }
  EXPECT_GT(retreated_without, 10);
  GvoParams bad;
  bad.max_retreat = -0.1;
  EXPECT_EQ(error_of([&] { GvoPlanner(robots[0], bad); }),
            "gvo max_retreat must be >= 0, got -0.1");
}

TEST(Gvo, BadProblemsAreRejectedNamingThem) {
  const auto robot = std::shared_ptr<RobotModel>(make_holonomic());
  GvoPlanner planner(robot);
  GvoProblem pb;
  pb.hard = {0.9};
  pb.soft = {1.3};
  EXPECT_EQ(error_of([&] { planner.plan(pb); }),
            "gvo forecast must hold 1 pedestrians x 30 steps = 30 positions, got 0");
  pb.forecast.assign(30, {1, 1});
  pb.forecast[4] = {std::nan(""), 0};
  pb.ids = {42};
  EXPECT_EQ(error_of([&] { planner.plan(pb); }),
            "gvo forecast of pedestrian 42 is not finite at step 5");
  pb.forecast[4] = {1, 1};
  pb.robot.velocity.x = INFINITY;
  EXPECT_EQ(error_of([&] { planner.plan(pb); }),
            "gvo robot state is not finite: position (0, 0), velocity (inf, 0)");
  GvoParams bad;
  bad.horizon = -1;
  EXPECT_EQ(error_of([&] { GvoPlanner(robot, bad); }), "gvo horizon must be > 0, got -1");
}

}  // namespace
}  // namespace emonav
