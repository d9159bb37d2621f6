// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/forecast_adapter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "emonav/error.hpp"
#include "emonav/prediction.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

using Gram = std::array<double, kForecastComponents * kForecastComponents>;

TEST(ForecastAdapter, SimplexWeightsOfIndependentErrorsAreInverseVariance) {
  // Independent residuals of variances 1, 3, 100, 100, 100: w ∝ 1/σ².
  constexpr std::size_t J = kForecastComponents;
  Gram g{};
  g[0 * J + 0] = 1.0;
  g[1 * J + 1] = 3.0;
  for (std::size_t j = 2; j < J; ++j) g[j * J + j] = 100.0;
  const BlendWeights w = ForecastAdapter::solve_simplex(g);
  double sum = 0;
  for (double v : w) {
    EXPECT_GE(v, 0.0);
    sum += v;
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  // Exact: w_j ∝ 1/G_jj for a diagonal G.
  const double inv = 1.0 + 1.0 / 3.0 + static_cast<double>(J - 2) / 100.0;
  EXPECT_NEAR(w[0], 1.0 / inv, 1e-6);
  EXPECT_NEAR(w[1], (1.0 / 3.0) / inv, 1e-6);  // the ridge (1e-9 of G's mean diagonal)
  EXPECT_NEAR(w[2], 0.01 / inv, 1e-6);
}

TEST(ForecastAdapter, SimplexWeightsStayOnTheSimplex) {
  // Two perfectly correlated components with the second always worse: unconstrained least
  // squares would give it a negative weight; on the simplex it gets 0.
  constexpr std::size_t J = kForecastComponents;
  Gram g{};
  const double a[J] = {1.0, 2.0, 5.0, 7.0, 9.0};  // residual r_j = a_j · r
  for (std::size_t i = 0; i < J; ++i)
    for (std::size_t j = 0; j < J; ++j) g[i * J + j] = a[i] * a[j];
  const BlendWeights w = ForecastAdapter::solve_simplex(g);
  EXPECT_NEAR(w[0], 1.0, 1e-9);
  for (std::size_t j = 1; j < J; ++j) EXPECT_NEAR(w[j], 0.0, 1e-9);
}

// Walkers moving east at 1 m/s, one every 0.8 s along a row; the predictor is told velocity 0
// (a filter that lags), so only the track's last observed step knows the truth.
TEST(ForecastAdapter, LearnsWhichComponentPredictsTheScene) {
  PredictionParams params;
  params.adapt = true;
  params.use_patterns = false;
  params.adapt_min_samples = 20;
  Predictor predictor(params);
  for (int k = 0; k < 200; ++k) {
    const double t = 0.4 * k;
    std::vector<Observation> frame;
    std::vector<PredictionAgent> agents;
    for (long i = 0; i < 10; ++i) {
      const Vec2 p{t - 2.0 * static_cast<double>(i), 3.0 * static_cast<double>(i)};
      frame.push_back({i, p});
      PredictionAgent a;
      a.id = i;
      a.position = p;
      agents.push_back(a);  // velocity (0, 0)
    }
    predictor.observe(t, frame);
    predictor.predict(agents);
  }
  const BlendWeights w = predictor.adapter().weights(2.0);
  EXPECT_NEAR(w[static_cast<std::size_t>(ForecastComponent::kLastStep)], 1.0, 1e-6);
  // The forecast is now exact, and the spread's scale has shrunk (every error inside the disc).
  PredictionAgent a;
  a.id = 3;
  a.position = {100.0, 9.0};
  const Prediction out = predictor.predict({a});
  EXPECT_NEAR(out.position(0, 11).x, 104.8, 1e-6);
  EXPECT_LT(predictor.adapter().spread_scale(2.0), 0.5);
  EXPECT_GT(predictor.adapter().samples(2.0), 20.0);
  // reset() forgets it.
  predictor.reset();
  EXPECT_EQ(predictor.adapter().weights(2.0)[0], 1.0);
  EXPECT_EQ(predictor.adapter().spread_scale(2.0), 1.0);
}

TEST(ForecastAdapter, OffKeepsTheRollOutAndThePriorSpread) {
  PredictionParams params;
  params.adapt = false;
  params.use_patterns = false;
  Predictor predictor(params);
  for (int k = 0; k < 50; ++k) {
    predictor.observe(0.4 * k, {{1, {0.4 * k, 0.0}}});
    PredictionAgent a;
    a.id = 1;
    a.position = {0.4 * k, 0.0};
    const Prediction out = predictor.predict({a});
    EXPECT_EQ(out.position(0, 11).x, 0.4 * k);  // velocity 0: it stays
  }
  EXPECT_EQ(predictor.adapter().live_forecasts(), 0u);
}

TEST(ForecastAdapter, BadParamsQuoteTheirValues) {
  PredictionParams p;
  p.coverage_target = 1.2;
  EXPECT_NE(
      testing::error_of([&] { validate(p); }).find("coverage_target must be in (0, 1), got 1.2"),
      std::string::npos);
  p = PredictionParams{};
  p.adapt_memory = -1;
  EXPECT_NE(
      testing::error_of([&] { validate(p); }).find("adapt_memory must be finite and > 0, got -1"),
      std::string::npos);
  p = PredictionParams{};
  p.adapt_min_samples = 0;
  EXPECT_THROW(Predictor{p}, invalid_argument);
}

}  // namespace
}  // namespace emonav
