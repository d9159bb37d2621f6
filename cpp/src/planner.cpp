// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/planner.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <sstream>

#include "emonav/error.hpp"
#include "emonav/navigator.hpp"
#include "emonav/orca.hpp"
#include "emonav/params.hpp"
#include "emonav/replay.hpp"

namespace emonav {

namespace {

// Towards the goal at top speed, slowing so as not to overshoot within one period.
Vec2 towards_goal(const PlannerInput& in) {
  const Vec2 d = in.goal - in.robot.position;
  const double n = norm(d);
  if (n < 1e-9) return {};
  return d * (std::min(in.limits.max_speed, n / in.dt) / n);
}

// Earliest time t ≥ 0 at which two discs at relative position p, relative velocity v come within
// `r` of each other; 0 when already in contact, +inf when never.
double time_to_contact(const Vec2& p, const Vec2& v, double r) {
  const double c = abs_sq(p) - r * r;
  if (c <= 0) return 0.0;
  const double a = abs_sq(v);
  const double b = dot(p, v);
  if (a < 1e-12 || b >= 0) return INFINITY;
  const double disc = b * b - a * c;
  if (disc < 0) return INFINITY;
  return (-b - std::sqrt(disc)) / a;
}

class StraightPlanner final : public Planner {
 public:
  explicit StraightPlanner(const BaselineParams& p) : p_(p) {}
  std::string name() const override { return "straight"; }
  PlannerOutput plan(const PlannerInput& in) override {
    const Vec2 v = towards_goal(in);
    const double r = in.limits.radius + p_.pedestrian_radius;
    for (std::size_t i = 0; i < in.pedestrian_positions.size(); ++i) {
      const Vec2 rel_p = in.pedestrian_positions[i] - in.robot.position;
      const Vec2 rel_v = in.pedestrian_velocities[i] - v;
      if (time_to_contact(rel_p, rel_v, r) < p_.brake_horizon) return {Vec2{0.0, 0.0}, true};
    }
    return {v, false};
  }

 private:
  BaselineParams p_;
};

class OrcaPlanner final : public Planner {
 public:
  explicit OrcaPlanner(const BaselineParams& p) : p_(p) {}
  std::string name() const override { return "orca"; }
  PlannerOutput plan(const PlannerInput& in) override {
    neighbors_.clear();
    for (std::size_t i = 0; i < in.pedestrian_positions.size(); ++i)
      neighbors_.push_back(
          {in.pedestrian_positions[i], in.pedestrian_velocities[i], p_.pedestrian_radius});
    AgentParams ap;
    ap.radius = in.limits.radius;
    ap.time_horizon = p_.time_horizon;
    ap.obstacle_time_horizon = p_.obstacle_time_horizon;
    ap.max_speed = in.limits.max_speed;
    ap.neighbor_dist = p_.neighbor_dist;
    ap.max_neighbors = p_.max_neighbors;
    const AgentState s{in.robot.position, in.robot.velocity, towards_goal(in)};
    const OrcaResult r = solver_.velocity(s, ap, neighbors_, in.obstacles, in.dt);
    return {r.velocity, false};
  }

