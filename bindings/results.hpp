// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
// The planner's and the Navigator's results as Python classes: the C++ structs themselves, their
// per-pedestrian rows turned into columns (numpy arrays) once, in C++ (bind_results.cpp).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "emonav/navigator.hpp"

namespace emonav::bindings {

namespace py = pybind11;

/// NavigatorCommand::pedestrians as columns, one row per input track.
struct PedestrianColumns {
  explicit PedestrianColumns(const std::vector<PedestrianState>& rows);
  py::array_t<long> id;
  py::array_t<double> emotion;  // (N, 3)
  py::array label;              // (N,) str
  py::array_t<bool> converged, face;
  py::array_t<double> alpha, tau, radius, speed, hard, soft;
  py::array_t<double> velocity;  // (N, 2)
};

/// One Navigator step as Python sees it: the command, with its columns and forecast built once.
struct NavigatorStepResult {
  explicit NavigatorStepResult(NavigatorCommand command);
  NavigatorCommand command;
  PedestrianColumns pedestrians;
  py::array_t<double> forecast;  // (N, K, 2)
};

void bind_results(py::module_& m);

}  // namespace emonav::bindings
