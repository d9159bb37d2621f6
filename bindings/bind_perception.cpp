// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// emonav::Perception (perception.hpp): one call per frame, detection + tracking + projection.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "emonav/perception.hpp"
#include "perception_arrays.hpp"

namespace py = pybind11;

namespace emonav::bindings {

void bind_perception(py::module_& m) {
  py::class_<PerceptionParams>(m, "PerceptionParams", "Detector name and parameters, tracker.")
      .def(py::init<>())
      .def_readwrite("detector", &PerceptionParams::detector, "a name from detector_names()")
      .def_readwrite("detection", &PerceptionParams::detection, "DetectorParams")
      .def_readwrite("tracking", &PerceptionParams::tracking, "TrackerParams");

  py::class_<Perception>(m, "Perception",
                         "Video → ground-plane tracks, one frame a call (perception.hpp).")
      .def(py::init([](const PerceptionParams& params, const py::object& ground) {
             std::optional<Homography> h;
             if (!ground.is_none()) h = ground.cast<Homography>();
             return Perception(params, h);
           }),
           py::arg("params") = PerceptionParams{}, py::arg("ground") = py::none())
      .def(
          "process",
          [](Perception& p, const py::array& image, double time) {
            const cv::Mat view = image_view(image);
            std::vector<TrackState> tracks;
            {
              py::gil_scoped_release release;
              tracks = p.process(view, time);
            }
            return track_frame(tracks);
          },
          py::arg("image"), py::arg("time"),
          "Detects and tracks one (H, W, 3) uint8 BGR frame at `time` [s]; returns the\n"
          "TrackFrame of the confirmed tracks updated by a detection in this frame.")
      .def(
          "live", [](const Perception& p) { return track_frame(p.tracker().tracks()); },
          "TrackFrame of every live track (tentative and coasting ones included).")
      .def(
          "detections", [](const Perception& p) { return detections_array(p.detections()); },
          "(N, 5) [x, y, w, h, score] of the last frame's detections, before tracking.")
      .def_property_readonly("detect_ms", [](const Perception& p) { return p.timing().detect_ms; })
      .def_property_readonly("track_ms", [](const Perception& p) { return p.timing().track_ms; })
      .def("reset", &Perception::reset, "Forgets every track and the background model.");
}

}  // namespace emonav::bindings
