// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// The camera's image → ground-plane homography: fitted from point pairs (cv::findHomography,
/// least squares or RANSAC), saved and loaded as JSON, or read from a plain `H.txt`.
///
/// Pixels are (u, v): u the column (to the right), v the row (down), origin the top-left corner
/// of the image. Ground points are (x, y) in metres in the world frame W of the calibration.

#include <array>
#include <string>
#include <vector>

#include "emonav/vec2.hpp"

namespace emonav {

/// A plane homography from image pixels to the ground plane, H_GI (row-major 3 × 3), with its
/// inverse. Both are finite and non-singular by construction.
class Homography {
 public:
  /// The identity (ground coordinates = pixel coordinates).
  Homography();
  /// From H_GI, row-major: [x, y, w]ᵀ = H_GI [u, v, 1]ᵀ, ground point (x/w, y/w). Throws
  /// invalid_argument on a non-finite or singular (|det| ≤ 1e-12 ‖H‖³, Frobenius) matrix.
  explicit Homography(const std::array<double, 9>& H_GI);

  /// Ground point [m] of pixel `px`. Throws invalid_argument when the pixel lies on the horizon
  /// line of the ground plane (it maps to infinity).
  Vec2 to_ground(const Vec2& px) const;
  /// Pixel of ground point `p_W` [m]. Throws invalid_argument when the point maps to infinity.
  Vec2 to_image(const Vec2& p_W) const;
  /// Jacobian ∂ground/∂pixel at `px`, row-major 2 × 2 [m/px] (how pixel noise becomes metres).
  std::array<double, 4> jacobian(const Vec2& px) const;

  /// H_GI, row-major.
  const std::array<double, 9>& matrix() const { return H_GI_; }
  /// The ground → image homography H_IG = H_GI⁻¹.
  Homography inverse() const;

 private:
  std::array<double, 9> H_GI_;
  std::array<double, 9> H_IG_;
};

/// How `calibrate` fits the homography.
enum class CalibrationMethod {
  least_squares,  ///< every point: DLT + Levenberg–Marquardt on the ground-plane error
  ransac,         ///< RANSAC on the ground-plane error, then a least-squares refit on inliers
};

/// Parameters of `calibrate`.
struct CalibrationParams {
  CalibrationMethod method = CalibrationMethod::least_squares;  ///< fitting method
  double ransac_threshold_m = 0.3;   ///< RANSAC inlier distance on the ground [m], > 0
  int ransac_iterations = 2000;      ///< RANSAC's iteration cap, ≥ 1
  double ransac_confidence = 0.995;  ///< RANSAC's stopping confidence, in (0, 1)

  /// Throws invalid_argument quoting the first field out of range.
  void validate() const;
};

/// A fitted homography with its reprojection errors. The errors are over the inliers (every
/// point for least squares); NaN, and points = inliers = 0, when loaded from an `H.txt`.
struct CalibrationResult {
  Homography homography;      ///< image → ground
  double rms_error_m = 0;     ///< RMS ground-plane distance, H(pixel) to its ground point [m]
  double median_error_m = 0;  ///< median of the same distances [m]
  double max_error_m = 0;     ///< largest of the same distances [m]
  double rms_error_px = 0;    ///< RMS image distance, H⁻¹(ground point) to its pixel [px]
  int points = 0;             ///< point pairs given
  int inliers = 0;            ///< point pairs kept by the fit (= points for least squares)
};

/// Fits the image → ground homography to N ≥ 4 point pairs (image_px[i] ↔ ground_m[i]) with
/// cv::findHomography. Throws invalid_argument on mismatched sizes, fewer than 4 pairs,
/// non-finite values, collinear or repeated points, or a fit that fails.
CalibrationResult calibrate(const std::vector<Vec2>& image_px, const std::vector<Vec2>& ground_m,
                            const CalibrationParams& params = {});

/// Writes `result` as JSON, atomically (a temporary file beside it, then rename):
/// `{"format": "emonav-calibration-1", "image_to_ground": [[h00, h01, h02], [h10, h11, h12],
/// [h20, h21, h22]], "rms_error_m": …, "median_error_m": …, "max_error_m": …, "rms_error_px": …,
/// "points": N, "inliers": K}`; NaN errors are written as null. Throws invalid_argument naming the
/// file when it cannot be written.
void save_calibration(const std::string& json_path, const CalibrationResult& result);

/// How a plain-text `H.txt` orders its pixel coordinates.
enum class PixelOrder {
  uv,       ///< H · [u, v, 1] is the ground point (the usual form, and emonav's)
  row_col,  ///< H · [row, col, 1] = H · [v, u, 1] (OpenTraj's ETH `H.txt`)
};

/// Reads a calibration: the JSON that save_calibration writes (only "image_to_ground" is
/// required; missing or null errors read as NaN), or a plain `H.txt` of 9 whitespace-separated
/// numbers (row-major image → ground), told apart by the first character ('{' for JSON). An
/// `H.txt` maps (u, v) pixels unless `order` says row_col; JSON is always (u, v). Throws
/// invalid_argument naming the file and the problem (missing, malformed, not 3 × 3, singular).
CalibrationResult load_calibration(const std::string& path, PixelOrder order = PixelOrder::uv);

}  // namespace emonav
