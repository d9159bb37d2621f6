// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/forecast_adapter.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

#include "emonav/prediction.hpp"

namespace emonav {

namespace {

constexpr std::size_t kJ = kForecastComponents;
using Gram = std::array<double, kJ * kJ>;

// Solves A x = 1 for the m×m principal sub-matrix of `g` on `idx` (Gaussian elimination with
// partial pivoting); false when singular.
bool solve_ones(const Gram& g, const std::size_t* idx, std::size_t m, double* x) {
  double a[kJ][kJ + 1];
  for (std::size_t r = 0; r < m; ++r) {
    for (std::size_t c = 0; c < m; ++c) a[r][c] = g[idx[r] * kJ + idx[c]];
    a[r][m] = 1.0;
  }
  for (std::size_t c = 0; c < m; ++c) {
    std::size_t p = c;
    for (std::size_t r = c + 1; r < m; ++r)
      if (std::abs(a[r][c]) > std::abs(a[p][c])) p = r;
    if (!(std::abs(a[p][c]) > 1e-300)) return false;
    for (std::size_t k = 0; k <= m; ++k) std::swap(a[c][k], a[p][k]);
    for (std::size_t r = 0; r < m; ++r) {
      if (r == c) continue;
      const double f = a[r][c] / a[c][c];
      for (std::size_t k = c; k <= m; ++k) a[r][k] -= f * a[c][k];
    }
  }
  for (std::size_t r = 0; r < m; ++r) x[r] = a[r][m] / a[r][r];
  return true;
}

double quadratic(const Gram& g, const BlendWeights& w) {
  double s = 0;
  for (std::size_t i = 0; i < kJ; ++i)
    for (std::size_t j = 0; j < kJ; ++j) s += w[i] * g[i * kJ + j] * w[j];
  return s;
}

}  // namespace

ForecastAdapter::ForecastAdapter(const PredictionParams& params)
    : memory_(params.adapt_memory),
      min_samples_(static_cast<double>(params.adapt_min_samples)),
      bin_width_(params.adapt_lead_bin),
      coverage_target_(params.coverage_target),
      calibration_rate_(params.calibration_rate),
      agent_spread_max_(params.agent_spread_max) {}

double ForecastAdapter::agent_factor(long id) const {
  const auto it = surprise_.find(id);
  if (it == surprise_.end() || !(surprise_mean_ > 0.0)) return 1.0;
  const double g = std::sqrt(it->second.mean_sq / surprise_mean_);
  return std::clamp(g, 1.0 / agent_spread_max_, agent_spread_max_);
}

BlendWeights ForecastAdapter::solve_simplex(const Gram& gram) {
  // A small ridge keeps every support's system regular; its scale follows G's.
  Gram g = gram;
  double trace = 0;
  for (std::size_t i = 0; i < kJ; ++i) trace += g[i * kJ + i];
  const double ridge = 1e-9 * (trace / static_cast<double>(kJ)) + 1e-300;
  for (std::size_t i = 0; i < kJ; ++i) g[i * kJ + i] += ridge;
  // On a support S the minimiser of wᵀGw with Σw = 1 is G_S⁻¹1 / 1ᵀG_S⁻¹1; the best feasible
  // (all ≥ 0) support is the simplex's minimiser, since the problem is convex.
  BlendWeights best{1.0, 0.0, 0.0, 0.0, 0.0};
  double best_cost = std::numeric_limits<double>::infinity();
  for (unsigned mask = 1; mask < (1u << kJ); ++mask) {
    std::size_t idx[kJ];
    std::size_t m = 0;
    for (std::size_t i = 0; i < kJ; ++i)
      if (mask & (1u << i)) idx[m++] = i;
    double x[kJ];
    if (!solve_ones(g, idx, m, x)) continue;
    double sum = 0;
    for (std::size_t r = 0; r < m; ++r) sum += x[r];
    if (!(sum > 0.0)) continue;
    BlendWeights w{};
    bool feasible = true;
    for (std::size_t r = 0; r < m; ++r) {
      w[idx[r]] = x[r] / sum;
      feasible = feasible && w[idx[r]] >= -1e-12;
    }
    if (!feasible) continue;
    for (double& v : w) v = std::max(v, 0.0);
    const double cost = quadratic(g, w);
    if (cost < best_cost) {
      best_cost = cost;
      best = w;
    }
  }
  return best;
}

std::size_t ForecastAdapter::bin_of(double lead) const {
  const double b = std::ceil(lead / bin_width_ - 1e-9) - 1.0;
  return b <= 0.0 ? 0 : static_cast<std::size_t>(b);
}

const ForecastAdapter::LeadBin* ForecastAdapter::ready_bin(double lead, bool for_weights) const {
  if (bins_.empty()) return nullptr;
  std::size_t b = std::min(bin_of(lead), bins_.size() - 1);
  for (;; --b) {
    if (for_weights ? bins_[b].count >= min_samples_ : bins_[b].scored) return &bins_[b];
    if (b == 0) return nullptr;
  }
}

BlendWeights ForecastAdapter::weights(double lead) const {
  const LeadBin* bin = ready_bin(lead, true);
  return bin != nullptr ? bin->weights : BlendWeights{1.0, 0.0, 0.0, 0.0, 0.0};
}

double ForecastAdapter::spread_scale(double lead) const {
  const LeadBin* bin = ready_bin(lead, false);
  return bin != nullptr ? std::exp(bin->log_scale) : 1.0;
}

double ForecastAdapter::samples(double lead) const {
  const std::size_t b = bin_of(lead);
  return b < bins_.size() ? bins_[b].count : 0.0;
}

void ForecastAdapter::record(double t0, double dt, std::size_t steps, const std::vector<long>& ids,
                             const std::vector<Vec2>& components, const std::vector<Vec2>& output,
                             const std::vector<double>& sigma, const std::vector<double>& factors) {
  Forecast f;
  if (!spare_.empty()) {
    f = std::move(spare_.back());
    spare_.pop_back();
  }
  f.t0 = t0;
  f.dt = dt;
  f.steps = steps;
  f.rows.clear();
  for (std::size_t i = 0; i < ids.size(); ++i) f.rows.emplace_back(ids[i], i);
  std::sort(f.rows.begin(), f.rows.end());
  f.components.assign(components.begin(), components.end());
  f.output.assign(output.begin(), output.end());
  f.sigma.assign(sigma.begin(), sigma.end());
  f.factors.assign(factors.begin(), factors.end());
  live_.push_back(std::move(f));
  last_record_ = t0;
  has_record_ = true;
}

void ForecastAdapter::decay(double time) {
  if (has_score_ && time > last_score_) {
    const double lambda = std::exp(-(time - last_score_) / memory_);
    for (LeadBin& bin : bins_) {
      for (double& g : bin.gram) g *= lambda;
      bin.count *= lambda;
    }
  }
  last_score_ = time;
  has_score_ = true;
}

void ForecastAdapter::score_forecast(const Forecast& f, std::size_t k,
                                     const std::vector<Observation>& frame) {
  const std::size_t n = f.rows.size();
  const std::size_t b = bin_of(f.dt * static_cast<double>(k + 1));
  if (bins_.size() <= b) bins_.resize(b + 1);
  LeadBin& bin = bins_[b];
  for (const Observation& o : frame) {
    const auto it =
        std::lower_bound(f.rows.begin(), f.rows.end(), std::make_pair(o.id, std::size_t{0}));
    if (it == f.rows.end() || it->first != o.id) continue;
    const std::size_t e = it->second * f.steps + k;
    Vec2 r[kJ];
    for (std::size_t j = 0; j < kJ; ++j) r[j] = f.components[j * n * f.steps + e] - o.position;
    for (std::size_t i = 0; i < kJ; ++i)
      for (std::size_t j = 0; j < kJ; ++j) bin.gram[i * kJ + j] += dot(r[i], r[j]);
    // Adaptive conformal step on the log-scale (see the header).
    const double err = norm(f.output[e] - o.position);
    const double sigma = f.factors[it->second] * f.sigma[e];
    const bool miss = err > 2.0 * std::exp(bin.log_scale) * sigma;
    bin.log_scale += calibration_rate_ * ((miss ? 1.0 : 0.0) - (1.0 - coverage_target_));
    bin.scored = true;
    if (k == 0 && f.sigma[e] > 0.0) {  // the track's surprise (see the header)
      const double rho_sq = (err / f.sigma[e]) * (err / f.sigma[e]);
      const auto [sp, fresh] = surprise_.try_emplace(o.id, Surprise{rho_sq, time_});
      if (!fresh) sp->second = {0.5 * (sp->second.mean_sq + rho_sq), time_};
      surprise_mean_ = surprise_mean_ > 0.0 ? 0.99 * surprise_mean_ + 0.01 * rho_sq : rho_sq;
    }
    bin.count += 1.0;
    bin.touched = true;
  }
}

void ForecastAdapter::score(double time, const std::vector<Observation>& frame) {
  decay(time);
  time_ = time;
  for (const Forecast& f : live_) {
    const double lead = time - f.t0;
    if (!(lead > 0.0)) continue;
    const double kf = std::round(lead / f.dt);
    if (kf < 1.0 || kf > static_cast<double>(f.steps)) continue;
    if (std::abs(lead - kf * f.dt) > 0.25 * f.dt) continue;  // between two predicted steps
    score_forecast(f, static_cast<std::size_t>(kf) - 1, frame);
  }
  while (!live_.empty() &&
         time - live_.front().t0 >=
             live_.front().dt * (static_cast<double>(live_.front().steps) + 0.5)) {
    spare_.push_back(std::move(live_.front()));
    live_.pop_front();
  }
  for (auto it = surprise_.begin(); it != surprise_.end();)  // tracks long gone
    it = time - it->second.time > memory_ ? surprise_.erase(it) : std::next(it);
  for (LeadBin& bin : bins_) {
    if (!bin.touched) continue;
    bin.touched = false;
    bin.weights = solve_simplex(bin.gram);
  }
}

void ForecastAdapter::reset() {
  while (!live_.empty()) {
    spare_.push_back(std::move(live_.front()));
    live_.pop_front();
  }
  bins_.clear();
  surprise_.clear();
  surprise_mean_ = 0;
  has_score_ = false;
  has_record_ = false;
  last_score_ = last_record_ = 0;
}

}  // namespace emonav
