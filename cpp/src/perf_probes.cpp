// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/perf_probes.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>

#include "emonav/error.hpp"
#include "emonav/kdtree.hpp"
#include "emonav/navigator.hpp"
#include "emonav/orca.hpp"
#include "emonav/proxemics.hpp"
#include "emonav/robot.hpp"
#include "emonav/spacetime.hpp"

namespace emonav::perf {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// A random planning problem: n pedestrians within 6 m walking across, the robot at the origin.
GvoProblem random_problem(std::mt19937& rng, std::size_t n, std::size_t K, double dt) {
  std::uniform_real_distribution<double> u(-6, 6), uv(-1.2, 1.2);
  GvoProblem pb;
  pb.robot.velocity = {0.6, 0.1};
  pb.preferred_velocity = {0.83, 0};
  for (std::size_t j = 0; j < n; ++j) {
    Vec2 p{u(rng), u(rng)};
    while (norm(p) < 1.3) p = {u(rng), u(rng)};
    const Vec2 v{uv(rng), uv(rng)};
    for (std::size_t k = 1; k <= K; ++k)
      pb.forecast.push_back(p + v * (dt * static_cast<double>(k)));
    const ProxemicDistances px = proxemic_distances(static_cast<Emotion>(j % 4));
    pb.hard.push_back(px.comfort);
    pb.soft.push_back(px.reachability);
  }
  return pb;
}

// A random look-ahead problem: n pedestrians within 6 m walking across at up to 1.2 m/s, the
// forecast's spread growing as the predictor's does at 1 m/s, the goal 12 m ahead.
SpaceTimeProblem random_search(std::mt19937& rng, std::size_t n, std::size_t K, double dt) {
  std::uniform_real_distribution<double> u(-6, 6), uv(-1.2, 1.2);
  SpaceTimeProblem pb;
  pb.goal = {12, 0};
  for (std::size_t j = 0; j < n; ++j) {
    Vec2 p{u(rng), u(rng)};
    while (norm(p) < 1.3) p = {u(rng), u(rng)};
    const Vec2 v{uv(rng), uv(rng)};
    for (std::size_t k = 1; k <= K; ++k) {
      pb.forecast.push_back(p + v * (dt * static_cast<double>(k)));
      pb.sigma.push_back(0.25 * dt * static_cast<double>(k));
    }
    const ProxemicDistances px = proxemic_distances(static_cast<Emotion>(j % 4));
    pb.comfort.push_back(px.comfort);
    pb.reach.push_back(px.reachability);
  }
  for (std::size_t k = 0; k <= K; ++k)
    pb.reference.push_back({std::min(12.0, 0.83 * dt * static_cast<double>(k)), 0.0});
  return pb;
}

// Pedestrians walking across the robot's way at 0.8–1.4 m/s, wrapping round a 16 m box.
class CrossingWalkers {
 public:
  explicit CrossingWalkers(std::size_t n) : p_(n), v_(n), frame_(n) {
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(-8, 8), us(0.8, 1.4), ua(0, 6.283185307179586);
    for (std::size_t j = 0; j < n; ++j) {
      p_[j] = {u(rng), u(rng)};
      const double a = ua(rng);
      v_[j] = Vec2{std::cos(a), std::sin(a)} * us(rng);
    }
  }
  // Moves everyone on by 0.1 s; returns the frame of where they are.
  const std::vector<Observation>& step() {
    for (std::size_t j = 0; j < p_.size(); ++j) {
      p_[j] = p_[j] + v_[j] * 0.1;
      if (std::abs(p_[j].x) > 8) p_[j].x = -p_[j].x;
      if (std::abs(p_[j].y) > 8) p_[j].y = -p_[j].y;
      frame_[j] = {static_cast<long>(j), p_[j]};
    }
    return frame_;
  }

 private:
  std::vector<Vec2> p_, v_;
  std::vector<Observation> frame_;
};

// Mean seconds of one planner.plan over `problems`, each planned `repeats` times (the plans'
// costs summed so that no plan is optimised away).
template <class Planner, class Problem>
double mean_plan_seconds(Planner& planner, const std::vector<Problem>& problems, int repeats) {
  double sink = 0;
  const auto t0 = Clock::now();
  for (int r = 0; r < repeats; ++r)
    for (const Problem& pb : problems) sink += planner.plan(pb).cost;
  return seconds_since(t0) / (repeats * static_cast<double>(problems.size())) + 0.0 * sink;
}

}  // namespace

double time_spacetime_plans(std::size_t pedestrians, const ObstacleMap& obstacles, int repeats) {
  EMONAV_CHECK(repeats >= 1, "repeats must be >= 1, got " << repeats);
  SpaceTimePlanner planner({}, obstacles);
  std::mt19937 rng(5);
  std::vector<SpaceTimeProblem> problems;
  for (int r = 0; r < 10; ++r)
    problems.push_back(random_search(rng, pedestrians, planner.steps(), planner.params().dt));
  return mean_plan_seconds(planner, problems, repeats);
}

