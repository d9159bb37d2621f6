// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// Timing hooks of `emonav bench perf` (private, underscored): the loops are timed in C++ so that
// Python's call overhead does not count.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <optional>
#include <random>

#include "arrays.hpp"
#include "emonav/gvo.hpp"
#include "emonav/navigator.hpp"
#include "emonav/robot.hpp"
#include "emonav/spacetime.hpp"

namespace emonav::bindings {

namespace {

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

}  // namespace

void bind_bench(py::module_& m) {
  m.def(
      "_time_spacetime_plans",
      [](std::size_t pedestrians, const std::optional<ObstacleMap>& obstacles, int repeats) {
        EMONAV_CHECK(repeats >= 1, "repeats must be >= 1, got " << repeats);
        SpaceTimePlanner planner({}, obstacles ? *obstacles : ObstacleMap{});
        std::mt19937 rng(5);
        std::vector<SpaceTimeProblem> problems;
        for (int r = 0; r < 10; ++r)
          problems.push_back(random_search(rng, pedestrians, planner.steps(), planner.params().dt));
        py::gil_scoped_release release;
        double sink = 0;
        const auto t0 = std::chrono::steady_clock::now();
        for (int r = 0; r < repeats; ++r)
          for (const SpaceTimeProblem& pb : problems) sink += planner.plan(pb).cost;
        const double s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return s / (repeats * 10.0) + 0.0 * sink;
      },
      py::arg("pedestrians"), py::arg("obstacles") = py::none(), py::arg("repeats") = 3);
  m.def(
      "_time_gvo_plans",
      [](std::size_t pedestrians, const std::optional<ObstacleMap>& obstacles, int repeats,
         const GvoParams& params) {
        EMONAV_CHECK(repeats >= 1, "repeats must be >= 1, got " << repeats);
        std::shared_ptr<const RobotModel> robot(make_holonomic());
        GvoPlanner planner(robot, params, obstacles ? *obstacles : ObstacleMap{});
        std::mt19937 rng(5);
        std::vector<GvoProblem> problems;
        for (int r = 0; r < 20; ++r)
          problems.push_back(
              random_problem(rng, pedestrians, planner.steps(), planner.params().dt));
        py::gil_scoped_release release;
        double sink = 0;
        const auto t0 = std::chrono::steady_clock::now();
        for (int r = 0; r < repeats; ++r)
          for (const GvoProblem& pb : problems) sink += planner.plan(pb).cost;
        const double s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return s / (repeats * 20.0) + 0.0 * sink;
      },
      py::arg("pedestrians"), py::arg("obstacles") = py::none(), py::arg("repeats") = 5,
      py::arg("params") = GvoParams{});
  m.def(
      "_time_navigator_steps",
      [](std::size_t pedestrians, const std::optional<ObstacleMap>& obstacles, int steps,
         bool look_ahead) {
        EMONAV_CHECK(steps >= 1, "steps must be >= 1, got " << steps);
        std::shared_ptr<const RobotModel> robot(make_holonomic());
        NavigatorParams params;
        params.look_ahead = look_ahead;
        Navigator nav(robot, params, obstacles ? *obstacles : ObstacleMap{});
        nav.set_goal({8, 0});
        // Pedestrians walking across the robot's way at 0.8–1.4 m/s, wrapping round a 16 m box.
        std::mt19937 rng(9);
        std::uniform_real_distribution<double> u(-8, 8), us(0.8, 1.4), ua(0, 6.283185307179586);
        std::vector<Vec2> p(pedestrians), v(pedestrians);
        for (std::size_t j = 0; j < pedestrians; ++j) {
          p[j] = {u(rng), u(rng)};
          const double a = ua(rng);
          v[j] = Vec2{std::cos(a), std::sin(a)} * us(rng);
        }
        RobotState s;
        s.position = {-8, 0};
        std::vector<Observation> frame(pedestrians);
        py::gil_scoped_release release;
        double seconds = 0;
        for (int k = 0; k < steps + 40; ++k) {  // the first 4 s warm the estimator up, untimed
          for (std::size_t j = 0; j < pedestrians; ++j) {
            p[j] = p[j] + v[j] * 0.1;
            if (std::abs(p[j].x) > 8) p[j].x = -p[j].x;
            if (std::abs(p[j].y) > 8) p[j].y = -p[j].y;
            frame[j] = {static_cast<long>(j), p[j]};
          }
          const auto t0 = std::chrono::steady_clock::now();
          const NavigatorCommand c = nav.step(0.1 * k, frame, {}, s);
          if (k >= 40)
            seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          s = robot->step(s, c.control, 0.1);
          if (norm(s.position - Vec2{8, 0}) < 0.5) s.position = {-8, 0};
        }
        return seconds / steps;
      },
      py::arg("pedestrians"), py::arg("obstacles") = py::none(), py::arg("steps") = 200,
      py::arg("look_ahead") = false);
}

}  // namespace emonav::bindings
