// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// Timing hooks of `emonav bench perf` and `emonav bench track` (private, underscored): the probes
// of emonav/perf_probes.hpp, which time their loops in C++ so that Python's call overhead does not
// count. Each hook converts its arguments and runs the probe without the GIL.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>
#include <vector>

#include "arrays.hpp"
#include "emonav/perf_probes.hpp"
#include "perception_arrays.hpp"

namespace emonav::bindings {

namespace {

ObstacleMap map_or_empty(const std::optional<ObstacleMap>& obstacles) {
  return obstacles ? *obstacles : ObstacleMap{};
}

void bind_planner_probes(py::module_& m) {
  m.def(
      "_time_spacetime_plans",
      [](std::size_t pedestrians, const std::optional<ObstacleMap>& obstacles, int repeats) {
        const ObstacleMap map = map_or_empty(obstacles);
        py::gil_scoped_release release;
        return perf::time_spacetime_plans(pedestrians, map, repeats);
      },
      py::arg("pedestrians"), py::arg("obstacles") = py::none(), py::arg("repeats") = 3);
  m.def(
      "_time_gvo_plans",
      [](std::size_t pedestrians, const std::optional<ObstacleMap>& obstacles, int repeats,
         const GvoParams& params) {
        const ObstacleMap map = map_or_empty(obstacles);
        py::gil_scoped_release release;
        return perf::time_gvo_plans(pedestrians, map, repeats, params);
      },
      py::arg("pedestrians"), py::arg("obstacles") = py::none(), py::arg("repeats") = 5,
      py::arg("params") = GvoParams{});
  m.def(
      "_time_navigator_steps",
      [](std::size_t pedestrians, const std::optional<ObstacleMap>& obstacles, int steps,
         bool look_ahead) {
        const ObstacleMap map = map_or_empty(obstacles);
        py::gil_scoped_release release;
        return perf::time_navigator_steps(pedestrians, map, steps, look_ahead);
      },
      py::arg("pedestrians"), py::arg("obstacles") = py::none(), py::arg("steps") = 200,
      py::arg("look_ahead") = false);
}

void bind_estimation_probes(py::module_& m) {
  m.def(
      "_time_orca_queries",
      [](const DoubleArray& positions, const DoubleArray& velocities, const EnkfParams& p,
         int repeats) {
        const auto pos = points(positions, "positions");
        const auto vel = points(velocities, "velocities", static_cast<py::ssize_t>(pos.size()));
        py::gil_scoped_release release;
        return perf::time_orca_queries(pos, vel, p, repeats);
      },
      py::arg("positions"), py::arg("velocities"), py::arg("params"), py::arg("repeats"));
  m.def(
      "_time_prediction",
      [](Predictor& pr, const DoubleArray& positions, const DoubleArray& velocities, double horizon,
         double dt, int repeats) {
        const auto pos = points(positions, "positions");
        const auto vel = points(velocities, "velocities", static_cast<py::ssize_t>(pos.size()));
        py::gil_scoped_release release;
        return perf::time_prediction(pr, pos, vel, horizon, dt, repeats);
      },
      py::arg("predictor"), py::arg("positions"), py::arg("velocities"), py::arg("horizon"),
      py::arg("dt"), py::arg("repeats"));
}

void bind_tracking_probes(py::module_& m) {
  // Frames are (N, 5) arrays [x, y, w, h, score] at times 0, dt, 2 dt, ….
  m.def(
      "_time_tracker",
      [](const TrackerParams& p, const std::optional<Homography>& h,
         const std::vector<DoubleArray>& frames, double dt, int repeats) {
        std::vector<std::vector<Detection>> dets;
        for (const DoubleArray& f : frames) dets.push_back(detections_of(f));
        py::gil_scoped_release release;
        return perf::time_tracker(p, h, dets, dt, repeats);
      },
      py::arg("params"), py::arg("homography"), py::arg("frames"), py::arg("dt"),
      py::arg("repeats"));
}

}  // namespace

void bind_bench(py::module_& m) {
  bind_planner_probes(m);
  bind_estimation_probes(m);
  bind_tracking_probes(m);
}

}  // namespace emonav::bindings
