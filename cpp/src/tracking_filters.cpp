// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The tracker's two Kalman filters (tracking.hpp): the image box's, after ByteTrack's, and the
// ground position's.
#include <cmath>

#include "emonav/tracking.hpp"
#include "tracking_internal.hpp"

namespace emonav {

using namespace tracking;  // the filter states' Eigen views

namespace {

Vec4 measurement_of(const Detection& d) { return {d.x + d.w / 2, d.y + d.h / 2, d.w / d.h, d.h}; }

}  // namespace

// ---- the box filter (ByteTrack's KalmanFilter, velocities per second) -------------------------

BoxFilter::BoxFilter(const Detection& first, const TrackerParams& params)
    : wp_(params.std_weight_position),
      wv_(params.std_weight_velocity),
      t_ref_(params.noise_frame_interval) {
  const Vec4 z = measurement_of(first);
  Eigen::Map<Vec8> m(mean_.data());
  m << z, Vec4::Zero();
  const double h = z[3], sp = 2 * wp_ * h, sv = 10 * wv_ * h / t_ref_;
  Vec8 sd;
  sd << sp, sp, 1e-2, sp, sv, sv, 1e-5 / t_ref_, sv;
  Eigen::Map<Mat8>(cov_.data()) = sd.array().square().matrix().asDiagonal();
}

void BoxFilter::predict(double dt, bool freeze_height) {
  Eigen::Map<Vec8> m(mean_.data());
  Eigen::Map<Mat8> P(cov_.data());
  if (freeze_height) m[7] = 0;
  const double h = m[3], sp = wp_ * h, sv = wv_ * h / t_ref_, k = dt / t_ref_;
  Vec8 sd;
  sd << sp, sp, 1e-2, sp, sv, sv, 1e-5 / t_ref_, sv;
  // F = [I, dt I; 0, I] blockwise: P₁₁ += dt (P₁₂ + P₂₁) + dt² P₂₂, P₁₂ += dt P₂₂, P₂₁ += dt P₂₂.
  m.head<4>() += dt * m.tail<4>();
  const Mat4 P22 = P.bottomRightCorner<4, 4>();
  P.topLeftCorner<4, 4>() +=
      dt * (P.topRightCorner<4, 4>() + P.bottomLeftCorner<4, 4>()) + dt * dt * P22;
  P.topRightCorner<4, 4>() += dt * P22;
  P.bottomLeftCorner<4, 4>() += dt * P22;
  P.diagonal() += k * sd.array().square().matrix();
}

void BoxFilter::update(const Detection& d) {
  Eigen::Map<Vec8> m(mean_.data());
  Eigen::Map<Mat8> P(cov_.data());
  const double h = m[3], sp = wp_ * h;
  Vec4 r;
  r << sp * sp, sp * sp, 1e-2, sp * sp;
  // H = [I 0]: S = P₁₁ + R, K = P[:, :4] S⁻¹.
  const Mat4 S = P.topLeftCorner<4, 4>() + Mat4(r.asDiagonal());
  const Eigen::LLT<Mat4> llt(S);
  const Mat48 PHt_T = P.topRows<4>();  // (P Hᵀ)ᵀ = H P, P symmetric
  const Eigen::Matrix<double, 8, 4> K = llt.solve(PHt_T).transpose();
  m += K * (measurement_of(d) - m.head<4>());
  P -= K * S * K.transpose();
}

double BoxFilter::mahalanobis_sq(const Detection& d) const {
  const Eigen::Map<const Vec8> m(mean_.data());
  const Eigen::Map<const Mat8> P(cov_.data());
  const double sp = wp_ * m[3];
  Vec4 r;
  r << sp * sp, sp * sp, 1e-2, sp * sp;
  const Mat4 S = P.topLeftCorner<4, 4>() + Mat4(r.asDiagonal());
  const Vec4 y = measurement_of(d) - m.head<4>();
  return y.dot(S.llt().solve(y));
}

Detection BoxFilter::box() const {
  const double h = mean_[3], w = mean_[2] * h;
  return {mean_[0] - w / 2, mean_[1] - h / 2, w, h, 0.0};
}

// ---- the ground filter
// ---------------------------------------------------------------------------

GroundFilter::GroundFilter(const Vec2& z, const std::array<double, 4>& R, double q,
                           double init_speed_sigma)
    : last_z_(z), last_R_(R), q_(q) {
  mean_ = {z.x, z.y, 0, 0};
  Eigen::Map<Mat4> P(cov_.data());
  P.setZero();
  P.topLeftCorner<2, 2>() = Eigen::Map<const Mat2>(R.data());
  P.bottomRightCorner<2, 2>() = Mat2::Identity() * init_speed_sigma * init_speed_sigma;
}

void GroundFilter::predict(double dt) {
  Eigen::Map<Vec4> m(mean_.data());
  Eigen::Map<Mat4> P(cov_.data());
  Mat4 F = Mat4::Identity();
  F(0, 2) = F(1, 3) = dt;
  m = F * m;
  P = F * P * F.transpose();
  // Continuous white acceleration (Bar-Shalom et al. 2001, §6.2.2), per axis.
  const double q11 = q_ * dt * dt * dt / 3, q12 = q_ * dt * dt / 2, q22 = q_ * dt;
  for (int a = 0; a < 2; ++a) {
    P(a, a) += q11;
    P(a, a + 2) += q12;
    P(a + 2, a) += q12;
    P(a + 2, a + 2) += q22;
  }
}

double GroundFilter::mahalanobis_sq(const Vec2& z, const std::array<double, 4>& R) const {
  const Eigen::Map<const Mat4> P(cov_.data());
  const Mat2 S = P.topLeftCorner<2, 2>() + Eigen::Map<const Mat2>(R.data());
  const Eigen::Vector2d y(z.x - mean_[0], z.y - mean_[1]);
  return y.dot(S.llt().solve(y));
}

void GroundFilter::update(const Vec2& z, const std::array<double, 4>& R, double dt_since_last) {
  Eigen::Map<Vec4> m(mean_.data());
  Eigen::Map<Mat4> P(cov_.data());
  const Eigen::Map<const Mat2> Rm(R.data());
  if (measurements_ == 1 && dt_since_last > 0) {
    // Two-point start: position z, velocity (z − z₁)/dt, with the covariance of that difference.
    const Mat2 R1 = Eigen::Map<const Mat2>(last_R_.data());
    m << z.x, z.y, (z.x - last_z_.x) / dt_since_last, (z.y - last_z_.y) / dt_since_last;
    P.topLeftCorner<2, 2>() = Rm;
    P.topRightCorner<2, 2>() = Rm / dt_since_last;
    P.bottomLeftCorner<2, 2>() = Rm / dt_since_last;
    P.bottomRightCorner<2, 2>() = (R1 + Rm) / (dt_since_last * dt_since_last);
  } else {
    const Mat2 S = P.topLeftCorner<2, 2>() + Rm;
    const Eigen::Matrix<double, 4, 2> K = P.leftCols<2>() * S.inverse();
    m += K * (Eigen::Vector2d(z.x, z.y) - m.head<2>());
    P -= K * S * K.transpose();
  }
  last_z_ = z;
  last_R_ = R;
  ++measurements_;
}

}  // namespace emonav
