// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "results.hpp"

namespace emonav::bindings {

namespace {

const char* binding_name(Binding b) {
  switch (b) {
    case Binding::kPedestrian:
      return "pedestrian";
    case Binding::kObstacle:
      return "obstacle";
    case Binding::kNone:
    default:
      return "none";
  }
}

// An (n,) or (n, width) array, each row from `get(i, out)`.
template <class T, class Get>
py::array_t<T> column(std::size_t n, std::size_t width, Get get) {
  std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(n)};
  if (width > 1) shape.push_back(static_cast<py::ssize_t>(width));
  py::array_t<T> a(shape);
  T* w = a.mutable_data();
  for (std::size_t i = 0; i < n; ++i) get(i, w + i * width);
  return a;
}

py::array_t<double> vec2(const Vec2& v) {
  py::array_t<double> a(2);
  a.mutable_data()[0] = v.x;
  a.mutable_data()[1] = v.y;
  return a;
}

constexpr const char* kPlanDoc =
    "One planning cycle's outcome (gvo.hpp, PlanResult).\n\n"
    "control : the command for this cycle; feasible : some sample kept every hard constraint;\n"
    "braking : nothing was feasible, the fallback ranker's choice; binding : 'none',\n"
    "'pedestrian' or 'obstacle', the constraint with the smallest margin on the plan;\n"
    "binding_id : its pedestrian id (or index), -1 for none; min_margin : smallest distance\n"
    "minus required distance on the plan [m]; min_pedestrian_distance : smallest\n"
    "pedestrian-centre-to-body distance [m]; min_obstacle_clearance [m] -- each None when\n"
    "nothing of its kind was within reach; cost; samples, feasible_samples : controls\n"
    "evaluated, of which feasible; trajectory : (K, 2) the robot's simulated positions [m].";

constexpr const char* kPedestriansDoc =
    "What the navigator made of each pedestrian this cycle, in the order of the input ids.\n\n"
    "id : (N,) int; emotion : (N, 3) joint emotion (happy, angry, sad); label : (N,) str;\n"
    "converged : (N,) bool, the estimate has converged; face : (N,) bool, a face contributed;\n"
    "alpha : (N,) tracking confidence; tau, radius, speed : (N,) P after clamping [s, m, m/s];\n"
    "hard, soft : (N,) the distances the planner kept [m]; velocity : (N, 2) [m/s].";

constexpr const char* kStepDoc =
    "One control cycle's command and what it was based on.\n\n"
    "control : the command for the robot model (robot.step(state, control, dt)); velocity :\n"
    "(2,) the world velocity the robot will have after this cycle [m/s]; feasible, braking : as\n"
    "in PlanResult; at_goal : within the goal tolerance (the command is stop); goal_blocked :\n"
    "the goal lies within the comfort distance of someone standing, so the robot heads for a\n"
    "point 0.3 m outside it and waits (never with proxemics 'off'); preferred_velocity : (2,)\n"
    "[m/s]; plan : PlanResult; pedestrians : Pedestrians; forecast : (N, K, 2) the predicted\n"
    "centres the plan used [m]; path : (L, 2) the look-ahead's path the preferred velocity\n"
    "tracks, positions every search.dt from path_time [s] (empty without look-ahead);\n"
    "recovering : recovering from a stall (caution 0, half speed); negotiating : the share of\n"
    "the caution in force in the final approach, in [0, 1] (1: no stall); following : the\n"
    "preferred velocity tracks the path (else the route); path_cost, route_cost : the search's\n"
    "costs of its path and of the route's way; rejected : (R,) int64 the tracks held back from\n"
    "the estimator this cycle (a jump faster than max_person_speed, or a non-finite estimate).";

void bind_plan_result(py::module_& m) {
  py::class_<PlanResult>(m, "PlanResult", kPlanDoc)
      .def_property_readonly(
          "control", [](const PlanResult& r) { return py::make_tuple(r.control.u1, r.control.u2); })
      .def_readonly("feasible", &PlanResult::feasible)
      .def_readonly("braking", &PlanResult::braking)
      .def_property_readonly(
          "binding", [](const PlanResult& r) { return std::string(binding_name(r.binding)); })
      .def_readonly("binding_id", &PlanResult::binding_id)
      .def_readonly("min_margin", &PlanResult::min_margin)
      .def_readonly("min_pedestrian_distance", &PlanResult::min_pedestrian_distance)
      .def_readonly("min_obstacle_clearance", &PlanResult::min_obstacle_clearance)
      .def_readonly("cost", &PlanResult::cost)
      .def_readonly("samples", &PlanResult::samples)
      .def_readonly("feasible_samples", &PlanResult::feasible_samples)
      .def_property_readonly("trajectory", [](const PlanResult& r) {
        return to_array(r.trajectory.size(),
                        [&](std::size_t k) { return r.trajectory[k].position; });
      });
}

void bind_step_result(py::module_& m) {
  using C = PedestrianColumns;
  py::class_<C>(m, "Pedestrians", kPedestriansDoc)
      .def_readonly("id", &C::id)
      .def_readonly("emotion", &C::emotion)
      .def_readonly("label", &C::label)
      .def_readonly("converged", &C::converged)
      .def_readonly("face", &C::face)
      .def_readonly("alpha", &C::alpha)
      .def_readonly("tau", &C::tau)
      .def_readonly("radius", &C::radius)
      .def_readonly("speed", &C::speed)
      .def_readonly("hard", &C::hard)
      .def_readonly("soft", &C::soft)
      .def_readonly("velocity", &C::velocity)
      .def("__len__", [](const C& c) { return c.id.shape(0); });
  using S = NavigatorStepResult;
  py::class_<S>(m, "NavigatorStep", kStepDoc)
      .def_property_readonly(
          "control",
          [](const S& s) { return py::make_tuple(s.command.control.u1, s.command.control.u2); })
      .def_property_readonly("velocity", [](const S& s) { return vec2(s.command.velocity); })
      .def_property_readonly("feasible", [](const S& s) { return s.command.feasible; })
      .def_property_readonly("braking", [](const S& s) { return s.command.braking; })
      .def_property_readonly("at_goal", [](const S& s) { return s.command.at_goal; })
      .def_property_readonly("goal_blocked", [](const S& s) { return s.command.goal_blocked; })
      .def_property_readonly("preferred_velocity",
                             [](const S& s) { return vec2(s.command.preferred_velocity); })
      .def_property_readonly(
          "plan", [](const S& s) -> const PlanResult& { return s.command.plan; },
          py::return_value_policy::reference_internal)
      .def_property_readonly("path",
                             [](const S& s) {
                               const std::vector<Vec2>& p = s.command.path.positions;
                               return to_array(p.size(), [&](std::size_t i) { return p[i]; });
                             })
      .def_property_readonly("path_time", [](const S& s) { return s.command.path_time; })
      .def_property_readonly("recovering", [](const S& s) { return s.command.recovering; })
      .def_property_readonly("negotiating", [](const S& s) { return s.command.negotiating; })
      .def_property_readonly("following", [](const S& s) { return s.command.following; })
      .def_property_readonly("rejected",
                             [](const S& s) {
                               return py::array_t<long>(
                                   static_cast<py::ssize_t>(s.command.rejected.size()),
                                   s.command.rejected.data());
                             })
      .def_property_readonly("path_cost", [](const S& s) { return s.command.path.cost; })
      .def_property_readonly("route_cost", [](const S& s) { return s.command.path.reference_cost; })
      .def_readonly("pedestrians", &S::pedestrians)
      .def_readonly("forecast", &S::forecast);
}

}  // namespace

