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

EpisodeResult run_episode(const PedestrianTracks& tracks, const ObstacleMap& obstacles,
                          const std::map<long, Emotion>& labels, const Episode& ep,
                          Planner& planner, const ReplayParams& params,
                          const PedestrianTracks* perceived) {
  validate(params);
  EMONAV_CHECK(perceived == nullptr || !params.reactive,
               "perceived tracks are a recording of the crowd: they cannot follow pedestrians "
               "that respond to the robot (reactive)");
  const PedestrianTracks& seen = perceived != nullptr ? *perceived : tracks;  // the planner's view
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
    if (tw < seen.start_time()) continue;
    seen.at(tw, ids, pos);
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
  // The pedestrians present at `time` in `source` (the recording says who), where they are, their
  // velocities.
  std::vector<Vec2> vel;
  auto people = [&](const PedestrianTracks& source, double time) {
    source.at(time, ids, pos);
    vel.assign(ids.size(), Vec2{});
    for (std::size_t i = 0; i < ids.size(); ++i) {
      Vec2 before;
      if (source.position(ids[i], time - dt, before)) vel[i] = (pos[i] - before) / dt;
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
    people(seen, t);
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

    // Metrics on the new state, against the recording.
    people(tracks, t);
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

BoundResult intrusion_free_arrival(const PedestrianTracks& tracks, const ObstacleMap& obstacles,
                                   const std::map<long, Emotion>& labels, const Episode& ep,
                                   const ReplayParams& params, const BoundParams& bound) {
  validate(params);
  check_positive(bound.cell, "bound cell");
  check_non_negative(bound.border, "bound border");
  EMONAV_CHECK(bound.max_cells >= 1, "bound max_cells must be >= 1");
  EMONAV_CHECK(is_finite(ep.start) && is_finite(ep.goal) && std::isfinite(ep.start_time),
               "episode start, goal and start_time must be finite");
  EMONAV_CHECK(std::isfinite(ep.timeout) && ep.timeout > 0,
               "episode timeout must be > 0, got " << ep.timeout);
  const double dt = params.dt, radius = params.robot.radius;
  // The cell, shrunk so that a step's travel is a whole number of cells: along the axes the
  // growth is then exact (with 1 cm and 8.3 cells a step it lost 3.6 %).
  const double travel = params.robot.max_speed * dt;
  const double h = travel / std::ceil(travel / bound.cell - 1e-9);
  // The start on a cell centre, so that every path of the grid begins where the robot is.
  const Vec2 lo{
      ep.start.x - h * std::ceil((ep.start.x - std::min(ep.start.x, ep.goal.x) + bound.border) / h),
      ep.start.y -
          h * std::ceil((ep.start.y - std::min(ep.start.y, ep.goal.y) + bound.border) / h)};
  const long nx =
      static_cast<long>(std::ceil((std::max(ep.start.x, ep.goal.x) + bound.border - lo.x) / h)) + 1;
  const long ny =
      static_cast<long>(std::ceil((std::max(ep.start.y, ep.goal.y) + bound.border - lo.y) / h)) + 1;
  EMONAV_CHECK(
      static_cast<double>(nx) * static_cast<double>(ny) <= static_cast<double>(bound.max_cells),
      "bound grid of " << nx << " x " << ny << " cells exceeds max_cells " << bound.max_cells
                       << " (raise cell or max_cells)");
  auto index = [&](long i, long j) { return static_cast<std::size_t>(i * ny + j); };
  auto centre = [&](long i, long j) {
    return Vec2{lo.x + static_cast<double>(i) * h, lo.y + static_cast<double>(j) * h};
  };
  const std::size_t cells = static_cast<std::size_t>(nx * ny);
  // Static: cells within the robot's radius of an obstacle edge.
  std::vector<unsigned char> free_static(cells, 1);
  std::vector<ObstacleMap::Segment> edges = obstacles.segments();
  for (const auto& poly : obstacles.polygons())
    for (std::size_t v = 0; v < poly.size(); ++v)
      edges.push_back({poly[v], poly[(v + 1) % poly.size()]});
  // The cells [first, last] whose centres lie within [a, b] on one axis (grid origin o),
  // clipped to [clip0, clip1].
  auto span = [&](double a, double b, double o, long clip0, long clip1) {
    return std::pair<long, long>{std::max(clip0, static_cast<long>(std::floor((a - o) / h))),
                                 std::min(clip1, static_cast<long>(std::ceil((b - o) / h)))};
  };
  for (const auto& e : edges) {
    const auto [c0, c1] =
        span(std::min(e[0].x, e[1].x) - radius, std::max(e[0].x, e[1].x) + radius, lo.x, 0, nx - 1);
    const auto [d0, d1] =
        span(std::min(e[0].y, e[1].y) - radius, std::max(e[0].y, e[1].y) + radius, lo.y, 0, ny - 1);
    for (long i = c0; i <= c1; ++i)
      for (long j = d0; j <= d1; ++j)
        if (detail::point_segment_distance(centre(i, j), e[0], e[1]) < radius)
          free_static[index(i, j)] = 0;
  }
  // One step of growth: every cell within max_speed × dt of a reachable one.
  const double reach = travel / h;
  const long rmax = static_cast<long>(std::floor(reach));
  std::vector<std::pair<long, long>> disc;
  for (long a = -rmax; a <= rmax; ++a)
    for (long b = -rmax; b <= rmax; ++b)
      if (static_cast<double>(a * a + b * b) <= reach * reach + 1e-9) disc.emplace_back(a, b);
  std::vector<std::size_t> goal_cells;
  for (long i = 0; i < nx; ++i)
    for (long j = 0; j < ny; ++j)
      if (norm(centre(i, j) - ep.goal) <= params.goal_tolerance) goal_cells.push_back(index(i, j));

  std::vector<unsigned char> now(cells, 0), next(cells, 0);
  const long si = std::lround((ep.start.x - lo.x) / h), sj = std::lround((ep.start.y - lo.y) / h);
  now[index(si, sj)] = 1;
  long i0 = si, i1 = si, j0 = sj, j1 = sj;  // bounding box of the reachable set (in `now`)
  long q0 = 0, q1 = -1, r0 = 0, r1 = -1;    // and of what `next` still holds
  std::vector<long> ids;
  std::vector<Vec2> pos;
  BoundResult out;
  const int max_steps = static_cast<int>(std::ceil(ep.timeout / dt));
  for (int k = 1; k <= max_steps; ++k) {
    const long a0 = std::max(0L, i0 - rmax - 1), a1 = std::min(nx - 1, i1 + rmax + 1);
    const long b0 = std::max(0L, j0 - rmax - 1), b1 = std::min(ny - 1, j1 + rmax + 1);
    for (long i = q0; i <= q1; ++i)  // the set of two steps ago
      std::fill(next.begin() + static_cast<std::ptrdiff_t>(index(i, r0)),
                next.begin() + static_cast<std::ptrdiff_t>(index(i, r1)) + 1, 0);
    for (long i = i0; i <= i1; ++i)
      for (long j = j0; j <= j1; ++j) {
        if (!now[index(i, j)]) continue;
        // Inside the set (all four neighbours reachable) a cell's disc adds nothing its
        // neighbours' do not, but for the cell itself.
        const bool inner = i > 0 && j > 0 && i + 1 < nx && j + 1 < ny && now[index(i - 1, j)] &&
                           now[index(i + 1, j)] && now[index(i, j - 1)] && now[index(i, j + 1)];
        if (inner) {
          next[index(i, j)] = 1;
          continue;
        }
        for (const auto& [da, db] : disc) {
          const long a = i + da, b = j + db;
          if (a >= 0 && b >= 0 && a < nx && b < ny) next[index(a, b)] = 1;
        }
      }
    // Now remove where the robot may not be at t.
    const double t = ep.start_time + k * dt;
    tracks.at(t, ids, pos);
    for (std::size_t p = 0; p < ids.size(); ++p) {
      const auto lab = labels.find(ids[p]);
      const double rr =
          proxemic_distances(lab == labels.end() ? Emotion::kNeutral : lab->second).comfort +
          radius;
      const auto [c0, c1] = span(pos[p].x - rr, pos[p].x + rr, lo.x, a0, a1);
      const auto [e0, e1] = span(pos[p].y - rr, pos[p].y + rr, lo.y, b0, b1);
      for (long i = c0; i <= c1; ++i)
        for (long j = e0; j <= e1; ++j)
          if (norm(centre(i, j) - pos[p]) < rr) next[index(i, j)] = 0;
    }
    long n0 = nx, n1 = -1, m0 = ny, m1 = -1;
    for (long i = a0; i <= a1; ++i)
      for (long j = b0; j <= b1; ++j) {
        unsigned char& c = next[index(i, j)];
        c &= free_static[index(i, j)];
        if (!c) continue;
        n0 = std::min(n0, i);
        n1 = std::max(n1, i);
        m0 = std::min(m0, j);
        m1 = std::max(m1, j);
      }
    if (n1 < 0) return out;  // caught: every place is inside someone's disc
    // What the growth wrote outside the new set's box was removed again, so the box holds it.
    now.swap(next);
    q0 = i0, q1 = i1, r0 = j0, r1 = j1;
    i0 = n0, i1 = n1, j0 = m0, j1 = m1;
    for (std::size_t g : goal_cells)
      if (now[g]) {
        out.reachable = true;
        out.time_s = k * dt;
        return out;
      }
  }
  return out;
}

}  // namespace emonav
