// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// emonav._core: the C++ core as seen from Python. Private: users import `emonav`.
#include <pybind11/pybind11.h>

#include "emonav/version.hpp"

namespace py = pybind11;

namespace emonav::bindings {
void bind_bench(py::module_& m);
void bind_detection(py::module_& m);
void bind_emotion(py::module_& m);
void bind_enkf(py::module_& m);
void bind_navigation(py::module_& m);
void bind_obstacles(py::module_& m);
void bind_orca(py::module_& m);
void bind_perception(py::module_& m);
void bind_prediction(py::module_& m);
void bind_replay(py::module_& m);
void bind_results(py::module_& m);
void bind_tracking(py::module_& m);
}  // namespace emonav::bindings

PYBIND11_MODULE(_core, m) {
  m.doc() = "emonav C++ core (private; use the emonav package)";
  m.attr("__version__") = emonav::kVersion;
  emonav::bindings::bind_obstacles(m);
  emonav::bindings::bind_orca(m);
  emonav::bindings::bind_enkf(m);
  emonav::bindings::bind_prediction(m);
  emonav::bindings::bind_emotion(m);
  emonav::bindings::bind_results(m);
  emonav::bindings::bind_navigation(m);  // before replay: run_episodes takes NavigatorParams
  emonav::bindings::bind_replay(m);
  emonav::bindings::bind_detection(m);
  emonav::bindings::bind_tracking(m);
  emonav::bindings::bind_perception(m);  // after both: it takes their params and returns TrackFrame
  emonav::bindings::bind_bench(m);
}
