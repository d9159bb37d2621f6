// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/orca.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "emonav/error.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Preferred velocity towards a goal at `speed`, slowing so as not to overshoot in one step.
Vec2 towards(const Vec2& from, const Vec2& goal, double speed, double dt) {
  const Vec2 d = goal - from;
  const double n = norm(d);
  if (n < 1e-12) return {};
  return d * (std::min(speed, n / dt) / n);
}

// Sets every preferred velocity towards the agent's goal. With `rng`, adds a perturbation of at
// most 1e-4 m/s, as RVO2's examples do: ORCA is symmetric, and a perfectly symmetric meeting
// (two agents exactly head-on, a ring of agents) is an equilibrium in which agents stop.
void steer(Crowd& crowd, const std::vector<Vec2>& goals, double speed,
           std::mt19937* rng = nullptr) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t i = 0; i < crowd.size(); ++i) {
    Vec2 v = towards(crowd.state(i).position, goals[i], speed, crowd.params().time_step);
    if (rng != nullptr) {
      const double angle = 2.0 * kPi * u(*rng);
      v += 1e-4 * u(*rng) * Vec2{std::cos(angle), std::sin(angle)};
    }
    crowd.set_pref_velocity(i, v);
  }
}

double min_pairwise_gap(const Crowd& crowd) {
  double gap = 1e300;
  for (std::size_t i = 0; i < crowd.size(); ++i)
    for (std::size_t j = i + 1; j < crowd.size(); ++j)
      gap = std::min(gap, norm(crowd.state(i).position - crowd.state(j).position) -
                              crowd.agent_params(i).radius - crowd.agent_params(j).radius);
  return gap;
}

using testing::error_of;

TEST(Orca, HeadOnAgentsPassEachOtherSymmetrically) {
  // Head-on, 2 cm apart laterally: the scene is symmetric under rotation by π about the origin,
  // and so must be the trajectories.
  Crowd crowd(CrowdParams{0.1});
  const AgentParams p;  // r = 0.3 m, τ = 2 s
  crowd.add_agent({{-5.0, 0.01}, {}, {}}, p);
  crowd.add_agent({{5.0, -0.01}, {}, {}}, p);
  const std::vector<Vec2> goals{{5.0, 0.01}, {-5.0, -0.01}};
  double y_when_abreast = 0.0;
  double max_lateral = 0.0;
  for (int k = 0; k < 200; ++k) {
    steer(crowd, goals, 1.0);
    crowd.step();
    const Vec2 a = crowd.state(0).position;
    const Vec2 b = crowd.state(1).position;
    // Point symmetry about the origin is exact: every operation is sign-symmetric.
    ASSERT_NEAR(a.x, -b.x, 1e-12) << "step " << k;
    ASSERT_NEAR(a.y, -b.y, 1e-12) << "step " << k;
    ASSERT_GE(norm(a - b), 2.0 * p.radius - 1e-9) << "overlap at step " << k;
    max_lateral = std::max(max_lateral, std::fabs(a.y));
    if (std::fabs(a.x) < 0.06) y_when_abreast = a.y;
  }
  EXPECT_GT(max_lateral, 0.2) << "they must step aside, not stop";
  // Agent 0 starts on the left of the line joining them (seen walking +x) and passes on that side.
  EXPECT_GT(y_when_abreast, 0.25);
  EXPECT_LT(norm(crowd.state(0).position - goals[0]), 1e-6);
  EXPECT_LT(norm(crowd.state(1).position - goals[1]), 1e-6);
}

TEST(Orca, ExactlyHeadOnIsASymmetricStandstillWithoutOverlap) {
  // With no lateral offset at all, ORCA's half-planes never push sideways: both agents slow down
  // and stop facing each other (as in RVO2). They must not overlap.
  Crowd crowd(CrowdParams{0.1});
  const AgentParams p;
  crowd.add_agent({{-3.0, 0.0}, {}, {}}, p);
  crowd.add_agent({{3.0, 0.0}, {}, {}}, p);
  for (int k = 0; k < 200; ++k) {
    steer(crowd, {{3.0, 0.0}, {-3.0, 0.0}}, 1.0);
    crowd.step();
    ASSERT_EQ(crowd.state(0).position.y, 0.0);
    ASSERT_EQ(crowd.state(0).position.x, -crowd.state(1).position.x);
    ASSERT_GE(norm(crowd.state(0).position - crowd.state(1).position), 2 * p.radius - 1e-9);
  }
}

