// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/navigator.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include "emonav/error.hpp"
#include "emonav/limits.hpp"
#include "emonav/params.hpp"

namespace emonav {

namespace {
constexpr double kTimeSlack = 1e-6;  // [s] frames this close to a period boundary count as on it
// [m] a disc the search's path enters by more than this is one no way keeps; the GVO then keeps
// this much less than the path does (it tracks the path, not exactly).
constexpr double kClearanceSlack = 0.1;

EmotionStageParams emotion_params(const NavigatorParams& p) {
  return {p.tem, p.label_threshold, p.bound_gamma, p.unconverged, p.running_mean};
}

GoalRouterParams router_params(const NavigatorParams& p) {
  return {p.grid, p.slowdown_distance, p.gvo.horizon, p.proxemics != Proxemics::kOff};
}
}  // namespace

LookAheadParams look_ahead_params(const NavigatorParams& p) {
  return {p.search,     p.replan_period,  p.track_lead,   p.detour_margin,
          p.stall_time, p.stall_progress, p.recovery_time};
}

NegotiationParams negotiation_params(const NavigatorParams& p) {
  return {p.negotiate_after, p.negotiate_progress, p.negotiate_ramp, p.negotiate_within};
}

void validate(const NavigatorParams& p) {
  check_magnitudes(p, "navigator");
  validate(p.enkf);
  check_positive(p.estimation_period, "navigator estimation_period");
  check_positive(p.max_person_speed, "navigator max_person_speed");
  validate(emotion_params(p));
  check_non_negative(p.comfort_margin, "navigator comfort_margin");
  check_positive(p.pedestrian_radius, "navigator pedestrian_radius");
  validate(p.prediction);
  validate(p.gvo);
  validate(router_params(p));
  EMONAV_CHECK(std::isfinite(p.caution) && p.caution >= 0 && p.caution <= 1,
               "navigator caution must be in [0, 1], got " << p.caution);
  validate(look_ahead_params(p));
  validate(negotiation_params(p));
}

Navigator::Navigator(std::shared_ptr<const RobotModel> robot, const NavigatorParams& params,
                     const ObstacleMap& obstacles)
    : robot_(std::move(robot)),
      params_((validate(params), params)),
      obstacles_(obstacles),
      emotion_(emotion_params(params)),
      router_(robot_, router_params(params), obstacles),
      planner_(robot_, params.gvo, obstacles),
      look_(look_ahead_params(params), obstacles),
      negotiation_(negotiation_params(params)) {
  reset();
}

Navigator::~Navigator() = default;
Navigator::Navigator(Navigator&&) noexcept = default;
Navigator& Navigator::operator=(Navigator&&) noexcept = default;

void Navigator::reset() {
  estimator_ = std::make_unique<EnkfEstimator>(params_.enkf, obstacles_);
  estimates_.clear();
  predictor_ = std::make_unique<Predictor>(params_.prediction, obstacles_);
  emotion_.reset();
  router_.clear();
  look_.clear();
  negotiation_.clear();
  has_time_ = has_fed_ = false;
  last_positions_.clear();
  fed_now_.clear();
  fed_before_.clear();
  previous_ = {};
}

void Navigator::set_goal(const Vec2& goal, double tolerance) {
  router_.set_goal(goal, tolerance);
  look_.clear();
  negotiation_.clear();
}

NavigatorCommand Navigator::step(double time, const std::vector<Observation>& tracks,
                                 const std::vector<FaceEmotion>& faces, const RobotState& robot,
                                 const Prediction* forecast) {
  const CheckedInput input = check(time, tracks, faces, robot, forecast);  // changes nothing
  NavigatorCommand out;
  out.rejected = feed(time, tracks, input.jumped);  // 1. estimation
  Assessment seen = assess(time, tracks, input);    // 2–3. emotion
  remember(time, tracks, input.ids);

  out.pedestrians = std::move(seen.pedestrians);
  std::vector<Bystander> bystanders;  // 4. route
  for (const PedestrianState& ps : out.pedestrians)
    bystanders.push_back({ps.position, ps.velocity, ps.hard});
  const Route route = router_.route(robot, bystanders);
  out.preferred_velocity = route.preferred_velocity;
  out.at_goal = route.at_goal;
  out.goal_blocked = route.goal_blocked;

  out.prediction = forecast == nullptr  // 5. prediction
                       ? predictor_->predict(seen.agents, params_.gvo.horizon, params_.gvo.dt)
                       : in_track_order(*forecast, input.forecast_row, tracks);
  if (params_.look_ahead && router_.has_goal() && !out.at_goal &&
      robot_->turning_circles(robot).radius <= 0)
    look_ahead(time, robot, route, seen, out);  // 5b. look-ahead
  else if (router_.has_goal() && !out.at_goal)
    negotiate(time, robot, out);
  apply_caution(out);
  out.plan = planner_.plan(problem(robot, out, tracks));  // 6. planning
  const bool stop = !router_.has_goal() || out.at_goal;   // the plan still reports stopping's
  out.control = stop ? robot_->stop(robot) : out.plan.control;
  out.feasible = out.plan.feasible;
  out.braking = out.plan.braking;
  out.velocity = robot_->step(robot, out.control, params_.gvo.control_dt).velocity;
  previous_ = out.control;
  return out;
}

double Navigator::caution(bool recovering) const { return recovering ? 0.0 : params_.caution; }

void Navigator::apply_caution(NavigatorCommand& out) const {
  if (params_.proxemics == Proxemics::kOff) return;
  const double c = caution(out.recovering) * out.negotiating, r = params_.pedestrian_radius;
  const bool looked = !out.path.positions.empty();
  for (PedestrianState& ps : out.pedestrians) {
    ps.hard = r + c * (ps.hard - r);
    ps.soft = ps.soft > 0 ? r + c * (ps.soft - r) : 0.0;
    // No way keeps this disc (the search's enters it by more than the slack): the GVO keeps
    // what the search's way keeps, less the slack, and no soft cost (look_ahead.hpp).
    const double keep = looked ? look_.clearance(ps.id) : ps.hard;
    if (keep < ps.hard - kClearanceSlack) {
      ps.hard = std::max(r, keep - kClearanceSlack);
      ps.soft = 0;
    }
  }
}

void Navigator::negotiate(double time, const RobotState& robot, NavigatorCommand& out) {
  if (params_.proxemics == Proxemics::kOff) return;  // no comfort to negotiate
  out.negotiating = negotiation_.update(time, router_.cost_to_go(robot.position));
}

void Navigator::look_ahead(double time, const RobotState& robot, const Route& route,
                           const Assessment& seen, NavigatorCommand& out) {
  out.recovering = look_.recovering(time, router_.cost_to_go(robot.position));
  if (look_.due(time)) {
    const Prediction far =
        predictor_->predict(seen.agents, params_.search.horizon, params_.search.dt);
    SpaceTimeProblem pb;
    pb.start = robot.position;
    pb.goal = route.target;
    pb.goal_tolerance = router_.tolerance();
    pb.max_speed = robot_->max_speed();
    pb.robot_radius = robot_->bounding_radius();
    pb.forecast = far.positions;
    pb.sigma = far.sigma;
    const bool off = params_.proxemics == Proxemics::kOff;
    for (const PedestrianState& ps : out.pedestrians) {  // before caution: the full distances
      pb.comfort.push_back(off ? 0.0 : ps.hard);
      pb.reach.push_back(off ? 0.0 : ps.soft);
    }
    const double c = caution(out.recovering);
    pb.comfort_scale = c * c;
    pb.cost_to_go = [this](const Vec2& p) { return router_.cost_to_go(p); };
    std::vector<long> ids;
    for (const PedestrianState& ps : out.pedestrians) ids.push_back(ps.id);
    pb.reference = route_way(robot, route, pb.goal, pb.goal_tolerance);
    look_.replan(time, std::move(pb), ids);
  }
  const double top = robot_->max_speed() * (out.recovering ? 0.5 : 1.0);
  Vec2 along_route = route.preferred_velocity;
  if (norm(along_route) > top) along_route = along_route * (top / norm(along_route));
  out.preferred_velocity = look_.preferred_velocity(time, robot.position, top, along_route);
  out.path = look_.path();
  out.path_time = look_.path_time();
  out.following = look_.following();
}

std::vector<Vec2> Navigator::route_way(const RobotState& robot, const Route& route,
                                       const Vec2& goal, double tolerance) const {
  // Along the grid's directions at the route's speed, every search step, held once arrived.
  std::vector<Vec2> way{robot.position};
  const double step = norm(route.preferred_velocity) * params_.search.dt;
  Vec2 p = robot.position;
  for (std::size_t k = 1; k <= look_.steps(); ++k) {
    if (norm(goal - p) > tolerance) {
      const Vec2 d = router_.direction(p);
      p = norm(goal - p) <= step ? goal : p + d * step;
    }
    way.push_back(p);
  }
  return way;
}

void Navigator::check_time(double time) const {
  EMONAV_CHECK(
      std::isfinite(time) && (!has_time_ || time > last_time_),
      "navigator time " << time << " must be finite and after the last call's " << last_time_);
  limits::check_time(time, "navigator time");
}

Navigator::CheckedInput Navigator::check(double time, const std::vector<Observation>& tracks,
                                         const std::vector<FaceEmotion>& faces,
                                         const RobotState& robot,
                                         const Prediction* forecast) const {
  check_time(time);
  EMONAV_CHECK(is_finite(robot.position) && is_finite(robot.velocity) &&
                   std::isfinite(robot.heading) && std::isfinite(robot.turn),
               "navigator robot state is not finite: position (" << robot.position.x << ", "
                                                                 << robot.position.y << ")");
  EMONAV_CHECK(limits::in_world(robot.position) && limits::plausible_velocity(robot.velocity) &&
                   std::abs(robot.heading) <= limits::kMaxCoordinate &&
                   std::abs(robot.turn) <= limits::kMaxSpeed,
               "navigator robot state out of range: position ("
                   << robot.position.x << ", " << robot.position.y << ") within +-"
                   << limits::kMaxCoordinate << " m, velocity (" << robot.velocity.x << ", "
                   << robot.velocity.y << ") within +-" << limits::kMaxSpeed << " m/s, heading "
                   << robot.heading << ", turn " << robot.turn);
  CheckedInput in;
  for (const Observation& o : tracks) {
    EMONAV_CHECK(is_finite(o.position), "track " << o.id << " has a non-finite position ("
                                                 << o.position.x << ", " << o.position.y << ")");
    EMONAV_CHECK(limits::in_world(o.position), "track " << o.id << " at (" << o.position.x << ", "
                                                        << o.position.y << ") is outside +-"
                                                        << limits::kMaxCoordinate << " m");
    EMONAV_CHECK(in.ids.insert(o.id).second, "track " << o.id << " appears twice in one frame");
  }
  for (const FaceEmotion& f : faces) {
    EMONAV_CHECK(in.ids.count(f.id),
                 "face given for track " << f.id << ", which is not in the frame");
    for (double v : f.e)
      EMONAV_CHECK(std::isfinite(v) && v >= 0 && v <= 1,
                   "face of track " << f.id << " has E_f component " << v << " outside [0, 1]");
    in.face_of[f.id] = &f.e;
  }
  if (forecast != nullptr) in.forecast_row = forecast_rows(*forecast, tracks);
  in.jumped = jumps(time, tracks);
  return in;
}

std::set<long> Navigator::jumps(double time, const std::vector<Observation>& tracks) const {
  std::set<long> out;
  if (!has_time_) return out;
  const double reach = params_.max_person_speed * (time - last_time_);
  for (const Observation& o : tracks) {
    const auto last = last_positions_.find(o.id);
    if (last != last_positions_.end() && norm(o.position - last->second) > reach) out.insert(o.id);
  }
  return out;
}

std::vector<long> Navigator::feed(double time, const std::vector<Observation>& tracks,
                                  const std::set<long>& held_back) {
  std::vector<long> rejected(held_back.begin(), held_back.end());
  if (has_fed_ && time - last_fed_ < params_.estimation_period - kTimeSlack) return rejected;
  // Held back too: a jump since the estimator's last frame (between calls it may look smooth).
  const double reach = params_.max_person_speed * (time - fed_now_time_);
  std::vector<Observation> frame;
  frame.reserve(tracks.size());
  for (const Observation& o : tracks) {
    if (held_back.count(o.id) != 0) continue;
    const auto fed = fed_now_.find(o.id);
    if (has_fed_ && fed != fed_now_.end() && norm(o.position - fed->second) > reach)
      rejected.push_back(o.id);
    else
      frame.push_back(o);
  }
  fed_before_.swap(fed_now_);
  fed_before_time_ = fed_now_time_;
  fed_now_.clear();
  for (const Observation& o : frame) fed_now_[o.id] = o.position;
  fed_now_time_ = time;
  estimator_->update(time, frame);
  estimator_->clear_finished();  // never read here: a long run must not keep everyone ever seen
  estimates_ = estimator_->estimates();
  predictor_->observe(time, frame);
  last_fed_ = time;
  has_fed_ = true;
  const std::vector<long>& dropped = estimator_->dropped();
  rejected.insert(rejected.end(), dropped.begin(), dropped.end());
  std::sort(rejected.begin(), rejected.end());
  return rejected;
}

void Navigator::observe(double time, const std::vector<Observation>& tracks) {
  check_time(time);
  for (const Observation& o : tracks)
    EMONAV_CHECK(limits::in_world(o.position),
                 "track " << o.id << " at (" << o.position.x << ", " << o.position.y
                          << ") is not finite or outside +-" << limits::kMaxCoordinate << " m");
  feed(time, tracks, jumps(time, tracks));
  last_positions_.clear();
  for (const Observation& o : tracks) last_positions_[o.id] = o.position;
  last_time_ = time;
  has_time_ = true;
}

Navigator::Assessment Navigator::assess(double time, const std::vector<Observation>& tracks,
                                        const CheckedInput& input) {
  const double dt_seen = has_time_ ? time - last_time_ : 0.0;
  const std::vector<PedestrianEstimate>& estimates = estimates_;
  const std::array<double, 6> b = estimator_->bounds();
  const MotionParams lower{b[0], b[2], b[4]}, upper{b[1], b[3], b[5]};
  Assessment out;
  for (const Observation& o : tracks) {
    const auto est =
        std::lower_bound(estimates.begin(), estimates.end(), o.id,
                         [](const PedestrianEstimate& e, long id) { return e.id < id; });
    const bool tracked = est != estimates.end() && est->id == o.id;
    PedestrianState ps;
    Vec2 pref;
    // A jump says nothing of the velocity: it is planned around standing where it is seen.
    const double dt = input.jumped.count(o.id) ? 0.0 : dt_seen;
    EmotionInput in = emotion_input(o, tracked ? &*est : nullptr, dt, ps, pref);
    const auto face = input.face_of.find(o.id);
    in.face = face == input.face_of.end() ? nullptr : face->second;
    const EmotionReading r = emotion_.read(in, lower, upper);
    ps.e = r.e;
    ps.label = r.label;
    ps.face = r.face;
    ps.tau = r.p[0];
    ps.radius = r.p[1];
    ps.speed = r.p[2];
    const double s = norm(pref);
    if (s > 1e-9) pref = pref * (r.p[2] / s);
    set_distances(ps);
    out.agents.push_back({o.id, o.position, ps.velocity, pref, r.p[0], r.p[1], 0.0});
    out.pedestrians.push_back(ps);
  }
  return out;
}

EmotionInput Navigator::emotion_input(const Observation& o, const PedestrianEstimate* est,
                                      double dt_seen, PedestrianState& ps, Vec2& pref) const {
  EmotionInput in;
  in.id = o.id;
  ps.id = o.id;
  ps.position = o.position;
  if (est != nullptr) {
    ps.velocity = est->velocity;
    pref = est->pref_velocity;
    in.p = {est->tau, est->radius, est->speed};
    ps.alpha = in.alpha = est->alpha;
    ps.converged = in.converged = est->converged;
    in.updates = est->updates;
    return in;
  }
  // Not tracked yet (seen once): the velocity measured between the last two calls, P's defaults.
  const auto last = last_positions_.find(o.id);
  if (last != last_positions_.end() && dt_seen > 0)
    ps.velocity = (o.position - last->second) / dt_seen;
  pref = ps.velocity;
  in.p = {2.0, 0.3, norm(pref)};
  in.alpha = ps.alpha;
  return in;
}

void Navigator::set_distances(PedestrianState& ps) const {
  if (params_.proxemics == Proxemics::kOff) {
    ps.hard = params_.pedestrian_radius;
    ps.soft = 0;
    return;
  }
  const ProxemicDistances px =
      proxemic_distances(params_.proxemics == Proxemics::kEmotion ? ps.label : Emotion::kNeutral);
  ps.hard = px.comfort + params_.comfort_margin;
  ps.soft = px.reachability;
}

void Navigator::remember(double time, const std::vector<Observation>& tracks,
                         const std::set<long>& ids) {
  last_positions_.clear();
  for (const Observation& o : tracks) last_positions_[o.id] = o.position;
  emotion_.keep_only(ids);  // tracks that ended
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

GvoProblem Navigator::problem(const RobotState& robot, const NavigatorCommand& out,
                              const std::vector<Observation>& tracks) const {
  GvoProblem pb;
  for (const PedestrianState& ps : out.pedestrians) {
    pb.hard.push_back(ps.hard);
    pb.soft.push_back(ps.soft);
    pb.ids.push_back(ps.id);
  }
  pb.robot = robot;
  pb.preferred_velocity = out.preferred_velocity;
  pb.previous_control = previous_;
  pb.forecast = out.prediction.positions;
  if (params_.constant_velocity_hypothesis) add_constant_velocity_rows(tracks, pb);
  return pb;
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

}  // namespace emonav
