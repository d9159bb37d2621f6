// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
// NumPy ↔ C++ conversions of the perception bindings (bind_detection, bind_tracking,
// bind_perception): images without copies, detections as (N, 5) arrays, tracks as a struct of
// arrays built in C++.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "arrays.hpp"
#include "emonav/detection_types.hpp"
#include "emonav/tracking.hpp"

namespace emonav::bindings {

using ImageArray = py::array_t<std::uint8_t>;

// An (H, W, 3) or (H, W) uint8 C-contiguous array as a cv::Mat over the same memory (no copy).
inline cv::Mat image_view(const py::array& image) {
  EMONAV_CHECK(
      image.dtype().kind() == 'u' && image.itemsize() == 1,
      "image must be a uint8 array, got dtype " << py::str(image.dtype()).cast<std::string>());
  EMONAV_CHECK((image.ndim() == 3 && image.shape(2) == 3) || image.ndim() == 2,
               "image must have shape (H, W, 3) (BGR) or (H, W), got " << shape_of(image));
  EMONAV_CHECK(image.shape(0) > 0 && image.shape(1) > 0,
               "image must not be empty, got " << shape_of(image));
  EMONAV_CHECK(image.flags() & py::array::c_style,
               "image must be C-contiguous (np.ascontiguousarray), got strides of another layout");
  const int type = image.ndim() == 3 ? CV_8UC3 : CV_8UC1;
  return cv::Mat(static_cast<int>(image.shape(0)), static_cast<int>(image.shape(1)), type,
                 const_cast<void*>(image.data()));
}

// Detections as an (N, 5) float64 array [x, y, w, h, score].
inline py::array_t<double> detections_array(const std::vector<Detection>& dets) {
  py::array_t<double> out({static_cast<py::ssize_t>(dets.size()), py::ssize_t{5}});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < dets.size(); ++i) {
    const auto k = static_cast<py::ssize_t>(i);
    w(k, 0) = dets[i].x;
    w(k, 1) = dets[i].y;
    w(k, 2) = dets[i].w;
    w(k, 3) = dets[i].h;
    w(k, 4) = dets[i].score;
  }
  return out;
}

// A frame as an (H, W, 3) uint8 array that owns the cv::Mat's pixels (no copy).
inline ImageArray frame_array(cv::Mat frame) {
  auto* owner = new cv::Mat(std::move(frame));
  py::capsule free_when_done(owner, [](void* p) { delete static_cast<cv::Mat*>(p); });
  return ImageArray({static_cast<py::ssize_t>(owner->rows), static_cast<py::ssize_t>(owner->cols),
                     py::ssize_t{3}},
                    {static_cast<py::ssize_t>(owner->step[0]), py::ssize_t{3}, py::ssize_t{1}},
                    owner->data, free_when_done);
}

// Tracks as a struct of arrays over K tracks, built in C++.
struct TrackFrame {
  py::array_t<long> ids;                  // (K,)
  py::array_t<double> boxes;              // (K, 4) x, y, w, h [px]
  py::array_t<double> scores;             // (K,)
  py::array_t<double> positions;          // (K, 2)
  py::array_t<double> velocities;         // (K, 2)
  py::array_t<long> hits;                 // (K,)
  py::array_t<double> time_since_update;  // (K,)
  py::array_t<bool> confirmed;            // (K,)
};

inline TrackFrame track_frame(const std::vector<TrackState>& ts) {
  const auto k = static_cast<py::ssize_t>(ts.size());
  TrackFrame f{py::array_t<long>(k),
               py::array_t<double>({k, py::ssize_t{4}}),
               py::array_t<double>(k),
               to_array(ts.size(), [&](std::size_t i) { return ts[i].position; }),
               to_array(ts.size(), [&](std::size_t i) { return ts[i].velocity; }),
               py::array_t<long>(k),
               py::array_t<double>(k),
               py::array_t<bool>(k)};
  auto b = f.boxes.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < k; ++i) {
    const TrackState& s = ts[static_cast<std::size_t>(i)];
    f.ids.mutable_at(i) = s.id;
    b(i, 0) = s.box.x;
    b(i, 1) = s.box.y;
    b(i, 2) = s.box.w;
    b(i, 3) = s.box.h;
    f.scores.mutable_at(i) = s.box.score;
    f.hits.mutable_at(i) = s.hits;
    f.time_since_update.mutable_at(i) = s.time_since_update;
    f.confirmed.mutable_at(i) = s.confirmed;
  }
  return f;
}

// (N, 5) [x, y, w, h, score] → detections (values are checked by the tracker, naming the row).
inline std::vector<Detection> detections_of(const DoubleArray& a) {
  EMONAV_CHECK(a.ndim() == 2 && a.shape(1) == 5,
               "detections must have shape (N, 5) [x, y, w, h, score], got " << shape_of(a));
  auto r = a.unchecked<2>();
  std::vector<Detection> out(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    out[static_cast<std::size_t>(i)] = {r(i, 0), r(i, 1), r(i, 2), r(i, 3), r(i, 4)};
  return out;
}

}  // namespace emonav::bindings
