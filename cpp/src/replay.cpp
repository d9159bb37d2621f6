// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/replay.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "emonav/error.hpp"
#include "emonav/orca.hpp"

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

EpisodeResult run_episode(const PedestrianTracks& tracks, const ObstacleMap& obstacles,
                          const std::map<long, Emotion>& labels, const Episode& ep,
                          Planner& planner, const ReplayParams& params) {
  validate(params);
  EMONAV_CHECK(is_finite(ep.start) && is_finite(ep.goal) && std::isfinite(ep.start_time),
               "episode start " << ep.start << ", goal " << ep.goal << " and start_time "
                                << ep.start_time << " must be finite");
  check_positive(ep.timeout, "episode timeout");
  planner.reset();
  const double dt = params.dt;
  const std::shared_ptr<const RobotModel> model = replay_robot(params);
  EpisodeResult out;
  EpisodeMetrics& m = out.metrics;
  struct Contact {
    bool collision = false, comfort = false, reach = false;
  };
  std::map<long, Contact> inside;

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
  std::vector<long> ids;
  std::vector<Vec2> pos;
  Vec2 prev_accel;
  double accel_sum = 0, jerk_sum = 0;
  int accel_n = 0, jerk_n = 0;
  const int max_steps = static_cast<int>(std::ceil(ep.timeout / dt));
  double last_braking = -std::numeric_limits<double>::infinity();  // scene time of the last brake
  double t = ep.start_time;
  out.times.push_back(0.0);
  out.positions.push_back(robot.position);

  // The past before the robot sets off, as the tracker saw it.
  const int warm_steps = static_cast<int>(std::floor(params.warmup / dt + 1e-9));
  for (int k = warm_steps; k >= 1; --k) {
    const double tw = ep.start_time - k * dt;
    if (tw < tracks.start_time()) continue;
    tracks.at(tw, ids, pos);
    planner.observe(tw, ids, pos);
  }

  // Responding pedestrians (params.reactive): where each is and its velocity over the last step.
  struct Walker {
    Vec2 position, velocity;
  };
  std::map<long, Walker> walkers;
  OrcaSolver solver;
  AgentParams walker;
  walker.radius = params.crowd.radius;
  walker.time_horizon = walker.obstacle_time_horizon = params.crowd.time_horizon;
  walker.max_speed = params.crowd.max_speed;
  // The pedestrians present at `time` (the recording says who), where they are, their velocities.
  std::vector<Vec2> vel;
  auto people = [&](double time) {
    tracks.at(time, ids, pos);
    vel.assign(ids.size(), Vec2{});
    for (std::size_t i = 0; i < ids.size(); ++i) {
      Vec2 before;
      if (tracks.position(ids[i], time - dt, before)) vel[i] = (pos[i] - before) / dt;
      if (!params.reactive) continue;
      const auto [w, added] = walkers.emplace(ids[i], Walker{pos[i], vel[i]});
      pos[i] = w->second.position;
      vel[i] = w->second.velocity;
    }
    if (params.reactive)  // recordings that ended take their walkers with them
      for (auto it = walkers.begin(); it != walkers.end();)
        it = std::binary_search(ids.begin(), ids.end(), it->first) ? std::next(it)
                                                                   : walkers.erase(it);
  };
  // Moves the responding pedestrians present at `time` on by dt, giving way to `robot_now`.
  auto respond = [&](double time, const RobotState& robot_now) {
    const Neighbor them{robot_now.position, robot_now.velocity, model->bounding_radius()};
    for (auto& [id, w] : walkers) {
      Vec2 target;
      tracks.position(id, std::min(time + params.crowd.follow_time, tracks.last_time(id)), target);
      Vec2 pref = (target - w.position) / params.crowd.follow_time;
      const double s = norm(pref);
      if (s > params.crowd.max_speed) pref = pref * (params.crowd.max_speed / s);
      const AgentState a{w.position, w.velocity, pref};
      w.velocity = solver.velocity(a, walker, &them, 1, in.obstacles, dt).velocity;
    }
    for (auto& [id, w] : walkers) w.position = w.position + w.velocity * dt;
  };

  for (int k = 0; k < max_steps; ++k) {
    // What the planner sees: pedestrians now, velocities over the last period (the past only).
    people(t);
    in.time = t;
    in.robot = robot;
    in.pedestrian_ids = ids;
    in.pedestrian_positions = pos;
    in.pedestrian_velocities = vel;
    const PlannerOutput cmd = planner.plan(in);
    m.braked = m.braked || cmd.braking;
    if (cmd.braking) last_braking = t;
    const RobotState next =
        model->step(robot, cmd.has_control ? cmd.control : model->track(robot, cmd.velocity), dt);
    m.path_m += norm(next.position - robot.position);
    const Vec2 accel = (next.velocity - robot.velocity) / dt;
    accel_sum += norm(accel);
    m.max_accel = std::max(m.max_accel, norm(accel));
    ++accel_n;
    if (k > 0) {
      const double jerk = norm(accel - prev_accel) / dt;
      jerk_sum += jerk;
      m.max_jerk = std::max(m.max_jerk, jerk);
      ++jerk_n;
    }
    prev_accel = accel;
    if (params.reactive) respond(t, robot);  // they react to the robot as it is now
    robot = next;
    t += dt;
    out.times.push_back(t - ep.start_time);
    out.positions.push_back(robot.position);

    // Metrics on the new state.
    people(t);
    const bool moving = norm(robot.velocity) > params.moving_speed;
    constexpr double kSlack = 1e-9;
    const bool braked_recently = t - last_braking <= params.attribution_window + kSlack;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const double d = model->distance_to_body(robot, pos[i]);  // centre to the robot's body
      m.min_distance_m = std::min(m.min_distance_m, d);
      const auto lab = labels.find(ids[i]);
      const ProxemicDistances px =
          proxemic_distances(lab == labels.end() ? Emotion::kNeutral : lab->second);
      Contact& c = inside[ids[i]];
      const bool collision = d < params.pedestrian_radius;
      const bool comfort = d < px.comfort;
      const bool entered = (collision && !c.collision) || (comfort && !c.comfort);
      const bool appeared =
          entered && t - tracks.first_time(ids[i]) < params.attribution_window - kSlack;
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
    for (auto it = inside.begin(); it != inside.end();)
      it = std::binary_search(ids.begin(), ids.end(), it->first) ? std::next(it) : inside.erase(it);

    if (norm(robot.position - ep.goal) <= params.goal_tolerance) {
      m.success = true;
      break;
    }
  }
  m.time_s = out.times.back();
  m.mean_accel = accel_n ? accel_sum / accel_n : 0.0;
  m.mean_jerk = jerk_n ? jerk_sum / jerk_n : 0.0;
  return out;
}

}  // namespace emonav
