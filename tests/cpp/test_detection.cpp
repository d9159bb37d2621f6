// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/detection.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/background_segm.hpp>

#include <random>

#include "test_util.hpp"

namespace emonav {
namespace {

using testing::error_of;

TEST(Detection, HogWindowToBodyIsTheMiddleOfTheWindow) {
  const Detection body = hog_window_to_body({100, 40, 64, 128, 0.7});
  EXPECT_DOUBLE_EQ(body.x, 116);
  EXPECT_DOUBLE_EQ(body.y, 56);
  EXPECT_DOUBLE_EQ(body.w, 32);
  EXPECT_DOUBLE_EQ(body.h, 96);
  EXPECT_DOUBLE_EQ(body.score, 0.7);
  EXPECT_DOUBLE_EQ(body.bottom_centre().x, 132);
  EXPECT_DOUBLE_EQ(body.bottom_centre().y, 152);
}

TEST(Detection, FootFromForegroundIsWhereTheMaskEndsBelowTheShins) {
  // A person in the mask: rows 20–59 (feet: the lower edge of row 59 is y = 60), columns 10–29.
  cv::Mat mask(100, 60, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(10, 20, 20, 40)).setTo(255);
  // The box's bottom 4 px below the feet: the scan from row 20 + 0.75 · 44 = 53 ends at 60.
  EXPECT_EQ(foot_from_foreground(mask, {10, 20, 20, 44, 0.9}, 0.25), 60.0);
  // 6 px above the feet: from row floor(20 + 0.75 · 34) = 45 down past the box to 60.
  EXPECT_EQ(foot_from_foreground(mask, {10, 20, 20, 34, 0.9}, 0.25), 60.0);
  // Only part of the box's columns has foreground: the same end (any foreground in a row).
  EXPECT_EQ(foot_from_foreground(mask, {25, 20, 20, 44, 0.9}, 0.25), 60.0);
  // The same in a half-resolution mask (scale 0.5): image rows are twice the mask's.
  EXPECT_EQ(foot_from_foreground(mask, {20, 40, 40, 88, 0.9}, 0.25, 0.5), 120.0);
  // No foreground at the start row (the box is above the person): the box's own bottom.
  EXPECT_EQ(foot_from_foreground(mask, {10, 0, 20, 16, 0.9}, 0.25), std::nullopt);
  // Another person right below (rows 60–79): the foreground runs past 1.25 of the height.
  cv::Mat merged = mask.clone();
  merged(cv::Rect(12, 60, 20, 20)).setTo(255);
  EXPECT_EQ(foot_from_foreground(merged, {10, 20, 20, 44, 0.9}, 0.25), std::nullopt);
  // Foreground down to the image's bottom edge: the feet may be cut off.
  cv::Mat cut(60, 60, CV_8UC1, cv::Scalar(0));
  cut(cv::Rect(10, 20, 20, 40)).setTo(255);
  EXPECT_EQ(foot_from_foreground(cut, {10, 20, 20, 38, 0.9}, 0.25), std::nullopt);
  // A box outside the mask, bad arguments.
  EXPECT_EQ(foot_from_foreground(mask, {100, 20, 20, 44, 0.9}, 0.25), std::nullopt);
  EXPECT_EQ(error_of([&] { foot_from_foreground(mask, {10, 20, 20, 44, 0.9}, 1.0); }),
            "foot_from_foreground: search must be in (0, 1), got 1");
  EXPECT_EQ(error_of([&] { foot_from_foreground(cv::Mat(), {10, 20, 20, 44, 0.9}, 0.25); }),
            "foot_from_foreground: mask must be a non-empty CV_8UC1 image, got 0x0 type 0");
}

TEST(Detection, IouOfKnownBoxes) {
  EXPECT_DOUBLE_EQ(iou({0, 0, 10, 10, 1}, {0, 0, 10, 10, 1}), 1.0);
  EXPECT_DOUBLE_EQ(iou({0, 0, 10, 10, 1}, {5, 0, 10, 10, 1}), 50.0 / 150.0);
  EXPECT_DOUBLE_EQ(iou({0, 0, 10, 10, 1}, {10, 0, 10, 10, 1}), 0.0);
  EXPECT_DOUBLE_EQ(iou({0, 0, 0, 0, 1}, {0, 0, 10, 10, 1}), 0.0);
}

TEST(Detection, NmsKeepsTheBestOfEachOverlappingGroup) {
  const std::vector<Detection> boxes = {
      {0, 0, 10, 10, 0.5},    // overlaps the next one by IoU 0.818: suppressed
      {1, 0, 10, 10, 0.9},    // kept first
      {50, 50, 10, 10, 0.3},  // alone: kept
      {5, 0, 10, 10, 0.8},    // IoU 0.43 with the 0.9 box: kept at threshold 0.5
  };
  const auto kept = non_maximum_suppression(boxes, 0.5);
  ASSERT_EQ(kept.size(), 3u);
  EXPECT_DOUBLE_EQ(kept[0].score, 0.9);
  EXPECT_DOUBLE_EQ(kept[1].score, 0.8);
  EXPECT_DOUBLE_EQ(kept[2].score, 0.3);
  // A stricter threshold suppresses the 0.8 box too.
  EXPECT_EQ(non_maximum_suppression(boxes, 0.4).size(), 2u);
}

TEST(Detection, NmsContainmentDropsNestedBoxes) {
  // A small box inside a big one: IoU 0.25, but all of the small box is inside the big one.
  const std::vector<Detection> boxes = {{0, 0, 20, 20, 0.9}, {5, 5, 10, 10, 0.95}};
  EXPECT_EQ(non_maximum_suppression(boxes, 0.4).size(), 2u);
  const auto kept = non_maximum_suppression(boxes, 0.4, 0.7);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_DOUBLE_EQ(kept[0].score, 0.95);
  // Half of the small box inside: kept at containment 0.7, dropped at 0.4.
  const std::vector<Detection> half = {{0, 0, 20, 20, 0.9}, {15, 5, 10, 10, 0.8}};
  EXPECT_EQ(non_maximum_suppression(half, 0.4, 0.7).size(), 2u);
  EXPECT_EQ(non_maximum_suppression(half, 0.4, 0.4).size(), 1u);
}

TEST(Detection, RegistryKnowsTheFourDetectors) {
  EXPECT_EQ(detector_names(), (std::vector<std::string>{"fused", "hog", "mog2", "onnx"}));
  for (const std::string name : {"fused", "hog", "mog2"})
    EXPECT_EQ(make_detector(name)->name(), name);
  EXPECT_EQ(error_of([] { make_detector("yolo"); }),
            "unknown detector 'yolo': known detectors are fused, hog, mog2, onnx");
}

TEST(Detection, BadParametersAreRejectedQuotingTheValue) {
  DetectorParams p;
  p.hog.upscale = -1;
  EXPECT_EQ(error_of([&] { make_detector("hog", p); }),
            "hog.upscale must be 0 (auto) or in (0, 8], got -1");
  p = {};
  p.hog.win_stride = 12;
  EXPECT_EQ(error_of([&] { make_detector("fused", p); }),
            "hog.win_stride must be a multiple of 8, >= 8, got 12");
  p = {};
  p.hog.roi_x = 0.5;
  p.hog.roi_w = 0.6;
  EXPECT_EQ(error_of([&] { make_detector("hog", p); }),
            "hog.roi_w must be in (0, 1 - roi_x], got 0.6 with roi_x 0.5");
  p = {};
  p.mog2.max_aspect = 0.5;
  EXPECT_EQ(error_of([&] { make_detector("mog2", p); }),
            "mog2.max_aspect must be >= min_aspect (0.8), got 0.5");
  p = {};
  p.fused.support_min = 1.5;
  EXPECT_EQ(error_of([&] { make_detector("fused", p); }),
            "fused.support_min must be in [0, 1], got 1.5");
  p = {};
  EXPECT_EQ(error_of([&] { make_detector("onnx", p); }),
            "onnx.model must name an .onnx file, got an empty path");
  p.onnx.model = "/nonexistent/model.onnx";
  EXPECT_EQ(error_of([&] { make_detector("onnx", p); }),
            "onnx model '/nonexistent/model.onnx' does not exist or cannot be read");
  p.onnx.layout = "yolov9";
  EXPECT_EQ(error_of([&] { make_detector("onnx", p); }),
            "onnx.layout must be 'auto', 'yolov5' or 'yolov8', got 'yolov9'");
}

TEST(Detection, WrongImageTypeIsRejected) {
  auto hog = make_detector("hog");
  const cv::Mat f32(64, 64, CV_32FC3, cv::Scalar(0));
  EXPECT_EQ(error_of([&] { hog->detect(f32); }),
            "image must be a non-empty CV_8UC3 (BGR) or CV_8UC1 image, got 64x64 type 21");
  EXPECT_EQ(error_of([&] { hog->detect(cv::Mat()); }),
            "image must be a non-empty CV_8UC3 (BGR) or CV_8UC1 image, got 0x0 type 0");
}

// A static textured background with two coloured rectangles ("people") moving across it, each
// casting a shadow (the background darkened to 60 %) beside its feet. Coordinates are even so
// that MOG2's half-scale mask maps back to the exact pixels.
class SyntheticScene {
 public:
  static constexpr int kW = 320, kH = 240;
  SyntheticScene() : background_(kH, kW, CV_8UC3) {
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> grey(90, 170);
    cv::Mat small(kH / 8, kW / 8, CV_8UC3);
    for (int y = 0; y < small.rows; ++y)
      for (int x = 0; x < small.cols; ++x) {
        const int g = grey(rng);
        small.at<cv::Vec3b>(y, x) =
            cv::Vec3b(static_cast<uchar>(g), static_cast<uchar>(g + 5), static_cast<uchar>(g - 5));
      }
    cv::resize(small, background_, background_.size(), 0, 0, cv::INTER_NEAREST);
  }
  // The people's boxes at frame k (k < 0: nobody).
  static std::vector<cv::Rect> people(int k) {
    if (k < 0) return {};
    return {cv::Rect(20 + 4 * k, 60, 24, 60), cv::Rect(260 - 4 * k, 140, 26, 64)};
  }
  cv::Mat frame(int k) const {
    cv::Mat f = background_.clone();
    const cv::Scalar colours[] = {cv::Scalar(40, 200, 60), cv::Scalar(200, 40, 160)};
    const auto boxes = people(k);
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      const cv::Rect& b = boxes[i];
      const cv::Rect shadow(b.x + b.width, b.y + b.height - 12, 30, 12);
      f(shadow) = background_(shadow) * 0.6;
      f(b).setTo(colours[i]);
    }
    return f;
  }

