// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include <limits>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/typing.h>

#include "arrays.hpp"
#include "emonav/planner.hpp"
#include "emonav/replay.hpp"

namespace emonav::bindings {

namespace {

py::typing::Dict<py::str, py::object> metrics_dict(const EpisodeMetrics& m) {
  py::typing::Dict<py::str, py::object> d;
  d["success"] = m.success;
  d["time_s"] = m.time_s;
  d["path_m"] = m.path_m;
  d["collisions_moving"] = m.collisions_moving;
  d["collisions_standing"] = m.collisions_standing;
  d["comfort_intrusions"] = m.comfort_intrusions;
  d["comfort_appeared"] = m.comfort_appeared;
  d["comfort_braking"] = m.comfort_braking;
  d["collisions_moving_appeared"] = m.collisions_moving_appeared;
  d["collisions_moving_braking"] = m.collisions_moving_braking;
  d["comfort_time_s"] = m.comfort_time_s;
  d["reachability_intrusions"] = m.reachability_intrusions;
  d["reachability_time_s"] = m.reachability_time_s;
  d["min_distance_m"] = m.min_distance_m;
  d["mean_accel"] = m.mean_accel;
  d["max_accel"] = m.max_accel;
  d["mean_jerk"] = m.mean_jerk;
  d["max_jerk"] = m.max_jerk;
  d["braked"] = m.braked;
  return d;
}

// Rows [start x, start y, goal x, goal y, start_time, timeout] as episodes.
std::vector<Episode> episodes_of(const DoubleArray& episodes) {
  EMONAV_CHECK(episodes.ndim() == 2 && episodes.shape(1) == 6,
               "episodes must have shape (E, 6) [start x, start y, goal x, goal y, start_time, "
               "timeout], got "
                   << shape_of(episodes));
  auto e = episodes.unchecked<2>();
  std::vector<Episode> out;
  for (py::ssize_t k = 0; k < episodes.shape(0); ++k)
    out.push_back({{e(k, 0), e(k, 1)}, {e(k, 2), e(k, 3)}, e(k, 4), e(k, 5)});
  return out;
}

std::map<long, Emotion> emotions_of(const std::map<long, std::string>& labels) {
  std::map<long, Emotion> out;
  for (const auto& [id, name] : labels) out[id] = emotion_from_string(name);
  return out;
}

// (T, 3) [t, x, y] of an episode's robot trajectory.
py::array_t<double> trajectory_array(const EpisodeResult& r) {
  py::array_t<double> traj({static_cast<py::ssize_t>(r.times.size()), py::ssize_t{3}});
  auto w = traj.mutable_unchecked<2>();
  for (std::size_t i = 0; i < r.times.size(); ++i) {
    const auto row = static_cast<py::ssize_t>(i);
    w(row, 0) = r.times[i];
    w(row, 1) = r.positions[i].x;
    w(row, 2) = r.positions[i].y;
  }
  return traj;
}

using EpisodeList =
    py::typing::List<py::typing::Tuple<py::typing::Dict<py::str, py::object>, py::array>>;

EpisodeList run_episodes(const PedestrianTracks& tracks,
                         const py::typing::Optional<ObstacleMap>& obstacles,
                         const std::map<long, std::string>& labels, const DoubleArray& episodes,
                         const std::string& planner_name, double dt, double goal_tolerance,
                         double pedestrian_radius, double robot_radius, double max_speed,
                         double max_accel, const std::string& robot_model, bool reactive,
                         const py::typing::Optional<NavigatorParams>& navigator,
                         const py::typing::Optional<PedestrianTracks>& perceived) {
  const std::vector<Episode> tasks = episodes_of(episodes);
  const std::map<long, Emotion> emotions = emotions_of(labels);
  ReplayParams params;
  params.dt = dt;
  params.goal_tolerance = goal_tolerance;
  params.pedestrian_radius = pedestrian_radius;
  params.robot.radius = robot_radius;
  params.robot.max_speed = max_speed;
  params.robot.max_accel = max_accel;
  params.robot_model = robot_model;
  params.reactive = reactive;
  validate(params);
  replay_robot(params);  // an unknown model fails here, before any episode
  BaselineParams baseline;
  baseline.pedestrian_radius = pedestrian_radius;
  if (!navigator.is_none()) baseline.navigator = navigator.cast<NavigatorParams>();
  auto planner = make_planner(planner_name, baseline);
  const ObstacleMap map = obstacles.is_none() ? ObstacleMap{} : obstacles.cast<ObstacleMap>();
  const PedestrianTracks* seen =
      perceived.is_none() ? nullptr : &perceived.cast<const PedestrianTracks&>();
  std::vector<EpisodeResult> results;
  {
    py::gil_scoped_release release;
    for (const Episode& ep : tasks)
      results.push_back(run_episode(tracks, map, emotions, ep, *planner, params, seen));
  }
  EpisodeList out;
  for (const EpisodeResult& r : results)
    out.append(py::make_tuple(metrics_dict(r.metrics), trajectory_array(r)));
  return out;
}

py::array_t<double> intrusion_free_arrivals(const PedestrianTracks& tracks,
                                            const py::typing::Optional<ObstacleMap>& obstacles,
                                            const std::map<long, std::string>& labels,
                                            const DoubleArray& episodes, double dt,
                                            double goal_tolerance, double robot_radius,
                                            double max_speed, double cell, double border) {
  const std::vector<Episode> tasks = episodes_of(episodes);
  const std::map<long, Emotion> emotions = emotions_of(labels);
  ReplayParams params;
  params.dt = dt;
  params.goal_tolerance = goal_tolerance;
  params.robot.radius = robot_radius;
  params.robot.max_speed = max_speed;
  BoundParams bound;
  bound.cell = cell;
  bound.border = border;
  const ObstacleMap map = obstacles.is_none() ? ObstacleMap{} : obstacles.cast<ObstacleMap>();
  std::vector<double> times;
  {
    py::gil_scoped_release release;
    for (const Episode& ep : tasks) {
      const BoundResult r = intrusion_free_arrival(tracks, map, emotions, ep, params, bound);
      times.push_back(r.reachable ? r.time_s : std::numeric_limits<double>::quiet_NaN());
    }
  }
  return py::array_t<double>(static_cast<py::ssize_t>(times.size()), times.data());
}

void bind_tracks(py::module_& m) {
  py::class_<PedestrianTracks>(m, "PedestrianTracks", "Recorded tracks (see replay.hpp).")
      .def(py::init([](const DoubleArray& t,
                       const py::array_t<long, py::array::c_style | py::array::forcecast>& ids,
                       const DoubleArray& xy) {
             EMONAV_CHECK(t.ndim() == 1, "t must have shape (R,), got " << shape_of(t));
             const py::ssize_t n = t.shape(0);
             EMONAV_CHECK(ids.ndim() == 1 && ids.shape(0) == n,
                          "ids must have shape (" << n << ",), got " << shape_of(ids));
             const auto pts = points(xy, "xy", n);
             return PedestrianTracks(std::vector<double>(t.data(), t.data() + n),
                                     std::vector<long>(ids.data(), ids.data() + n), pts);
           }),
           py::arg("t"), py::arg("ids"), py::arg("xy"))
      .def_property_readonly("start_time", &PedestrianTracks::start_time)
      .def_property_readonly("end_time", &PedestrianTracks::end_time)
      .def_property_readonly("size", &PedestrianTracks::size)
      .def(
          "at",
          [](const PedestrianTracks& tr, double time) {
            std::vector<long> ids;
            std::vector<Vec2> pos;
            tr.at(time, ids, pos);
            return py::make_tuple(
                py::array_t<long>(static_cast<py::ssize_t>(ids.size()), ids.data()),
                to_array(pos.size(), [&](std::size_t i) { return pos[i]; }));
          },
          py::arg("time"), "(ids (n,), positions (n, 2)) of the pedestrians present at `time`.");
}

void bind_planner_registry(py::module_& m) {
  py::class_<PlannerPreset>(m, "PlannerPreset",
                            "A named parameter set of a registered algorithm (planner.hpp).")
      .def_readonly("name", &PlannerPreset::name)
      .def_readonly("algorithm", &PlannerPreset::algorithm)
      .def_readonly("changes", &PlannerPreset::changes,
                    "[(NAME, VALUE)] over the caller's parameters, in order")
      .def_readonly("description", &PlannerPreset::description)
      .def("__repr__", [](const PlannerPreset& p) {
        return "PlannerPreset(name='" + p.name + "', algorithm='" + p.algorithm + "')";
      });

  m.def("planner_names", &planner_names,
        "Every name make_planner takes: the presets and the algorithms, sorted.");
  m.def("preset_names", &preset_names, "The presets' names, in the table's order.");
  m.def("algorithm_names", &algorithm_names, "The registered algorithms, sorted.");
  m.def("planner_presets", &planner_presets, "The presets, in the table's order.");
}

void bind_episodes(py::module_& m) {
  m.def("run_episodes", &run_episodes, py::arg("tracks"), py::arg("obstacles"), py::arg("labels"),
        py::arg("episodes"), py::arg("planner"), py::arg("dt"), py::arg("goal_tolerance"),
        py::arg("pedestrian_radius"), py::arg("robot_radius"), py::arg("max_speed"),
        py::arg("max_accel"), py::arg("robot_model") = "holonomic", py::arg("reactive") = false,
        py::arg("navigator") = py::none(), py::arg("perceived") = py::none(),
        "Runs the episodes with one planner in C++; returns [(metrics dict, (T, 3) [t, x, y])].\n"
        "reactive: the pedestrians give way to the robot (replay.hpp, ReactiveCrowd).\n"
        "navigator: the Navigator presets' NavigatorParams (planner.hpp, "
        "BaselineParams::navigator).\n"
        "perceived: a tracker's tracks of the crowd, all the planner sees (replay.hpp, "
        "run_episode).");

  m.def(
      "intrusion_free_arrival", &intrusion_free_arrivals, py::arg("tracks"), py::arg("obstacles"),
      py::arg("labels"), py::arg("episodes"), py::arg("dt"), py::arg("goal_tolerance"),
      py::arg("robot_radius"), py::arg("max_speed"), py::arg("cell") = BoundParams{}.cell,
      py::arg("border") = BoundParams{}.border,
      "The omniscient reference per episode (replay.hpp, intrusion_free_arrival): the earliest\n"
      "arrival [s] with no comfort intrusion for a robot that knows the future, at top speed and\n"
      "without acceleration limit; NaN where no such path exists within the timeout.");
}

}  // namespace

void bind_replay(py::module_& m) {
  bind_tracks(m);
  bind_planner_registry(m);
  bind_episodes(m);
}

}  // namespace emonav::bindings