PedestrianColumns::PedestrianColumns(const std::vector<PedestrianState>& rows) {
  const std::size_t n = rows.size();
  id = column<long>(n, 1, [&](std::size_t i, long* w) { *w = rows[i].id; });
  emotion = column<double>(n, 3, [&](std::size_t i, double* w) {
    for (int c = 0; c < 3; ++c) w[c] = rows[i].e[c];
  });
  py::list names;
  for (const PedestrianState& p : rows) names.append(to_string(p.label));
  label = py::module_::import("numpy").attr("array")(names, "str").cast<py::array>();
  converged = column<bool>(n, 1, [&](std::size_t i, bool* w) { *w = rows[i].converged; });
  face = column<bool>(n, 1, [&](std::size_t i, bool* w) { *w = rows[i].face; });
  auto scalar = [&](double PedestrianState::*field) {
    return column<double>(n, 1, [&](std::size_t i, double* w) { *w = rows[i].*field; });
  };
  alpha = scalar(&PedestrianState::alpha);
  tau = scalar(&PedestrianState::tau);
  radius = scalar(&PedestrianState::radius);
  speed = scalar(&PedestrianState::speed);
  hard = scalar(&PedestrianState::hard);
  soft = scalar(&PedestrianState::soft);
  velocity = column<double>(n, 2, [&](std::size_t i, double* w) {
    w[0] = rows[i].velocity.x;
    w[1] = rows[i].velocity.y;
  });
}

NavigatorStepResult::NavigatorStepResult(NavigatorCommand c)
    : command(std::move(c)), pedestrians(command.pedestrians) {
  const Prediction& pr = command.prediction;
  forecast = py::array_t<double>({static_cast<py::ssize_t>(pr.ids.size()),
                                  static_cast<py::ssize_t>(pr.steps), py::ssize_t{2}});
  double* w = forecast.mutable_data();
  for (std::size_t i = 0; i < pr.positions.size(); ++i) {
    w[2 * i] = pr.positions[i].x;
    w[2 * i + 1] = pr.positions[i].y;
  }
}

void bind_results(py::module_& m) {
  bind_plan_result(m);
  bind_step_result(m);
}

}  // namespace emonav::bindings
