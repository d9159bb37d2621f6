// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// GVO's `feasible` means "some sample keeps every disc" (gvo.hpp, docs/model/planner.md): checked
// on random crowds against a simulation of every sample written here from the documented rules —
// the samples are the robot's sample_controls plus track(preferred velocity); each is held for
// `hold`, then tracks the preferred velocity; every step k = 1…K must keep each pedestrian's
// body distance ≥ ρ_j, where ρ_j = hard_j, or max(0, now_j − 0.02 m) for someone already inside
// their disc (now_j: the distance to where the forecast puts them one step before its first);
// a sample whose velocity along the preferred direction ê falls, over the hold, below
// min(−max_retreat, v_0 · ê) is no candidate at all (the retreat constraint).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "emonav/gvo.hpp"

namespace emonav {
namespace {

constexpr double kApproachTolerance = 0.02;  // docs/model/planner.md, ρ_j

struct Verdict {
  bool feasible = false;         // some sample keeps every disc
  double best_margin = -1e300;   // the largest, over samples, of the smallest margin
  std::vector<Control> keeping;  // the samples that keep every disc
};

Verdict simulate(const RobotModel& robot, const GvoParams& p, const GvoProblem& pb, std::size_t K) {
  const std::size_t n = pb.hard.size();
  std::vector<double> rho(n);
  for (std::size_t j = 0; j < n; ++j) {
    const Vec2 here = pb.forecast[j * K] * 2.0 - pb.forecast[j * K + 1];
    const double now = robot.distance_to_body(pb.robot, here);
    rho[j] = now < pb.hard[j] ? std::max(0.0, now - kApproachTolerance) : pb.hard[j];
  }
  std::vector<Control> samples;
  robot.sample_controls(pb.robot, p.control_dt, p.resolution, samples);
  samples.insert(samples.begin(), robot.track(pb.robot, pb.preferred_velocity));
  const auto hold = static_cast<std::size_t>(std::max(1L, std::lround(p.hold / p.dt)));
  const Vec2 e = pb.preferred_velocity / norm(pb.preferred_velocity);
  const double floor = std::min(-p.max_retreat, dot(pb.robot.velocity, e));
  Verdict v;
  for (const Control& u : samples) {
    RobotState s = pb.robot;
    double worst = 1e300;
    bool retreats = false;
    for (std::size_t k = 0; k < K; ++k) {
      s = robot.step(s, k < hold ? u : robot.track(s, pb.preferred_velocity), p.dt);
      retreats |= p.limit_retreat && k < hold && dot(s.velocity, e) < floor - 1e-9;
      for (std::size_t j = 0; j < n; ++j)
        worst = std::min(worst, robot.distance_to_body(s, pb.forecast[j * K + k]) - rho[j]);
    }
    if (retreats) continue;
    v.best_margin = std::max(v.best_margin, worst);
    if (worst >= 0) v.keeping.push_back(u);
  }
  v.feasible = !v.keeping.empty();
  return v;
}

// A random crowd round the robot: some walking across, some standing, some already inside
// their disc; hard distances between the physical radius and the sad comfort distance.
GvoProblem random_problem(std::mt19937& rng, std::size_t K, double dt) {
  std::uniform_real_distribution<double> u(-1, 1), dist(0.2, 3.5), hard(0.3, 1.3);
  std::uniform_int_distribution<int> count(1, 6);
  GvoProblem pb;
  pb.robot.heading = u(rng) * M_PI;
  pb.robot.velocity =
      Vec2{std::cos(pb.robot.heading), std::sin(pb.robot.heading)} * (0.3 + 0.3 * u(rng));
  pb.preferred_velocity = Vec2{1.0, 0.2 * u(rng)};
  const int n = count(rng);
  for (int j = 0; j < n; ++j) {
    const double a = u(rng) * M_PI, r = dist(rng);
    const Vec2 p0{r * std::cos(a), r * std::sin(a)};
    const Vec2 v = u(rng) > 0 ? Vec2{u(rng), u(rng)} * 1.2 : Vec2{0, 0};
    for (std::size_t k = 1; k <= K; ++k)
      pb.forecast.push_back(p0 + v * (dt * static_cast<double>(k)));
    pb.hard.push_back(hard(rng));
    pb.soft.push_back(pb.hard.back() + 0.5);
    pb.ids.push_back(100 + j);
  }
  return pb;
}

class GvoFeasibility : public ::testing::TestWithParam<std::string> {};

TEST_P(GvoFeasibility, FeasibleIffSomeSampleKeepsEveryDiscInAnIndependentSimulation) {
  std::shared_ptr<const RobotModel> robot(make_robot(GetParam()));
  GvoParams p;
  GvoPlanner planner(robot, p);
  const std::size_t K = planner.steps();
  std::mt19937 rng(2022);
  int feasible = 0, infeasible = 0, tight = 0, inside = 0;
  for (int trial = 0; trial < 150; ++trial) {
    const GvoProblem pb = random_problem(rng, K, p.dt);
    const Verdict v = simulate(*robot, p, pb, K);
    const PlanResult r = planner.plan(pb);
    ASSERT_EQ(r.feasible, v.feasible)
        << "trial " << trial << ": best sample's smallest margin " << v.best_margin;
    EXPECT_EQ(r.braking, !v.feasible) << "trial " << trial;
    if (v.feasible) {
      // The chosen control is one of the samples that keep every disc, and its reported
      // trajectory keeps them too.
      const bool listed = std::any_of(v.keeping.begin(), v.keeping.end(), [&](const Control& c) {
        return c.u1 == r.control.u1 && c.u2 == r.control.u2;
      });
      EXPECT_TRUE(listed) << "trial " << trial << ": control (" << r.control.u1 << ", "
                          << r.control.u2 << ") does not keep every disc";
      // (No margin: nobody within reach of anything the robot can do.)
      EXPECT_GE(r.min_margin.value_or(0.0), 0.0) << "trial " << trial;
      ++feasible;
      tight += v.best_margin < 0.25;
    } else {
      ++infeasible;
    }
    for (std::size_t j = 0; j < pb.hard.size(); ++j) {
      const Vec2 here = pb.forecast[j * K] * 2.0 - pb.forecast[j * K + 1];
      inside += robot->distance_to_body(pb.robot, here) < pb.hard[j];
    }
  }
  // Both answers occur, some feasible scenes with under 25 cm to spare, and people inside their
  // disc: a planner that refuses tight plans or lets someone inside be approached fails above.
  EXPECT_GT(feasible, 20);
  EXPECT_GT(infeasible, 20);
  EXPECT_GT(tight, 5);
  EXPECT_GT(inside, 20);
}

// Passive safety (GvoParams::brake_safe, docs/model/planner.md): from the state after control u's
// first step, braking as hard as the robot can (RobotModel::stop at every step) brings it below
// rest_speed before any forecast comes within contact_distance + brake_margin + brake_spread ×
// lead time of its body.
bool brake_safe(const RobotModel& robot, const GvoParams& p, const GvoProblem& pb, std::size_t K,
                const Control& u) {
  RobotState s = robot.step(pb.robot, u, p.dt);
  for (std::size_t k = 0; k < K; ++k) {
    if (norm(s.velocity) < p.rest_speed) return true;
    const double limit =
        p.contact_distance + p.brake_margin + p.brake_spread * p.dt * static_cast<double>(k + 1);
    for (std::size_t j = 0; j < pb.hard.size(); ++j)
      if (robot.distance_to_body(s, pb.forecast[j * K + k]) < limit) return false;
    s = robot.step(s, robot.stop(s), p.dt);
  }
  return true;
}

TEST_P(GvoFeasibility, WithNothingFeasibleTheRobotKeepsTheMeansToStopInTime) {
  std::shared_ptr<const RobotModel> robot(make_robot(GetParam()));
  GvoParams p, unchecked;
  unchecked.brake_safe = false;
  GvoPlanner planner(robot, p), planner_unchecked(robot, unchecked);
  const std::size_t K = planner.steps();
  std::mt19937 rng(7);
  int safe_kept = 0, none_safe = 0, unchecked_unsafe = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const GvoProblem pb = random_problem(rng, K, p.dt);
    const PlanResult r = planner.plan(pb);
    if (!r.braking) continue;
    const Control stop = robot->stop(pb.robot);
    const bool stops = r.control.u1 == stop.u1 && r.control.u2 == stop.u2;
    std::vector<Control> samples;
    robot->sample_controls(pb.robot, p.control_dt, p.resolution, samples);
    samples.push_back(robot->track(pb.robot, pb.preferred_velocity));
    const bool any_safe = std::any_of(samples.begin(), samples.end(), [&](const Control& u) {
      return brake_safe(*robot, p, pb, K, u);
    });
    if (!any_safe) {
      EXPECT_TRUE(stops) << "trial " << trial << ": no control is brake-safe, yet the robot "
                         << "does not brake";
      ++none_safe;
    } else if (!stops) {
      EXPECT_TRUE(brake_safe(*robot, p, pb, K, r.control))
          << "trial " << trial << ": the fallback's control (" << r.control.u1 << ", "
          << r.control.u2 << ") cannot brake in time";
      ++safe_kept;
    }
    const PlanResult o = planner_unchecked.plan(pb);
    const bool o_stops = o.control.u1 == stop.u1 && o.control.u2 == stop.u2;
    unchecked_unsafe += o.braking && !o_stops && !brake_safe(*robot, p, pb, K, o.control);
  }
  // Both branches occur, and without the check the fallback does pick controls it cannot brake
  // from in time (so the check above decides something).
  EXPECT_GT(safe_kept, 5);
  EXPECT_GT(none_safe, 5);
  EXPECT_GT(unchecked_unsafe, 5);
}

INSTANTIATE_TEST_SUITE_P(Models, GvoFeasibility,
                         ::testing::Values("holonomic", "unicycle", "bicycle"));

}  // namespace
}  // namespace emonav
