// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
//
// Video → tracks → emotions, from C++ alone (the embedded loop): every frame of a video or a
// folder of frames goes through emonav::Perception (detector, tracker, the camera's image →
// ground homography), and each frame's confirmed tracks go to EnkfEstimator::update; at the end
// it prints each track's motion parameters and TEM label.
//
//   track_example SOURCE FPS CALIBRATION.json [DETECTOR]
//   track_example --self-test     (renders a synthetic sequence of two walkers and checks it)
//
// The self-test exits 1 unless both walkers are tracked with one id each and their ground
// speeds are right to 0.2 m/s. Build: link emonav::emonav.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "emonav/emonav.hpp"

namespace {

// Image → ground: 40 px per metre, the origin at pixel (40, 440), y up.
const emonav::Homography kSynthetic({1 / 40.0, 0, -1, 0, -1 / 40.0, 11, 0, 0, 1});

// Two walkers at 1.5 m/s towards each other along y = 5 m and y = 6 m, 10 fps, 5 s.
std::string render_self_test() {
  const auto dir = std::filesystem::temp_directory_path() / "emonav_track_example";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  cv::Mat bg(480, 640, CV_8UC3);
  cv::randu(bg, cv::Scalar(100, 100, 100), cv::Scalar(140, 140, 140));
  cv::GaussianBlur(bg, bg, cv::Size(9, 9), 0);
  for (int k = 0; k < 50; ++k) {
    cv::Mat img = bg.clone();
    const double t = k / 10.0;
    const emonav::Vec2 feet[2] = {kSynthetic.to_image({1.0 + 1.5 * t, 5.0}),
                                  kSynthetic.to_image({13.0 - 1.5 * t, 6.0})};
    for (const emonav::Vec2& f : feet)
      cv::rectangle(img, cv::Point(int(f.x - 12), int(f.y - 60)),
                    cv::Point(int(f.x + 12), int(f.y)), cv::Scalar(40, 40, 200), cv::FILLED);
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", k + 1);
    cv::imwrite((dir / name).string(), img);
  }
  return dir.string();
}

}  // namespace

int main(int argc, char** argv) {
  const bool self_test = argc == 2 && std::string(argv[1]) == "--self-test";
  if (!self_test && argc < 4) {
    std::fprintf(stderr, "usage: %s SOURCE FPS CALIBRATION.json [DETECTOR] | --self-test\n",
                 argv[0]);
    return 2;
  }
  try {
    const std::string source = self_test ? render_self_test() : argv[1];
    const double fps = self_test ? 10.0 : std::stod(argv[2]);
    const emonav::Homography ground =
        self_test ? kSynthetic : emonav::load_calibration(argv[3]).homography;
    emonav::PerceptionParams params;
    params.detector = self_test ? "mog2" : (argc > 4 ? argv[4] : "fused");
    emonav::Perception perception(params, ground);
    emonav::FrameSource frames(source, fps);
    emonav::EnkfEstimator estimator;
    std::map<long, std::vector<double>> speeds;  // ground speed of each track, per frame
    const long n = emonav::run_perception(
        frames, perception,
        [&](long, double time, const cv::Mat&, const std::vector<emonav::TrackState>& tracks) {
          const emonav::GroundFrame frame = emonav::frame_of(time, tracks);
          std::vector<emonav::Observation> obs;
          for (std::size_t i = 0; i < frame.ids.size(); ++i) {
            obs.push_back({frame.ids[i], frame.positions[i]});
            speeds[frame.ids[i]].push_back(emonav::norm(frame.velocities[i]));
          }
          estimator.update(time, obs);
          return true;
        });
    std::printf("%ld frames, %zu tracks\n", n, speeds.size());
    for (const emonav::PedestrianEstimate& e : estimator.estimates()) {
      const emonav::EmotionVector E = emonav::Tem{}({e.tau, e.radius, e.speed});
      std::printf("track %ld: tau %.2f s, r %.2f m, s %.2f m/s -> %s%s\n", e.id, e.tau, e.radius,
                  e.speed, emonav::to_string(emonav::label(E)), e.converged ? "" : " (converging)");
    }
    if (!self_test) return 0;
    // Both walkers, one id each (MOG2 needs a few frames to learn the background first).
    int good = 0;
    for (const auto& [id, s] : speeds) {
      if (s.size() < 30) continue;
      const double last = s.back();
      std::printf("self-test: track %ld seen %zu frames, ground speed %.2f m/s\n", id, s.size(),
                  last);
      if (std::fabs(last - 1.5) < 0.2) ++good;
    }
    if (good != 2) {
      std::fprintf(stderr, "self-test failed: %d of 2 walkers tracked at 1.5 m/s\n", good);
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
