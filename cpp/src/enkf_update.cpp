// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The estimator's update of one track: the perturbed-observation update with its own
// observation, then r from the observations of the neighbours whose forecasts used it (serial
// assimilation through an augmented state), then the EM re-estimation of the process noise Q.
#include "emonav/enkf.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "enkf_internal.hpp"

namespace emonav {

namespace {

// The mean of augmented position k over the m members.
Eigen::Vector2d augmented_mean(const std::vector<Eigen::Vector2d>& augmented, std::size_t k,
                               std::size_t m) {
  Eigen::Vector2d a = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < m; ++i) a += augmented[k * m + i];
  return Eigen::Vector2d(a / static_cast<double>(m));
}

}  // namespace

void EnkfEstimator::update_track(Track& track) {
  const std::size_t n = gather_observers(track);
  update_with_own_observation(track, n);
  update_radius_from_observers(track, n);
  State mean = State::Zero();
  for (const State& x : track.members) mean += x;
  mean /= static_cast<double>(track.members.size());
  track.mean = mean;
  ++track.updates;
  reestimate_noise(track);
  track.dt_last = track.dt;
}

// The nearest tracks whose forecasts used this track's members' radii, and their forecast
// positions (augmented state): updated with this track's own observation first, then with each
// one's observation in turn, so that no observation counts twice (serial assimilation). Returns
// how many (at most neighbor_observations).
std::size_t EnkfEstimator::gather_observers(Track& track) {
  const EnkfParams& p = params_;
  const std::size_t m = track.members.size();
  Scratch& s = *scratch_;
  s.observers.clear();
  const Vec2 at{track.mean[kPx], track.mean[kPy]};
  for (const Track* j : track.used_by)
    if (j->forecast.size() == m) s.observers.push_back({abs_sq(j->z - at), j});
  std::sort(s.observers.begin(), s.observers.end(),
            [](const auto& a, const auto& c) { return a.first < c.first; });
  const std::size_t n =
      std::min(s.observers.size(), static_cast<std::size_t>(std::max(0, p.neighbor_observations)));
  s.augmented.resize(n * m);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t i = 0; i < m; ++i) {
      const Vec2& f = s.observers[k].second->forecast[i];
      s.augmented[k * m + i] = {f.x, f.y};
    }
  s.gains.assign(n, Eigen::Matrix2d::Zero());  // whether or not the own update runs
  return n;
}

// Update with perturbed observations of the track's own position (and, through their covariance
// with it, the `n` observers' augmented positions).
void EnkfEstimator::update_with_own_observation(Track& track, std::size_t n) {
  const EnkfParams& p = params_;
  const Bounds b = widened(p);
  const std::size_t m = track.members.size();
  const Vec2 z = track.z;
  const Eigen::Vector2d zv(z.x, z.y);
  const double r2 = p.measurement_sigma * p.measurement_sigma;
  Scratch& s = *scratch_;
  State mean = State::Zero();
  for (const State& x : track.members) mean += x;
  mean /= static_cast<double>(m);
  Eigen::Matrix<double, 8, 2> pht = Eigen::Matrix<double, 8, 2>::Zero();
  for (const State& x : track.members) {
    const State d = x - mean;
    pht.col(0) += d * d[kPx];
    pht.col(1) += d * d[kPy];
  }
  pht /= static_cast<double>(m - 1);
  Eigen::Matrix2d S = pht.topRows<2>();
  S(0, 0) += r2;
  S(1, 1) += r2;
  const double det_s = S.determinant();
  if (!(det_s > 1e-18)) return;  // a collapsed ensemble with exact measurements: no information
  const Eigen::Matrix2d S_inv = S.inverse();
  const Eigen::Matrix<double, 8, 2> K = pht * S_inv;
  // The augmented positions' gains: their covariance with this track's forecast position.
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector2d a = augmented_mean(s.augmented, k, m);
    Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
    for (std::size_t i = 0; i < m; ++i)
      c += (s.augmented[k * m + i] - a) * (track.members[i].head<2>() - mean.head<2>()).transpose();
    s.gains[k] = c / static_cast<double>(m - 1) * S_inv;
  }
  const Eigen::Vector2d innovation = zv - mean.head<2>();
  track.nis.push_back(innovation.dot(S_inv * innovation));
  if (static_cast<int>(track.nis.size()) > p.em_window) track.nis.pop_front();
  for (std::size_t i = 0; i < m; ++i) {
    State& x = track.members[i];
    const Eigen::Vector2d noisy(zv.x() + p.measurement_sigma * track.rng.normal(),
                                zv.y() + p.measurement_sigma * track.rng.normal());
    const Eigen::Vector2d nu = noisy - x.head<2>();
    x += K * nu;
    clamp(x, b);
    for (std::size_t k = 0; k < n; ++k) s.augmented[k * m + i] += s.gains[k] * nu;
  }
}

