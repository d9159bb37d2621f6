// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The image → ground homography and its fit to point pairs (calibrate). Saving and loading a
// calibration: camera_io.cpp.
#include "emonav/camera.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <opencv2/calib3d.hpp>
#include <sstream>

#include "emonav/error.hpp"

namespace emonav {

namespace {

// [x, y] / w of H · [p, 1]; throws when w vanishes (the point maps to infinity).
Vec2 apply(const std::array<double, 9>& h, const Vec2& p, const char* what) {
  const double x = h[0] * p.x + h[1] * p.y + h[2];
  const double y = h[3] * p.x + h[4] * p.y + h[5];
  const double w = h[6] * p.x + h[7] * p.y + h[8];
  EMONAV_CHECK(std::abs(w) > 1e-12 * std::max({std::abs(x), std::abs(y), 1.0}),
               what << " (" << p.x << ", " << p.y << ") maps to infinity (on the horizon line)");
  return {x / w, y / w};
}

double det3(const std::array<double, 9>& h) {
  return h[0] * (h[4] * h[8] - h[5] * h[7]) - h[1] * (h[3] * h[8] - h[5] * h[6]) +
         h[2] * (h[3] * h[7] - h[4] * h[6]);
}

std::string matrix_text(const std::array<double, 9>& h) {
  std::ostringstream os;
  os << std::setprecision(17) << '[';
  for (int r = 0; r < 3; ++r) {
    os << (r ? ", [" : "[");
    for (int c = 0; c < 3; ++c) os << (c ? ", " : "") << h[3 * r + c];
    os << ']';
  }
  os << ']';
  return os.str();
}

// Smallest over largest eigenvalue of the points' scatter matrix: 0 for collinear (or
// coincident) points, 1 for an isotropic spread.
double spread_ratio(const std::vector<Vec2>& pts) {
  Vec2 mean;
  for (const Vec2& p : pts) mean += p;
  mean = mean / static_cast<double>(pts.size());
  double sxx = 0, sxy = 0, syy = 0;
  for (const Vec2& p : pts) {
    const Vec2 d = p - mean;
    sxx += d.x * d.x;
    sxy += d.x * d.y;
    syy += d.y * d.y;
  }
  const double tr = sxx + syy, disc = std::sqrt((sxx - syy) * (sxx - syy) + 4 * sxy * sxy);
  const double hi = 0.5 * (tr + disc), lo = 0.5 * (tr - disc);
  return hi > 0 ? std::max(lo, 0.0) / hi : 0.0;
}

// Hartley normalisation: x' = s (x − c) with the centroid c and mean distance √2 afterwards.
Eigen::Matrix3d normaliser(const std::vector<Vec2>& pts, const std::vector<unsigned char>& keep) {
  Vec2 c;
  double n = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (keep[i]) {
      c += pts[i];
      ++n;
    }
  c = c / n;
  double spread = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (keep[i]) spread += norm(pts[i] - c);
  const double s = std::sqrt(2.0) * n / spread;
  Eigen::Matrix3d T;
  T << s, 0, -s * c.x, 0, s, -s * c.y, 0, 0, 1;
  return T;
}

// Gauss–Newton on the ground-plane error of the kept pairs, in double precision and normalised
// coordinates, from cv::findHomography's estimate (which fits in float32: ~1e-7 relative).
// Returns h, refined where that lowers the summed squared error.
std::array<double, 9> refine(const std::array<double, 9>& h, const std::vector<Vec2>& px,
                             const std::vector<Vec2>& g, const std::vector<unsigned char>& keep) {
  const Eigen::Matrix3d Ti = normaliser(px, keep), Tg = normaliser(g, keep);
  const Eigen::Matrix3d H0 =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(h.data());
  Eigen::Matrix3d Hn = Tg * H0 * Ti.inverse();
  if (std::abs(Hn(2, 2)) < 1e-8 * Hn.norm()) return h;  // keep h22 = 1 as the gauge
  Hn /= Hn(2, 2);
  std::vector<Eigen::Vector2d> a, b;
  for (std::size_t i = 0; i < px.size(); ++i)
    if (keep[i]) {
      a.push_back((Ti * Eigen::Vector3d(px[i].x, px[i].y, 1)).head<2>());
      b.push_back((Tg * Eigen::Vector3d(g[i].x, g[i].y, 1)).head<2>());
    }
  const auto n = static_cast<Eigen::Index>(a.size());
  const auto residuals = [&](const Eigen::Matrix3d& H, Eigen::VectorXd& r) {
    r.resize(2 * n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector3d q = H * Eigen::Vector3d(a[i].x(), a[i].y(), 1);
      if (!(std::abs(q.z()) > 1e-12)) return false;
      r.segment<2>(2 * i) = q.head<2>() / q.z() - b[i];
    }
    return true;
  };
  Eigen::VectorXd r, r_new;
  if (!residuals(Hn, r)) return h;
  double cost = r.squaredNorm();
  Eigen::MatrixXd J(2 * n, 8);
  bool improved = false;
  for (int it = 0; it < 10 && cost > 0; ++it) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const double u = a[i].x(), v = a[i].y();
      const Eigen::Vector3d q = Hn * Eigen::Vector3d(u, v, 1);
      const double w = q.z(), gx = q.x() / w, gy = q.y() / w;
      J.row(2 * i) << u / w, v / w, 1 / w, 0, 0, 0, -gx * u / w, -gx * v / w;
      J.row(2 * i + 1) << 0, 0, 0, u / w, v / w, 1 / w, -gy * u / w, -gy * v / w;
    }
    const Eigen::VectorXd delta = J.colPivHouseholderQr().solve(-r);
    Eigen::Matrix3d candidate = Hn;
    for (int k = 0; k < 8; ++k) candidate(k / 3, k % 3) += delta[k];
    if (!residuals(candidate, r_new) || !(r_new.squaredNorm() < cost)) break;
    Hn = candidate;
    r = r_new;
    cost = r.squaredNorm();
    improved = true;
  }
  if (!improved) return h;
  Eigen::Matrix3d H = Tg.inverse() * Hn * Ti;
  H /= std::abs(H(2, 2)) > 1e-12 * H.norm() ? H(2, 2) : H.norm();
  std::array<double, 9> out{};
  for (int k = 0; k < 9; ++k) out[k] = H(k / 3, k % 3);
  return out;
}

}  // namespace

