// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/replay.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "emonav/error.hpp"
#include "emonav/orca.hpp"
#include "geometry.hpp"

namespace emonav {

namespace {
std::ostream& operator<<(std::ostream& os, const Vec2& v) {
  return os << '(' << v.x << ", " << v.y << ')';
}
}  // namespace

PedestrianTracks::PedestrianTracks(const std::vector<double>& t, const std::vector<long>& id,
                                   const std::vector<Vec2>& xy) {
  EMONAV_CHECK(t.size() == id.size() && t.size() == xy.size(),
               "tracks need as many times, ids and positions, got " << t.size() << ", " << id.size()
                                                                    << ", " << xy.size());
  std::map<long, std::size_t> index;
  for (std::size_t i = 0; i < t.size(); ++i) {
    EMONAV_CHECK(std::isfinite(t[i]) && is_finite(xy[i]),
                 "track row " << i << " (id " << id[i] << ") is not finite: time " << t[i]
                              << ", position " << xy[i]);
    EMONAV_CHECK(i == 0 || t[i] >= t[i - 1], "track rows must be sorted by time: row "
                                                 << i << " has " << t[i] << " after " << t[i - 1]);
    auto [it, added] = index.emplace(id[i], tracks_.size());
    if (added) tracks_.push_back({id[i], {}, {}});
    Track& tr = tracks_[it->second];
    EMONAV_CHECK(tr.t.empty() || t[i] > tr.t.back(), "pedestrian " << id[i]
                                                                   << " appears twice at time "
                                                                   << t[i] << " (row " << i << ")");
    tr.t.push_back(t[i]);
    tr.xy.push_back(xy[i]);
  }
  std::sort(tracks_.begin(), tracks_.end(),
            [](const Track& a, const Track& b) { return a.id < b.id; });
  if (!t.empty()) {
    start_ = t.front();
    end_ = t.back();
  }
}

Vec2 PedestrianTracks::interpolate(const Track& tr, double time) {
  const auto hi = std::upper_bound(tr.t.begin(), tr.t.end(), time);
  if (hi == tr.t.end()) return tr.xy.back();
  if (hi == tr.t.begin()) return tr.xy.front();
  const std::size_t k = static_cast<std::size_t>(hi - tr.t.begin());
  const double a = (time - tr.t[k - 1]) / (tr.t[k] - tr.t[k - 1]);
  return tr.xy[k - 1] + a * (tr.xy[k] - tr.xy[k - 1]);
}

void PedestrianTracks::at(double time, std::vector<long>& ids, std::vector<Vec2>& positions) const {
  ids.clear();
  positions.clear();
  for (const Track& tr : tracks_) {
    if (time < tr.t.front() || time > tr.t.back()) continue;
    ids.push_back(tr.id);
    positions.push_back(interpolate(tr, time));
  }
}

bool PedestrianTracks::position(long id, double time, Vec2& out) const {
  const auto it = std::lower_bound(tracks_.begin(), tracks_.end(), id,
                                   [](const Track& tr, long v) { return tr.id < v; });
  if (it == tracks_.end() || it->id != id || time < it->t.front() || time > it->t.back())
    return false;
  out = interpolate(*it, time);
  return true;
}

const PedestrianTracks::Track& PedestrianTracks::track(long id) const {
  const auto it = std::lower_bound(tracks_.begin(), tracks_.end(), id,
                                   [](const Track& tr, long v) { return tr.id < v; });
  EMONAV_CHECK(it != tracks_.end() && it->id == id, "no track with id " << id);
  return *it;
}

double PedestrianTracks::first_time(long id) const { return track(id).t.front(); }

double PedestrianTracks::last_time(long id) const { return track(id).t.back(); }

void validate(const ReplayParams& p) {
  check_positive(p.dt, "dt");
  check_positive(p.goal_tolerance, "goal_tolerance");
  check_positive(p.pedestrian_radius, "pedestrian_radius");
  check_non_negative(p.moving_speed, "moving_speed");
  check_non_negative(p.warmup, "warmup");
  check_non_negative(p.attribution_window, "attribution_window");
  validate(p.robot);
  check_positive(p.crowd.radius, "crowd radius");
  check_positive(p.crowd.time_horizon, "crowd time_horizon");
  check_positive(p.crowd.follow_time, "crowd follow_time");
  check_positive(p.crowd.max_speed, "crowd max_speed");
}

std::shared_ptr<const RobotModel> replay_robot(const ReplayParams& p) {
  if (p.robot_model == "holonomic") return make_holonomic(p.robot);
  if (p.robot_model == "unicycle") {
    UnicycleLimits u;
    u.radius = p.robot.radius;
    u.max_speed = p.robot.max_speed;
    u.max_accel = p.robot.max_accel;
    return make_unicycle(u);
  }
  if (p.robot_model == "bicycle") {
    BicycleLimits b;
    b.max_speed = p.robot.max_speed;
    b.max_accel = p.robot.max_accel;
    return make_bicycle(b);
  }
  return make_robot(p.robot_model);  // throws, listing the known models
}

namespace {

void check_episode(const ReplayParams& params, const Episode& ep,
                   const PedestrianTracks* perceived) {
  validate(params);
  EMONAV_CHECK(perceived == nullptr || !params.reactive,
               "perceived tracks are a recording of the crowd: they cannot follow pedestrians "
               "that respond to the robot (reactive)");
  EMONAV_CHECK(is_finite(ep.start) && is_finite(ep.goal) && std::isfinite(ep.start_time),
               "episode start " << ep.start << ", goal " << ep.goal << " and start_time "
                                << ep.start_time << " must be finite");
  check_positive(ep.timeout, "episode timeout");
}

// The past before the robot sets off, as the tracker saw it.
void warm_up(Planner& planner, const PedestrianTracks& seen, const Episode& ep,
             const ReplayParams& params, std::vector<long>& ids, std::vector<Vec2>& pos) {
  const double dt = params.dt;
  const int warm_steps = static_cast<int>(std::floor(params.warmup / dt + 1e-9));
  for (int k = warm_steps; k >= 1; --k) {
    const double tw = ep.start_time - k * dt;
    if (tw < seen.start_time()) continue;
    seen.at(tw, ids, pos);
    planner.observe(tw, ids, pos);
  }
}

// The pedestrians of an episode: who is present (the recording says), where, at what velocity;
// with params.reactive they respond to the robot (ORCA), starting where the recording has them.
class Pedestrians {
 public:
  Pedestrians(const PedestrianTracks& tracks, const ReplayParams& params,
              const ObstacleMap* obstacles, double robot_radius)
      : tracks_(tracks), params_(params), obstacles_(obstacles), robot_radius_(robot_radius) {
    walker_.radius = params.crowd.radius;
    walker_.time_horizon = walker_.obstacle_time_horizon = params.crowd.time_horizon;
    walker_.max_speed = params.crowd.max_speed;
  }