TEST(Orca, FiftyAgentsSwapOnACircleWithoutOverlapAndAllArrive) {
  // 50 pedestrians on a 30 m ring walk to the antipodal point at speeds spread over 0.6–1.6 m/s,
  // as people do. ORCA guarantees no overlap only while every agent's linear program is
  // feasible; when all 50 reach the centre at the same instant (identical speeds), the program
  // turns infeasible and RVO2 and emonav alike let agents overlap by up to a third of a radius.
  Crowd crowd(CrowdParams{0.1});
  AgentParams p;
  p.max_speed = 2.0;
  p.time_horizon = 3.0;
  p.neighbor_dist = 10.0;
  std::vector<Vec2> goals;
  std::vector<double> speeds;
  for (int i = 0; i < 50; ++i) {
    const double a = 2.0 * kPi * i / 50.0;
    const Vec2 start{30.0 * std::cos(a), 30.0 * std::sin(a)};
    crowd.add_agent({start, {}, {}}, p);
    goals.push_back(-start);
    speeds.push_back(0.6 + 1.0 * ((i * 37) % 50) / 49.0);
  }
  double worst_gap = 1e300;
  int k = 0;
  bool arrived = false;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (; k < 2000 && !arrived; ++k) {
    for (std::size_t i = 0; i < crowd.size(); ++i) {
      Vec2 v = towards(crowd.state(i).position, goals[i], speeds[i], 0.1);
      const double angle = 2.0 * kPi * u(rng);
      v += 1e-4 * u(rng) * Vec2{std::cos(angle), std::sin(angle)};
      crowd.set_pref_velocity(i, v);
    }
    crowd.step();
    worst_gap = std::min(worst_gap, min_pairwise_gap(crowd));
    arrived = true;
    for (std::size_t i = 0; i < crowd.size(); ++i)
      arrived = arrived && norm(crowd.state(i).position - goals[i]) < 0.05;
  }
  EXPECT_TRUE(arrived) << "not everyone arrived within " << k * 0.1 << " s";
  EXPECT_GE(worst_gap, -1e-9) << "two agents overlapped by " << -worst_gap << " m";
}

TEST(Orca, AgentNeverCrossesAStaticSegment) {
  const Vec2 w0{0.0, -2.0};
  const Vec2 w1{0.0, 2.0};
  const ObstacleMap wall({{w0, w1}}, {});
  for (double angle : {0.0, 0.3, -0.6, 1.0}) {
    for (double dt : {0.1, 0.25}) {
      Crowd crowd(CrowdParams{dt}, wall);
      AgentParams p;
      p.max_speed = 3.0;
      const Vec2 start{-3.0 * std::cos(angle), -3.0 * std::sin(angle)};
      crowd.add_agent({start, {}, {}}, p);
      const std::vector<Vec2> goals{-start};
      for (int k = 0; k < 300; ++k) {
        const Vec2 before = crowd.state(0).position;
        steer(crowd, goals, 2.5);
        crowd.step();
        const Vec2 after = crowd.state(0).position;
        ASSERT_FALSE(wall.intersects(before, after))
            << "crossed the wall at step " << k << " (angle " << angle << ", dt " << dt << ")";
        ASSERT_GE(wall.distance(after), p.radius - 1e-9) << "touched the wall at step " << k;
      }
      // Straight at the wall it stops against it (ORCA is local: no detour without a planner);
      // obliquely it slides along and round the end. Either way it got closer to its goal.
      EXPECT_LT(norm(crowd.state(0).position - goals[0]), norm(start - goals[0]) - 2.0);
    }
  }
}

TEST(Orca, RandomCrowdsNeverCrossSegments) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-8.0, 8.0);
  std::vector<ObstacleMap::Segment> segments;
  for (int s = 0; s < 12; ++s) {
    const Vec2 a{u(rng), u(rng)};
    const Vec2 b = a + Vec2{u(rng), u(rng)} * 0.3;
    segments.push_back({a, b});
  }
  const ObstacleMap map(segments, {});
  Crowd crowd(CrowdParams{0.1}, map);
  std::vector<Vec2> goals;
  while (crowd.size() < 60) {
    const Vec2 p{u(rng), u(rng)};
    if (map.distance(p) < 0.4) continue;
    crowd.add_agent({p, {}, {}}, AgentParams{});
    goals.push_back({u(rng), u(rng)});
  }
  for (int k = 0; k < 200; ++k) {
    std::vector<Vec2> before;
    for (std::size_t i = 0; i < crowd.size(); ++i) before.push_back(crowd.state(i).position);
    steer(crowd, goals, 1.4);
    crowd.step();
    for (std::size_t i = 0; i < crowd.size(); ++i)
      ASSERT_FALSE(map.intersects(before[i], crowd.state(i).position))
          << "agent " << i << " crossed a segment at step " << k;
  }
}

