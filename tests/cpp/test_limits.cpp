// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// limits.hpp's ranges at every entry point, and what the estimator and the Navigator do with a
// glitch inside them: refuse it whole, or hold it back, never let it poison the state.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "emonav/enkf.hpp"
#include "emonav/gvo.hpp"
#include "emonav/limits.hpp"
#include "emonav/navigator.hpp"
#include "emonav/orca.hpp"
#include "emonav/params.hpp"
#include "emonav/prediction.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

using testing::error_of;

// Two walkers along x at 1 m/s, one frame every 0.4 s.
std::vector<Observation> walkers(int k) { return {{1, {0.4 * k, 0.0}}, {2, {0.4 * k, 2.0}}}; }

bool finite(const PedestrianEstimate& e) {
  return is_finite(e.position) && is_finite(e.velocity) && std::isfinite(e.tau) &&
         std::isfinite(e.radius) && std::isfinite(e.speed);
}

TEST(Limits, AGlitchBeyondTheWorldIsRefusedWholeAndChangesNothing) {
  EnkfEstimator est, twin;
  for (int k = 0; k < 6; ++k) {
    est.update(0.4 * k, walkers(k));
    twin.update(0.4 * k, walkers(k));
  }
  std::vector<Observation> glitch = walkers(6);
  glitch[0].position.x = 1e160;  // finite, but its square is not
  EXPECT_EQ(error_of([&] { est.update(2.4, glitch); }),
            "pedestrian 1 at time 2.4 has position (1e+160, 0) outside +-1e+06 m");
  // Nothing changed: the same frame at the same time is accepted, and the twin agrees.
  est.update(2.4, walkers(6));
  twin.update(2.4, walkers(6));
  ASSERT_EQ(est.estimates().size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(est.estimates()[i].tau, twin.estimates()[i].tau);
    EXPECT_EQ(est.estimates()[i].position.x, twin.estimates()[i].position.x);
  }
}

TEST(Limits, AJumpWithinTheWorldLeavesEveryEstimateFiniteAndTheOthersUntouched) {
  EnkfEstimator est, alone;  // `alone` stops seeing walker 1 when it starts jumping
  for (int k = 0; k < 6; ++k) {
    est.update(0.4 * k, walkers(k));
    alone.update(0.4 * k, walkers(k));
  }
  for (int k = 6; k < 12; ++k) {
    std::vector<Observation> f = walkers(k);
    f[0].position = {k % 2 ? 1e6 : -1e6, 1e6};  // walker 1 jumps across the world each frame
    est.update(0.4 * k, f);
    alone.update(0.4 * k, {f[1]});
    EXPECT_TRUE(est.dropped().empty());
    for (const PedestrianEstimate& e : est.estimates()) EXPECT_TRUE(finite(e)) << e.id;
    for (const PedestrianEstimate& e : est.estimates())
      EXPECT_LE(std::hypot(e.velocity.x, e.velocity.y), limits::kMaxSpeed + 1e-9) << e.id;
  }
  // Walker 2 is far from walker 1's jumps (beyond neighbour range): its estimate is the same as
  // when walker 1 has gone.
  const PedestrianEstimate two = est.estimates().back(), lone = alone.estimates().back();
  EXPECT_EQ(two.id, 2);
  EXPECT_NEAR(two.position.x, lone.position.x, 1e-9);
  EXPECT_NEAR(two.tau, lone.tau, 1e-9);
}

TEST(Limits, AfterAGapLongerThanAnyModelStepEveryTrackStartsAfresh) {
  EnkfEstimator est;
  for (int k = 0; k < 4; ++k) est.update(0.4 * k, walkers(k));
  ASSERT_EQ(est.estimates().size(), 2u);
  // The stream stopped for 11 days (found by the fuzz tests: a 1e6 s ORCA step was refused
  // half-way through the update).
  est.update(1e6, walkers(4));
  EXPECT_TRUE(est.estimates().empty()) << "both wait for a second observation again";
  EXPECT_EQ(est.finished().size(), 2u);
  est.update(1e6 + 0.4, walkers(5));
  EXPECT_EQ(est.estimates().size(), 2u);
}

