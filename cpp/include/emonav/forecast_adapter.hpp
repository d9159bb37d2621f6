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
/// - per lead-time bin, the log of the spread's scale c, tracked as adaptive conformal inference
///   does (Gibbs & Candès, NeurIPS 2021): each scored position moves it by
///   η · (1[|e| > 2 · c · σ] − (1 − coverage_target)), η = calibration_rate, e the blended
///   forecast's error and σ its uncalibrated spread; the long-run fraction of errors inside the
///   disc of radius 2 · c · σ then follows coverage_target even where the errors' scale drifts.
///
/// - per track, its surprise: an exponential mean (weight ½ per scored frame) of ρ² = (|e| / σ)²
///   at the shortest lead, against the same mean over everyone (weight 1 % per position); the
///   track's spread is multiplied by g = sqrt(its surprise / everyone's), clamped to
///   [1 / agent_spread_max, agent_spread_max] (1 for a track not yet scored): someone who has
///   just surprised the predictor gets a wider disc at once, without waiting for the lead-time
///   bins to catch up.
///
/// The Gram matrices decay with the age of the frame that scored them: λ = exp(−Δt /
/// adapt_memory). A bin's weights are used once its effective sample count reaches
/// adapt_min_samples, its scale once it has scored anything; before that (and beyond the last
/// such bin, the highest one below) the prior holds: the roll-out alone, scale 1. Only the past: a
/// forecast made at t₀ is scored by frames after t₀, and the weights used at t₀ come from forecasts
/// scored by frames up to t₀.

#include <array>
#include <cstddef>
#include <deque>
#include <unordered_map>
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
  /// a priori spread sigma (ids.size() × steps each), and each agent's factor g (ids.size()).
  void record(double t0, double dt, std::size_t steps, const std::vector<long>& ids,
              const std::vector<Vec2>& components, const std::vector<Vec2>& output,
              const std::vector<double>& sigma, const std::vector<double>& factors);

  /// The spread factor g of track `id` from its recent surprise (1 when unknown).
  double agent_factor(long id) const;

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

 private:
  struct Forecast {
    double t0 = 0;
    double dt = 0;
    std::size_t steps = 0;
    std::vector<std::pair<long, std::size_t>> rows;  // (id, row), sorted by id
    std::vector<Vec2> components;
    std::vector<Vec2> output;
    std::vector<double> sigma;
    std::vector<double> factors;
  };
  struct Surprise {
    double mean_sq = 0;  // exponential mean of ρ²
    double time = 0;     // when last scored
  };
  struct LeadBin {
    std::array<double, kForecastComponents * kForecastComponents> gram{};
    double count = 0;
    bool touched = false;
    BlendWeights weights{1.0, 0.0, 0.0, 0.0, 0.0};
    double log_scale = 0.0;
    bool scored = false;
  };
  std::size_t bin_of(double lead) const;
  const LeadBin* ready_bin(double lead, bool for_weights) const;
  void decay(double time);
  void score_forecast(const Forecast& f, std::size_t k, const std::vector<Observation>& frame);

  double memory_;
  double min_samples_;
  double bin_width_;
  double coverage_target_;
  double calibration_rate_;
  double agent_spread_max_;
  std::unordered_map<long, Surprise> surprise_;
  double surprise_mean_ = 0;  // everyone's exponential mean of ρ²
  std::deque<Forecast> live_;
  std::vector<Forecast> spare_;
  std::vector<LeadBin> bins_;
  double last_score_ = 0;
  double time_ = 0;  // the frame being scored
  bool has_score_ = false;
  double last_record_ = 0;
  bool has_record_ = false;
};

}  // namespace emonav
