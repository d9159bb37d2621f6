// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// Differential dump of the GVO planner: ~2000 random problems (every robot model, with and
// without obstacles, pedestrians near and far, inside their hard distance and exactly on the
// robot, soft distances 0 and > 0, duplicated rows as the cautious Navigator makes, resume on and
// off, several horizons), each PlanResult printed with %.17g. A refactor that keeps the
// behaviour leaves the output byte-identical: `gvo_dump > before.txt`, change, `gvo_dump | diff`.
#include <cstdio>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "emonav/gvo.hpp"
#include "emonav/robot.hpp"

namespace {

using namespace emonav;

void put(const char* name, double v) { std::printf(" %s=%.17g", name, v); }
[[maybe_unused]] void put(const char* name, const std::optional<double>& v) {
  if (v)
    std::printf(" %s=%.17g", name, *v);
  else
    std::printf(" %s=none", name);
}

void print(int id, const PlanResult& r) {
  std::printf("plan %d control=%.17g,%.17g feasible=%d braking=%d binding=%d binding_id=%ld", id,
              r.control.u1, r.control.u2, int(r.feasible), int(r.braking), int(r.binding),
              r.binding_id);
  put("min_margin", r.min_margin);
  put("min_pedestrian_distance", r.min_pedestrian_distance);
  put("min_obstacle_clearance", r.min_obstacle_clearance);
  put("cost", r.cost);
  std::printf(" samples=%zu feasible_samples=%zu\n", r.samples, r.feasible_samples);
  for (const RobotState& s : r.trajectory)
    std::printf("  %.17g %.17g %.17g %.17g %.17g %.17g\n", s.position.x, s.position.y, s.velocity.x,
                s.velocity.y, s.heading, s.turn);
}

ObstacleMap some_walls(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-5, 5), l(0.5, 4);
  std::vector<ObstacleMap::Segment> segments;
  std::vector<std::vector<Vec2>> polygons;
  for (int i = 0; i < 3; ++i) {
    const Vec2 a{u(rng), u(rng)};
    segments.push_back({a, a + Vec2{l(rng) - 2.25, l(rng) - 2.25}});
  }
  const Vec2 c{u(rng), u(rng)};
  const double w = l(rng) * 0.5, h = l(rng) * 0.5;
  polygons.push_back({c, c + Vec2{w, 0}, c + Vec2{w, h}, c + Vec2{0, h}});
  // Walls close round the origin, so that the robot starts near them.
  segments.push_back({Vec2{-3, 0.8}, Vec2{3, 0.8}});
  return ObstacleMap(segments, polygons);
}

GvoProblem random_problem(std::mt19937& rng, const RobotModel& robot, std::size_t K, double dt,
                          int scene) {
  std::uniform_real_distribution<double> u(-1, 1), near(-3, 3), far(-14, 14), a(-3.2, 3.2);
  GvoProblem pb;
  pb.robot.position = {0.3 * u(rng), 0.3 * u(rng)};
  pb.robot.heading = a(rng);
  const double speed = std::abs(u(rng)) * 0.7;
  pb.robot.velocity = robot.name() == "holonomic"
                          ? Vec2{speed * u(rng), speed * u(rng)}
                          : Vec2{std::cos(pb.robot.heading), std::sin(pb.robot.heading)} * speed;
  if (robot.name() != "holonomic") pb.robot.turn = 0.2 * u(rng);
  const double pref = 0.9 * std::abs(u(rng));
  const double ph = a(rng);
  pb.preferred_velocity = {pref * std::cos(ph), pref * std::sin(ph)};
  pb.previous_control = {0.5 * u(rng), 0.5 * u(rng)};
  const int n = scene % 17;
  for (int j = 0; j < n; ++j) {
    const bool close = (scene + j) % 3 != 0;
    Vec2 p = close ? Vec2{near(rng), near(rng)} : Vec2{far(rng), far(rng)};
    if ((scene + j) % 11 == 0) p = pb.robot.position + Vec2{0.4 * u(rng), 0.4 * u(rng)};
    Vec2 v{1.3 * u(rng), 1.3 * u(rng)};
    // k = 1…K; k = 0 (now) = p, so "exactly on the robot" puts p at the robot's position.
    const bool on_robot = (scene + 3 * j) % 23 == 0;
    if (on_robot) p = pb.robot.position;
    if (on_robot && j % 2 == 0) v = {0, 0};  // standing exactly on it
    for (std::size_t k = 1; k <= K; ++k) pb.forecast.push_back(p + v * (dt * double(k)));
    const double hard = (scene + j) % 5 == 0 ? 0.25 : 0.9 + 0.25 * std::abs(u(rng));
    pb.hard.push_back(hard);
    pb.soft.push_back((scene + j) % 4 == 0 ? 0.0 : hard + 0.4 * std::abs(u(rng)));
  }
  // Cautious rows: a copy of some pedestrians, once exactly and once along another velocity.
  const std::size_t original = pb.hard.size();
  for (std::size_t j = 0; j < original; ++j) {
    if ((scene + j) % 4 != 1) continue;
    const Vec2 dv{0.3 * u(rng), 0.3 * u(rng)};
    const bool exact = (scene + j) % 8 == 1;
    for (std::size_t k = 0; k < K; ++k)
      pb.forecast.push_back(pb.forecast[j * K + k] + (exact ? Vec2{} : dv * (dt * double(k + 1))));
    pb.hard.push_back(pb.hard[j]);
    pb.soft.push_back(pb.soft[j]);
  }
  if (scene % 3 == 0)
    for (std::size_t j = 0; j < pb.hard.size(); ++j) pb.ids.push_back(100 + 7 * long(j));
  return pb;
}

}  // namespace

int main() {
  std::mt19937 rng(2024);
  const char* models[] = {"holonomic", "unicycle", "bicycle"};
  struct Config {
    double horizon, dt, hold;
    bool resume;
    double extrapolation;
  };
  const Config configs[] = {{3.0, 0.1, 1.5, true, 2.0},  {3.0, 0.1, 1.5, false, 2.0},
                            {2.0, 0.1, 5.0, true, 2.0},  {3.0, 0.2, 1.0, true, 0.0},
                            {1.5, 0.1, 0.5, false, 1.0}, {0.1, 0.1, 1.5, true, 2.0}};
  int id = 0;
  for (const char* name : models) {
    const std::shared_ptr<const RobotModel> robot(make_robot(name));
    for (const Config& c : configs) {
      for (int with_map = 0; with_map < 2; ++with_map) {
        GvoParams params;
        params.horizon = c.horizon;
        params.dt = c.dt;
        params.hold = c.hold;
        params.resume = c.resume;
        params.extrapolation = c.extrapolation;
        const ObstacleMap map = with_map ? some_walls(rng) : ObstacleMap{};
        GvoPlanner planner(robot, params, map);
        std::printf("config %s horizon=%g dt=%g hold=%g resume=%d extrapolation=%g map=%d\n", name,
                    c.horizon, c.dt, c.hold, int(c.resume), c.extrapolation, with_map);
        for (int scene = 0; scene < 56; ++scene) {
          const GvoProblem pb = random_problem(rng, *robot, planner.steps(), params.dt, scene);
          print(id++, planner.plan(pb));
        }
      }
    }
  }
  std::printf("plans %d\n", id);
  return 0;
}