// ---- Homography
// ----------------------------------------------------------------------------------

Homography::Homography() : H_GI_{1, 0, 0, 0, 1, 0, 0, 0, 1}, H_IG_{1, 0, 0, 0, 1, 0, 0, 0, 1} {}

Homography::Homography(const std::array<double, 9>& H_GI) : H_GI_(H_GI) {
  double norm_sq = 0;
  for (double v : H_GI) {
    EMONAV_CHECK(std::isfinite(v), "homography is not finite: " << matrix_text(H_GI));
    norm_sq += v * v;
  }
  const double d = det3(H_GI);
  EMONAV_CHECK(norm_sq > 0 && std::abs(d) > 1e-12 * norm_sq * std::sqrt(norm_sq),
               "homography is singular (det " << d << "): " << matrix_text(H_GI));
  const auto& h = H_GI;
  H_IG_ = {(h[4] * h[8] - h[5] * h[7]) / d, (h[2] * h[7] - h[1] * h[8]) / d,
           (h[1] * h[5] - h[2] * h[4]) / d, (h[5] * h[6] - h[3] * h[8]) / d,
           (h[0] * h[8] - h[2] * h[6]) / d, (h[2] * h[3] - h[0] * h[5]) / d,
           (h[3] * h[7] - h[4] * h[6]) / d, (h[1] * h[6] - h[0] * h[7]) / d,
           (h[0] * h[4] - h[1] * h[3]) / d};
}

Vec2 Homography::to_ground(const Vec2& px) const { return apply(H_GI_, px, "pixel"); }

Vec2 Homography::to_image(const Vec2& p_W) const { return apply(H_IG_, p_W, "ground point"); }

std::array<double, 4> Homography::jacobian(const Vec2& px) const {
  const auto& h = H_GI_;
  const Vec2 g = to_ground(px);
  const double w = h[6] * px.x + h[7] * px.y + h[8];
  // ∂(a/w)/∂u = (h0 − (a/w) h6) / w, and likewise for the other entries.
  return {(h[0] - g.x * h[6]) / w, (h[1] - g.x * h[7]) / w, (h[3] - g.y * h[6]) / w,
          (h[4] - g.y * h[7]) / w};
}