 private:
  BaselineParams p_;
  OrcaSolver solver_;
  std::vector<Neighbor> neighbors_;
};

// A Navigator behind the Planner interface; built at the first cycle of an episode (it needs the
// robot's limits and the map, which come with the input) from `params.navigator` (its control_dt
// set to the episode's period). With Forecast::kRecorded it plans with the recorded future.
class NavigatorPlanner final : public Planner {
 public:
  NavigatorPlanner(std::string name, const BaselineParams& params)
      : name_(std::move(name)),
        params_(params.navigator),
        oracle_(params.forecast == Forecast::kRecorded) {}
  std::string name() const override { return name_; }
  void reset() override {
    nav_.reset();
    pending_.clear();
  }
  void observe(double time, const std::vector<long>& ids, const std::vector<Vec2>& pos) override {
    pending_.push_back({time, frame(ids, pos)});
  }
  PlannerOutput plan(const PlannerInput& in) override {
    if (!nav_) {
      NavigatorParams p = params_;
      p.gvo.control_dt = in.dt;
      nav_ = std::make_unique<Navigator>(
          in.model ? in.model : std::shared_ptr<const RobotModel>(make_holonomic(in.limits)), p,
          in.obstacles ? *in.obstacles : ObstacleMap{});
      nav_->set_goal(in.goal, 0.1);
      for (const auto& [t, f] : pending_)
        if (t < in.time) nav_->observe(t, f);
      pending_.clear();
    }
    const std::vector<Observation> now = frame(in.pedestrian_ids, in.pedestrian_positions);
    if (oracle_) {
      EMONAV_CHECK(in.recording != nullptr,
                   name_ << " plans with the recorded future: it runs on replayed pedestrians "
                            "only, not on responding ones");
      recorded_future(in, *in.recording);
    }
    const NavigatorCommand c = nav_->step(in.time, now, {}, in.robot, oracle_ ? &future_ : nullptr);
    return {c.control, c.velocity, c.braking};
  }

 private:
  static std::vector<Observation> frame(const std::vector<long>& ids, const std::vector<Vec2>& p) {
    std::vector<Observation> f;
    for (std::size_t i = 0; i < ids.size(); ++i) f.push_back({ids[i], p[i]});
    return f;
  }
  // The recording at the planner's steps; past a track's end, its last velocity carries on.
  void recorded_future(const PlannerInput& in, const PedestrianTracks& rec) {
    const GvoParams& g = nav_->params().gvo;
    const std::size_t K = nav_->forecast_steps();
    future_.dt = g.dt;
    future_.steps = K;
    future_.ids = in.pedestrian_ids;
    future_.positions.clear();
    future_.sigma.clear();
    for (long id : in.pedestrian_ids) {
      const double end = rec.last_time(id);
      Vec2 last, before;
      rec.position(id, end, last);
      const Vec2 v = rec.position(id, end - in.dt, before) ? (last - before) / in.dt : Vec2{};
      for (std::size_t k = 1; k <= K; ++k) {
        const double t = in.time + g.dt * static_cast<double>(k);
        Vec2 q;
        if (!rec.position(id, t, q)) q = last + v * (t - end);
        future_.positions.push_back(q);
      }
    }
  }
  std::string name_;
  NavigatorParams params_;
  bool oracle_;
  Prediction future_;
  std::unique_ptr<Navigator> nav_;
  std::vector<std::pair<double, std::vector<Observation>>> pending_;
};

// A planner under another name (a preset's over a user's algorithm).
class Renamed final : public Planner {
 public:
  Renamed(std::unique_ptr<Planner> inner, std::string name)
      : inner_(std::move(inner)), name_(std::move(name)) {}
  void reset() override { inner_->reset(); }
  void observe(double time, const std::vector<long>& ids, const std::vector<Vec2>& p) override {
    inner_->observe(time, ids, p);
  }
  PlannerOutput plan(const PlannerInput& input) override { return inner_->plan(input); }
  std::string name() const override { return name_; }