TEST(Limits, TheNavigatorHoldsBackAJumpAndPlansAroundItWhereItIsSeen) {
  std::shared_ptr<const RobotModel> robot(make_holonomic());
  Navigator nav(robot), clean(robot);
  nav.set_goal({10, 0});
  clean.set_goal({10, 0});
  const long big = std::numeric_limits<std::int64_t>::max();
  RobotState s;
  for (int k = 0; k < 8; ++k) {
    const double t = 0.4 * k;
    const std::vector<Observation> frame{{big, {2 + 0.4 * k, 1.0}}, {-big - 1, {3, -1}}};
    std::vector<Observation> seen = frame;
    if (k == 5) seen[0].position = {40, 40};  // an id switch or a glitch, 100 m/s away
    const NavigatorCommand c = nav.step(t, seen, {}, s);
    clean.step(t, frame, {}, s);
    ASSERT_EQ(c.pedestrians.size(), 2u);
    EXPECT_EQ(c.pedestrians[0].id, big) << "ids pass exactly";
    EXPECT_EQ(c.pedestrians[1].id, -big - 1);
    if (k == 5 || k == 6) {  // the jump there, and the jump back
      EXPECT_EQ(c.rejected, std::vector<long>{big}) << k;
      EXPECT_TRUE(std::isfinite(c.control.u1) && std::isfinite(c.control.u2));
    } else {
      EXPECT_TRUE(c.rejected.empty()) << k;
    }
    if (k == 5) {
      EXPECT_EQ(c.pedestrians[0].position.x, 40.0) << "planned where it is seen";
    }
  }
}

TEST(Limits, EveryParamsStructRefusesMagnitudesThatWouldOverflow) {
  GvoParams g;
  g.reach_weight = 1e300;
  EXPECT_EQ(error_of([&] { validate(g); }),
            "gvo reach_weight must be <= 1e+06 in magnitude, got 1e+300");
  NavigatorParams n;
  n.comfort_margin = 2e6;
  EXPECT_EQ(error_of([&] { validate(n); }),
            "navigator comfort_margin must be <= 1e+06 in magnitude, got 2e+06");
  PredictionParams p;
  p.dt = 1e-6;  // 5.7 s and 2 GB per predict() before the cap
  EXPECT_EQ(error_of([&] { validate(p); }), "dt must be in [0.001, 600] s, got 1e-06");
  EnkfParams e;
  e.members = 20000;
  EXPECT_EQ(error_of([&] { EnkfEstimator bad(e); }), "members must be in [2, 10000], got 20000");
}

TEST(Limits, ExtremeButAcceptedInputsGiveFiniteOutputs) {
  OrcaSolver solver;
  AgentParams ap;
  ap.radius = limits::kMaxRadius;
  ap.max_speed = limits::kMaxSpeed;
  ap.neighbor_dist = limits::kMaxDistance;
  const AgentState a{{limits::kMaxCoordinate, -limits::kMaxCoordinate}, {100, -100}, {-100, 100}};
  const std::vector<Neighbor> nb{{{limits::kMaxCoordinate - 1, -limits::kMaxCoordinate}, {}, 100}};
  const Vec2 v = solver.velocity(a, ap, nb, nullptr, limits::kMaxDuration).velocity;
  EXPECT_TRUE(is_finite(v));
  EXPECT_EQ(error_of([&] {
              AgentParams bad = ap;
              bad.radius = 1.7e308;
              solver.velocity(a, bad, nb, nullptr, 0.1);
            }),
            "radius must be in [0, 100], got 1.7e+308");
  Predictor pr;
  const Prediction out = pr.predict({{1, {1e6, 1e6}, {100, 0}, {100, 0}, 600, 100, 0}}, 60, 0.1);
  for (const Vec2& q : out.positions) EXPECT_TRUE(is_finite(q));
}

}  // namespace
}  // namespace emonav