Homography Homography::inverse() const { return Homography(H_IG_); }

// ---- calibration
// ---------------------------------------------------------------------------------

void CalibrationParams::validate() const {
  EMONAV_CHECK(method == CalibrationMethod::least_squares || method == CalibrationMethod::ransac,
               "method must be least_squares or ransac, got " << static_cast<int>(method));
  check_positive(ransac_threshold_m, "ransac_threshold_m");
  EMONAV_CHECK(ransac_iterations >= 1, "ransac_iterations must be >= 1, got " << ransac_iterations);
  EMONAV_CHECK(ransac_confidence > 0 && ransac_confidence < 1,
               "ransac_confidence must be in (0, 1), got " << ransac_confidence);
}

CalibrationResult calibrate(const std::vector<Vec2>& image_px, const std::vector<Vec2>& ground_m,
                            const CalibrationParams& params) {
  params.validate();
  const std::size_t n = image_px.size();
  EMONAV_CHECK(ground_m.size() == n,
               "calibrate: " << n << " image points but " << ground_m.size() << " ground points");
  EMONAV_CHECK(n >= 4, "calibrate: a homography needs at least 4 point pairs, got " << n);
  for (std::size_t i = 0; i < n; ++i) {
    EMONAV_CHECK(is_finite(image_px[i]), "calibrate: image_px[" << i << "] is not finite: ("
                                                                << image_px[i].x << ", "
                                                                << image_px[i].y << ")");
    EMONAV_CHECK(is_finite(ground_m[i]), "calibrate: ground_m[" << i << "] is not finite: ("
                                                                << ground_m[i].x << ", "
                                                                << ground_m[i].y << ")");
  }
  EMONAV_CHECK(spread_ratio(image_px) > 1e-12,
               "calibrate: the image points are degenerate (all on one line, or repeated)");
  EMONAV_CHECK(spread_ratio(ground_m) > 1e-12,
               "calibrate: the ground points are degenerate (all on one line, or repeated)");

  std::vector<cv::Point2d> src(n), dst(n);
  for (std::size_t i = 0; i < n; ++i) {
    src[i] = {image_px[i].x, image_px[i].y};
    dst[i] = {ground_m[i].x, ground_m[i].y};
  }
  std::vector<unsigned char> mask;
  cv::Mat H;
  if (params.method == CalibrationMethod::ransac)
    H = cv::findHomography(src, dst, cv::RANSAC, params.ransac_threshold_m, mask,
                           params.ransac_iterations, params.ransac_confidence);
  else
    H = cv::findHomography(src, dst, 0, 3, mask);
  EMONAV_CHECK(!H.empty(), "calibrate: cv::findHomography found no homography for these "
                               << n << " points (degenerate: three or more on one line?)");
  std::array<double, 9> h{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) h[3 * r + c] = H.at<double>(r, c);
  if (params.method == CalibrationMethod::least_squares || mask.size() != n) mask.assign(n, 1);
  h = refine(h, image_px, ground_m, mask);

  CalibrationResult out;
  out.homography = Homography(h);
  out.points = static_cast<int>(n);
  std::vector<double> err_m;
  double sq_px = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (mask[i] == 0) continue;
    err_m.push_back(norm(out.homography.to_ground(image_px[i]) - ground_m[i]));
    sq_px += abs_sq(out.homography.to_image(ground_m[i]) - image_px[i]);
  }
  out.inliers = static_cast<int>(err_m.size());
  EMONAV_CHECK(out.inliers >= 4,
               "calibrate: only " << out.inliers << " of " << n << " points are inliers (need 4)");
  double sq_m = 0;
  for (double e : err_m) sq_m += e * e;
  const double k = static_cast<double>(err_m.size());
  out.rms_error_m = std::sqrt(sq_m / k);
  out.rms_error_px = std::sqrt(sq_px / k);
  out.max_error_m = *std::max_element(err_m.begin(), err_m.end());
  std::sort(err_m.begin(), err_m.end());
  const std::size_t mid = err_m.size() / 2;
  out.median_error_m = err_m.size() % 2 ? err_m[mid] : 0.5 * (err_m[mid - 1] + err_m[mid]);
  return out;
}

}  // namespace emonav
