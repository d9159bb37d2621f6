// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/enkf.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>

#include "emonav/error.hpp"
#include "emonav/orca.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

using testing::error_of;

std::vector<Observation> frame_of(const Crowd& crowd) {
  std::vector<Observation> frame;
  for (std::size_t i = 0; i < crowd.size(); ++i)
    frame.push_back({static_cast<long>(10 * i + 7), crowd.state(i).position});
  return frame;
}

// Every agent's position with Gaussian noise, as observations with ids 0…n−1.
std::vector<Observation> noisy_frame(const Crowd& crowd, std::normal_distribution<double>& noise,
                                     std::mt19937& rng) {
  std::vector<Observation> frame;
  for (std::size_t i = 0; i < crowd.size(); ++i)
    frame.push_back({static_cast<long>(i), crowd.state(i).position + Vec2{noise(rng), noise(rng)}});
  return frame;
}

TEST(Enkf, ZeroNoiseReproducesTheExactOrcaPropagation) {
  // No process noise, no measurement noise, no initial spread: every member is the mean, and the
  // estimator's one-step prediction must be exactly ORCA's next position, interactions included.
  EnkfParams p;
  p.measurement_sigma = 0;
  p.floor_position = p.floor_velocity = p.floor_pref = p.floor_tau = p.floor_radius = 0;
  p.init_pref_sigma = 0;
  p.init_uniform_tau_radius = false;
  p.neighbors_estimated_radius = true;  // the crowd below is plain ORCA: radii r_i + r_j
  p.speed_min = 0.93;                   // Table I
  p.members = 4;
  EnkfEstimator est(p);
  const auto b = est.bounds();
  AgentParams ap;
  ap.time_horizon = ap.obstacle_time_horizon = 0.5 * (b[0] + b[1]);
  ap.radius = 0.5 * (b[2] + b[3]);
  ap.max_speed = p.max_speed;
  ap.neighbor_dist = p.neighbor_dist;
  ap.max_neighbors = p.max_neighbors;
  const double dt = 0.4;
  Crowd crowd(CrowdParams{dt});
  // Three people converging on one spot: far apart at first, so their first step is free.
  crowd.add_agent({{-6.0, 0.3}, {1.2, 0.0}, {1.2, 0.0}}, ap);
  crowd.add_agent({{6.0, -0.2}, {-1.1, 0.0}, {-1.1, 0.0}}, ap);
  crowd.add_agent({{0.2, -7.0}, {0.0, 1.3}, {0.0, 1.3}}, ap);
  double t = 0;
  est.update(t, frame_of(crowd));
  int checked = 0;
  for (int k = 1; k <= 14; ++k) {
    const std::vector<PedestrianEstimate> before = est.estimates();
    crowd.step();
    t += dt;
    for (const PedestrianEstimate& e : before) {
      const Vec2 truth = crowd.state(static_cast<std::size_t>((e.id - 7) / 10)).position;
      ASSERT_NEAR(e.predicted_position.x, truth.x, 1e-9) << "id " << e.id << " frame " << k;
      ASSERT_NEAR(e.predicted_position.y, truth.y, 1e-9) << "id " << e.id << " frame " << k;
      ++checked;
    }
    est.update(t, frame_of(crowd));
  }
  EXPECT_EQ(checked, 13 * 3);
  // They did interact: somebody's velocity left its preferred one.
  double deviation = 0;
  for (std::size_t i = 0; i < 3; ++i)
    deviation = std::max(deviation, norm(crowd.state(i).velocity - crowd.state(i).pref_velocity));
  EXPECT_GT(deviation, 0.1);
}

TEST(Enkf, EnsembleMeanConvergesOnAStraightWalker) {
  EnkfParams p;
  p.seed = 3;
  EnkfEstimator est(p);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, p.measurement_sigma);
  const Vec2 v{1.3 * std::cos(0.4), 1.3 * std::sin(0.4)};
  for (int k = 0; k < 40; ++k) {
    const Vec2 truth = Vec2{-10.0, -4.0} + v * (0.4 * k);
    est.update(0.4 * k, {{42, truth + Vec2{noise(rng), noise(rng)}}});
  }
  const auto e = est.estimates().at(0);
  EXPECT_TRUE(e.converged);
  EXPECT_NEAR(e.speed, 1.3, 0.05 * 1.3);
  EXPECT_NEAR(norm(e.velocity - v), 0.0, 0.1);
  EXPECT_GT(e.alpha, 0.3) << "the observations agree with the model";
  // Alone, τ is unobservable: its spread stays near the prior's (uniform: var = width² / 12).
  const auto bd = est.bounds();
  EXPECT_GT(e.covariance[0], 0.25 * (bd[1] - bd[0]) * (bd[1] - bd[0]) / 12.0);
}

