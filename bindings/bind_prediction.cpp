// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/typing.h>

#include "arrays.hpp"
#include "emonav/prediction.hpp"
#include "params.hpp"

namespace emonav::bindings {

namespace {

// Agents from per-agent arrays (ids (N,), positions/velocities/pref (N, 2), tau/radius/sigma (N,)).
std::vector<PredictionAgent> agents_of(const LongArray& ids, const DoubleArray& positions,
                                       const DoubleArray& velocities,
                                       const DoubleArray& pref_velocities, const DoubleArray& tau,
                                       const DoubleArray& radius,
                                       const DoubleArray& position_sigma) {
  EMONAV_CHECK(ids.ndim() == 1, "ids must have shape (N,), got " << shape_of(ids));
  const py::ssize_t n = ids.shape(0);
  const auto p = points(positions, "positions", n);
  const auto v = points(velocities, "velocities", n);
  const auto vp = points(pref_velocities, "pref_velocities", n);
  const auto t = values(tau, "tau", n);
  const auto r = values(radius, "radius", n);
  const auto s = values(position_sigma, "position_sigma", n);
  std::vector<PredictionAgent> out(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = {ids.at(static_cast<py::ssize_t>(i)), p[i], v[i], vp[i], t[i], r[i], s[i]};
  return out;
}

py::typing::Dict<py::str, py::object> to_dict(const Prediction& pr) {
  const auto n = static_cast<py::ssize_t>(pr.ids.size());
  const auto k = static_cast<py::ssize_t>(pr.steps);
  py::array_t<long> ids(n);
  py::array_t<double> pos({n, k, py::ssize_t{2}});
  py::array_t<double> sigma({n, k});
  auto w = pos.mutable_unchecked<3>();
  auto s = sigma.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    ids.mutable_at(i) = pr.ids[static_cast<std::size_t>(i)];
    for (py::ssize_t j = 0; j < k; ++j) {
      const std::size_t e = static_cast<std::size_t>(i * k + j);
      w(i, j, 0) = pr.positions[e].x;
      w(i, j, 1) = pr.positions[e].y;
      s(i, j) = pr.sigma[e];
    }
  }
  py::typing::Dict<py::str, py::object> d;
  d["ids"] = ids;
  d["positions"] = pos;
  d["sigma"] = sigma;
  d["dt"] = py::float_(pr.dt);
  d["steps"] = py::int_(pr.steps);
  return d;
}

// What the forecast adapter makes of a lead time (forecast_adapter.hpp).
void def_adapter_queries(py::class_<Predictor>& cls) {
  cls.def(
         "blend_weights",
         [](const Predictor& pr, double lead) {
           const BlendWeights w = pr.adapter().weights(lead);
           py::array_t<double> out(static_cast<py::ssize_t>(w.size()));
           for (std::size_t j = 0; j < w.size(); ++j)
             out.mutable_at(static_cast<py::ssize_t>(j)) = w[j];
           return out;
         },
         py::arg("lead"))
      .def(
          "spread_scale",
          [](const Predictor& pr, double lead) { return pr.adapter().spread_scale(lead); },
          py::arg("lead"))
      .def(
          "scored_samples",
          [](const Predictor& pr, double lead) { return pr.adapter().samples(lead); },
          py::arg("lead"));
}

// The scene's learnt motion patterns: samples, exit regions, headings.
void def_pattern_queries(py::class_<Predictor>& cls) {
  cls.def("pattern_samples", &Predictor::pattern_samples)
      .def("exit_regions",
           [](const Predictor& pr) {
             const auto& ex = pr.exit_regions();
             py::array_t<long> counts(static_cast<py::ssize_t>(ex.size()));
             for (std::size_t i = 0; i < ex.size(); ++i)
               counts.mutable_at(static_cast<py::ssize_t>(i)) = static_cast<long>(ex[i].count);
             return py::make_tuple(to_array(ex.size(), [&](std::size_t i) { return ex[i].center; }),
                                   counts);
           })
      .def(
          "pattern_heading",
          [](const Predictor& pr, const DoubleArray& positions, const DoubleArray& headings) {
            const auto p = points(positions, "positions");
            const auto h = points(headings, "headings", static_cast<py::ssize_t>(p.size()));
            py::array_t<double> out({static_cast<py::ssize_t>(p.size()), py::ssize_t{2}});
            auto w = out.mutable_unchecked<2>();
            for (std::size_t i = 0; i < p.size(); ++i) {
              Vec2 heading{std::nan(""), std::nan("")};
              pr.pattern_heading(p[i], h[i], heading);
              w(static_cast<py::ssize_t>(i), 0) = heading.x;
              w(static_cast<py::ssize_t>(i), 1) = heading.y;
            }
            return out;
          },
          py::arg("positions"), py::arg("headings"));
}

void bind_predictor(py::module_& m) {
  py::class_<Predictor> cls(m, "Predictor", "GLMP-style path prediction (see prediction.hpp).");
  cls.def(py::init([](const PredictionParams& p, const py::typing::Optional<ObstacleMap>& obs) {
            return Predictor(p, obs.is_none() ? ObstacleMap{} : obs.cast<ObstacleMap>());
          }),
          py::arg("params"), py::arg("obstacles"))
      .def(
          "observe",
          [](Predictor& pr, double time, const LongArray& ids, const DoubleArray& positions) {
            const std::vector<Observation> frame = observations(ids, positions);
            py::gil_scoped_release release;
            pr.observe(time, frame);
          },
          py::arg("time"), py::arg("ids"), py::arg("positions"))
      .def(
          "predict",
          [](Predictor& pr, const LongArray& ids, const DoubleArray& positions,
             const DoubleArray& velocities, const DoubleArray& pref_velocities,
             const DoubleArray& tau, const DoubleArray& radius, const DoubleArray& position_sigma,
             double horizon, double dt) {
            const auto agents =
                agents_of(ids, positions, velocities, pref_velocities, tau, radius, position_sigma);
            Prediction out;
            {
              py::gil_scoped_release release;
              out = pr.predict(agents, horizon, dt);
            }
            return to_dict(out);
          },
          py::arg("ids"), py::arg("positions"), py::arg("velocities"), py::arg("pref_velocities"),
          py::arg("tau"), py::arg("radius"), py::arg("position_sigma"), py::arg("horizon"),
          py::arg("dt"))
      .def("reset", &Predictor::reset);
  def_adapter_queries(cls);
  def_pattern_queries(cls);
}

}  // namespace

void bind_prediction(py::module_& m) {
  bind_params<PredictionParams>(m, "PredictionParams", "Predictor parameters (prediction.hpp).",
                                [](const PredictionParams& p) { validate(p); });
  bind_predictor(m);
}

}  // namespace emonav::bindings
