// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// Box geometry (IoU, NMS), "fused" (HOG in crops around the foreground, confirmed by it) and the
// registry of detectors by name. The others: detection_hog.cpp, detection_mog2.cpp,
// detection_onnx.cpp.
#include "emonav/detection.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numeric>
#include <sstream>

#include "detection_internal.hpp"
#include "emonav/error.hpp"

namespace emonav {

namespace {

using detail::Blob;
using detail::box_rect;
using detail::finite_in;
using detail::Foreground;
using detail::hog_nms;
using detail::HogCore;
using detail::to_gray;

double overlap_of_smaller(const Detection& a, const Detection& b) {
  const double iw = std::min(a.x + a.w, b.x + b.w) - std::max(a.x, b.x);
  const double ih = std::min(a.y + a.h, b.y + b.h) - std::max(a.y, b.y);
  if (iw <= 0 || ih <= 0) return 0;
  const double smaller = std::min(a.w * a.h, b.w * b.h);
  return smaller > 0 ? iw * ih / smaller : 0;
}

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
    // By decreasing score; the next frame's search regions and history (last_) keep HOG's own
    // boxes, the output has their bottoms refined.
    std::vector<std::size_t> order(out.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return out[a].score > out[b].score; });
    last_.clear();
    std::vector<Detection> result;
    for (std::size_t i : order) {
      last_.push_back(out[i]);
      result.push_back(out[i]);
      if (i < hog_count && p_.foot_search > 0) refine_bottom(result.back());
    }
    return result;
  }
  void reset() override {
    fg_.reset();
    last_.clear();
    frame_ = 0;
  }
  std::string name() const override { return "fused"; }

 private:
  // A HOG box's bottom moved to where the person's foreground ends (foot_from_foreground).
  void refine_bottom(Detection& d) const {
    if (const std::optional<double> foot = fg_.foot(d, p_.foot_search)) d.h = *foot - d.y;
  }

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
         return detail::make_hog_detector(p.hog);
       }},
      {"mog2",
       [](const DetectorParams& p) {
         p.mog2.validate();
         return detail::make_mog2_detector(p.mog2);
       }},
      {"onnx",
       [](const DetectorParams& p) {
         p.onnx.validate();
         return detail::make_onnx_detector(p.onnx);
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
  EMONAV_CHECK(finite_in(foot_search, 0, 1) && foot_search < 1,
               "fused.foot_search must be in [0, 1), got " << foot_search);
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
