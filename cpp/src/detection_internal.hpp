// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
// Detection's private pieces (detection.hpp), shared by detection.cpp (box geometry, "fused" and
// the registry), detection_hog.cpp (HOG), detection_mog2.cpp (background subtraction) and
// detection_onnx.cpp (a user's ONNX model).

#include <cmath>
#include <memory>
#include <optional>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#include <opencv2/video/background_segm.hpp>

#include "emonav/detection.hpp"
#include "emonav/error.hpp"

namespace emonav::detail {

constexpr double kWindowBodyHeight = 96.0;  // 0.75 × the 128-px window: the body at level 0

inline bool finite_in(double v, double lo, double hi) {
  return std::isfinite(v) && v >= lo && v <= hi;
}

inline cv::Rect clip(const cv::Rect& r, const cv::Size& size) { return r & cv::Rect({0, 0}, size); }

inline cv::Rect box_rect(double x, double y, double w, double h) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const int x1 = static_cast<int>(std::ceil(x + w)), y1 = static_cast<int>(std::ceil(y + h));
  return {x0, y0, x1 - x0, y1 - y0};
}

inline void check_image(const cv::Mat& image) {
  EMONAV_CHECK(
      !image.empty() && image.depth() == CV_8U && (image.channels() == 3 || image.channels() == 1),
      "image must be a non-empty CV_8UC3 (BGR) or CV_8UC1 image, got "
          << image.cols << "x" << image.rows << " type " << image.type());
}

inline cv::Mat to_gray(const cv::Mat& image) {
  check_image(image);
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

// ---- HOG (detection_hog.cpp) -----------------------------------------------------------------

// The HOG part shared by "hog" and "fused": windows in a region of the image, as body boxes in
// image pixels, before NMS.
class HogCore {
 public:
  explicit HogCore(const HogParams& p) : p_(p) {
    hog_.setSVMDetector(cv::HOGDescriptor::getDefaultPeopleDetector());
  }
  const HogParams& params() const { return p_; }

  double upscale(int image_height) const {
    return p_.upscale > 0 ? p_.upscale : kWindowBodyHeight / (p_.min_person_height * image_height);
  }
  // The region of interest in image pixels.
  cv::Rect roi(const cv::Size& size) const {
    return clip(box_rect(p_.roi_x * size.width, p_.roi_y * size.height, p_.roi_w * size.width,
                         p_.roi_h * size.height),
                size);
  }
  // Windows of `region` (image pixels) of `gray`, appended to `out` as body boxes.
  void detect(const cv::Mat& gray, const cv::Rect& region, std::vector<Detection>& out);

 private:
  HogParams p_;
  cv::HOGDescriptor hog_;
};

// NMS over raw body boxes, keeping those supported by at least min_windows of them.
std::vector<Detection> hog_nms(const std::vector<Detection>& raw, const HogParams& p);

std::unique_ptr<Detector> make_hog_detector(const HogParams& p);

// ---- MOG2 (detection_mog2.cpp) ---------------------------------------------------------------

// A foreground blob in image pixels with its foreground fraction.
struct Blob {
  cv::Rect box;
  double fill = 0;
};

// Background subtraction and blobs, shared by "mog2" and "fused".
class Foreground {
 public:
  explicit Foreground(const Mog2Params& p) : p_(p) { reset(); }
  void reset() { mog2_ = cv::createBackgroundSubtractorMOG2(p_.history, p_.var_threshold, true); }
  const Mog2Params& params() const { return p_; }

  // Updates the model with `image` (colour when given: MOG2 tells shadows from dark clothes by
  // their colour); the mask (0/255, shadows removed) at the process scale, and every blob of at
  // least min_height (shape filters not applied).
  void update(const cv::Mat& image);
  const std::vector<Blob>& blobs() const { return blobs_; }

  // Whether a blob passes the size and shape filters of a person.
  bool person_like(const Blob& b) const;

  // Foreground fraction of a box given in image pixels.
  double support(const Detection& d) const;

  // Where the person's foreground ends below box `d` (foot_from_foreground on this mask).
  std::optional<double> foot(const Detection& d, double search) const {
    return foot_from_foreground(mask_, d, search, scale_);
  }

 private:
  Mog2Params p_;
  cv::Ptr<cv::BackgroundSubtractorMOG2> mog2_;
  cv::Mat mask_, integral_;
  std::vector<Blob> blobs_;
  double scale_ = 1;
  int image_height_ = 1;
};

std::unique_ptr<Detector> make_mog2_detector(const Mog2Params& p);

// ---- ONNX (detection_onnx.cpp) ---------------------------------------------------------------

std::unique_ptr<Detector> make_onnx_detector(const OnnxParams& p);

}  // namespace emonav::detail
