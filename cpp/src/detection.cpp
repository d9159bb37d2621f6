// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/detection.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <numeric>
#include <sstream>
#include <tuple>

#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#include <opencv2/video/background_segm.hpp>

#include "emonav/error.hpp"

namespace emonav {

namespace {

constexpr double kWindowBodyHeight = 96.0;  // 0.75 × the 128-px window: the body at level 0

bool finite_in(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

double logistic(double z) { return 1.0 / (1.0 + std::exp(-z)); }

cv::Rect clip(const cv::Rect& r, const cv::Size& size) { return r & cv::Rect({0, 0}, size); }

cv::Rect box_rect(double x, double y, double w, double h) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const int x1 = static_cast<int>(std::ceil(x + w)), y1 = static_cast<int>(std::ceil(y + h));
  return {x0, y0, x1 - x0, y1 - y0};
}

void check_image(const cv::Mat& image) {
  EMONAV_CHECK(
      !image.empty() && image.depth() == CV_8U && (image.channels() == 3 || image.channels() == 1),
      "image must be a non-empty CV_8UC3 (BGR) or CV_8UC1 image, got "
          << image.cols << "x" << image.rows << " type " << image.type());
}

cv::Mat to_gray(const cv::Mat& image) {
  check_image(image);
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

double overlap_of_smaller(const Detection& a, const Detection& b) {
  const double iw = std::min(a.x + a.w, b.x + b.w) - std::max(a.x, b.x);
  const double ih = std::min(a.y + a.h, b.y + b.h) - std::max(a.y, b.y);
  if (iw <= 0 || ih <= 0) return 0;
  const double smaller = std::min(a.w * a.h, b.w * b.h);
  return smaller > 0 ? iw * ih / smaller : 0;
}

// ---- HOG ----------------------------------------------------------------------------------------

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
  void detect(const cv::Mat& gray, const cv::Rect& region, std::vector<Detection>& out) {
    const double s = upscale(gray.rows);
    // Levels from the smallest person (level 0) to the largest: s · max_h ≤ 96 · step^k.
    const double max_body = p_.max_person_height * gray.rows * s;
    hog_.nlevels =
        1 + std::max(0, static_cast<int>(std::ceil(std::log(max_body / kWindowBodyHeight) /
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

 private:
  HogParams p_;
  cv::HOGDescriptor hog_;
};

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

// ---- MOG2 ---------------------------------------------------------------------------------------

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
  void update(const cv::Mat& image) {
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
          {clip(box_rect(b.x * inv, b.y * inv, b.width * inv, b.height * inv), image.size()),
           fill});
    }
    image_height_ = image.rows;
  }
  const std::vector<Blob>& blobs() const { return blobs_; }

  // Whether a blob passes the size and shape filters of a person.
  bool person_like(const Blob& b) const {
    const double h = static_cast<double>(b.box.height) / image_height_;
    const double aspect = static_cast<double>(b.box.height) / std::max(1, b.box.width);
    return h >= p_.min_height && h <= p_.max_height && aspect >= p_.min_aspect &&
           aspect <= p_.max_aspect && b.fill >= p_.min_fill;
  }

  // Foreground fraction of a box given in image pixels.
  double support(const Detection& d) const {
    cv::Rect r =
        clip(box_rect(d.x * scale_, d.y * scale_, d.w * scale_, d.h * scale_), mask_.size());
    if (r.area() <= 0) return 0;
    const int s = integral_.at<int>(r.y + r.height, r.x + r.width) -
                  integral_.at<int>(r.y, r.x + r.width) - integral_.at<int>(r.y + r.height, r.x) +
                  integral_.at<int>(r.y, r.x);
    return s / 255.0 / r.area();
  }

 private:
  Mog2Params p_;
  cv::Ptr<cv::BackgroundSubtractorMOG2> mog2_;
  cv::Mat mask_, integral_;
  std::vector<Blob> blobs_;
  double scale_ = 1;
  int image_height_ = 1;
};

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

// ---- fused --------------------------------------------------------------------------------------

class FusedDetector : public Detector {
 public:
  FusedDetector(const HogParams& h, const Mog2Params& m, const FusedParams& f)
      : hog_(h), fg_(m), p_(f) {}

  std::vector<Detection> detect(const cv::Mat& image) override {
    const cv::Mat gray = to_gray(image);
    fg_.update(image);
    const bool first = frame_ == 0;
    const bool full = first || (p_.full_frame_period > 0 && frame_ % p_.full_frame_period == 0);
    ++frame_;
    std::vector<Detection> boxes;
    if (full)
      hog_.detect(gray, hog_.roi(gray.size()), boxes);
    else
      for (const cv::Rect& r : search_regions(gray.size())) hog_.detect(gray, r, boxes);
    boxes = hog_nms(boxes, hog_.params());
    if (first) return last_ = boxes;  // no background model yet: HOG alone
    std::vector<Detection> out;
    for (Detection d : boxes) {
      bool confirmed = fg_.support(d) >= p_.support_min;
      for (std::size_t i = 0; i < last_.size() && !confirmed; ++i)
        confirmed = last_[i].score >= p_.confirmed_min && iou(last_[i], d) >= p_.history_iou;
      d.score = confirmed ? p_.confirmed_min + (1 - p_.confirmed_min) * d.score
                          : p_.unconfirmed_max * d.score;
      out.push_back(d);
    }
    const std::size_t hog_count = out.size();
    for (const Blob& b : fg_.blobs()) {
      if (!fg_.person_like(b)) continue;
      const Detection blob{double(b.box.x), double(b.box.y), double(b.box.width),
                           double(b.box.height), p_.proposal_max * b.fill};
      bool explained = false;
      for (std::size_t i = 0; i < hog_count && !explained; ++i)
        explained = overlap_of_smaller(out[i], blob) >= p_.explained_overlap;
      if (!explained) out.push_back(blob);
    }
    std::stable_sort(out.begin(), out.end(),
                     [](const Detection& a, const Detection& b) { return a.score > b.score; });
    last_ = out;
    return out;
  }
  void reset() override {
    fg_.reset();
    last_.clear();
    frame_ = 0;
  }
  std::string name() const override { return "fused"; }

 private:
  // Foreground blobs and the last frame's confident detections, widened by roi_margin of their
  // height and to at least a HOG window of the smallest person, overlapping ones merged.
  std::vector<cv::Rect> search_regions(const cv::Size& size) const {
    const cv::Rect roi = hog_.roi(size);
    const double s = hog_.upscale(size.height);
    const double min_w = 64 / s + 2.0 * hog_.params().win_stride / s;
    const double min_h = 128 / s + 2.0 * hog_.params().win_stride / s;
    std::vector<cv::Rect> regions;
    const auto add = [&](const cv::Rect& b) {
      const double m = p_.roi_margin * b.height;
      double w = b.width + 2 * m, h = b.height + 2 * m;
      w = std::max(w, min_w);
      h = std::max(h, min_h);
      const double cx = b.x + b.width / 2.0, cy = b.y + b.height / 2.0;
      const cv::Rect r = box_rect(cx - w / 2, cy - h / 2, w, h) & roi;
      if (r.area() > 0) regions.push_back(r);
    };
    for (const Blob& b : fg_.blobs()) add(b.box);
    for (const Detection& d : last_)
      if (d.score >= p_.keep_score) add(box_rect(d.x, d.y, d.w, d.h));
    // Merge overlapping regions into their bounding rectangle until none overlap.
    for (bool merged = true; merged;) {
      merged = false;
      for (std::size_t i = 0; i < regions.size() && !merged; ++i)
        for (std::size_t j = i + 1; j < regions.size() && !merged; ++j)
          if ((regions[i] & regions[j]).area() > 0) {
            regions[i] |= regions[j];
            regions.erase(regions.begin() + static_cast<std::ptrdiff_t>(j));
            merged = true;
          }
    }
    return regions;
  }

  HogCore hog_;
  Foreground fg_;
  FusedParams p_;
  std::vector<Detection> last_;
  long frame_ = 0;
};

// ---- ONNX ---------------------------------------------------------------------------------------

class OnnxDetector : public Detector {
 public:
  explicit OnnxDetector(const OnnxParams& p) : p_(p) {
    EMONAV_CHECK(std::ifstream(p.model).good(),
                 "onnx model '" << p.model << "' does not exist or cannot be read");
    try {
      net_ = cv::dnn::readNetFromONNX(p.model);
    } catch (const cv::Exception& e) {
      EMONAV_CHECK(false, "onnx model '" << p.model << "' could not be loaded: " << e.what());
    }
    EMONAV_CHECK(!net_.empty(), "onnx model '" << p.model << "' could not be loaded: empty net");
    net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  }

  std::vector<Detection> detect(const cv::Mat& image) override {
    EMONAV_CHECK(!image.empty() && image.type() == CV_8UC3,
                 "onnx: image must be a non-empty CV_8UC3 (BGR) image, got "
                     << image.cols << "x" << image.rows << " type " << image.type());
    // Letterbox: scale r keeps the aspect ratio, the rest is padded evenly with grey (114).
    const double r = std::min(static_cast<double>(p_.input_width) / image.cols,
                              static_cast<double>(p_.input_height) / image.rows);
    const int nw = std::max(1, static_cast<int>(std::lround(image.cols * r)));
    const int nh = std::max(1, static_cast<int>(std::lround(image.rows * r)));
    const int px = (p_.input_width - nw) / 2, py = (p_.input_height - nh) / 2;
    cv::Mat canvas(p_.input_height, p_.input_width, CV_8UC3, cv::Scalar(114, 114, 114));
    cv::resize(image, canvas(cv::Rect(px, py, nw, nh)), cv::Size(nw, nh), 0, 0, cv::INTER_LINEAR);
    net_.setInput(cv::dnn::blobFromImage(canvas, p_.pixel_scale, cv::Size(), cv::Scalar(),
                                         p_.swap_rb, false, CV_32F));
    cv::Mat out = net_.forward();
    EMONAV_CHECK(out.dims == 3 && out.size[0] == 1 && out.type() == CV_32F,
                 "onnx model '" << p_.model << "': output must be a [1, A, B] float tensor, got "
                                << out.dims << " dims");
    const int a = out.size[1], b = out.size[2];
    const bool v8 = p_.layout == "yolov8" || (p_.layout == "auto" && a < b);
    const int n = v8 ? b : a, k = v8 ? a : b;
    const int classes = k - (v8 ? 4 : 5);
    EMONAV_CHECK(classes > p_.person_class,
                 "onnx model '" << p_.model << "': output [1, " << a << ", " << b << "] read as "
                                << (v8 ? "yolov8" : "yolov5") << " has " << classes
                                << " classes, person_class is " << p_.person_class);
    const float* data = out.ptr<float>();
    const auto at = [&](int i, int j) { return v8 ? data[j * n + i] : data[i * k + j]; };
    std::vector<cv::Rect2d> rects;
    std::vector<float> scores;
    for (int i = 0; i < n; ++i) {
      const double score = v8 ? at(i, 4 + p_.person_class)
                              : static_cast<double>(at(i, 4)) * at(i, 5 + p_.person_class);
      if (!(score >= p_.score_threshold)) continue;
      const double cx = at(i, 0), cy = at(i, 1), w = at(i, 2), h = at(i, 3);
      double x0 = (cx - w / 2 - px) / r, y0 = (cy - h / 2 - py) / r;
      double x1 = (cx + w / 2 - px) / r, y1 = (cy + h / 2 - py) / r;
      x0 = std::clamp(x0, 0.0, double(image.cols));
      x1 = std::clamp(x1, 0.0, double(image.cols));
      y0 = std::clamp(y0, 0.0, double(image.rows));
      y1 = std::clamp(y1, 0.0, double(image.rows));
      rects.emplace_back(x0, y0, x1 - x0, y1 - y0);
      scores.push_back(static_cast<float>(std::min(score, 1.0)));
    }
    std::vector<int> keep;
    cv::dnn::NMSBoxes(rects, scores, static_cast<float>(p_.score_threshold),
                      static_cast<float>(p_.nms_iou), keep);
    std::vector<Detection> dets;
    for (int i : keep) {
      const auto& q = rects[static_cast<std::size_t>(i)];
      dets.push_back({q.x, q.y, q.width, q.height, scores[static_cast<std::size_t>(i)]});
    }
    return dets;
  }
  std::string name() const override { return "onnx"; }

 private:
  OnnxParams p_;
  cv::dnn::Net net_;
};

using Factory = std::function<std::unique_ptr<Detector>(const DetectorParams&)>;

const std::map<std::string, Factory>& registry() {
  static const std::map<std::string, Factory> r = {
      {"fused",
       [](const DetectorParams& p) {
         p.hog.validate();
         p.mog2.validate();
         p.fused.validate();
         return std::unique_ptr<Detector>(new FusedDetector(p.hog, p.mog2, p.fused));
       }},
      {"hog",
       [](const DetectorParams& p) {
         p.hog.validate();
         return std::unique_ptr<Detector>(new HogDetector(p.hog));
       }},
      {"mog2",
       [](const DetectorParams& p) {
         p.mog2.validate();
         return std::unique_ptr<Detector>(new Mog2Detector(p.mog2));
       }},
      {"onnx",
       [](const DetectorParams& p) {
         p.onnx.validate();
         return std::unique_ptr<Detector>(new OnnxDetector(p.onnx));
       }},
  };
  return r;
}

}  // namespace

double iou(const Detection& a, const Detection& b) {
  const double iw = std::min(a.x + a.w, b.x + b.w) - std::max(a.x, b.x);
  const double ih = std::min(a.y + a.h, b.y + b.h) - std::max(a.y, b.y);
  if (iw <= 0 || ih <= 0) return 0;
  const double inter = iw * ih;
  return inter / (a.w * a.h + b.w * b.h - inter);
}

std::vector<Detection> non_maximum_suppression(std::vector<Detection> boxes, double iou_threshold,
                                               double containment) {
  std::stable_sort(boxes.begin(), boxes.end(),
                   [](const Detection& a, const Detection& b) { return a.score > b.score; });
  std::vector<Detection> kept;
  for (const Detection& d : boxes) {
    bool suppressed = false;
    for (const Detection& k : kept)
      if (iou(d, k) > iou_threshold || overlap_of_smaller(d, k) > containment) {
        suppressed = true;
        break;
      }
    if (!suppressed) kept.push_back(d);
  }
  return kept;
}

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

void FusedParams::validate() const {
  check_non_negative(roi_margin, "fused.roi_margin");
  EMONAV_CHECK(std::isfinite(keep_score) && keep_score >= 0,
               "fused.keep_score must be >= 0 (> 1 disables), got " << keep_score);
  EMONAV_CHECK(finite_in(support_min, 0, 1),
               "fused.support_min must be in [0, 1], got " << support_min);
  EMONAV_CHECK(std::isfinite(history_iou) && history_iou > 0,
               "fused.history_iou must be > 0 (> 1 disables), got " << history_iou);
  EMONAV_CHECK(full_frame_period >= 0,
               "fused.full_frame_period must be >= 0, got " << full_frame_period);
  EMONAV_CHECK(finite_in(confirmed_min, 0.5, 1),
               "fused.confirmed_min must be in [0.5, 1], got " << confirmed_min);
  EMONAV_CHECK(finite_in(unconfirmed_max, 0, 1),
               "fused.unconfirmed_max must be in [0, 1], got " << unconfirmed_max);
  EMONAV_CHECK(finite_in(proposal_max, 0, 1),
               "fused.proposal_max must be in [0, 1], got " << proposal_max);
  EMONAV_CHECK(finite_in(explained_overlap, 0, 1) && explained_overlap > 0,
               "fused.explained_overlap must be in (0, 1], got " << explained_overlap);
}

void OnnxParams::validate() const {
  EMONAV_CHECK(!model.empty(), "onnx.model must name an .onnx file, got an empty path");
  EMONAV_CHECK(input_width >= 1 && input_height >= 1,
               "onnx input size must be >= 1, got " << input_width << "x" << input_height);
  EMONAV_CHECK(layout == "auto" || layout == "yolov5" || layout == "yolov8",
               "onnx.layout must be 'auto', 'yolov5' or 'yolov8', got '" << layout << "'");
  EMONAV_CHECK(person_class >= 0, "onnx.person_class must be >= 0, got " << person_class);
  EMONAV_CHECK(finite_in(score_threshold, 0, 1),
               "onnx.score_threshold must be in [0, 1], got " << score_threshold);
  EMONAV_CHECK(finite_in(nms_iou, 0, 1) && nms_iou > 0,
               "onnx.nms_iou must be in (0, 1], got " << nms_iou);
  check_positive(pixel_scale, "onnx.pixel_scale");
}

std::vector<std::string> detector_names() {
  std::vector<std::string> names;
  for (const auto& [name, f] : registry()) names.push_back(name);
  return names;
}

std::unique_ptr<Detector> make_detector(const std::string& name, const DetectorParams& params) {
  const auto it = registry().find(name);
  if (it == registry().end()) {
    std::ostringstream known;
    for (const std::string& n : detector_names()) known << (known.tellp() > 0 ? ", " : "") << n;
    EMONAV_CHECK(false, "unknown detector '" << name << "': known detectors are " << known.str());
  }
  return it->second(params);
}

}  // namespace emonav
