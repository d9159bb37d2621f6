// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
//
// emonav from C++ alone: 20 pedestrians swap places across a circle around a square pillar,
// walking at different speeds (1.0–1.5 m/s), as people do. Prints the time everyone took to
// arrive, the smallest gap between two people and the closest approach to the pillar; exits with
// status 1 if someone did not arrive or touched the pillar. Build: link emonav::emonav.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "emonav/emonav.hpp"

int main() {
  using emonav::Vec2;
  constexpr int kAgents = 20;
  constexpr double kCircle = 6.0;  // m
  constexpr double kPi = 3.14159265358979323846;

  // A 1 m × 1 m pillar in the middle, turned by 30° so that nobody meets a face square-on
  // (ORCA is local: walking exactly perpendicular into a wall, an agent stops against it).
  std::vector<Vec2> square;
  for (int k = 0; k < 4; ++k) {  // counter-clockwise
    const double a = kPi / 6.0 + kPi / 4.0 + k * kPi / 2.0;
    square.push_back({std::sqrt(0.5) * std::cos(a), std::sqrt(0.5) * std::sin(a)});
  }
  const emonav::ObstacleMap pillar({}, {square});
  emonav::Crowd crowd(emonav::CrowdParams{0.1}, pillar);

  emonav::AgentParams params;  // a pedestrian: r = 0.3 m
  params.max_speed = 2.0;
  params.time_horizon = 3.0;
  std::vector<Vec2> goals;
  for (int i = 0; i < kAgents; ++i) {
    const double a = 2.0 * kPi * i / kAgents;
    const Vec2 start{kCircle * std::cos(a), kCircle * std::sin(a)};
    crowd.add_agent({start, {0, 0}, {0, 0}}, params);
    goals.push_back(-start);
  }

  double min_gap = 1e9;
  double min_clearance = 1e9;
  bool arrived = false;
  for (int step = 0; step < 1200 && !arrived; ++step) {
    arrived = true;
    for (int i = 0; i < kAgents; ++i) {
      const Vec2 to_goal = goals[i] - crowd.state(i).position;
      const double d = emonav::norm(to_goal);
      const double speed = 1.0 + 0.5 * i / (kAgents - 1);
      arrived = arrived && d < 0.05;
      crowd.set_pref_velocity(i, d > 1e-9 ? to_goal * (std::min(speed, d / 0.1) / d) : Vec2{});
    }
    crowd.step();
    for (int i = 0; i < kAgents; ++i) {
      const Vec2 p = crowd.state(i).position;
      min_clearance = std::min(min_clearance, pillar.distance(p) - params.radius);
      for (int j = i + 1; j < kAgents; ++j)
        min_gap = std::min(min_gap, emonav::norm(p - crowd.state(j).position) - 2 * params.radius);
    }
  }
  std::printf(
      "emonav %s: %d agents arrived=%s after %.1f s, smallest gap %.4f m, closest to the pillar "
      "%.4f m\n",
      emonav::kVersion, kAgents, arrived ? "yes" : "no", crowd.time(), min_gap, min_clearance);
  return arrived && min_clearance > -1e-9 ? 0 : 1;
}