double time_gvo_plans(std::size_t pedestrians, const ObstacleMap& obstacles, int repeats,
                      const GvoParams& params) {
  EMONAV_CHECK(repeats >= 1, "repeats must be >= 1, got " << repeats);
  std::shared_ptr<const RobotModel> robot(make_holonomic());
  GvoPlanner planner(robot, params, obstacles);
  std::mt19937 rng(5);
  std::vector<GvoProblem> problems;
  for (int r = 0; r < 20; ++r)
    problems.push_back(random_problem(rng, pedestrians, planner.steps(), planner.params().dt));
  return mean_plan_seconds(planner, problems, repeats);
}

double time_navigator_steps(std::size_t pedestrians, const ObstacleMap& obstacles, int steps,
                            bool look_ahead) {
  EMONAV_CHECK(steps >= 1, "steps must be >= 1, got " << steps);
  std::shared_ptr<const RobotModel> robot(make_holonomic());
  NavigatorParams params;
  params.look_ahead = look_ahead;
  Navigator nav(robot, params, obstacles);
  nav.set_goal({8, 0});
  CrossingWalkers walkers(pedestrians);
  RobotState s;
  s.position = {-8, 0};
  double seconds = 0;
  for (int k = 0; k < steps + 40; ++k) {  // the first 4 s warm the estimator up, untimed
    const std::vector<Observation>& frame = walkers.step();
    const auto t0 = Clock::now();
    const NavigatorCommand c = nav.step(0.1 * k, frame, {}, s);
    if (k >= 40) seconds += seconds_since(t0);
    s = robot->step(s, c.control, 0.1);
    if (norm(s.position - Vec2{8, 0}) < 0.5) s.position = {-8, 0};
  }
  return seconds / steps;
}

double time_tracker(const TrackerParams& params, const std::optional<Homography>& homography,
                    const std::vector<std::vector<Detection>>& frames, double dt, int repeats) {
  check_positive(dt, "dt");
  EMONAV_CHECK(repeats >= 1, "repeats must be >= 1, got " << repeats);
  double best = 0;
  std::size_t sink = 0;
  for (int r = 0; r < repeats; ++r) {
    Tracker tracker(params, homography);
    const auto t0 = Clock::now();
    for (std::size_t k = 0; k < frames.size(); ++k)
      sink += tracker.update(static_cast<double>(k) * dt, frames[k]).size();
    const double s = seconds_since(t0);
    best = r == 0 ? s : std::min(best, s);
  }
  return best / static_cast<double>(std::max<std::size_t>(frames.size(), 1)) +
         0.0 * static_cast<double>(sink);
}

double time_prediction(Predictor& predictor, const std::vector<Vec2>& positions,
                       const std::vector<Vec2>& velocities, double horizon, double dt,
                       int repeats) {
  EMONAV_CHECK(velocities.size() == positions.size(),
               "velocities must have as many rows as positions (" << positions.size() << "), got "
                                                                  << velocities.size());
  EMONAV_CHECK(repeats >= 1, "repeats must be >= 1, got " << repeats);
  std::vector<PredictionAgent> agents(positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i)
    agents[i] = {static_cast<long>(i), positions[i], velocities[i], velocities[i], 1.2, 0.4, 0.05};
  std::vector<double> times;
  double sink = 0;
  predictor.predict(agents, horizon, dt);  // warm-up: buffers sized
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    const Prediction p = predictor.predict(agents, horizon, dt);
    times.push_back(seconds_since(t0));
    sink += p.positions.back().x;
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2] + 0.0 * sink;
}

double time_orca_queries(const std::vector<Vec2>& positions, const std::vector<Vec2>& velocities,
                         const EnkfParams& params, int repeats) {
  EMONAV_CHECK(velocities.size() == positions.size(),
               "velocities must have as many rows as positions (" << positions.size() << "), got "
                                                                  << velocities.size());
  EMONAV_CHECK(repeats >= 1, "repeats must be >= 1, got " << repeats);
  const EnkfParams& p = params;
  PointKdTree tree;
  tree.build(positions);
  std::vector<std::vector<Neighbor>> candidates(positions.size());
  std::vector<std::pair<double, std::size_t>> near;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    tree.nearest(positions[i], (p.neighbor_dist + 1) * (p.neighbor_dist + 1),
                 2 * static_cast<std::size_t>(p.max_neighbors), i, near);
    for (const auto& e : near)
      candidates[i].push_back({positions[e.second], velocities[e.second], p.neighbor_radius});
  }
  AgentParams ap;
  ap.max_speed = p.max_speed;
  ap.neighbor_dist = p.neighbor_dist;
  ap.max_neighbors = p.max_neighbors;
  ap.radius = 0.5 * (p.radius_min + p.radius_max);
  ap.time_horizon = ap.obstacle_time_horizon = 0.5 * (p.tau_min + p.tau_max);
  OrcaSolver solver;
  double sink = 0;
  const auto t0 = Clock::now();
  for (int r = 0; r < repeats; ++r)
    for (std::size_t i = 0; i < positions.size(); ++i)
      sink += solver
                  .velocity({positions[i], velocities[i], velocities[i]}, ap, candidates[i],
                            nullptr, 0.4)
                  .velocity.x;
  const double s = seconds_since(t0);
  return s / (static_cast<double>(repeats) * static_cast<double>(positions.size())) + 0.0 * sink;
}

}  // namespace emonav::perf
