// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/typing.h>

#include "arrays.hpp"
#include "params.hpp"

#include "emonav/enkf.hpp"

namespace emonav::bindings {

namespace {

// Estimates as a dict of arrays over pedestrians (the Python side wraps it in a dataclass).
py::typing::Dict<py::str, py::array> to_dict(const std::vector<PedestrianEstimate>& es) {
  const auto n = static_cast<py::ssize_t>(es.size());
  py::array_t<long> id(n);
  py::array_t<double> tau(n), radius(n), speed(n), alpha(n), last_time(n);
  py::array_t<double> cov({n, py::ssize_t{3}, py::ssize_t{3}});
  py::array_t<long> updates(n);
  py::array_t<bool> converged(n);
  auto c = cov.mutable_unchecked<3>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const PedestrianEstimate& e = es[static_cast<std::size_t>(i)];
    id.mutable_at(i) = e.id;
    tau.mutable_at(i) = e.tau;
    radius.mutable_at(i) = e.radius;
    speed.mutable_at(i) = e.speed;
    alpha.mutable_at(i) = e.alpha;
    last_time.mutable_at(i) = e.last_time;
    updates.mutable_at(i) = e.updates;
    converged.mutable_at(i) = e.converged;
    for (py::ssize_t r = 0; r < 3; ++r)
      for (py::ssize_t k = 0; k < 3; ++k)
        c(i, r, k) = e.covariance[static_cast<std::size_t>(3 * r + k)];
  }
  auto vecs = [&](auto get) {
    return to_array(es.size(), [&](std::size_t i) { return get(es[i]); });
  };
  py::typing::Dict<py::str, py::array> d;
  d["id"] = id;
  d["tau"] = tau;
  d["radius"] = radius;
  d["speed"] = speed;
  d["covariance"] = cov;
  d["alpha"] = alpha;
  d["position"] = vecs([](const PedestrianEstimate& e) { return e.position; });
  d["velocity"] = vecs([](const PedestrianEstimate& e) { return e.velocity; });
  d["pref_velocity"] = vecs([](const PedestrianEstimate& e) { return e.pref_velocity; });
  d["predicted_position"] = vecs([](const PedestrianEstimate& e) { return e.predicted_position; });
  d["updates"] = updates;
  d["converged"] = converged;
  d["last_time"] = last_time;
  return d;
}

}  // namespace

void bind_enkf(py::module_& m) {
  bind_params<EnkfParams>(m, "EnkfParams", "EnKF-EM estimator parameters (enkf.hpp).",
                          [](const EnkfParams& p) { validate(p); });

  py::class_<EnkfEstimator>(m, "EnkfEstimator", "EnKF-EM over a scene (see enkf.hpp).")
      .def(py::init([](const EnkfParams& p, const py::typing::Optional<ObstacleMap>& obstacles) {
             return EnkfEstimator(
                 p, obstacles.is_none() ? ObstacleMap{} : obstacles.cast<ObstacleMap>());
           }),
           py::arg("params"), py::arg("obstacles"))
      .def(
          "update",
          [](EnkfEstimator& e, double time, const LongArray& ids, const DoubleArray& positions) {
            const std::vector<Observation> frame = observations(ids, positions);
            py::gil_scoped_release release;
            e.update(time, frame);
          },
          py::arg("time"), py::arg("ids"), py::arg("positions"))
      .def("estimates", [](const EnkfEstimator& e) { return to_dict(e.estimates()); })
      .def("finished", [](const EnkfEstimator& e) { return to_dict(e.finished()); })
      .def("finish_all", &EnkfEstimator::finish_all)
      .def("clear_finished", &EnkfEstimator::clear_finished)
      .def("dropped", [](const EnkfEstimator& e) { return e.dropped(); })
      .def(
          "members",
          [](const EnkfEstimator& e, long id) {
            const std::vector<double> m = e.members(id);
            py::array_t<double> out({static_cast<py::ssize_t>(m.size() / 8), py::ssize_t{8}});
            std::copy(m.begin(), m.end(), out.mutable_data());
            return out;
          },
          py::arg("id"))
      .def("bounds", &EnkfEstimator::bounds)
      .def("timing", [](const EnkfEstimator& e) {
        return py::make_tuple(e.timing().update_seconds, e.timing().orca_seconds,
                              e.timing().orca_queries);
      });
}

}  // namespace emonav::bindings
