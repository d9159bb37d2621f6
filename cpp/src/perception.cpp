// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/perception.hpp"

#include <algorithm>
#include <chrono>
#include <numeric>

#include "emonav/error.hpp"

namespace emonav {

namespace {
double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}
}  // namespace

Perception::Perception(const PerceptionParams& params, std::optional<Homography> ground)
    : params_(params),
      ground_(std::move(ground)),
      detector_(make_detector(params.detector, params.detection)),
      tracker_(params.tracking, ground_) {}

const std::vector<TrackState>& Perception::process(const cv::Mat& image_bgr, double time) {
  EMONAV_CHECK(!image_bgr.empty(), "perception: the frame at time " << time << " is empty");
  const auto t0 = std::chrono::steady_clock::now();
  detections_ = detector_->detect(image_bgr);
  timing_.detect_ms = ms_since(t0);
  const auto t1 = std::chrono::steady_clock::now();
  tracker_.set_image_size(image_bgr.cols, image_bgr.rows);
  tracks_ = tracker_.update(time, detections_);
  timing_.track_ms = ms_since(t1);
  return tracks_;
}

void Perception::reset() {
  detector_->reset();
  tracker_.reset();
  detections_.clear();
  tracks_.clear();
  timing_ = {};
}

GroundFrame frame_of(double time, const std::vector<TrackState>& tracks) {
  std::vector<std::size_t> order(tracks.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return tracks[a].id < tracks[b].id; });
  GroundFrame out;
  out.time = time;
  for (std::size_t i : order) {
    out.ids.push_back(tracks[i].id);
    out.positions.push_back(tracks[i].position);
    out.velocities.push_back(tracks[i].velocity);
  }
  return out;
}

long run_perception(FrameSource& source, Perception& perception,
                    const std::function<bool(long, double, const cv::Mat&,
                                             const std::vector<TrackState>&)>& on_frame) {
  cv::Mat image;
  long index = 0, processed = 0;
  double time = 0;
  while (source.read(image, index, time)) {
    const std::vector<TrackState>& tracks = perception.process(image, time);
    ++processed;
    if (on_frame && !on_frame(index, time, image, tracks)) break;
  }
  return processed;
}

}  // namespace emonav
