// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// "onnx": a user's YOLO-style ONNX model through cv::dnn (letterboxed input, YOLOv5 or YOLOv8
// output layouts, the person class only, NMS, boxes mapped back to the image).
#include <algorithm>
#include <cmath>
#include <fstream>

#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "detection_internal.hpp"
#include "emonav/detection.hpp"
#include "emonav/error.hpp"

namespace emonav {

namespace detail {

namespace {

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

}  // namespace

std::unique_ptr<Detector> make_onnx_detector(const OnnxParams& p) {
  return std::unique_ptr<Detector>(new OnnxDetector(p));
}

}  // namespace detail

using detail::finite_in;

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

}  // namespace emonav