  // The pedestrians present at `time` in `source`, where they are, their velocities over the
  // last step (the responding ones': their own).
  void observe(const PedestrianTracks& source, double time) {
    const double dt = params_.dt;
    source.at(time, ids, pos);
    vel.assign(ids.size(), Vec2{});
    for (std::size_t i = 0; i < ids.size(); ++i) {
      Vec2 before;
      if (source.position(ids[i], time - dt, before)) vel[i] = (pos[i] - before) / dt;
      if (!params_.reactive) continue;
      const auto [w, added] = walkers_.emplace(ids[i], Walker{pos[i], vel[i]});
      pos[i] = w->second.position;
      vel[i] = w->second.velocity;
    }
    if (params_.reactive)  // recordings that ended take their walkers with them
      for (auto it = walkers_.begin(); it != walkers_.end();)
        it = std::binary_search(ids.begin(), ids.end(), it->first) ? std::next(it)
                                                                   : walkers_.erase(it);
  }

  // Moves the responding pedestrians present at `time` on by dt, giving way to `robot`.
  void respond(double time, const RobotState& robot) {
    const ReactiveCrowd& c = params_.crowd;
    const Neighbor them{robot.position, robot.velocity, robot_radius_};
    for (auto& [id, w] : walkers_) {
      Vec2 target;
      tracks_.position(id, std::min(time + c.follow_time, tracks_.last_time(id)), target);
      Vec2 pref = (target - w.position) / c.follow_time;
      const double s = norm(pref);
      if (s > c.max_speed) pref = pref * (c.max_speed / s);
      const AgentState a{w.position, w.velocity, pref};
      w.velocity = solver_.velocity(a, walker_, &them, 1, obstacles_, params_.dt).velocity;
    }
    for (auto& [id, w] : walkers_) w.position = w.position + w.velocity * params_.dt;
  }

