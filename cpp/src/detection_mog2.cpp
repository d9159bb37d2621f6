// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// "mog2": background subtraction for a static camera, blobs filtered by size and shape;
// Foreground is also the foreground half of "fused" (detection.cpp).
#include <algorithm>
#include <cmath>
#include <optional>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/background_segm.hpp>

#include "detection_internal.hpp"
#include "emonav/detection.hpp"
#include "emonav/error.hpp"

namespace emonav {

namespace detail {

// Updates the model with `image` (colour when given: MOG2 tells shadows from dark clothes by
// their colour); the mask (0/255, shadows removed) at the process scale, and every blob of at
// least min_height (shape filters not applied).
void Foreground::update(const cv::Mat& image) {
  scale_ = p_.process_scale;
  cv::Mat small;
  if (scale_ < 1)
    cv::resize(image, small, cv::Size(), scale_, scale_, cv::INTER_AREA);
  else
    small = image;
  cv::Mat raw;
  mog2_->apply(small, raw, p_.learning_rate);
  // MOG2 marks shadows 127 and foreground 255: keep the foreground only.
  cv::threshold(raw, mask_, 200, 255, cv::THRESH_BINARY);
  const auto morph = [&](double size, int op) {
    const int k = static_cast<int>(std::lround(size * small.rows));
    if (k < 2) return;
    cv::morphologyEx(mask_, mask_, op, cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
  };
  morph(p_.open_size, cv::MORPH_OPEN);
  morph(p_.close_size, cv::MORPH_CLOSE);
  cv::integral(mask_, integral_, CV_32S);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask_, labels, stats, centroids, 8, CV_32S);
  blobs_.clear();
  const double min_h = p_.min_height * small.rows;
  for (int i = 1; i < n; ++i) {
    const int* st = stats.ptr<int>(i);
    if (st[cv::CC_STAT_HEIGHT] < min_h) continue;
    const cv::Rect b(st[cv::CC_STAT_LEFT], st[cv::CC_STAT_TOP], st[cv::CC_STAT_WIDTH],
                     st[cv::CC_STAT_HEIGHT]);
    const double fill = static_cast<double>(st[cv::CC_STAT_AREA]) / b.area();
    const double inv = 1.0 / scale_;
    blobs_.push_back(
        {clip(box_rect(b.x * inv, b.y * inv, b.width * inv, b.height * inv), image.size()), fill});
  }
  image_height_ = image.rows;
}

// Whether a blob passes the size and shape filters of a person.
bool Foreground::person_like(const Blob& b) const {
  const double h = static_cast<double>(b.box.height) / image_height_;
  const double aspect = static_cast<double>(b.box.height) / std::max(1, b.box.width);
  return h >= p_.min_height && h <= p_.max_height && aspect >= p_.min_aspect &&
         aspect <= p_.max_aspect && b.fill >= p_.min_fill;
}

// Foreground fraction of a box given in image pixels.
double Foreground::support(const Detection& d) const {
  cv::Rect r = clip(box_rect(d.x * scale_, d.y * scale_, d.w * scale_, d.h * scale_), mask_.size());
  if (r.area() <= 0) return 0;
  const int s = integral_.at<int>(r.y + r.height, r.x + r.width) -
                integral_.at<int>(r.y, r.x + r.width) - integral_.at<int>(r.y + r.height, r.x) +
                integral_.at<int>(r.y, r.x);
  return s / 255.0 / r.area();
}

namespace {

class Mog2Detector : public Detector {
 public:
  explicit Mog2Detector(const Mog2Params& p) : fg_(p) {}
  std::vector<Detection> detect(const cv::Mat& image) override {
    check_image(image);
    fg_.update(image);
    std::vector<Detection> out;
    for (const Blob& b : fg_.blobs())
      if (fg_.person_like(b))
        out.push_back(
            {double(b.box.x), double(b.box.y), double(b.box.width), double(b.box.height), b.fill});
    std::stable_sort(out.begin(), out.end(),
                     [](const Detection& a, const Detection& b) { return a.score > b.score; });
    return out;
  }
  void reset() override { fg_.reset(); }
  std::string name() const override { return "mog2"; }

 private:
  Foreground fg_;
};

}  // namespace

std::unique_ptr<Detector> make_mog2_detector(const Mog2Params& p) {
  return std::unique_ptr<Detector>(new Mog2Detector(p));
}

}  // namespace detail

using detail::finite_in;

std::optional<double> foot_from_foreground(const cv::Mat& mask, const Detection& box, double search,
                                           double scale) {
  EMONAV_CHECK(!mask.empty() && mask.type() == CV_8UC1,
               "foot_from_foreground: mask must be a non-empty CV_8UC1 image, got "
                   << mask.cols << "x" << mask.rows << " type " << mask.type());
  EMONAV_CHECK(finite_in(search, 0, 1) && search > 0 && search < 1,
               "foot_from_foreground: search must be in (0, 1), got " << search);
  EMONAV_CHECK(finite_in(scale, 0, 1) && scale > 0,
               "foot_from_foreground: scale must be in (0, 1], got " << scale);
  // The box's columns and the scan's rows in mask pixels.
  const int c0 = std::max(0, static_cast<int>(std::floor(box.x * scale)));
  const int c1 = std::min(mask.cols, static_cast<int>(std::ceil((box.x + box.w) * scale)));
  const int start = static_cast<int>(std::floor((box.y + (1 - search) * box.h) * scale));
  const int limit =
      std::min(mask.rows, static_cast<int>(std::ceil((box.y + (1 + search) * box.h) * scale)));
  if (c1 <= c0 || start < 0 || start >= limit) return std::nullopt;
  const auto foreground = [&](int r) { return cv::countNonZero(mask.row(r).colRange(c0, c1)) > 0; };
  if (!foreground(start)) return std::nullopt;
  int r = start + 1;
  while (r < limit && foreground(r)) ++r;
  if (r == limit) return std::nullopt;  // runs on past the search or off the image
  return r / scale;
}

void Mog2Params::validate() const {
  EMONAV_CHECK(history >= 1, "mog2.history must be >= 1, got " << history);
  check_positive(var_threshold, "mog2.var_threshold");
  EMONAV_CHECK(learning_rate == -1 || finite_in(learning_rate, 0, 1),
               "mog2.learning_rate must be -1 (auto) or in [0, 1], got " << learning_rate);
  EMONAV_CHECK(finite_in(process_scale, 0, 1) && process_scale > 0,
               "mog2.process_scale must be in (0, 1], got " << process_scale);
  check_non_negative(open_size, "mog2.open_size");
  check_non_negative(close_size, "mog2.close_size");
  EMONAV_CHECK(finite_in(min_height, 0, 1) && min_height > 0,
               "mog2.min_height must be in (0, 1], got " << min_height);
  EMONAV_CHECK(std::isfinite(max_height) && max_height >= min_height,
               "mog2.max_height must be >= min_height (" << min_height << "), got " << max_height);
  check_positive(min_aspect, "mog2.min_aspect");
  EMONAV_CHECK(std::isfinite(max_aspect) && max_aspect >= min_aspect,
               "mog2.max_aspect must be >= min_aspect (" << min_aspect << "), got " << max_aspect);
  EMONAV_CHECK(finite_in(min_fill, 0, 1), "mog2.min_fill must be in [0, 1], got " << min_fill);
}

}  // namespace emonav
