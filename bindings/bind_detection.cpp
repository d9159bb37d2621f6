// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include <pybind11/pybind11.h>

namespace py = pybind11;

namespace emonav::bindings {

void bind_detection(py::module_& /*m*/) {}

}  // namespace emonav::bindings
