// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// Robot models, the GVO planner, the Navigator, TEM in C++, and the planning benchmarks' hooks.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/typing.h>

#include <cctype>
#include <optional>

#include "arrays.hpp"
#include "emonav/emotion.hpp"
#include "emonav/gvo.hpp"
#include "emonav/navigator.hpp"
#include "emonav/robot.hpp"
#include "params.hpp"
#include "results.hpp"

namespace emonav::bindings {

namespace {

Vec2 vec(const std::pair<double, double>& p, const char* name) {
  const Vec2 v{p.first, p.second};
  EMONAV_CHECK(is_finite(v), name << " is not finite: (" << v.x << ", " << v.y << ")");
  return v;
}

// Sets the fields that `limits` names; throws naming an unknown key and listing the known ones.
void set_limits(const std::map<std::string, double>& limits, const char* model,
                std::initializer_list<std::pair<const char*, double*>> fields) {
  for (const auto& [key, value] : limits) {
    double* target = nullptr;
    std::string known;
    for (const auto& [field, ptr] : fields) {
      if (key == field) target = ptr;
      known += (known.empty() ? "" : ", ") + std::string(field);
    }
    EMONAV_CHECK(target != nullptr,
                 "unknown " << model << " limit '" << key << "': known limits are " << known);
    *target = value;
  }
}

// A nested Params field: an instance of its class, or a dict of the fields to change.
template <class Q>
Q nested(py::handle h, const Q& base, const char* field, const char* cls) {
  if (py::isinstance<Q>(h)) return h.cast<Q>();
  EMONAV_CHECK(py::isinstance<py::dict>(h), "NavigatorParams " << field << " must be a " << cls
                                                               << " or a dict of its fields, got "
                                                               << py::repr(h).cast<std::string>());
  return py::cast(base).attr("replace")(**h.cast<py::dict>()).template cast<Q>();
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// A name (any case) or the enum itself, for the enum fields ("" for anything else).
std::string enum_text(py::handle h) {
  if (py::isinstance<py::str>(h)) return lower(h.cast<std::string>());
  if (py::hasattr(h, "name")) {
    const py::object n = h.attr("name");
    if (py::isinstance<py::str>(n)) return lower(n.cast<std::string>());
  }
  return "";
}

Proxemics proxemics_of(py::handle h) {
  const std::string n = enum_text(h);
  if (n == "emotion") return Proxemics::kEmotion;
  if (n == "neutral") return Proxemics::kNeutral;
  if (n == "off") return Proxemics::kOff;
  EMONAV_CHECK(false, "proxemics must be one of 'emotion', 'neutral', 'off', got "
                          << py::repr(h).cast<std::string>());
  return Proxemics::kEmotion;
}

const char* proxemics_name(Proxemics p) {
  return p == Proxemics::kOff ? "off" : p == Proxemics::kNeutral ? "neutral" : "emotion";
}

std::vector<ParamExtra<NavigatorParams>> navigator_extras() {
  using P = NavigatorParams;
  return {
      {"enkf", "the estimator's EnkfParams (or a dict of fields to change)",
       [](const P& p) { return py::cast(p.enkf); },
       [](P& p, py::handle h) { p.enkf = nested(h, p.enkf, "enkf", "EnkfParams"); }},
      {"prediction",
       "the predictor's PredictionParams (or a dict of fields to change); horizon and step are "
       "the planner's",
       [](const P& p) { return py::cast(p.prediction); },
       [](P& p, py::handle h) {
         p.prediction = nested(h, p.prediction, "prediction", "PredictionParams");
       }},
      {"gvo", "the planner's GvoParams (or a dict of fields to change)",
       [](const P& p) { return py::cast(p.gvo); },
       [](P& p, py::handle h) { p.gvo = nested(h, p.gvo, "gvo", "GvoParams"); }},
      {"search", "the look-ahead's SpaceTimeParams (or a dict of fields to change)",
       [](const P& p) { return py::cast(p.search); },
       [](P& p, py::handle h) { p.search = nested(h, p.search, "search", "SpaceTimeParams"); }},
      {"proxemics",
       "'emotion' (comfort and reachability by label), 'neutral' (the neutral row for everyone) "
       "or 'off' (the physical radius, no soft cost)",
       [](const P& p) { return py::cast(std::string(proxemics_name(p.proxemics))); },
       [](P& p, py::handle h) { p.proxemics = proxemics_of(h); }},
      {"unconverged",
       "label of a pedestrian whose estimate has not converged and who shows no face: 'happy', "
       "'angry', 'sad' (default, the most cautious) or 'neutral'",
       [](const P& p) { return py::cast(std::string(to_string(p.unconverged))); },
       [](P& p, py::handle h) {
         const std::string n = enum_text(h);
         EMONAV_CHECK(n == "happy" || n == "angry" || n == "sad" || n == "neutral",
                      "unconverged must be one of happy, angry, sad, neutral, got "
                          << py::repr(h).cast<std::string>());
         p.unconverged = emotion_from_string(n);
       }},
      {"tem_matrix", "(3, 3) TEM matrix, rows (happy, angry, sad), columns (τ, r, s)",
       [](const P& p) {
         const auto& m = p.tem.matrix;
         return py::object(py::make_tuple(py::make_tuple(m[0], m[1], m[2]),
                                          py::make_tuple(m[3], m[4], m[5]),
                                          py::make_tuple(m[6], m[7], m[8])));
       },
       [](P& p, py::handle h) {
         const py::array_t<double> a = py::module_::import("numpy").attr("asarray")(h, "float64");
         EMONAV_CHECK(
             a.ndim() == 2 && a.shape(0) == 3 && a.shape(1) == 3,
             "tem_matrix must be a finite (3, 3) matrix, got " << py::repr(h).cast<std::string>());
         for (int i = 0; i < 9; ++i) {
           p.tem.matrix[i] = a.data()[i];
           EMONAV_CHECK(std::isfinite(p.tem.matrix[i]),
                        "tem_matrix must be a finite (3, 3) matrix, got "
                            << py::repr(h).cast<std::string>());
         }
       }},
      {"tem_intercept",
       "(3,) TEM intercept c of E = A·P + c (0 for the paper's reading; TEM.navigator_fields() "
       "gives A and c of every reading)",
       [](const P& p) {
         const auto& c = p.tem.intercept;
         return py::object(py::make_tuple(c[0], c[1], c[2]));
       },
       [](P& p, py::handle h) {
         const py::array_t<double> a = py::module_::import("numpy").attr("asarray")(h, "float64");
         EMONAV_CHECK(
             a.ndim() == 1 && a.shape(0) == 3,
             "tem_intercept must be a finite (3,) vector, got " << py::repr(h).cast<std::string>());
         for (int i = 0; i < 3; ++i) {
           p.tem.intercept[i] = a.data()[i];
           EMONAV_CHECK(std::isfinite(p.tem.intercept[i]),
                        "tem_intercept must be a finite (3,) vector, got "
                            << py::repr(h).cast<std::string>());
         }
       }},
  };
}

// A forecast given to Navigator.step: (N, K, 2) rows in the order of the frame's ids.
Prediction given_forecast(const DoubleArray& f, const std::vector<Observation>& frame, double dt) {
  EMONAV_CHECK(
      f.ndim() == 3 && f.shape(0) == static_cast<py::ssize_t>(frame.size()) && f.shape(2) == 2,
      "forecast must have shape (" << frame.size() << ", K, 2), got " << shape_of(f));
  Prediction given;
  given.dt = dt;
  given.steps = static_cast<std::size_t>(f.shape(1));
  for (const Observation& o : frame) given.ids.push_back(o.id);
  auto r = f.unchecked<3>();
  for (py::ssize_t i = 0; i < f.shape(0); ++i)
    for (py::ssize_t k = 0; k < f.shape(1); ++k)
      given.positions.push_back({r(i, k, 0), r(i, k, 1)});
  return given;
}

void bind_robots(py::module_& m) {
  py::class_<RobotState>(m, "RobotState", "A robot's state (see robot.hpp).")
      .def(py::init([](std::pair<double, double> p, std::pair<double, double> v, double heading,
                       double turn) {
             RobotState s;
             s.position = vec(p, "position");
             s.velocity = vec(v, "velocity");
             EMONAV_CHECK(std::isfinite(heading) && std::isfinite(turn),
                          "heading " << heading << " and turn " << turn << " must be finite");
             s.heading = heading;
             s.turn = turn;
             return s;
           }),
           py::arg("position") = std::make_pair(0.0, 0.0),
           py::arg("velocity") = std::make_pair(0.0, 0.0), py::arg("heading") = 0.0,
           py::arg("turn") = 0.0)
      .def_property_readonly(
          "position",
          [](const RobotState& s) { return py::make_tuple(s.position.x, s.position.y); })
      .def_property_readonly(
          "velocity",
          [](const RobotState& s) { return py::make_tuple(s.velocity.x, s.velocity.y); })
      .def_readonly("heading", &RobotState::heading)
      .def_readonly("turn", &RobotState::turn)
      .def("__repr__", [](const RobotState& s) {
        std::ostringstream os;
        os << "RobotState(position=(" << s.position.x << ", " << s.position.y << "), velocity=("
           << s.velocity.x << ", " << s.velocity.y << "), heading=" << s.heading
           << ", turn=" << s.turn << ")";
        return os.str();
      });

  py::class_<RobotModel, std::shared_ptr<RobotModel>>(m, "RobotModel",
                                                      "A robot model (see robot.hpp).")
      .def_property_readonly("name", &RobotModel::name)
      .def_property_readonly("max_speed", &RobotModel::max_speed)
      .def_property_readonly("max_accel", &RobotModel::max_accel)
      .def_property_readonly("bounding_radius", &RobotModel::bounding_radius)
      .def(
          "step",
          [](const RobotModel& r, const RobotState& s, std::pair<double, double> c, double dt) {
            EMONAV_CHECK(std::isfinite(dt) && dt > 0, "dt must be > 0, got " << dt);
            return r.step(s, {c.first, c.second}, dt);
          },
          py::arg("state"), py::arg("control"), py::arg("dt"))
      .def(
          "track",
          [](const RobotModel& r, const RobotState& s, std::pair<double, double> v) {
            const Control c = r.track(s, vec(v, "desired_velocity"));
            return py::make_tuple(c.u1, c.u2);
          },
          py::arg("state"), py::arg("desired_velocity"))
      .def(
          "distance_to_body",
          [](const RobotModel& r, const RobotState& s, std::pair<double, double> p) {
            return r.distance_to_body(s, vec(p, "point"));
          },
          py::arg("state"), py::arg("point"))
      .def(
          "turning_circles",
          [](const RobotModel& r, const RobotState& s) {
            const TurningCircles t = r.turning_circles(s);
            return py::make_tuple(py::make_tuple(t.left.x, t.left.y),
                                  py::make_tuple(t.right.x, t.right.y), t.radius);
          },
          py::arg("state"),
          "((left centre), (right centre), radius) of the tightest turns from `state` [m];\n"
          "radius 0 for a model that turns on the spot.");
}

void bind_robot_factory(py::module_& m) {
  m.def(
      "make_robot",
      [](const std::string& name,
         const std::map<std::string, double>& limits) -> std::shared_ptr<RobotModel> {
        if (name == "holonomic") {
          HolonomicLimits l;
          set_limits(
              limits, "holonomic",
              {{"radius", &l.radius}, {"max_speed", &l.max_speed}, {"max_accel", &l.max_accel}});
          return make_holonomic(l);
        }
        if (name == "unicycle") {
          UnicycleLimits l;
          set_limits(limits, "unicycle",
                     {{"radius", &l.radius},
                      {"max_speed", &l.max_speed},
                      {"max_reverse", &l.max_reverse},
                      {"max_accel", &l.max_accel},
                      {"max_yaw_rate", &l.max_yaw_rate},
                      {"max_yaw_accel", &l.max_yaw_accel}});
          return make_unicycle(l);
        }
        if (name == "bicycle") {
          BicycleLimits l;
          set_limits(limits, "bicycle",
                     {{"length", &l.length},
                      {"width", &l.width},
                      {"wheelbase", &l.wheelbase},
                      {"max_speed", &l.max_speed},
                      {"max_reverse", &l.max_reverse},
                      {"max_accel", &l.max_accel},
                      {"max_steer", &l.max_steer},
                      {"max_steer_rate", &l.max_steer_rate}});
          return make_bicycle(l);
        }
        return make_robot(name);  // throws, listing the known models
      },
      py::arg("name"), py::arg("limits") = std::map<std::string, double>{});
  m.def("robot_names", &robot_names);
}

void bind_planner(py::module_& m) {
  bind_params<GvoParams>(m, "GvoParams", "Parameters of the GVO planner (gvo.hpp).",
                         [](const GvoParams& p) { validate(p); });
  bind_params<SpaceTimeParams>(m, "SpaceTimeParams",
                               "Parameters of the look-ahead's space-time search (spacetime.hpp).",
                               [](const SpaceTimeParams& p) { validate(p); });

  py::class_<GvoPlanner>(m, "GvoPlanner", "The proxemic GVO planner (see gvo.hpp).")
      .def(py::init([](std::shared_ptr<RobotModel> robot, const GvoParams& p,
                       const std::optional<ObstacleMap>& obstacles) {
             return GvoPlanner(robot, p, obstacles ? *obstacles : ObstacleMap{});
           }),
           py::arg("robot"), py::arg("params") = GvoParams{}, py::arg("obstacles") = py::none())
      .def_property_readonly("steps", &GvoPlanner::steps)
      .def(
          "plan",
          [](GvoPlanner& planner, const RobotState& robot, std::pair<double, double> preferred,
             const DoubleArray& forecast, const DoubleArray& hard, const DoubleArray& soft,
             std::optional<std::vector<long>> ids, std::pair<double, double> previous) {
            const py::ssize_t K = static_cast<py::ssize_t>(planner.steps());
            EMONAV_CHECK(
                forecast.ndim() == 3 && forecast.shape(1) == K && forecast.shape(2) == 2,
                "forecast must have shape (N, " << K << ", 2), got " << shape_of(forecast));
            const py::ssize_t n = forecast.shape(0);
            GvoProblem pb;
            pb.robot = robot;
            pb.preferred_velocity = vec(preferred, "preferred_velocity");
            pb.previous_control = {previous.first, previous.second};
            const double* f = forecast.data();
            for (py::ssize_t i = 0; i < n * K; ++i) pb.forecast.push_back({f[2 * i], f[2 * i + 1]});
            pb.hard = values(hard, "hard", n);
            pb.soft = values(soft, "soft", n);
            if (ids) pb.ids = *ids;
            py::gil_scoped_release release;
            return planner.plan(pb);
          },
          py::arg("robot"), py::arg("preferred_velocity"), py::arg("forecast"), py::arg("hard"),
          py::arg("soft"), py::arg("ids") = py::none(),
          py::arg("previous_control") = std::make_pair(0.0, 0.0));
}

void bind_navigator(py::module_& m) {
  py::enum_<Proxemics>(m, "Proxemics")
      .value("EMOTION", Proxemics::kEmotion)
      .value("NEUTRAL", Proxemics::kNeutral)
      .value("OFF", Proxemics::kOff);

  bind_params<NavigatorParams>(
      m, "NavigatorParams", "Parameters of the Navigator (navigator.hpp).",
      [](const NavigatorParams& p) { validate(p); }, navigator_extras());

  py::class_<Navigator>(m, "Navigator", "The whole pipeline behind one object (see navigator.hpp).")
      .def(py::init([](std::shared_ptr<RobotModel> robot, const NavigatorParams& p,
                       const std::optional<ObstacleMap>& obstacles) {
             return Navigator(robot, p, obstacles ? *obstacles : ObstacleMap{});
           }),
           py::arg("robot"), py::arg("params") = NavigatorParams{},
           py::arg("obstacles") = py::none())
      .def(
          "set_goal",
          [](Navigator& n, std::pair<double, double> g, double tol) {
            n.set_goal(vec(g, "goal"), tol);
          },
          py::arg("goal"), py::arg("tolerance") = 0.3)
      .def(
          "observe",
          [](Navigator& n, double time, const LongArray& ids, const DoubleArray& positions) {
            n.observe(time, observations(ids, positions));
          },
          py::arg("time"), py::arg("ids"), py::arg("positions"))
      .def(
          "step",
          [](Navigator& n, double time, const LongArray& ids, const DoubleArray& positions,
             const RobotState& robot, const std::map<long, std::array<double, 3>>& faces,
             const std::optional<DoubleArray>& forecast) {
            std::vector<FaceEmotion> fs;
            for (const auto& [id, e] : faces) fs.push_back({id, e});
            NavigatorCommand c;
            const auto frame = observations(ids, positions);
            const Prediction given =
                forecast ? given_forecast(*forecast, frame, n.params().gvo.dt) : Prediction{};
            {
              py::gil_scoped_release release;
              c = n.step(time, frame, fs, robot, forecast ? &given : nullptr);
            }
            return NavigatorStepResult(std::move(c));
          },
          py::arg("time"), py::arg("ids"), py::arg("positions"), py::arg("robot"),
          py::arg("faces") = std::map<long, std::array<double, 3>>{},
          py::arg("forecast") = py::none())
      .def("reset", &Navigator::reset)
      .def_property_readonly("forecast_steps", &Navigator::forecast_steps,
                             "Steps K of a forecast given to step(), one every gvo.dt.");
}

}  // namespace

void bind_navigation(py::module_& m) {
  bind_robots(m);
  bind_robot_factory(m);
  bind_planner(m);
  bind_navigator(m);
}

}  // namespace emonav::bindings
