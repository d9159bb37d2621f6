// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Online adaptation of the predictor to its scene, from the scene's own past (issue #19,
/// docs/model/prediction.md "Online adaptation"). The Predictor records the forecasts it makes
/// (every component of each, and the spread it gave); when later frames arrive, the adapter
/// compares each recorded forecast with where the people really were, by lead time, and keeps:
///
/// - per lead-time bin, the Gram matrix G_jk = Σ λ^age (p_j − z)·(p_k − z) of the components'
///   residuals (p_j component j's forecast, z the observed position), from which the blend
///   weights w = argmin wᵀGw over the simplex (w ≥ 0, Σw = 1: the mean squared error of the
///   blended forecast) are solved exactly by enumerating the supports;
/// - per lead-time bin, a histogram of log₂(|e| / σ) (e the blended forecast's error, σ the
///   uncalibrated spread it carried), whose `coverage_target` quantile q gives the spread's
///   scale q / 2: the disc of radius 2 · scale · σ then holds that fraction of the recent errors.
///
/// Everything decays with the age of the frame that scored it: λ = exp(−Δt / adapt_memory).
/// A bin is used once its effective sample count reaches adapt_min_samples; before that (and
/// beyond the last ready bin, the highest ready bin below) the prior holds: the roll-out alone,
/// scale 1. Only the past: a forecast made at t₀ is scored by frames after t₀, and the weights
/// used at t₀ come from forecasts scored by frames up to t₀.

#include <array>
#include <cstddef>
#include <deque>
#include <utility>
#include <vector>

#include "emonav/enkf.hpp"
#include "emonav/vec2.hpp"

namespace emonav {

struct PredictionParams;

/// The forecast components the adapter blends, in this order.
enum class ForecastComponent : std::size_t {
  kRollout = 0,      ///< the ORCA roll-out steered by the heading field
  kFreeRollout = 1,  ///< the same roll-out without ORCA's reactions (field only)
  kVelocity = 2,     ///< constant velocity at the agent's given velocity
  kLastStep = 3,     ///< constant velocity at the track's last observed step
  kStationary = 4,   ///< standing still (with the others, it shrinks the speed by lead time)
};
constexpr std::size_t kForecastComponents = 5;

/// Blend weights of the components at one lead time (sum 1, each in [0, 1]).
using BlendWeights = std::array<double, kForecastComponents>;

class ForecastAdapter {
 public:
  explicit ForecastAdapter(const PredictionParams& params);

  /// Records a forecast made at `t0` of ids.size() agents × steps at step dt: components
  /// (kForecastComponents × ids.size() × steps, component-major), the blended output and its
  /// uncalibrated spread sigma (ids.size() × steps each).
  void record(double t0, double dt, std::size_t steps, const std::vector<long>& ids,
              const std::vector<Vec2>& components, const std::vector<Vec2>& output,
              const std::vector<double>& sigma);

  /// Scores the recorded forecasts due at `time` against the frame and drops those past their
  /// horizon; then re-solves the weights and scales of the bins it touched.
  void score(double time, const std::vector<Observation>& frame);

  /// The blend weights at lead time `lead` [s] (the prior where no bin is ready).
  BlendWeights weights(double lead) const;
  /// The spread's scale at lead time `lead` [s] (1 where no bin is ready).
  double spread_scale(double lead) const;
  /// Effective number of scored positions at lead time `lead` (decayed).
  double samples(double lead) const;
  /// Time of the last recorded forecast's start; false in `has` when none.
  double last_record(bool& has) const {
    has = has_record_;
    return last_record_;
  }
  /// Recorded forecasts not yet past their horizon.
  std::size_t live_forecasts() const { return live_.size(); }

  void reset();

  /// argmin wᵀGw over the simplex for a symmetric positive semi-definite G (exact, by supports).
  static BlendWeights solve_simplex(
      const std::array<double, kForecastComponents * kForecastComponents>& gram);
  /// The q-quantile of a histogram of log₂ ratios (bins of kHistogramStep from kHistogramMin).
  static double histogram_quantile(const std::vector<double>& histogram, double q);

  static constexpr double kHistogramMin = -6.0;    // log₂ ratio of the first bin's lower edge
  static constexpr double kHistogramStep = 0.125;  // bin width in log₂ ratio
  static constexpr std::size_t kHistogramBins = 96;

 private:
  struct Forecast {
    double t0 = 0;
    double dt = 0;
    std::size_t steps = 0;
    std::vector<std::pair<long, std::size_t>> rows;  // (id, row), sorted by id
    std::vector<Vec2> components;
    std::vector<Vec2> output;
    std::vector<double> sigma;
  };
  struct LeadBin {
    std::array<double, kForecastComponents * kForecastComponents> gram{};
    std::vector<double> histogram = std::vector<double>(kHistogramBins, 0.0);
    double count = 0;
    bool touched = false;
    BlendWeights weights{1.0, 0.0, 0.0, 0.0, 0.0};
    double scale = 1.0;
  };
  std::size_t bin_of(double lead) const;
  const LeadBin* ready_bin(double lead) const;
  void decay(double time);
  void score_forecast(const Forecast& f, std::size_t k, const std::vector<Observation>& frame);

  double memory_;
  double min_samples_;
  double bin_width_;
  double coverage_target_;
  std::deque<Forecast> live_;
  std::vector<Forecast> spare_;
  std::vector<LeadBin> bins_;
  double last_score_ = 0;
  bool has_score_ = false;
  double last_record_ = 0;
  bool has_record_ = false;
};

}  // namespace emonav