TEST(Enkf, MembersNeverLeaveTheBounds) {
  EnkfParams p;
  p.members = 16;
  EnkfEstimator est(p);
  const auto b = est.bounds();
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-6.0, 6.0);
  std::normal_distribution<double> noise(0.0, 0.08);
  Crowd crowd(CrowdParams{0.4});
  for (int i = 0; i < 25; ++i) {
    AgentParams ap;
    ap.time_horizon = 0.1 + 2.0 * (i % 5) / 4.0;
    ap.radius = 0.25 + 0.05 * (i % 3);
    crowd.add_agent({{u(rng), u(rng)}, {}, {u(rng) / 4.0, u(rng) / 4.0}}, ap);
  }
  for (int k = 0; k < 30; ++k) {
    est.update(0.4 * k, noisy_frame(crowd, noise, rng));
    for (const auto& e : est.estimates()) {
      const std::vector<double> m = est.members(e.id);
      for (std::size_t j = 0; j < m.size(); j += 8) {
        const double s = std::hypot(m[j + 4], m[j + 5]);
        ASSERT_GE(m[j + 6], b[0]);
        ASSERT_LE(m[j + 6], b[1]);
        ASSERT_GE(m[j + 7], b[2]);
        ASSERT_LE(m[j + 7], b[3]);
        ASSERT_GE(s, b[4] - 1e-12);
        ASSERT_LE(s, b[5] + 1e-12);
      }
      ASSERT_GE(e.alpha, 0.0);
      ASSERT_LE(e.alpha, 1.0);
    }
    crowd.step();
  }
}

TEST(Enkf, ResultsDependOnlyOnTheSeedNotOnTheOrderOfIds) {
  auto run = [](bool reversed, std::uint64_t seed, bool combined = false) {
    EnkfParams p;
    p.seed = seed;
    p.neighbors_estimated_radius = combined;  // with it, the neighbours' observations as well
    EnkfEstimator est(p);
    for (int k = 0; k < 10; ++k) {
      std::vector<Observation> frame{
          {1, {0.4 * k, 0.0}}, {2, {5.0 - 0.4 * k, 0.3}}, {3, {2.0, -4.0 + 0.5 * k}}};
      if (reversed) std::reverse(frame.begin(), frame.end());
      est.update(0.4 * k, frame);
    }
    return est.estimates();
  };
  const auto a = run(false, 1);
  const auto b = run(true, 1);
  const auto c = run(false, 2);
  ASSERT_EQ(a.size(), 3u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].tau, b[i].tau);
    EXPECT_EQ(a[i].speed, b[i].speed);
    EXPECT_EQ(a[i].predicted_position, b[i].predicted_position);
  }
  EXPECT_NE(a[0].tau, c[0].tau);
  const auto d = run(false, 1, true);
  const auto e = run(true, 1, true);
  ASSERT_EQ(d.size(), 3u);
  for (std::size_t i = 0; i < d.size(); ++i) {
    EXPECT_EQ(d[i].radius, e[i].radius);
    EXPECT_EQ(d[i].predicted_position, e[i].predicted_position);
  }
}

// A crowd of ORCA walkers with different radii, observed with noise (ids 0…n−1).
std::vector<PedestrianEstimate> run_crowd(const EnkfParams& p, int frames = 20) {
  EnkfEstimator est(p);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  std::normal_distribution<double> noise(0.0, 0.05);
  Crowd crowd(CrowdParams{0.4});
  for (int i = 0; i < 16; ++i) {
    AgentParams ap;
    ap.time_horizon = 0.5 + 0.3 * (i % 4);
    ap.radius = 0.3 + 0.1 * (i % 5);
    const Vec2 at{u(rng), u(rng)};
    crowd.add_agent({at, {}, -0.25 * at}, ap);  // everyone heads across the middle
  }
  for (int k = 0; k < frames; ++k) {
    est.update(0.4 * k, noisy_frame(crowd, noise, rng));
    crowd.step();
  }
  return est.estimates();
}