 private:
  cv::Mat background_;
};

// The detection best overlapping `r` and its IoU.
std::pair<Detection, double> best_match(const std::vector<Detection>& dets, const cv::Rect& r) {
  const Detection target{double(r.x), double(r.y), double(r.width), double(r.height), 1};
  std::pair<Detection, double> best{{}, 0};
  for (const Detection& d : dets)
    if (iou(d, target) > best.second) best = {d, iou(d, target)};
  return best;
}

TEST(Detection, Mog2FindsTheMovingRectanglesWithoutTheirShadows) {
  const SyntheticScene scene;
  auto mog2 = make_detector("mog2");
  for (int k = -60; k < 0; ++k) EXPECT_TRUE(mog2->detect(scene.frame(k)).empty());
  for (int k = 0; k < 20; ++k) {
    const auto dets = mog2->detect(scene.frame(k));
    if (k < 2) continue;  // the first frames still learn
    ASSERT_EQ(dets.size(), 2u) << "frame " << k;
    for (const cv::Rect& r : SyntheticScene::people(k)) {
      const auto [d, overlap] = best_match(dets, r);
      // The box is the rectangle's to the pixel: the shadow beside it is not foreground.
      EXPECT_NEAR(d.x, r.x, 2) << "frame " << k;
      EXPECT_NEAR(d.y, r.y, 2) << "frame " << k;
      EXPECT_NEAR(d.w, r.width, 2) << "frame " << k;
      EXPECT_NEAR(d.h, r.height, 2) << "frame " << k;
      EXPECT_GT(d.score, 0.9);
      EXPECT_LE(d.score, 1.0);
    }
  }
  // reset() forgets the background: the next frame is the new background, nothing is found.
  mog2->reset();
  EXPECT_TRUE(mog2->detect(scene.frame(5)).empty());
}

TEST(Detection, TheSceneCastsShadowsThatMog2LabelsShadow) {
  // The previous test means something only if MOG2 sees the shadows: its raw mask labels them
  // 127 (and the rectangles 255), and the detector must threshold them away.
  const SyntheticScene scene;
  auto mog2 = cv::createBackgroundSubtractorMOG2(500, 16, true);
  cv::Mat mask;
  for (int k = -60; k < 10; ++k) mog2->apply(scene.frame(k), mask);
  const cv::Rect r = SyntheticScene::people(9)[0];
  EXPECT_EQ(mask.at<uchar>(r.y + r.height / 2, r.x + r.width / 2), 255);
  EXPECT_EQ(mask.at<uchar>(r.y + r.height - 6, r.x + r.width + 15), 127);
}

TEST(Detection, FusedProposesForegroundThatHogMissesWithALowScore) {
  // With HOG silenced (no window reaches the margin), fused proposes the rectangles from the
  // foreground alone, scored at most proposal_max, so that a tracker uses them only to continue
  // tracks.
  const SyntheticScene scene;
  DetectorParams p;
  p.hog.hit_threshold = 1e3;
  auto fused = make_detector("fused", p);
  for (int k = -60; k < 0; ++k) EXPECT_TRUE(fused->detect(scene.frame(k)).empty());
  for (int k = 0; k < 20; ++k) {
    const auto dets = fused->detect(scene.frame(k));
    if (k < 2) continue;
    for (const cv::Rect& r : SyntheticScene::people(k)) {
      const auto [d, overlap] = best_match(dets, r);
      EXPECT_NEAR(d.x, r.x, 2) << "frame " << k;
      EXPECT_NEAR(d.y, r.y, 2) << "frame " << k;
      EXPECT_NEAR(d.w, r.width, 2) << "frame " << k;
      EXPECT_NEAR(d.h, r.height, 2) << "frame " << k;
      EXPECT_LE(d.score, p.fused.proposal_max);
      EXPECT_GT(d.score, 0.9 * p.fused.proposal_max);
    }
  }
}

}  // namespace
}  // namespace emonav
