// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// "hog": OpenCV's HOG people detector on an upscaled image, its windows corrected to body boxes;
// HogCore is also the HOG half of "fused" (detection.cpp).
#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "detection_internal.hpp"
#include "emonav/detection.hpp"
#include "emonav/error.hpp"

namespace emonav {

namespace detail {

namespace {

double logistic(double z) { return 1.0 / (1.0 + std::exp(-z)); }

}  // namespace

// Windows of `region` (image pixels) of `gray`, appended to `out` as body boxes.
void HogCore::detect(const cv::Mat& gray, const cv::Rect& region, std::vector<Detection>& out) {
  const double s = upscale(gray.rows);
  // Levels from the smallest person (level 0) to the largest: s · max_h ≤ 96 · step^k.
  const double max_body = p_.max_person_height * gray.rows * s;
  hog_.nlevels = 1 + std::max(0, static_cast<int>(std::ceil(std::log(max_body / kWindowBodyHeight) /
                                                            std::log(p_.scale_step))));
  cv::Mat crop;
  cv::resize(gray(region), crop, cv::Size(), s, s, s > 1 ? cv::INTER_LINEAR : cv::INTER_AREA);
  if (crop.cols < hog_.winSize.width || crop.rows < hog_.winSize.height) return;
  std::vector<cv::Rect> windows;
  std::vector<double> margins;
  hog_.detectMultiScale(crop, windows, margins, p_.hit_threshold,
                        cv::Size(p_.win_stride, p_.win_stride), cv::Size(p_.padding, p_.padding),
                        p_.scale_step, 0.0, false);
  // detectMultiScale gathers its pyramid levels in whatever order OpenCV's threads finish:
  // put the windows in one order, so that every tie broken downstream is broken the same way.
  std::vector<std::size_t> order(windows.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const cv::Rect &ra = windows[a], &rb = windows[b];
    return std::tie(ra.y, ra.x, ra.height, ra.width, margins[a]) <
           std::tie(rb.y, rb.x, rb.height, rb.width, margins[b]);
  });
  const double sx = static_cast<double>(region.width) / crop.cols;
  const double sy = static_cast<double>(region.height) / crop.rows;
  for (std::size_t i : order) {
    const cv::Rect& r = windows[i];
    Detection d{region.x + r.x * sx, region.y + r.y * sy, r.width * sx, r.height * sy,
                logistic(p_.score_slope * margins[i])};
    out.push_back(p_.body_box ? hog_window_to_body(d) : d);
  }
}

// NMS over raw body boxes, keeping those supported by at least min_windows of them.
std::vector<Detection> hog_nms(const std::vector<Detection>& raw, const HogParams& p) {
  std::vector<Detection> out;
  for (const Detection& k : non_maximum_suppression(raw, p.nms_iou, p.nms_containment)) {
    const auto support = std::count_if(raw.begin(), raw.end(), [&](const Detection& d) {
      return iou(d, k) > p.nms_iou || (d.x == k.x && d.y == k.y && d.w == k.w && d.h == k.h);
    });
    if (support >= p.min_windows) out.push_back(k);
  }
  return out;
}

namespace {

class HogDetector : public Detector {
 public:
  explicit HogDetector(const HogParams& p) : core_(p) {}
  std::vector<Detection> detect(const cv::Mat& image) override {
    const cv::Mat gray = to_gray(image);
    std::vector<Detection> boxes;
    core_.detect(gray, core_.roi(gray.size()), boxes);
    return hog_nms(boxes, core_.params());
  }
  std::string name() const override { return "hog"; }

 private:
  HogCore core_;
};

}  // namespace

std::unique_ptr<Detector> make_hog_detector(const HogParams& p) {
  return std::unique_ptr<Detector>(new HogDetector(p));
}

}  // namespace detail

using detail::finite_in;

Detection hog_window_to_body(const Detection& window) {
  return {window.x + 0.25 * window.w, window.y + 0.125 * window.h, 0.5 * window.w, 0.75 * window.h,
          window.score};
}

void HogParams::validate() const {
  EMONAV_CHECK(finite_in(min_person_height, 0, 1) && min_person_height > 0,
               "hog.min_person_height must be in (0, 1], got " << min_person_height);
  EMONAV_CHECK(std::isfinite(max_person_height) && max_person_height > min_person_height,
               "hog.max_person_height must be > min_person_height ("
                   << min_person_height << "), got " << max_person_height);
  EMONAV_CHECK(upscale == 0 || finite_in(upscale, 0, 8),
               "hog.upscale must be 0 (auto) or in (0, 8], got " << upscale);
  EMONAV_CHECK(finite_in(roi_x, 0, 1) && roi_x < 1, "hog.roi_x must be in [0, 1), got " << roi_x);
  EMONAV_CHECK(finite_in(roi_y, 0, 1) && roi_y < 1, "hog.roi_y must be in [0, 1), got " << roi_y);
  EMONAV_CHECK(std::isfinite(roi_w) && roi_w > 0 && roi_x + roi_w <= 1 + 1e-12,
               "hog.roi_w must be in (0, 1 - roi_x], got " << roi_w << " with roi_x " << roi_x);
  EMONAV_CHECK(std::isfinite(roi_h) && roi_h > 0 && roi_y + roi_h <= 1 + 1e-12,
               "hog.roi_h must be in (0, 1 - roi_y], got " << roi_h << " with roi_y " << roi_y);
  EMONAV_CHECK(std::isfinite(hit_threshold),
               "hog.hit_threshold must be finite, got " << hit_threshold);
  EMONAV_CHECK(win_stride >= 8 && win_stride % 8 == 0,
               "hog.win_stride must be a multiple of 8, >= 8, got " << win_stride);
  EMONAV_CHECK(padding >= 0, "hog.padding must be >= 0, got " << padding);
  EMONAV_CHECK(finite_in(scale_step, 1, 2) && scale_step > 1,
               "hog.scale_step must be in (1, 2], got " << scale_step);
  EMONAV_CHECK(finite_in(nms_iou, 0, 1) && nms_iou > 0,
               "hog.nms_iou must be in (0, 1], got " << nms_iou);
  EMONAV_CHECK(finite_in(nms_containment, 0, 1) && nms_containment > 0,
               "hog.nms_containment must be in (0, 1], got " << nms_containment);
  EMONAV_CHECK(min_windows >= 1, "hog.min_windows must be >= 1, got " << min_windows);
  check_positive(score_slope, "hog.score_slope");
}

}  // namespace emonav