TEST(Enkf, NeighbourObservationsUpdateRadiiOnlyInTheCombinedRadiusModel) {
  // With the others counted at a fixed radius, their walk does not depend on this track's r:
  // neighbour_observations must change nothing at all.
  EnkfParams own;
  own.neighbor_observations = 0;
  EnkfParams with = own;
  with.neighbor_observations = 2;
  const auto a = run_crowd(own), b = run_crowd(with);
  ASSERT_EQ(a.size(), 16u);
  ASSERT_EQ(b.size(), a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].radius, b[i].radius);
    EXPECT_EQ(a[i].tau, b[i].tau);
    EXPECT_EQ(a[i].position, b[i].position);
  }
  // With the combined radius r_i + r_j they are in use: the radii move, and stay in bounds.
  own.neighbors_estimated_radius = with.neighbors_estimated_radius = true;
  const auto c = run_crowd(own), d = run_crowd(with);
  ASSERT_EQ(d.size(), c.size());
  const auto bounds = EnkfEstimator(with).bounds();
  int moved = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (std::fabs(c[i].radius - d[i].radius) > 1e-3) ++moved;
    EXPECT_GE(d[i].radius, bounds[2]);
    EXPECT_LE(d[i].radius, bounds[3]);
    EXPECT_TRUE(std::isfinite(d[i].covariance[4]) && d[i].covariance[4] >= 0);
  }
  EXPECT_GE(moved, 8) << "the neighbours' observations should inform most radii";
  // Invalid settings are refused, naming the field.
  with.neighbor_observations = -1;
  EXPECT_EQ(error_of([&] { EnkfEstimator e(with); }), "neighbor_observations must be >= 0, got -1");
  with.neighbor_observations = 2;
  with.neighbor_gain = 1.5;
  EXPECT_EQ(error_of([&] { EnkfEstimator e(with); }), "neighbor_gain must be in [0, 1], got 1.5");
}

TEST(Enkf, TracksAppearAndEnd) {
  EnkfEstimator est;
  est.update(0.0, {{5, {0, 0}}});
  EXPECT_TRUE(est.estimates().empty()) << "one observation is not enough to start";
  est.update(0.4, {{5, {0.5, 0}}, {-3, {4, 4}}});
  ASSERT_EQ(est.estimates().size(), 1u);
  EXPECT_EQ(est.estimates()[0].id, 5);
  est.update(0.8, {{-3, {4.5, 4}}});  // 5 is gone
  ASSERT_EQ(est.finished().size(), 1u);
  EXPECT_EQ(est.finished()[0].id, 5);
  ASSERT_EQ(est.estimates().size(), 1u);
  EXPECT_EQ(est.estimates()[0].id, -3);
}

TEST(Enkf, BadFramesAreRejectedNamingTheProblemAndChangeNothing) {
  EnkfEstimator est;
  est.update(0.0, {{1, {0, 0}}, {2, {1, 1}}});
  est.update(0.4, {{1, {0.4, 0}}, {2, {1, 1.4}}});
  EXPECT_EQ(error_of([&] { est.update(0.8, {{1, {0.8, 0}}, {2, {std::nan(""), 1.8}}}); }),
            "pedestrian 2 at time 0.8 has a non-finite position (nan, 1.8)");
  EXPECT_EQ(error_of([&] { est.update(0.8, {{1, {0.8, 0}}, {1, {1, 1.8}}}); }),
            "pedestrian 1 appears twice in the frame at time 0.8");
  EXPECT_EQ(error_of([&] { est.update(0.4, {{1, {0.8, 0}}}); }),
            "frame time 0.4 is not after the previous frame's 0.4");
  EXPECT_EQ(est.estimates().size(), 2u) << "a rejected frame must not end any track";
  EXPECT_EQ(error_of([&] { est.members(99); }), "no initialised track with id 99");
  EnkfParams p;
  p.members = 1;
  EXPECT_EQ(error_of([&] { EnkfEstimator e(p); }), "members must be in [2, 10000], got 1");
  p.members = 10001;  // an ensemble beyond limits.hpp's is refused before it is allocated
  EXPECT_EQ(error_of([&] { EnkfEstimator e(p); }), "members must be in [2, 10000], got 10001");
  p = EnkfParams{};
  p.radius_max = 0.2;
  EXPECT_EQ(error_of([&] { EnkfEstimator e(p); }),
            "radius_max must be > radius_min (0.3), got 0.2");
}

}  // namespace
}  // namespace emonav

#include "../../cpp/src/rng.hpp"

namespace emonav {
namespace {

TEST(Rng, NormalDrawsHaveTheNormalMomentsAndTails) {
  Rng rng(12345);
  const int n = 2'000'000;
  double sum = 0, sum_sq = 0, sum_4 = 0;
  int beyond_2 = 0, beyond_3 = 0, beyond_r = 0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normal();
    sum += x;
    sum_sq += x * x;
    sum_4 += x * x * x * x;
    beyond_2 += std::fabs(x) > 2.0;
    beyond_3 += std::fabs(x) > 3.0;
    beyond_r += std::fabs(x) > 3.442619855899;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.003);
  EXPECT_NEAR(sum_sq / n, 1.0, 0.003);
  EXPECT_NEAR(sum_4 / n, 3.0, 0.02);
  EXPECT_NEAR(beyond_2 / double(n), 0.0455003, 0.0005);  // P(|X| > 2)
  EXPECT_NEAR(beyond_3 / double(n), 0.0026998, 0.0001);  // P(|X| > 3)
  EXPECT_GT(beyond_r, 0) << "the tail beyond the ziggurat's base is sampled";
}

}  // namespace
}  // namespace emonav
