// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/navigator.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include "emonav/error.hpp"

namespace emonav {

namespace {
constexpr double kTimeSlack = 1e-6;     // [s] frames this close to a period boundary count as on it
constexpr double kGoalClearance = 0.3;  // [m] a blocked goal's stand-in lies this far outside
constexpr double kBlockedApproach = 3.0;  // [m] within this of the stand-in, head straight for it
constexpr double kStandingSpeed = 0.3;    // [m/s] slower pedestrians can block the goal

NavGridParams grid_params(NavGridParams p, const RobotModel& robot) {
  p.clearance = std::max(p.clearance, robot.bounding_radius() + 0.05);
  return p;
}
}  // namespace

void validate(const NavigatorParams& p) {
  validate(p.enkf);
  check_positive(p.estimation_period, "navigator estimation_period");
  validate(p.tem);
  EMONAV_CHECK(std::isfinite(p.label_threshold) && p.label_threshold >= 0 && p.label_threshold <= 1,
               "navigator label_threshold must be in [0, 1], got " << p.label_threshold);
  EMONAV_CHECK(std::isfinite(p.bound_gamma) && p.bound_gamma >= 0 && p.bound_gamma < 1,
               "navigator bound_gamma must be in [0, 1), got " << p.bound_gamma);
  check_non_negative(p.comfort_margin, "navigator comfort_margin");
  check_positive(p.pedestrian_radius, "navigator pedestrian_radius");
  validate(p.prediction);
  validate(p.gvo);
  validate(p.grid);
  check_positive(p.slowdown_distance, "navigator slowdown_distance");
}

Navigator::Navigator(std::shared_ptr<const RobotModel> robot, const NavigatorParams& params,
                     const ObstacleMap& obstacles)
    : robot_(std::move(robot)),
      params_((validate(params), params)),
      obstacles_(obstacles),
      planner_(robot_, params.gvo, obstacles),
      grid_(obstacles, grid_params(params.grid, *robot_)) {
  reset();
}

Navigator::~Navigator() = default;
Navigator::Navigator(Navigator&&) noexcept = default;
Navigator& Navigator::operator=(Navigator&&) noexcept = default;

void Navigator::reset() {
  estimator_ = std::make_unique<EnkfEstimator>(params_.enkf, obstacles_);
  predictor_ = std::make_unique<Predictor>(params_.prediction, obstacles_);
  has_goal_ = grid_ready_ = has_time_ = has_fed_ = false;
  last_positions_.clear();
  fed_now_.clear();
  fed_before_.clear();
  emotion_sums_.clear();
  previous_ = {};
  clearing_turn_ = false;
}

Vec2 Navigator::steered_heading(const RobotState& robot, const TurningCircles& circles,
                                const Vec2& target, const Vec2& wanted) {
  const Vec2 ahead{std::cos(robot.heading), std::sin(robot.heading)};
  if (turning_clear(robot, circles, target)) return ahead;
  // At most a quarter turn from where the car points: backing up towards a goal behind matches a
  // world-frame preferred velocity better, over the first second, than the start of a forward
  // turn, and the car see-sawed between the two instead of turning round.
  constexpr double kQuarterTurn = 1.5707963267948966;
  const double e = std::atan2(det(ahead, wanted), dot(ahead, wanted));
  if (std::fabs(e) <= kQuarterTurn) return wanted;
  const double a = robot.heading + (e > 0 ? kQuarterTurn : -kQuarterTurn);
  return {std::cos(a), std::sin(a)};
}

bool Navigator::turning_clear(const RobotState& robot, const TurningCircles& tc,
                              const Vec2& target) {
  if (tc.radius <= 0) return false;
  const Vec2 ahead{std::cos(robot.heading), std::sin(robot.heading)};
  const Vec2 centre = det(ahead, target - robot.position) >= 0 ? tc.left : tc.right;
  const double d = norm(target - centre);
  // Deep enough inside that the tightest turn passes farther than the tolerance from it: clear
  // it; once clear (outside the circle), turn in.
  if (d < tc.radius - tolerance_) clearing_turn_ = true;
  if (d >= tc.radius) clearing_turn_ = false;
  return clearing_turn_;
}

void Navigator::set_goal(const Vec2& goal, double tolerance) {
  EMONAV_CHECK(is_finite(goal),
               "navigator goal must be finite, got (" << goal.x << ", " << goal.y << ")");
  check_positive(tolerance, "navigator goal tolerance");
  goal_ = goal;
  tolerance_ = tolerance;
  has_goal_ = true;
  grid_ready_ = false;
  clearing_turn_ = false;
}

void Navigator::feed(double time, const std::vector<Observation>& tracks) {
  if (has_fed_ && time - last_fed_ < params_.estimation_period - kTimeSlack) return;
  fed_before_.swap(fed_now_);
  fed_before_time_ = fed_now_time_;
  fed_now_.clear();
  for (const Observation& o : tracks) fed_now_[o.id] = o.position;
  fed_now_time_ = time;
  estimator_->update(time, tracks);
  predictor_->observe(time, tracks);
  last_fed_ = time;
  has_fed_ = true;
}

void Navigator::observe(double time, const std::vector<Observation>& tracks) {
  EMONAV_CHECK(
      std::isfinite(time) && (!has_time_ || time > last_time_),
      "navigator time " << time << " must be finite and after the last call's " << last_time_);
  feed(time, tracks);
  last_positions_.clear();
  for (const Observation& o : tracks) last_positions_[o.id] = o.position;
  last_time_ = time;
  has_time_ = true;
}

std::map<long, std::size_t> Navigator::forecast_rows(const Prediction& forecast,
                                                     const std::vector<Observation>& tracks) const {
  const std::size_t K = forecast_steps();
  EMONAV_CHECK(std::fabs(forecast.dt - params_.gvo.dt) < 1e-9 && forecast.steps == K,
               "navigator forecast must have dt " << params_.gvo.dt << " and " << K
                                                  << " steps (the planner's), got dt "
                                                  << forecast.dt << " and " << forecast.steps);
  EMONAV_CHECK(forecast.positions.size() == forecast.ids.size() * K,
               "navigator forecast holds " << forecast.positions.size() << " positions for "
                                           << forecast.ids.size() << " ids x " << K << " steps");
  std::map<long, std::size_t> row_of;
  for (std::size_t i = 0; i < forecast.ids.size(); ++i)
    EMONAV_CHECK(row_of.emplace(forecast.ids[i], i).second,
                 "navigator forecast has id " << forecast.ids[i] << " twice");
  for (const Observation& o : tracks) {
    const auto row = row_of.find(o.id);
    EMONAV_CHECK(row != row_of.end(), "navigator forecast has no row for track " << o.id);
    for (std::size_t k = 0; k < K; ++k)
      EMONAV_CHECK(is_finite(forecast.positions[row->second * K + k]),
                   "navigator forecast of track " << o.id << " is not finite at step " << k + 1);
  }
  return row_of;
}

Prediction Navigator::in_track_order(const Prediction& forecast,
                                     const std::map<long, std::size_t>& row_of,
                                     const std::vector<Observation>& tracks) const {
  const std::size_t K = forecast_steps();
  const bool has_sigma = forecast.sigma.size() == forecast.positions.size();
  Prediction pr;
  pr.dt = forecast.dt;
  pr.steps = K;
  for (const Observation& o : tracks) {
    const std::size_t row = row_of.at(o.id);
    pr.ids.push_back(o.id);
    for (std::size_t k = 0; k < K; ++k) {
      pr.positions.push_back(forecast.positions[row * K + k]);
      pr.sigma.push_back(has_sigma ? forecast.sigma[row * K + k] : 0.0);
    }
  }
  return pr;
}

std::optional<Vec2> Navigator::blocked_goal_stand_in(
    const std::vector<PedestrianState>& pedestrians) const {
  // A goal inside the comfort distance of someone standing cannot be reached without intruding:
  // the robot makes for the nearest point 0.3 m outside it and waits there (until they move),
  // rather than circle them. People walking (> 0.3 m/s) will clear it. Plain GVO: never.
  if (params_.proxemics == Proxemics::kOff) return std::nullopt;
  Vec2 reachable = goal_;
  bool blocked = false;
  const double body = robot_->bounding_radius() + kGoalClearance;
  for (int pass = 0; pass < 3; ++pass)  // pushed out of one disc, the point may enter another
    for (const PedestrianState& ps : pedestrians) {
      if (norm(ps.velocity) > kStandingSpeed) continue;  // will walk on
      const Vec2 away = reachable - ps.position;
      const double need = ps.hard + body, d = norm(away);
      if (d >= need) continue;
      reachable = ps.position + (d > 1e-9 ? away / d : Vec2{1.0, 0.0}) * need;
      blocked = true;
    }
  return blocked ? std::optional<Vec2>(reachable) : std::nullopt;
}

void Navigator::add_constant_velocity_rows(const std::vector<Observation>& tracks,
                                           GvoProblem& pb) const {
  // A second forecast per pedestrian (their displacement between the estimator's last two
  // frames, carried on), planned against like the first.
  const std::size_t K = forecast_steps();
  const double span = fed_now_time_ - fed_before_time_;
  if (span <= 0) return;
  for (std::size_t j = 0; j < tracks.size(); ++j) {
    const auto now = fed_now_.find(tracks[j].id), before = fed_before_.find(tracks[j].id);
    if (now == fed_now_.end() || before == fed_before_.end()) continue;
    const Vec2 v = (now->second - before->second) / span;
    for (std::size_t k = 1; k <= K; ++k)
      pb.forecast.push_back(tracks[j].position + v * (params_.gvo.dt * static_cast<double>(k)));
    pb.hard.push_back(pb.hard[j]);
    pb.soft.push_back(pb.soft[j]);
    pb.ids.push_back(tracks[j].id);
  }
}

NavigatorCommand Navigator::step(double time, const std::vector<Observation>& tracks,
                                 const std::vector<FaceEmotion>& faces, const RobotState& robot,
                                 const Prediction* forecast) {
  // Check everything before changing anything.
  EMONAV_CHECK(
      std::isfinite(time) && (!has_time_ || time > last_time_),
      "navigator time " << time << " must be finite and after the last call's " << last_time_);
  EMONAV_CHECK(is_finite(robot.position) && is_finite(robot.velocity) &&
                   std::isfinite(robot.heading) && std::isfinite(robot.turn),
               "navigator robot state is not finite: position (" << robot.position.x << ", "
                                                                 << robot.position.y << ")");
  std::set<long> ids;
  for (const Observation& o : tracks) {
    EMONAV_CHECK(is_finite(o.position), "track " << o.id << " has a non-finite position ("
                                                 << o.position.x << ", " << o.position.y << ")");
    EMONAV_CHECK(ids.insert(o.id).second, "track " << o.id << " appears twice in one frame");
  }
  std::map<long, const EmotionVector*> face_of;
  for (const FaceEmotion& f : faces) {
    EMONAV_CHECK(ids.count(f.id), "face given for track " << f.id << ", which is not in the frame");
    for (double v : f.e)
      EMONAV_CHECK(std::isfinite(v) && v >= 0 && v <= 1,
                   "face of track " << f.id << " has E_f component " << v << " outside [0, 1]");
    face_of[f.id] = &f.e;
  }
  std::map<long, std::size_t> row_of;  // a given forecast's row of each track
  if (forecast != nullptr) row_of = forecast_rows(*forecast, tracks);

  feed(time, tracks);
  const double dt_seen = has_time_ ? time - last_time_ : 0.0;
  const std::vector<PedestrianEstimate> estimates = estimator_->estimates();
  const std::array<double, 6> b = estimator_->bounds();

  NavigatorCommand out;
  std::vector<PredictionAgent> agents;
  GvoProblem pb;
  for (const Observation& o : tracks) {
    PedestrianState ps;
    ps.id = o.id;
    ps.position = o.position;
    const auto est =
        std::lower_bound(estimates.begin(), estimates.end(), o.id,
                         [](const PedestrianEstimate& e, long id) { return e.id < id; });
    const bool tracked = est != estimates.end() && est->id == o.id;
    Vec2 pref;
    MotionParams p{2.0, 0.3, 0.0};
    if (tracked) {
      ps.velocity = est->velocity;
      pref = est->pref_velocity;
      p = {est->tau, est->radius, est->speed};
      ps.alpha = est->alpha;
      ps.converged = est->converged;
    } else {
      const auto last = last_positions_.find(o.id);
      if (last != last_positions_.end() && dt_seen > 0)
        ps.velocity = (o.position - last->second) / dt_seen;
      pref = ps.velocity;
      p[2] = norm(pref);
    }
    const auto face = face_of.find(o.id);
    const EmotionVector* fe = face == face_of.end() ? nullptr : face->second;
    EmotionVector et = params_.tem(p);
    if (tracked && ps.converged && params_.running_mean) {
      EmotionSum& acc = emotion_sums_[o.id];
      if (acc.last_update != est->updates) {
        for (int i = 0; i < 3; ++i) acc.sum[i] += et[i];
        ++acc.count;
        acc.last_update = est->updates;
      }
      for (int i = 0; i < 3; ++i) et[i] = acc.sum[i] / acc.count;
    }
    ps.e = fuse(et, ps.converged ? ps.alpha : 0.0, fe);
    const bool face_counts =
        fe != nullptr && std::floor(std::max({(*fe)[0], (*fe)[1], (*fe)[2]}) + 0.5) > 0;
    ps.face = face_counts;
    if (ps.converged || face_counts) {
      ps.label = label(ps.e, params_.label_threshold);
      // The ±γ band round P: bounds of the unclipped M·P (of a clipped E they pin P to a corner).
      const auto bnd = bounds(params_.tem.raw(p), ps.label, params_.tem, params_.bound_gamma);
      p = clamp(p, bnd[0], bnd[1]);
    } else {
      ps.label = params_.unconverged;
    }
    p = clamp(p, {b[0], b[2], b[4]}, {b[1], b[3], b[5]});
    const double s = norm(pref);
    if (s > 1e-9) pref = pref * (p[2] / s);
    ps.tau = p[0];
    ps.radius = p[1];
    ps.speed = p[2];
    const ProxemicDistances px =
        proxemic_distances(params_.proxemics == Proxemics::kEmotion ? ps.label : Emotion::kNeutral);
    if (params_.proxemics == Proxemics::kOff) {
      ps.hard = params_.pedestrian_radius;
      ps.soft = 0;
    } else {
      ps.hard = px.comfort + params_.comfort_margin;
      ps.soft = px.reachability;
    }
    agents.push_back({o.id, o.position, ps.velocity, pref, p[0], p[1], 0.0});
    pb.hard.push_back(ps.hard);
    pb.soft.push_back(ps.soft);
    pb.ids.push_back(o.id);
    out.pedestrians.push_back(ps);
  }
  last_positions_.clear();
  for (const Observation& o : tracks) last_positions_[o.id] = o.position;
  for (auto it = emotion_sums_.begin(); it != emotion_sums_.end();)  // tracks that ended
    it = ids.count(it->first) ? std::next(it) : emotion_sums_.erase(it);
  last_time_ = time;
  has_time_ = true;

  // Where to go.
  double dist = 0;
  if (has_goal_) {
    if (!grid_ready_) {
      grid_.set_goal(goal_, robot.position);
      grid_ready_ = true;
    }
    dist = norm(goal_ - robot.position);
    const std::optional<Vec2> stand_in = blocked_goal_stand_in(out.pedestrians);
    out.goal_blocked = stand_in.has_value();
    const Vec2 reachable = stand_in.value_or(goal_);
    const double approach = norm(reachable - robot.position);
    // Near a blocked goal, straight for its stand-in (the grid's path leads into the disc).
    Vec2 heading = out.goal_blocked && approach < kBlockedApproach && approach > 1e-9
                       ? (reachable - robot.position) / approach
                       : grid_.direction(robot.position);
    const TurningCircles circles = robot_->turning_circles(robot);
    if (circles.radius > 0) heading = steered_heading(robot, circles, reachable, heading);
    double speed = robot_->max_speed() * std::min(1.0, approach / params_.slowdown_distance);
    // Towards a stand-in, no faster than reaches it within the planner's horizon: the plans hold
    // the preferred velocity, and one that would carry the robot past it into the disc is
    // infeasible (the robot weaves instead of slowing down).
    if (out.goal_blocked) speed = std::min(speed, approach / params_.gvo.horizon);
    out.preferred_velocity = heading * speed;
  }
  out.at_goal = has_goal_ && dist <= tolerance_;
  if (!has_goal_ || out.at_goal) out.preferred_velocity = {};

  if (forecast == nullptr) {
    out.prediction = predictor_->predict(agents, params_.gvo.horizon, params_.gvo.dt);
  } else {
    out.prediction = in_track_order(*forecast, row_of, tracks);
  }
  pb.robot = robot;
  pb.preferred_velocity = out.preferred_velocity;
  pb.previous_control = previous_;
  pb.forecast = out.prediction.positions;
  if (params_.constant_velocity_hypothesis) add_constant_velocity_rows(tracks, pb);
  out.plan = planner_.plan(pb);
  out.control = out.plan.control;
  if (!has_goal_ || out.at_goal) {
    // Stop; the plan still reports the clearances of stopping.
    out.control = robot_->stop(robot);
  }
  out.feasible = out.plan.feasible;
  out.braking = out.plan.braking;
  out.velocity = robot_->step(robot, out.control, params_.gvo.control_dt).velocity;
  previous_ = out.control;
  return out;
}

}  // namespace emonav
