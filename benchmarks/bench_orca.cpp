// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
//
// C++-only timing of Crowd::step: N pedestrians on a disc walking to the antipodal point.
// Usage: bench_orca [--agents N] [--steps K]. Prints microseconds per agent per step. The figures
// that the project reports (and the side-by-side ratio against RVO2) come from
// `emonav bench perf`; this program is for profiling the core without Python.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

#include "emonav/emonav.hpp"

int main(int argc, char** argv) {
  int agents = 1000;
  int steps = 100;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--agents") == 0) agents = std::atoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--steps") == 0) steps = std::atoi(argv[i + 1]);
  }
  if (agents <= 0 || steps <= 0) {
    std::fprintf(stderr, "--agents and --steps must be positive, got %d and %d\n", agents, steps);
    return 2;
  }
  using emonav::Vec2;
  // Density about 0.5 people/m²: disc radius sqrt(N / (0.5 π)).
  const double disc = std::sqrt(agents / (0.5 * 3.14159265358979323846));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  emonav::Crowd crowd(emonav::CrowdParams{0.1});
  std::vector<Vec2> goals;
  while (static_cast<int>(crowd.size()) < agents) {
    const Vec2 p{disc * u(rng), disc * u(rng)};
    if (emonav::abs_sq(p) > disc * disc) continue;
    crowd.add_agent({p, {0, 0}, {0, 0}}, emonav::AgentParams{});
    goals.push_back(-p);
  }
  double seconds = 0.0;
  for (int s = 0; s < steps; ++s) {
    for (int i = 0; i < agents; ++i) {
      const Vec2 d = goals[i] - crowd.state(i).position;
      const double n = emonav::norm(d);
      crowd.set_pref_velocity(i, n > 1.0 ? d / n * 1.3 : d * 1.3);
    }
    const auto t0 = std::chrono::steady_clock::now();
    crowd.step();
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  std::printf("orca_us_per_agent_step_%d %.4f\n", agents, 1e6 * seconds / (double(agents) * steps));
  return 0;
}
