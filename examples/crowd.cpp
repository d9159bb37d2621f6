// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
//
// emonav from C++ alone: 20 pedestrians swap places across a circle around a square pillar.
// Prints the time everyone took to arrive and the smallest gap between two people; exits with
// status 1 if someone did not arrive or two people overlapped. Build: link emonav::emonav.
#include <cmath>
#include <cstdio>
#include <vector>

#include "emonav/emonav.hpp"

int main() {
  using emonav::Vec2;
  constexpr int kAgents = 20;
  constexpr double kCircle = 6.0;   // m
  constexpr double kSpeed = 1.3;    // preferred walking speed, m/s
  constexpr double kPi = 3.14159265358979323846;

  // A 1 m × 1 m pillar in the middle, listed counter-clockwise.
  const emonav::ObstacleMap pillar({}, {{{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}}});
  emonav::Crowd crowd(emonav::CrowdParams{0.1}, pillar);

  emonav::AgentParams params;  // a pedestrian: r = 0.3 m, τ = 2 s
  params.max_speed = 1.8;
  std::vector<Vec2> goals;
  for (int i = 0; i < kAgents; ++i) {
    const double a = 2.0 * kPi * i / kAgents;
    const Vec2 start{kCircle * std::cos(a), kCircle * std::sin(a)};
    crowd.add_agent({start, {0, 0}, {0, 0}}, params);
    goals.push_back(-start);
  }

  double min_gap = 1e9;
  int steps = 0;
  bool arrived = false;
  for (; steps < 600 && !arrived; ++steps) {
    arrived = true;
    for (int i = 0; i < kAgents; ++i) {
      const Vec2 to_goal = goals[i] - crowd.state(i).position;
      const double d = emonav::norm(to_goal);
      arrived = arrived && d < 0.05;
      crowd.set_pref_velocity(i, d > 1e-9 ? to_goal * (std::min(kSpeed, d / 0.1) / d) : Vec2{});
    }
    crowd.step();
    for (int i = 0; i < kAgents; ++i)
      for (int j = i + 1; j < kAgents; ++j)
        min_gap = std::min(min_gap, emonav::norm(crowd.state(i).position - crowd.state(j).position) -
                                        2.0 * params.radius);
  }
  std::printf("emonav %s: %d agents arrived=%s after %.1f s, smallest gap %.4f m\n",
              emonav::kVersion, kAgents, arrived ? "yes" : "no", crowd.time(), min_gap);
  return arrived && min_gap > -1e-6 ? 0 : 1;
}
