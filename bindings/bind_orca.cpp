// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/typing.h>

#include <sstream>
#include <string>

#include "arrays.hpp"
#include "emonav/orca.hpp"

namespace emonav::bindings {

namespace {

py::array_t<double> vec(const Vec2& v) {
  py::array_t<double> out(2);
  out.mutable_at(0) = v.x;
  out.mutable_at(1) = v.y;
  return out;
}

// An optional ObstacleMap argument: None or a bound ObstacleMap (typed `ObstacleMap | None`).
using OptionalObstacles = py::typing::Optional<ObstacleMap>;
const ObstacleMap* obstacles_or_null(const OptionalObstacles& o) {
  return o.is_none() ? nullptr : o.cast<const ObstacleMap*>();
}

Vec2 point(const DoubleArray& a, const char* name) {
  EMONAV_CHECK(a.ndim() == 1 && a.shape(0) == 2,
               name << " must have shape (2,), got " << shape_of(a));
  const Vec2 v{a.at(0), a.at(1)};
  EMONAV_CHECK(is_finite(v), name << " is not finite: (" << v.x << ", " << v.y << ")");
  return v;
}

// Per-agent parameters from (N,) arrays, all validated before anything is changed.
std::vector<AgentParams> agent_params(
    py::ssize_t n, const DoubleArray& radius, const DoubleArray& time_horizon,
    const DoubleArray& obstacle_time_horizon, const DoubleArray& max_speed,
    const DoubleArray& neighbor_dist,
    const py::array_t<long, py::array::c_style | py::array::forcecast>& max_neighbors) {
  const auto r = values(radius, "radius", n);
  const auto tau = values(time_horizon, "time_horizon", n);
  const auto tau_o = values(obstacle_time_horizon, "obstacle_time_horizon", n);
  const auto vmax = values(max_speed, "max_speed", n);
  const auto nd = values(neighbor_dist, "neighbor_dist", n);
  EMONAV_CHECK(max_neighbors.ndim() == 1 && max_neighbors.shape(0) == n,
               "max_neighbors must have shape (" << n << ",), got " << shape_of(max_neighbors));
  std::vector<AgentParams> out(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < out.size(); ++i) {
    AgentParams& p = out[i];
    p.radius = r[i];
    p.time_horizon = tau[i];
    p.obstacle_time_horizon = tau_o[i];
    p.max_speed = vmax[i];
    p.neighbor_dist = nd[i];
    const long k = max_neighbors.at(static_cast<py::ssize_t>(i));
    EMONAV_CHECK(k >= 0 && k <= 100000,
                 "max_neighbors[" << i << "] must be in [0, 100000], got " << k);
    p.max_neighbors = static_cast<int>(k);
    try {
      validate(p);
    } catch (const invalid_argument& e) {
      throw invalid_argument("agent " + std::to_string(i) + ": " + e.what());
    }
  }
  return out;
}

void bind_agent(py::module_& m) {
  py::class_<AgentParams>(m, "AgentParams", "Per-agent ORCA parameters (see orca.hpp).")
      .def(py::init<>())
      .def_readwrite("radius", &AgentParams::radius)
      .def_readwrite("time_horizon", &AgentParams::time_horizon)
      .def_readwrite("obstacle_time_horizon", &AgentParams::obstacle_time_horizon)
      .def_readwrite("max_speed", &AgentParams::max_speed)
      .def_readwrite("neighbor_dist", &AgentParams::neighbor_dist)
      .def_readwrite("max_neighbors", &AgentParams::max_neighbors)
      .def("validate", [](const AgentParams& p) { validate(p); });

  py::class_<OrcaResult>(m, "OrcaResult", "Outcome of one ORCA velocity query.")
      .def_property_readonly("velocity", [](const OrcaResult& r) { return vec(r.velocity); })
      .def_readonly("feasible", &OrcaResult::feasible)
      .def_readonly("num_agent_lines", &OrcaResult::num_agent_lines)
      .def_readonly("num_obstacle_lines", &OrcaResult::num_obstacle_lines);
}

void bind_orca_velocity(py::module_& m) {
  m.def(
      "orca_velocity",
      [](const DoubleArray& position, const DoubleArray& velocity, const DoubleArray& pref_velocity,
         const AgentParams& params, const DoubleArray& neighbor_positions,
         const DoubleArray& neighbor_velocities, const DoubleArray& neighbor_radii,
         const OptionalObstacles& obstacles_arg, double time_step) {
        const ObstacleMap* obstacles = obstacles_or_null(obstacles_arg);
        const AgentState agent{point(position, "position"), point(velocity, "velocity"),
                               point(pref_velocity, "pref_velocity")};
        const auto np = points(neighbor_positions, "neighbor_positions");
        const auto n = static_cast<py::ssize_t>(np.size());
        const auto nv = points(neighbor_velocities, "neighbor_velocities", n);
        const auto nr = values(neighbor_radii, "neighbor_radii", n);
        std::vector<Neighbor> neighbors(np.size());
        for (std::size_t i = 0; i < np.size(); ++i) neighbors[i] = {np[i], nv[i], nr[i]};
        OrcaSolver solver;
        return solver.velocity(agent, params, neighbors, obstacles, time_step);
      },
      py::arg("position"), py::arg("velocity"), py::arg("pref_velocity"), py::arg("params"),
      py::arg("neighbor_positions"), py::arg("neighbor_velocities"), py::arg("neighbor_radii"),
      py::arg("obstacles"), py::arg("time_step"));
}

// The agents' states as (N, 2) arrays, read and written.
void def_crowd_states(py::class_<Crowd>& cls) {
  cls.def("positions",
          [](const Crowd& c) {
            return to_array(c.size(), [&](std::size_t i) { return c.state(i).position; });
          })
      .def("velocities",
           [](const Crowd& c) {
             return to_array(c.size(), [&](std::size_t i) { return c.state(i).velocity; });
           })
      .def("preferred_velocities",
           [](const Crowd& c) {
             return to_array(c.size(), [&](std::size_t i) { return c.state(i).pref_velocity; });
           })
      .def(
          "set_positions",
          [](Crowd& c, const DoubleArray& a) {
            const auto p = points(a, "positions", static_cast<py::ssize_t>(c.size()));
            for (std::size_t i = 0; i < p.size(); ++i) c.set_position(i, p[i]);
          },
          py::arg("positions"))
      .def(
          "set_velocities",
          [](Crowd& c, const DoubleArray& a) {
            const auto v = points(a, "velocities", static_cast<py::ssize_t>(c.size()));
            for (std::size_t i = 0; i < v.size(); ++i) c.set_velocity(i, v[i]);
          },
          py::arg("velocities"))
      .def(
          "set_preferred_velocities",
          [](Crowd& c, const DoubleArray& a) {
            const auto v = points(a, "preferred_velocities", static_cast<py::ssize_t>(c.size()));
            for (std::size_t i = 0; i < v.size(); ++i) c.set_pref_velocity(i, v[i]);
          },
          py::arg("preferred_velocities"));
}

// Per-agent parameters, feasibility, one agent's query, and stepping.
void def_crowd_queries(py::class_<Crowd>& cls) {
  cls.def("agent_params", &Crowd::agent_params, py::arg("index"))
      .def("set_agent_params", &Crowd::set_agent_params, py::arg("index"), py::arg("params"))
      .def("feasible",
           [](const Crowd& c) {
             py::array_t<bool> out(static_cast<py::ssize_t>(c.size()));
             auto w = out.mutable_unchecked<1>();
             for (std::size_t i = 0; i < c.size(); ++i)
               w(static_cast<py::ssize_t>(i)) = c.result(i).feasible;
             return out;
           })
      .def(
          "query",
          [](Crowd& c, std::size_t i) {
            std::vector<OrcaLine> lines;
            const OrcaResult r = c.query(i, lines);
            py::array_t<double> out({static_cast<py::ssize_t>(lines.size()), py::ssize_t{4}});
            auto w = out.mutable_unchecked<2>();
            for (std::size_t k = 0; k < lines.size(); ++k) {
              const auto row = static_cast<py::ssize_t>(k);
              w(row, 0) = lines[k].point.x;
              w(row, 1) = lines[k].point.y;
              w(row, 2) = lines[k].direction.x;
              w(row, 3) = lines[k].direction.y;
            }
            return py::make_tuple(r, out);
          },
          py::arg("index"),
          "Agent i's query from the current state: (OrcaResult, (L, 4) lines [px, py, dx, dy]).")
      .def(
          "step",
          [](Crowd& c, int steps) {
            EMONAV_CHECK(steps >= 0, "steps must be >= 0, got " << steps);
            py::gil_scoped_release release;
            for (int k = 0; k < steps; ++k) c.step();
          },
          py::arg("steps") = 1);
}

void bind_crowd(py::module_& m) {
  py::class_<Crowd> cls(m, "Crowd", "ORCA agents advanced in lock-step (see orca.hpp).");
  cls.def(py::init([](double time_step, const OptionalObstacles& obstacles,
                      const std::string& precision) {
            EMONAV_CHECK(precision == "double" || precision == "float",
                         "precision must be 'double' or 'float', got '" << precision << "'");
            CrowdParams params;
            params.time_step = time_step;
            params.precision = precision == "float" ? Precision::kFloat : Precision::kDouble;
            const ObstacleMap* map = obstacles_or_null(obstacles);
            return Crowd(params, map != nullptr ? *map : ObstacleMap{});
          }),
          py::arg("time_step"), py::arg("obstacles"), py::arg("precision") = "double")
      .def(
          "add_agents",
          [](Crowd& c, const DoubleArray& positions, const DoubleArray& velocities,
             const DoubleArray& pref_velocities, const DoubleArray& radius,
             const DoubleArray& time_horizon, const DoubleArray& obstacle_time_horizon,
             const DoubleArray& max_speed, const DoubleArray& neighbor_dist,
             const py::array_t<long, py::array::c_style | py::array::forcecast>& max_neighbors) {
            const auto p = points(positions, "positions");
            const auto n = static_cast<py::ssize_t>(p.size());
            const auto v = points(velocities, "velocities", n);
            const auto pv = points(pref_velocities, "preferred_velocities", n);
            const auto params = agent_params(n, radius, time_horizon, obstacle_time_horizon,
                                             max_speed, neighbor_dist, max_neighbors);
            for (std::size_t i = 0; i < p.size(); ++i) c.add_agent({p[i], v[i], pv[i]}, params[i]);
          },
          py::arg("positions"), py::arg("velocities"), py::arg("preferred_velocities"),
          py::arg("radius"), py::arg("time_horizon"), py::arg("obstacle_time_horizon"),
          py::arg("max_speed"), py::arg("neighbor_dist"), py::arg("max_neighbors"))
      .def_property_readonly("size", &Crowd::size)
      .def_property_readonly("time", &Crowd::time)
      .def_property_readonly("time_step", [](const Crowd& c) { return c.params().time_step; });
  def_crowd_states(cls);
  def_crowd_queries(cls);
}

}  // namespace

void bind_orca(py::module_& m) {
  bind_agent(m);
  bind_orca_velocity(m);
  bind_crowd(m);
}

}  // namespace emonav::bindings