  std::vector<long> ids;
  std::vector<Vec2> pos, vel;

 private:
  struct Walker {
    Vec2 position, velocity;
  };
  const PedestrianTracks& tracks_;
  const ReplayParams& params_;
  const ObstacleMap* obstacles_;
  double robot_radius_;
  std::map<long, Walker> walkers_;
  OrcaSolver solver_;
  AgentParams walker_;
};

// Path length, acceleration and jerk of the robot's steps.
class Motion {
 public:
  void add(const RobotState& robot, const RobotState& next, double dt, EpisodeMetrics& m) {
    m.path_m += norm(next.position - robot.position);
    const Vec2 accel = (next.velocity - robot.velocity) / dt;
    accel_sum_ += norm(accel);
    m.max_accel = std::max(m.max_accel, norm(accel));
    ++accel_n_;
    if (accel_n_ > 1) {
      const double jerk = norm(accel - prev_accel_) / dt;
      jerk_sum_ += jerk;
      m.max_jerk = std::max(m.max_jerk, jerk);
      ++jerk_n_;
    }
    prev_accel_ = accel;
  }
  void finish(EpisodeMetrics& m) const {
    m.mean_accel = accel_n_ ? accel_sum_ / accel_n_ : 0.0;
    m.mean_jerk = jerk_n_ ? jerk_sum_ / jerk_n_ : 0.0;
  }

 private:
  Vec2 prev_accel_;
  double accel_sum_ = 0, jerk_sum_ = 0;
  int accel_n_ = 0, jerk_n_ = 0;
};

// Contacts, comfort and reachability intrusions against the recording, counted as events (a
// pedestrian entering) and as time inside; attributed to pedestrians who appeared within the
// attribution window, or to the planner's braking within it.
class Intrusions {
 public:
  Intrusions(const PedestrianTracks& tracks, const std::map<long, Emotion>& labels,
             const ReplayParams& params, const RobotModel& model)
      : tracks_(tracks), labels_(labels), params_(params), model_(model) {}

  void count(const RobotState& robot, double t, double last_braking, const Pedestrians& crowd,
             EpisodeMetrics& m) {
    const double dt = params_.dt;
    const bool moving = norm(robot.velocity) > params_.moving_speed;
    constexpr double kSlack = 1e-9;
    const bool braked_recently = t - last_braking <= params_.attribution_window + kSlack;
    const std::vector<long>& ids = crowd.ids;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const double d = model_.distance_to_body(robot, crowd.pos[i]);  // centre to the body
      m.min_distance_m = std::min(m.min_distance_m, d);
      const auto lab = labels_.find(ids[i]);
      const ProxemicDistances px =
          proxemic_distances(lab == labels_.end() ? Emotion::kNeutral : lab->second);
      Contact& c = inside_[ids[i]];
      const bool collision = d < params_.pedestrian_radius;
      const bool comfort = d < px.comfort;
      const bool entered = (collision && !c.collision) || (comfort && !c.comfort);
      const bool appeared =
          entered && t - tracks_.first_time(ids[i]) < params_.attribution_window - kSlack;
      if (collision && !c.collision) {
        ++(moving ? m.collisions_moving : m.collisions_standing);
        if (moving && appeared) ++m.collisions_moving_appeared;
        if (moving && !appeared && braked_recently) ++m.collisions_moving_braking;
      }
      if (comfort && !c.comfort) {
        ++m.comfort_intrusions;
        if (appeared) ++m.comfort_appeared;
        if (!appeared && braked_recently) ++m.comfort_braking;
      }
      if (comfort) m.comfort_time_s += dt;
      const bool reach = d < px.reachability;
      if (reach && !c.reach) ++m.reachability_intrusions;
      if (reach) m.reachability_time_s += dt;
      c = {collision, comfort, reach};
    }
    // Pedestrians that left the scene are no longer inside anything.
    for (auto it = inside_.begin(); it != inside_.end();)
      it =
          std::binary_search(ids.begin(), ids.end(), it->first) ? std::next(it) : inside_.erase(it);
  }

