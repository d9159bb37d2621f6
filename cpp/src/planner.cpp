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

// Where a NavigatorPlanner's forecast comes from.
enum class Forecast { kPredicted, kRecorded };

NavigatorParams with_proxemics(const BaselineParams& base, Proxemics mode, bool cautious = false) {
  NavigatorParams p = base.navigator;
  p.proxemics = mode;
  p.constant_velocity_hypothesis = cautious;
  return p;
}

// A Navigator behind the Planner interface; built at the first cycle of an episode (it needs the
// robot's limits and the map, which come with the input) from `params` (its control_dt set to
// the episode's period). With Forecast::kRecorded it plans with the recorded future.
class NavigatorPlanner final : public Planner {
 public:
  NavigatorPlanner(std::string name, NavigatorParams params,
                   Forecast forecast = Forecast::kPredicted)
      : name_(std::move(name)),
        params_(std::move(params)),
        oracle_(forecast == Forecast::kRecorded) {}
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

using Factory = std::function<std::unique_ptr<Planner>(const BaselineParams&)>;

std::map<std::string, Factory>& registry() {
  static std::map<std::string, Factory> r{
      {"straight", [](const BaselineParams& p) { return std::make_unique<StraightPlanner>(p); }},
      {"orca", [](const BaselineParams& p) { return std::make_unique<OrcaPlanner>(p); }},
      {"gvo",
       [](const BaselineParams& b) {
         return std::make_unique<NavigatorPlanner>("gvo", with_proxemics(b, Proxemics::kOff));
       }},
      {"proxemic",
       [](const BaselineParams& b) {
         return std::make_unique<NavigatorPlanner>("proxemic",
                                                   with_proxemics(b, Proxemics::kEmotion));
       }},
      {"proxemic-neutral",
       [](const BaselineParams& b) {
         return std::make_unique<NavigatorPlanner>("proxemic-neutral",
                                                   with_proxemics(b, Proxemics::kNeutral));
       }},
      {"proxemic-cautious",
       [](const BaselineParams& b) {
         return std::make_unique<NavigatorPlanner>(
             "proxemic-cautious", with_proxemics(b, Proxemics::kEmotion, /*cautious=*/true));
       }},
      {"proxemic-oracle",
       [](const BaselineParams& b) {
         return std::make_unique<NavigatorPlanner>(
             "proxemic-oracle", with_proxemics(b, Proxemics::kEmotion), Forecast::kRecorded);
       }},
  };
  return r;
}

std::mutex& registry_mutex() {
  static std::mutex m;
  return m;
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

std::vector<std::string> planner_names() {
  std::lock_guard<std::mutex> lock(registry_mutex());
  std::vector<std::string> names;
  for (const auto& [name, f] : registry()) names.push_back(name);
  return names;
}

std::unique_ptr<Planner> make_planner(const std::string& name, const BaselineParams& params) {
  validate(params);
  Factory f;
  {
    std::lock_guard<std::mutex> lock(registry_mutex());
    const auto it = registry().find(name);
    if (it != registry().end()) f = it->second;
  }
  if (!f) {
    std::ostringstream known;
    for (const std::string& n : planner_names()) known << (known.tellp() > 0 ? ", " : "") << n;
    EMONAV_CHECK(false, "unknown planner '" << name << "': known planners are " << known.str());
  }
  return f(params);
}

void register_planner(const std::string& name, Factory factory) {
  EMONAV_CHECK(!name.empty() && factory, "register_planner needs a name and a factory");
  std::lock_guard<std::mutex> lock(registry_mutex());
  registry()[name] = std::move(factory);
}

}  // namespace emonav
