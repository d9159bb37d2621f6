// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// Assignment, camera calibration and tracking (assignment.hpp, camera.hpp, tracking.hpp).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/typing.h>

#include <algorithm>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "emonav/assignment.hpp"
#include "emonav/camera.hpp"
#include "emonav/tracking.hpp"
#include "perception_arrays.hpp"

namespace emonav::bindings {

namespace {

std::array<double, 9> matrix_of(const DoubleArray& a) {
  EMONAV_CHECK(a.ndim() == 2 && a.shape(0) == 3 && a.shape(1) == 3,
               "homography must have shape (3, 3), got " << shape_of(a));
  std::array<double, 9> h{};
  std::copy(a.data(), a.data() + 9, h.begin());
  return h;
}

py::array_t<double> matrix_array(const std::array<double, 9>& h) {
  py::array_t<double> out({py::ssize_t{3}, py::ssize_t{3}});
  std::copy(h.begin(), h.end(), out.mutable_data());
  return out;
}

// Row-major (R, C) cost → (rows, cols) index arrays of the matched pairs, by row (scipy's form).
py::typing::Tuple<py::array_t<long>, py::array_t<long>> matching(const Assignment& a) {
  std::vector<long> rows, cols;
  for (std::size_t i = 0; i < a.row_to_col.size(); ++i)
    if (a.row_to_col[i] >= 0) {
      rows.push_back(static_cast<long>(i));
      cols.push_back(a.row_to_col[i]);
    }
  return py::make_tuple(py::array_t<long>(static_cast<py::ssize_t>(rows.size()), rows.data()),
                        py::array_t<long>(static_cast<py::ssize_t>(cols.size()), cols.data()));
}

std::vector<double> cost_of(const DoubleArray& cost, int& rows, int& cols) {
  EMONAV_CHECK(cost.ndim() == 2, "cost must have shape (R, C), got " << shape_of(cost));
  rows = static_cast<int>(cost.shape(0));
  cols = static_cast<int>(cost.shape(1));
  return std::vector<double>(cost.data(), cost.data() + cost.size());
}

void bind_assignment(py::module_& m) {
  m.def(
      "solve_assignment",
      [](const DoubleArray& cost) {
        int rows = 0, cols = 0;
        const std::vector<double> c = cost_of(cost, rows, cols);
        return matching(solve_assignment(c, rows, cols));
      },
      py::arg("cost"),
      "Minimum-cost assignment of an (R, C) cost matrix (+inf: forbidden).\n\n"
      "Returns (rows, cols) int64 index arrays, by row, like\n"
      "scipy.optimize.linear_sum_assignment.");
  m.def(
      "solve_assignment_limited",
      [](const DoubleArray& cost, double max_cost) {
        int rows = 0, cols = 0;
        const std::vector<double> c = cost_of(cost, rows, cols);
        return matching(solve_assignment_limited(c, rows, cols, max_cost));
      },
      py::arg("cost"), py::arg("max_cost"),
      "Minimum-cost partial matching: pairs costing >= max_cost are never matched.\n\n"
      "Minimises the sum of (cost - max_cost) over the pairs; returns (rows, cols)\n"
      "int64 index arrays, by row.");
}

void bind_camera(py::module_& m) {
  py::class_<Homography>(m, "Homography", "Image → ground homography (see camera.hpp).")
      .def(py::init<>())
      .def(py::init([](const DoubleArray& h) { return Homography(matrix_of(h)); }),
           py::arg("matrix"))
      .def_property_readonly("matrix", [](const Homography& h) { return matrix_array(h.matrix()); })
      .def(
          "to_ground",
          [](const Homography& h, const DoubleArray& px) {
            const auto p = points(px, "pixels");
            return to_array(p.size(), [&](std::size_t i) { return h.to_ground(p[i]); });
          },
          py::arg("pixels"), "(N, 2) pixels (u, v) → (N, 2) ground points [m].")
      .def(
          "to_image",
          [](const Homography& h, const DoubleArray& g) {
            const auto p = points(g, "ground");
            return to_array(p.size(), [&](std::size_t i) { return h.to_image(p[i]); });
          },
          py::arg("ground"), "(N, 2) ground points [m] → (N, 2) pixels (u, v).")
      .def("inverse", &Homography::inverse);

  py::enum_<CalibrationMethod>(m, "CalibrationMethod")
      .value("least_squares", CalibrationMethod::least_squares)
      .value("ransac", CalibrationMethod::ransac);
  py::enum_<PixelOrder>(m, "PixelOrder")
      .value("uv", PixelOrder::uv)
      .value("row_col", PixelOrder::row_col);

  py::class_<CalibrationParams>(m, "CalibrationParams", "Parameters of calibrate (camera.hpp).")
      .def(py::init<>())
      .def_readwrite("method", &CalibrationParams::method)
      .def_readwrite("ransac_threshold_m", &CalibrationParams::ransac_threshold_m)
      .def_readwrite("ransac_iterations", &CalibrationParams::ransac_iterations)
      .def_readwrite("ransac_confidence", &CalibrationParams::ransac_confidence)
      .def("validate", &CalibrationParams::validate);

  py::class_<CalibrationResult>(m, "CalibrationResult", "A fitted homography and its errors.")
      .def(py::init<>())
      .def_readwrite("homography", &CalibrationResult::homography)
      .def_readwrite("rms_error_m", &CalibrationResult::rms_error_m)
      .def_readwrite("median_error_m", &CalibrationResult::median_error_m)
      .def_readwrite("max_error_m", &CalibrationResult::max_error_m)
      .def_readwrite("rms_error_px", &CalibrationResult::rms_error_px)
      .def_readwrite("points", &CalibrationResult::points)
      .def_readwrite("inliers", &CalibrationResult::inliers);

  m.def(
      "calibrate",
      [](const DoubleArray& image_px, const DoubleArray& ground_m, const CalibrationParams& p) {
        const auto img = points(image_px, "image_px");
        const auto gnd = points(ground_m, "ground_m", static_cast<py::ssize_t>(img.size()));
        return calibrate(img, gnd, p);
      },
      py::arg("image_px"), py::arg("ground_m"), py::arg("params"));
  m.def("save_calibration", &save_calibration, py::arg("json_path"), py::arg("result"));
  m.def("load_calibration", &load_calibration, py::arg("path"), py::arg("order") = PixelOrder::uv);
}

void bind_tracker_params(py::module_& m) {
  py::class_<TrackerParams>(m, "TrackerParams", "Tracker parameters (see tracking.hpp).")
      .def(py::init<>())
      .def_readwrite("high_score", &TrackerParams::high_score)
      .def_readwrite("low_score", &TrackerParams::low_score)
      .def_readwrite("new_track_score", &TrackerParams::new_track_score)
      .def_readwrite("match_iou_high", &TrackerParams::match_iou_high)
      .def_readwrite("match_iou_low", &TrackerParams::match_iou_low)
      .def_readwrite("match_iou_tentative", &TrackerParams::match_iou_tentative)
      .def_readwrite("reacquire_gate", &TrackerParams::reacquire_gate)
      .def_readwrite("ground_gate", &TrackerParams::ground_gate)
      .def_readwrite("direction_weight", &TrackerParams::direction_weight)
      .def_readwrite("fuse_score", &TrackerParams::fuse_score)
      .def_readwrite("duplicate_iou", &TrackerParams::duplicate_iou)
      .def_readwrite("min_hits", &TrackerParams::min_hits)
      .def_readwrite("max_coast", &TrackerParams::max_coast)
      .def_readwrite("reid_memory", &TrackerParams::reid_memory)
      .def_readwrite("reid_gate", &TrackerParams::reid_gate)
      .def_readwrite("std_weight_position", &TrackerParams::std_weight_position)
      .def_readwrite("std_weight_velocity", &TrackerParams::std_weight_velocity)
      .def_readwrite("noise_frame_interval", &TrackerParams::noise_frame_interval)
      .def_readwrite("ground_accel_psd", &TrackerParams::ground_accel_psd)
      .def_readwrite("ground_init_speed_sigma", &TrackerParams::ground_init_speed_sigma)
      .def("validate", &TrackerParams::validate);
}

void bind_tracker(py::module_& m) {
  py::class_<TrackFrame>(m, "TrackFrame", "Tracks as arrays over K tracks, in id order.")
      .def_readonly("ids", &TrackFrame::ids, "(K,) int64 track ids")
      .def_readonly("boxes", &TrackFrame::boxes, "(K, 4) float64 filtered boxes x, y, w, h [px]")
      .def_readonly("scores", &TrackFrame::scores, "(K,) score of each last matched detection")
      .def_readonly("positions", &TrackFrame::positions,
                    "(K, 2) ground positions [m] (bottom-centre pixels without a homography)")
      .def_readonly("velocities", &TrackFrame::velocities,
                    "(K, 2) ground velocities [m/s] ([px/s] without a homography)")
      .def_readonly("hits", &TrackFrame::hits, "(K,) int64 detections matched so far")
      .def_readonly("time_since_update", &TrackFrame::time_since_update,
                    "(K,) seconds since each track's last detection")
      .def_readonly("confirmed", &TrackFrame::confirmed, "(K,) bool")
      .def("__len__", [](const TrackFrame& f) { return f.ids.size(); });

  py::class_<Tracker>(m, "Tracker", "ByteTrack-style tracker with ground-plane filters.")
      .def(py::init([](const TrackerParams& p, const std::optional<Homography>& h) {
             return Tracker(p, h);
           }),
           py::arg("params"), py::arg("homography") = py::none())
      .def(
          "update",
          [](Tracker& tr, double t, const DoubleArray& dets) {
            const std::vector<Detection> d = detections_of(dets);
            std::vector<TrackState> out;
            {
              py::gil_scoped_release release;
              out = tr.update(t, d);
            }
            return track_frame(out);
          },
          py::arg("t"), py::arg("detections"),
          "One frame at time t [s]: detections (N, 5) [x, y, w, h, score].\n\n"
          "Returns the confirmed tracks matched this frame.")
      .def(
          "tracks", [](const Tracker& tr) { return track_frame(tr.tracks()); },
          "Every live track (tentative and coasting included).")
      .def(
          "lost", [](const Tracker& tr) { return track_frame(tr.lost()); },
          "The lost tracks: ended, remembered reid_memory seconds for re-identification.")
      .def("set_image_size", &Tracker::set_image_size, py::arg("width"), py::arg("height"),
           "The detections' image size [px]: lost tracks predicted out of it are forgotten.")
      .def("reset", &Tracker::reset)
      .def_property_readonly("params", &Tracker::params)
      .def_property_readonly("homography", &Tracker::homography);
}

}  // namespace

void bind_tracking(py::module_& m) {
  bind_assignment(m);
  bind_camera(m);
  bind_tracker_params(m);
  bind_tracker(m);
}

}  // namespace emonav::bindings