TEST(Orca, SingleAgentQueryMatchesCrowdStep) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  const ObstacleMap map({{Vec2{-1.0, 3.0}, Vec2{2.0, 3.5}}}, {});
  Crowd crowd(CrowdParams{0.1}, map);
  AgentParams p;
  p.max_neighbors = 4;
  for (int i = 0; i < 30; ++i)
    crowd.add_agent({{u(rng), u(rng)}, {u(rng) * 0.3, u(rng) * 0.3}, {u(rng) * 0.4, u(rng) * 0.4}},
                    p);
  Crowd copy = crowd;
  crowd.step();
  OrcaSolver solver;
  for (std::size_t i = 0; i < copy.size(); ++i) {
    std::vector<Neighbor> others;
    for (std::size_t j = 0; j < copy.size(); ++j)
      if (j != i) others.push_back({copy.state(j).position, copy.state(j).velocity, p.radius});
    const OrcaResult r = solver.velocity(copy.state(i), p, others, &map, 0.1);
    EXPECT_EQ(r.velocity, crowd.state(i).velocity) << "agent " << i;
    EXPECT_EQ(r.feasible, crowd.result(i).feasible);
    EXPECT_LE(r.num_agent_lines, 4u);
  }
}

TEST(Orca, AloneTheAgentTakesItsPreferredVelocityCappedAtMaxSpeed) {
  OrcaSolver solver;
  AgentParams p;
  p.max_speed = 1.5;
  OrcaResult r = solver.velocity({{0, 0}, {0, 0}, {0.6, 0.8}}, p, {}, nullptr, 0.1);
  EXPECT_EQ(r.velocity, Vec2(0.6, 0.8));
  EXPECT_TRUE(r.feasible);
  r = solver.velocity({{0, 0}, {0, 0}, {3.0, 4.0}}, p, {}, nullptr, 0.1);
  EXPECT_NEAR(r.velocity.x, 0.9, 1e-15);
  EXPECT_NEAR(r.velocity.y, 1.2, 1e-15);
}

TEST(Orca, CoincidentAgentsGiveFiniteVelocities) {
  Crowd crowd(CrowdParams{0.1});
  crowd.add_agent({{1.0, 1.0}, {}, {}}, AgentParams{});
  crowd.add_agent({{1.0, 1.0}, {}, {}}, AgentParams{});
  const ObstacleMap map({{Vec2{1.0, 1.0}, Vec2{2.0, 1.0}}}, {});
  OrcaSolver solver;
  const OrcaResult r = solver.velocity({{1.0, 1.0}, {}, {1.0, 0.0}}, AgentParams{},
                                       {{{1.0, 1.0}, {}, 0.3}}, &map, 0.1);
  EXPECT_TRUE(is_finite(r.velocity));
  crowd.step();
  EXPECT_TRUE(is_finite(crowd.state(0).velocity));
  EXPECT_TRUE(is_finite(crowd.state(1).velocity));
}

TEST(Orca, InvalidParametersAreRejectedQuotingTheValue) {
  AgentParams p;
  p.radius = -0.25;
  EXPECT_EQ(error_of([&] { validate(p); }), "radius must be finite and > 0, got -0.25");
  p = AgentParams{};
  p.time_horizon = 0.0;
  EXPECT_EQ(error_of([&] { validate(p); }), "time_horizon must be finite and > 0, got 0");
  p = AgentParams{};
  p.max_speed = std::nan("");
  EXPECT_NE(error_of([&] { validate(p); }).find("max_speed must be finite and >= 0, got nan"),
            std::string::npos);
  p = AgentParams{};
  p.max_neighbors = -3;
  EXPECT_EQ(error_of([&] { validate(p); }), "max_neighbors must be >= 0, got -3");
  p = AgentParams{};
  p.obstacle_time_horizon = -1.5;
  EXPECT_EQ(error_of([&] { validate(p); }),
            "obstacle_time_horizon must be finite and > 0, got -1.5");
  p = AgentParams{};
  p.neighbor_dist = -2;
  EXPECT_EQ(error_of([&] { validate(p); }), "neighbor_dist must be finite and >= 0, got -2");

  EXPECT_EQ(error_of([] { Crowd c(CrowdParams{0.0}); }), "time_step must be finite and > 0, got 0");
  Crowd crowd;
  AgentParams bad;
  bad.radius = 0.0;
  EXPECT_EQ(error_of([&] { crowd.add_agent({}, bad); }), "radius must be finite and > 0, got 0");
  EXPECT_EQ(crowd.size(), 0u) << "a rejected agent must not be added";
  EXPECT_EQ(error_of([&] { crowd.add_agent({{std::nan(""), 0.0}, {}, {}}, AgentParams{}); }),
            "position must be finite, got (nan, 0)");
  EXPECT_EQ(error_of([&] { crowd.state(3); }), "agent index 3 out of range for a crowd of 0");
  OrcaSolver solver;
  EXPECT_EQ(error_of([&] { solver.velocity({}, AgentParams{}, {}, nullptr, -0.1); }),
            "time_step must be finite and > 0, got -0.1");
  EXPECT_EQ(
      error_of([&] { solver.velocity({}, AgentParams{}, {{{1, 1}, {}, -2.0}}, nullptr, 0.1); }),
      "neighbor 0 radius must be finite and in (0, 100], got -2");
}

}  // namespace
}  // namespace emonav