 private:
  std::unique_ptr<Planner> inner_;
  std::string name_;
};

using Factory = std::function<std::unique_ptr<Planner>(const BaselineParams&)>;
// The registry's factories take the name the planner reports (the preset's or the algorithm's).
using NamedFactory =
    std::function<std::unique_ptr<Planner>(const std::string&, const BaselineParams&)>;

std::map<std::string, NamedFactory>& registry() {
  static std::map<std::string, NamedFactory> r{
      {"straight", [](const std::string&,
                      const BaselineParams& p) { return std::make_unique<StraightPlanner>(p); }},
      {"orca", [](const std::string&,
                  const BaselineParams& p) { return std::make_unique<OrcaPlanner>(p); }},
      {"navigator",
       [](const std::string& name, const BaselineParams& p) {
         return std::make_unique<NavigatorPlanner>(name, p);
       }},
  };
  return r;
}

std::vector<PlannerPreset>& presets() {
  static std::vector<PlannerPreset> table{
      {"straight", "straight", {}, "to the goal at top speed; brakes for contact within 1.5 s"},
      {"orca", "orca", {}, "the robot as an ORCA agent among the observed pedestrians"},
      {"gvo",
       "navigator",
       {{"navigator.proxemics", "off"},
        {"navigator.constant_velocity_hypothesis", "false"},
        {"navigator.look_ahead", "false"},
        {"navigator.gvo.limit_retreat", "false"},
        {"navigator.gvo.brake_safe", "false"},
        {"forecast", "predicted"}},
       "the Navigator, physical radii only, no look-ahead, retreat unlimited: the paper's "
       "baseline"},
      {"proxemic",
       "navigator",
       {{"navigator.proxemics", "emotion"},
        {"navigator.constant_velocity_hypothesis", "false"},
        {"navigator.look_ahead", "false"},
        {"forecast", "predicted"}},
       "the Navigator keeping comfort distances by emotion"},
      {"proxemic-neutral",
       "navigator",
       {{"navigator.proxemics", "neutral"},
        {"navigator.constant_velocity_hypothesis", "false"},
        {"forecast", "predicted"}},
       "proxemic, neutral distances for all: what emotion adds"},
      {"proxemic-cautious",
       "navigator",
       {{"navigator.proxemics", "emotion"},
        {"navigator.constant_velocity_hypothesis", "true"},
        {"forecast", "predicted"}},
       "proxemic, also avoiding constant velocity's forecast"},
      {"proxemic-oracle",
       "navigator",
       {{"navigator.proxemics", "emotion"},
        {"navigator.constant_velocity_hypothesis", "false"},
        {"forecast", "recorded"}},
       "proxemic planning with the recorded future (diagnostic)"},
      {"proxemic-look",
       "navigator",
       {{"navigator.proxemics", "emotion"},
        {"navigator.constant_velocity_hypothesis", "false"},
        {"navigator.look_ahead", "true"},
        {"forecast", "predicted"}},
       "proxemic with the look-ahead: the space-time search over 8 s that the GVO tracks"},
  };
  return table;
}

std::mutex& registry_mutex() {
  static std::mutex m;
  return m;
}

// Under registry_mutex().
const PlannerPreset* find_preset(const std::string& name) {
  for (const PlannerPreset& p : presets())
    if (p.name == name) return &p;
  return nullptr;
}

std::string joined(const std::vector<std::string>& names) {
  std::ostringstream out;
  for (const std::string& n : names) out << (out.tellp() > 0 ? ", " : "") << n;
  return out.str();
}

constexpr const char* kGvoPrefix = "navigator.gvo.";

// One NAME=VALUE change of a preset (planner.hpp, PlannerPreset::changes).
void apply_change(const std::string& name, const std::string& value, BaselineParams& p) {
  const std::string bad = "preset change " + name + " must be ";
  if (name == "navigator.proxemics") {
    const std::map<std::string, Proxemics> modes{{"emotion", Proxemics::kEmotion},
                                                 {"neutral", Proxemics::kNeutral},
                                                 {"off", Proxemics::kOff}};
    const auto it = modes.find(value);
    EMONAV_CHECK(it != modes.end(), bad << "emotion, neutral or off, got '" << value << "'");
    p.navigator.proxemics = it->second;
  } else if (name == "navigator.constant_velocity_hypothesis") {
    EMONAV_CHECK(value == "true" || value == "false",
                 bad << "true or false, got '" << value << "'");
    p.navigator.constant_velocity_hypothesis = value == "true";
  } else if (name == "navigator.look_ahead") {
    EMONAV_CHECK(value == "true" || value == "false",
                 bad << "true or false, got '" << value << "'");
    p.navigator.look_ahead = value == "true";
  } else if (name.rfind(kGvoPrefix, 0) == 0) {
    set_param(p.navigator.gvo, name.substr(std::string(kGvoPrefix).size()), value,
              "preset change navigator.gvo");
  } else if (name == "forecast") {
    EMONAV_CHECK(value == "predicted" || value == "recorded",
                 bad << "predicted or recorded, got '" << value << "'");
    p.forecast = value == "recorded" ? Forecast::kRecorded : Forecast::kPredicted;
  } else {
    const char* known =
        "forecast, navigator.constant_velocity_hypothesis, navigator.look_ahead, "
        "navigator.proxemics, navigator.gvo.FIELD";
    EMONAV_CHECK(false, "unknown preset change '" << name << "': known changes are " << known);
  }
}

}  // namespace

void validate(const BaselineParams& p) {
  check_positive(p.pedestrian_radius, "pedestrian_radius");
  check_positive(p.brake_horizon, "brake_horizon");
  check_positive(p.time_horizon, "time_horizon");
  check_positive(p.obstacle_time_horizon, "obstacle_time_horizon");
  check_positive(p.neighbor_dist, "neighbor_dist");
  EMONAV_CHECK(p.max_neighbors >= 1, "max_neighbors must be >= 1, got " << p.max_neighbors);
  validate(p.navigator);
}

BaselineParams apply_preset(const PlannerPreset& preset, BaselineParams params) {
  for (const auto& [name, value] : preset.changes) apply_change(name, value, params);
  return params;
}

std::vector<std::string> algorithm_names() {
  std::lock_guard<std::mutex> lock(registry_mutex());
  std::vector<std::string> names;
  for (const auto& [name, f] : registry()) names.push_back(name);
  return names;
}

std::vector<PlannerPreset> planner_presets() {
  std::lock_guard<std::mutex> lock(registry_mutex());
  return presets();
}

std::vector<std::string> preset_names() {
  std::vector<std::string> names;
  for (const PlannerPreset& p : planner_presets()) names.push_back(p.name);
  return names;
}

std::vector<std::string> planner_names() {
  std::vector<std::string> names = algorithm_names();
  for (const std::string& n : preset_names())
    if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  std::sort(names.begin(), names.end());
  return names;
}

std::unique_ptr<Planner> make_planner(const std::string& name, const BaselineParams& params) {
  validate(params);
  NamedFactory f;
  BaselineParams p = params;
  {
    std::lock_guard<std::mutex> lock(registry_mutex());
    std::string algorithm = name;
    if (const PlannerPreset* preset = find_preset(name)) {
      algorithm = preset->algorithm;
      p = apply_preset(*preset, p);
    }
    const auto it = registry().find(algorithm);
    if (it != registry().end()) f = it->second;
  }
  EMONAV_CHECK(f,
               "unknown planner '" << name << "': known planners are " << joined(planner_names()));
  return f(name, p);
}

void register_planner(const std::string& name, Factory factory) {
  EMONAV_CHECK(!name.empty() && factory, "register_planner needs a name and a factory");
  std::lock_guard<std::mutex> lock(registry_mutex());
  if (const PlannerPreset* preset = find_preset(name))
    EMONAV_CHECK(preset->algorithm == name, "'" << name << "' is a preset of the "
                                                << preset->algorithm
                                                << " algorithm: register yours under another name");
  registry()[name] = [factory = std::move(factory)](const std::string& as,
                                                    const BaselineParams& p) {
    std::unique_ptr<Planner> planner = factory(p);
    EMONAV_CHECK(planner, "the factory of planner '" << as << "' returned no planner");
    if (planner->name() == as) return planner;
    return std::unique_ptr<Planner>(std::make_unique<Renamed>(std::move(planner), as));
  };
}

void register_preset(PlannerPreset preset) {
  EMONAV_CHECK(!preset.name.empty(), "register_preset needs a name");
  apply_preset(preset, BaselineParams{});  // a change it cannot apply fails here
  std::lock_guard<std::mutex> lock(registry_mutex());
  EMONAV_CHECK(registry().count(preset.algorithm) == 1,
               "preset '" << preset.name << "': unknown algorithm '" << preset.algorithm << "'");
  EMONAV_CHECK(preset.name == preset.algorithm || registry().count(preset.name) == 0,
               "preset '" << preset.name << "' has the name of another algorithm");
  for (PlannerPreset& p : presets())
    if (p.name == preset.name) {
      p = std::move(preset);
      return;
    }
  presets().push_back(std::move(preset));
}

}  // namespace emonav
