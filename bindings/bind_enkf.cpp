// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/typing.h>

#include <chrono>
#include "arrays.hpp"

#include "emonav/enkf.hpp"
#include "emonav/kdtree.hpp"
#include "emonav/orca.hpp"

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
  py::class_<EnkfParams> params(m, "EnkfParams", "EnKF-EM parameters (see enkf.hpp).");
  params.def(py::init<>())
      .def_readwrite("members", &EnkfParams::members)
      .def_readwrite("measurement_sigma", &EnkfParams::measurement_sigma)
      .def_readwrite("em_window", &EnkfParams::em_window)
      .def_readwrite("converged_frames", &EnkfParams::converged_frames)
      .def_readwrite("floor_position", &EnkfParams::floor_position)
      .def_readwrite("floor_velocity", &EnkfParams::floor_velocity)
      .def_readwrite("floor_pref", &EnkfParams::floor_pref)
      .def_readwrite("floor_tau", &EnkfParams::floor_tau)
      .def_readwrite("floor_radius", &EnkfParams::floor_radius)
      .def_readwrite("inflation", &EnkfParams::inflation)
      .def_readwrite("em_pref", &EnkfParams::em_pref)
      .def_readwrite("pref_speed_noise_ratio", &EnkfParams::pref_speed_noise_ratio)
      .def_readwrite("maneuver_nis", &EnkfParams::maneuver_nis)
      .def_readwrite("maneuver_heading_sigma", &EnkfParams::maneuver_heading_sigma)
      .def_readwrite("init_pref_sigma", &EnkfParams::init_pref_sigma)
      .def_readwrite("init_uniform_tau_radius", &EnkfParams::init_uniform_tau_radius)
      .def_readwrite("tau_min", &EnkfParams::tau_min)
      .def_readwrite("tau_max", &EnkfParams::tau_max)
      .def_readwrite("radius_min", &EnkfParams::radius_min)
      .def_readwrite("radius_max", &EnkfParams::radius_max)
      .def_readwrite("speed_min", &EnkfParams::speed_min)
      .def_readwrite("speed_max", &EnkfParams::speed_max)
      .def_readwrite("bound_margin", &EnkfParams::bound_margin)
      .def_readwrite("max_speed", &EnkfParams::max_speed)
      .def_readwrite("neighbor_dist", &EnkfParams::neighbor_dist)
      .def_readwrite("max_neighbors", &EnkfParams::max_neighbors)
      .def_readwrite("neighbor_radius", &EnkfParams::neighbor_radius)
      .def_readwrite("neighbors_estimated_radius", &EnkfParams::neighbors_estimated_radius)
      .def_readwrite("neighbor_observations", &EnkfParams::neighbor_observations)
      .def_readwrite("neighbor_gain", &EnkfParams::neighbor_gain)
      .def_readwrite("seed", &EnkfParams::seed)
      .def("validate", [](const EnkfParams& p) { validate(p); });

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

  // Benchmark hook (private): mean seconds of one single-agent ORCA query as the EnKF makes it —
  // each pedestrian among its 2·max_neighbors nearest others as candidates, with the estimator's
  // fixed ORCA parameters — timed in C++ so that Python's call overhead does not count.
  m.def(
      "_time_orca_queries",
      [](const DoubleArray& positions, const DoubleArray& velocities, const EnkfParams& p,
         int repeats) {
        const auto pos = points(positions, "positions");
        const auto vel = points(velocities, "velocities", static_cast<py::ssize_t>(pos.size()));
        EMONAV_CHECK(repeats >= 1, "repeats must be >= 1, got " << repeats);
        PointKdTree tree;
        tree.build(pos);
        std::vector<std::vector<Neighbor>> candidates(pos.size());
        std::vector<std::pair<double, std::size_t>> near;
        for (std::size_t i = 0; i < pos.size(); ++i) {
          tree.nearest(pos[i], (p.neighbor_dist + 1) * (p.neighbor_dist + 1),
                       2 * static_cast<std::size_t>(p.max_neighbors), i, near);
          for (const auto& e : near)
            candidates[i].push_back({pos[e.second], vel[e.second], p.neighbor_radius});
        }
        AgentParams ap;
        ap.max_speed = p.max_speed;
        ap.neighbor_dist = p.neighbor_dist;
        ap.max_neighbors = p.max_neighbors;
        ap.radius = 0.5 * (p.radius_min + p.radius_max);
        ap.time_horizon = ap.obstacle_time_horizon = 0.5 * (p.tau_min + p.tau_max);
        OrcaSolver solver;
        double sink = 0;
        py::gil_scoped_release release;
        const auto t0 = std::chrono::steady_clock::now();
        for (int r = 0; r < repeats; ++r)
          for (std::size_t i = 0; i < pos.size(); ++i)
            sink += solver.velocity({pos[i], vel[i], vel[i]}, ap, candidates[i], nullptr, 0.4)
                        .velocity.x;
        const double s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return s / (static_cast<double>(repeats) * static_cast<double>(pos.size())) + 0.0 * sink;
      },
      py::arg("positions"), py::arg("velocities"), py::arg("params"), py::arg("repeats"));
}

}  // namespace emonav::bindings