 private:
  struct Contact {
    bool collision = false, comfort = false, reach = false;
  };
  const PedestrianTracks& tracks_;
  const std::map<long, Emotion>& labels_;
  const ReplayParams& params_;
  const RobotModel& model_;
  std::map<long, Contact> inside_;
};

}  // namespace

EpisodeResult run_episode(const PedestrianTracks& tracks, const ObstacleMap& obstacles,
                          const std::map<long, Emotion>& labels, const Episode& ep,
                          Planner& planner, const ReplayParams& params,
                          const PedestrianTracks* perceived) {
  check_episode(params, ep, perceived);
  const PedestrianTracks& seen = perceived != nullptr ? *perceived : tracks;  // the planner's view
  planner.reset();
  const double dt = params.dt;
  const std::shared_ptr<const RobotModel> model = replay_robot(params);
  EpisodeResult out;
  EpisodeMetrics& m = out.metrics;

  RobotState robot;
  robot.position = ep.start;
  robot.heading = std::atan2(ep.goal.y - ep.start.y, ep.goal.x - ep.start.x);  // facing the goal
  PlannerInput in;
  in.dt = dt;
  in.limits = params.robot;
  in.goal = ep.goal;
  in.obstacles = obstacles.empty() ? nullptr : &obstacles;
  in.model = model;
  in.recording = params.reactive ? nullptr : &tracks;
  Pedestrians crowd(tracks, params, in.obstacles, model->bounding_radius());
  Motion motion;
  Intrusions intrusions(tracks, labels, params, *model);
  const int max_steps = static_cast<int>(std::ceil(ep.timeout / dt));
  double last_braking = -std::numeric_limits<double>::infinity();  // scene time of the last brake
  double t = ep.start_time;
  out.times.push_back(0.0);
  out.positions.push_back(robot.position);
  warm_up(planner, seen, ep, params, crowd.ids, crowd.pos);

  for (int k = 0; k < max_steps; ++k) {
    // What the planner sees: pedestrians now, velocities over the last period (the past only).
    crowd.observe(seen, t);
    in.time = t;
    in.robot = robot;
    in.pedestrian_ids = crowd.ids;
    in.pedestrian_positions = crowd.pos;
    in.pedestrian_velocities = crowd.vel;
    const PlannerOutput cmd = planner.plan(in);
    m.braked = m.braked || cmd.braking;
    if (cmd.braking) last_braking = t;
    const RobotState next =
        model->step(robot, cmd.has_control ? cmd.control : model->track(robot, cmd.velocity), dt);
    motion.add(robot, next, dt, m);
    if (params.reactive) crowd.respond(t, robot);  // they react to the robot as it is now
    robot = next;
    t += dt;
    out.times.push_back(t - ep.start_time);
    out.positions.push_back(robot.position);

    // Metrics on the new state, against the recording.
    crowd.observe(tracks, t);
    intrusions.count(robot, t, last_braking, crowd, m);
    if (norm(robot.position - ep.goal) <= params.goal_tolerance) {
      m.success = true;
      break;
    }
  }
  m.time_s = out.times.back();
  motion.finish(m);
  return out;
}

}  // namespace emonav
