// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "emonav/obstacles.hpp"

namespace emonav::bindings {

void bind_obstacles(py::module_& m) {
  py::class_<ObstacleMap>(m, "ObstacleMap", "Static obstacles: segments and CCW polygons.")
      .def(py::init([](const DoubleArray& segments, const std::vector<DoubleArray>& polygons) {
             EMONAV_CHECK(segments.ndim() == 3 && segments.shape(1) == 2 && segments.shape(2) == 2,
                          "segments must have shape (K, 2, 2), got " << shape_of(segments));
             std::vector<ObstacleMap::Segment> segs(static_cast<std::size_t>(segments.shape(0)));
             auto r = segments.unchecked<3>();
             for (py::ssize_t k = 0; k < segments.shape(0); ++k)
               segs[static_cast<std::size_t>(k)] = {Vec2{r(k, 0, 0), r(k, 0, 1)},
                                                    Vec2{r(k, 1, 0), r(k, 1, 1)}};
             std::vector<std::vector<Vec2>> polys;
             for (std::size_t k = 0; k < polygons.size(); ++k) {
               const std::string name = "polygons[" + std::to_string(k) + "]";
               polys.push_back(points(polygons[k], name.c_str()));
             }
             return ObstacleMap(segs, polys);
           }),
           py::arg("segments"), py::arg("polygons"))
      .def_property_readonly("num_edges", &ObstacleMap::num_edges)
      .def(
          "distance",
          [](const ObstacleMap& map, const DoubleArray& p) {
            const std::vector<Vec2> pts = points(p, "points");
            py::array_t<double> out(static_cast<py::ssize_t>(pts.size()));
            auto w = out.mutable_unchecked<1>();
            for (std::size_t i = 0; i < pts.size(); ++i)
              w(static_cast<py::ssize_t>(i)) = map.distance(pts[i]);
            return out;
          },
          py::arg("points"), "Distance [m] from each of (N, 2) points to the nearest edge.")
      .def(
          "intersects",
          [](const ObstacleMap& map, const DoubleArray& a, const DoubleArray& b) {
            const std::vector<Vec2> pa = points(a, "starts");
            const std::vector<Vec2> pb = points(b, "ends", static_cast<py::ssize_t>(pa.size()));
            py::array_t<bool> out(static_cast<py::ssize_t>(pa.size()));
            auto w = out.mutable_unchecked<1>();
            for (std::size_t i = 0; i < pa.size(); ++i)
              w(static_cast<py::ssize_t>(i)) = map.intersects(pa[i], pb[i]);
            return out;
          },
          py::arg("starts"), py::arg("ends"),
          "Whether each segment starts[i] → ends[i] touches an obstacle edge.");
}

}  // namespace emonav::bindings
