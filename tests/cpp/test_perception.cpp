// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/perception.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "emonav/error.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

using testing::error_of;

// Image → ground: 40 px per metre, the origin at pixel (40, 440), y up.
const Homography kGround({1 / 40.0, 0, -1, 0, -1 / 40.0, 11, 0, 0, 1});

// A textured background with a block person whose feet stand at `feet_W` [m].
cv::Mat frame_with_walker(const cv::Mat& background, const Vec2& feet_W) {
  cv::Mat img = background.clone();
  const Vec2 f = kGround.to_image(feet_W);
  cv::rectangle(img, cv::Point(int(std::lround(f.x - 12)), int(std::lround(f.y - 60))),
                cv::Point(int(std::lround(f.x + 12)), int(std::lround(f.y))),
                cv::Scalar(40, 40, 200), cv::FILLED);
  return img;
}

TEST(Perception, AWalkerBecomesOneTrackWithItsGroundPositionAndVelocity) {
  cv::Mat background(480, 640, CV_8UC3);
  cv::randu(background, cv::Scalar(100, 100, 100), cv::Scalar(140, 140, 140));
  cv::GaussianBlur(background, background, cv::Size(9, 9), 0);
  PerceptionParams params;
  params.detector = "mog2";
  Perception perception(params, kGround);
  std::map<long, int> seen;
  Vec2 last_p, last_v;
  for (int k = 0; k < 60; ++k) {
    const double t = k / 10.0;
    const Vec2 truth{2.0 + 1.2 * t, 5.0};  // 1.2 m/s along x
    const std::vector<TrackState>& tracks =
        perception.process(frame_with_walker(background, truth), t);
    for (const TrackState& s : tracks) {
      ++seen[s.id];
      last_p = s.position;
      last_v = s.velocity;
      // Once MOG2 has learnt the background and the ground filter has settled: within 8 px
      // (0.2 m at 40 px/m) of the feet, the closing kernel and half-scale subtraction included.
      if (k >= 30) {
        EXPECT_LT(norm(s.position - truth), 0.2) << "frame " << k;
      }
    }
    EXPECT_LE(perception.timing().detect_ms + perception.timing().track_ms, 1e4);
  }
  ASSERT_EQ(seen.size(), 1u);  // one id from first to last
  EXPECT_GT(seen.begin()->second, 30);
  EXPECT_NEAR(last_v.x, 1.2, 0.15);
  EXPECT_NEAR(last_v.y, 0.0, 0.15);
  const GroundFrame frame = frame_of(5.9, perception.tracks());
  ASSERT_EQ(frame.ids.size(), 1u);
  EXPECT_EQ(frame.positions[0], last_p);
  perception.reset();
  EXPECT_TRUE(perception.tracks().empty());
  EXPECT_TRUE(perception.tracker().tracks().empty());
}

TEST(Perception, FrameOfOrdersTracksById) {
  std::vector<TrackState> tracks(3);
  tracks[0].id = 9;
  tracks[1].id = 2;
  tracks[2].id = 5;
  for (std::size_t i = 0; i < 3; ++i) tracks[i].position = {double(i), 0};
  const GroundFrame f = frame_of(1.5, tracks);
  EXPECT_EQ(f.ids, (std::vector<long>{2, 5, 9}));
  EXPECT_EQ(f.positions[0], Vec2(1, 0));
  EXPECT_EQ(f.time, 1.5);
}

TEST(Perception, BadInputIsRejectedNamingIt) {
  PerceptionParams params;
  params.detector = "yolo";
  EXPECT_EQ(error_of([&] { Perception p(params); }),
            "unknown detector 'yolo': known detectors are fused, hog, mog2, onnx");
  params.detector = "mog2";
  Perception p(params);
  EXPECT_EQ(error_of([&] { p.process(cv::Mat(), 0.0); }),
            "perception: the frame at time 0 is empty");
}

}  // namespace
}  // namespace emonav