// Then r from each of the `n` observers' observations against its forecast, through their
// covariance (its transition saw this track with each member's radius).
void EnkfEstimator::update_radius_from_observers(Track& track, std::size_t n) {
  const EnkfParams& p = params_;
  const Bounds b = widened(p);
  const std::size_t m = track.members.size();
  const double r2 = p.measurement_sigma * p.measurement_sigma;
  Scratch& s = *scratch_;
  for (std::size_t k = 0; k < n; ++k) {
    const Track& j = *s.observers[k].second;
    const Eigen::Vector2d yk = augmented_mean(s.augmented, k, m);
    double rbar = 0;
    for (const State& x : track.members) rbar += x[kRadius];
    rbar /= static_cast<double>(m);
    Eigen::Matrix2d Sj = Eigen::Matrix2d::Zero();
    Eigen::RowVector2d cr = Eigen::RowVector2d::Zero();
    for (std::size_t i = 0; i < m; ++i) {
      const Eigen::Vector2d dy = s.augmented[k * m + i] - yk;
      Sj += dy * dy.transpose();
      cr += (track.members[i][kRadius] - rbar) * dy.transpose();
    }
    Sj /= static_cast<double>(m - 1);
    cr /= static_cast<double>(m - 1);
    Sj(0, 0) += r2;
    Sj(1, 1) += r2;
    if (Sj.determinant() <= 1e-18) continue;
    const Eigen::Matrix2d Sj_inv = Sj.inverse();
    // The later neighbours' augmented positions: their covariance with this one's.
    for (std::size_t l = k + 1; l < n; ++l) {
      const Eigen::Vector2d a = augmented_mean(s.augmented, l, m);
      Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
      for (std::size_t i = 0; i < m; ++i)
        c += (s.augmented[l * m + i] - a) * (s.augmented[k * m + i] - yk).transpose();
      s.gains[l] = c / static_cast<double>(m - 1) * Sj_inv;
    }
    const Eigen::RowVector2d kr = p.neighbor_gain * cr * Sj_inv;
    for (std::size_t i = 0; i < m; ++i) {
      const Eigen::Vector2d noisy(j.z.x + p.measurement_sigma * track.rng.normal(),
                                  j.z.y + p.measurement_sigma * track.rng.normal());
      const Eigen::Vector2d nu = noisy - s.augmented[k * m + i];
      State& x = track.members[i];
      x[kRadius] += kr.dot(nu);
      clamp(x, b);
      for (std::size_t l = k + 1; l < n; ++l) s.augmented[l * m + i] += s.gains[l] * nu;
    }
  }
}

// EM: re-estimate Q from the window of residuals x̄_k − f(x̄_{k−1}) (same Δt only), with the
// floor; τ, r (and v_pref without em_pref) keep a fixed random walk of their floors.
void EnkfEstimator::reestimate_noise(Track& track) {
  const EnkfParams& p = params_;
  const double dt = track.dt;
  const State& mean = track.mean;
  if (track.has_propagated && std::fabs(dt - track.dt_last) < 1e-9) {
    track.residuals.push_back(mean - track.propagated);
    if (static_cast<int>(track.residuals.size()) > p.em_window) track.residuals.pop_front();
  }
  const State f = floor_std(p);
  if (track.residuals.size() >= 2) {
    Matrix8 q = Matrix8::Zero();
    for (const State& e : track.residuals) q += e * e.transpose();
    track.Q = q / static_cast<double>(track.residuals.size());
    track.Q.diagonal() += f.cwiseProduct(f);
  } else {
    track.Q = (2.0 * f).cwiseProduct(2.0 * f).asDiagonal();
  }
  for (int k = p.em_pref ? kTau : kPrefX; k < 8; ++k) {
    track.Q.row(k).setZero();
    track.Q.col(k).setZero();
    track.Q(k, k) = f[k] * f[k];
  }
}

}  // namespace emonav
