// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The GVO planner: its stages (gvo_stages.hpp) composed into one control cycle.
#include "emonav/gvo.hpp"

#include <cmath>
#include <optional>

#include "emonav/error.hpp"
#include "emonav/limits.hpp"
#include "emonav/params.hpp"
#include "gvo_stages.hpp"

namespace emonav {

namespace {
constexpr double kMaxGvoHorizon = 60.0;  // a local planner's horizon [s]; beyond, the search's
constexpr int kMaxGvoResolution = 64;    // samples per axis (resolution² controls per cycle)
}  // namespace

void validate(const GvoParams& p) {
  check_magnitudes(p, "gvo");
  check_positive(p.horizon, "gvo horizon");
  EMONAV_CHECK(std::isfinite(p.dt) && p.dt > 0 && p.dt <= p.horizon,
               "gvo dt must be in (0, horizon], got " << p.dt);
  EMONAV_CHECK(p.horizon <= kMaxGvoHorizon,
               "gvo horizon must be <= " << kMaxGvoHorizon << " s, got " << p.horizon);
  limits::check_horizon(p.horizon, p.dt, "gvo horizon", "gvo dt");
  EMONAV_CHECK(p.resolution <= kMaxGvoResolution,
               "gvo resolution must be <= " << kMaxGvoResolution << ", got " << p.resolution);
  check_positive(p.control_dt, "gvo control_dt");
  check_non_negative(p.fallback_progress_weight, "gvo fallback_progress_weight");
  check_non_negative(p.contact_distance, "gvo contact_distance");
  check_non_negative(p.contact_horizon, "gvo contact_horizon");
  check_non_negative(p.max_retreat, "gvo max_retreat");
  check_non_negative(p.brake_margin, "gvo brake_margin");
  check_non_negative(p.brake_spread, "gvo brake_spread");
  check_positive(p.rest_speed, "gvo rest_speed");
  check_positive(p.hold, "gvo hold");
  EMONAV_CHECK(p.resolution >= 2, "gvo resolution must be >= 2, got " << p.resolution);
  check_positive(p.velocity_time_constant, "gvo velocity_time_constant");
  check_non_negative(p.reach_weight, "gvo reach_weight");
  check_non_negative(p.smooth_weight, "gvo smooth_weight");
  check_non_negative(p.obstacle_margin, "gvo obstacle_margin");
  check_non_negative(p.extrapolation, "gvo extrapolation");
  check_non_negative(p.extrapolation_weight, "gvo extrapolation_weight");
  EMONAV_CHECK(std::isfinite(p.obstacle_check) && p.obstacle_check > p.obstacle_margin,
               "gvo obstacle_check must be > obstacle_margin, got " << p.obstacle_check);
}

namespace gvo {

namespace {

std::shared_ptr<const RobotModel> checked(std::shared_ptr<const RobotModel> robot) {
  EMONAV_CHECK(robot != nullptr, "GvoPlanner needs a robot model");
  return robot;
}

const GvoParams& checked(const GvoParams& params) {
  validate(params);
  return params;
}

std::optional<double> finite_or_none(double v) {
  return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
}

}  // namespace

// The stages, composed in the order of gvo.hpp's list; each cycle prepares them, evaluates every
// sample through them, and reports the chosen control's evaluation.
class Pipeline {
 public:
  Pipeline(std::shared_ptr<const RobotModel> robot, const GvoParams& params,
           const ObstacleMap& obstacles)
      : robot_(checked(std::move(robot))),
        params_(checked(params)),
        world_(obstacles),
        steps_(static_cast<std::size_t>(std::max(1L, std::lround(params_.horizon / params_.dt)))),
        distance_(*robot_),
        rollout_(*robot_, params_),
        comfort_(pedestrians_, params_.dt),
        retreat_(params_.limit_retreat, params_.max_retreat),
        brake_(*robot_, pedestrians_, distance_, params_, steps_),
        contact_(params_.contact_distance,
                 static_cast<std::size_t>(std::lround(params_.contact_horizon / params_.dt))),
        obstacle_(*robot_, world_, params_),
        velocity_(steps_, params_.dt, params_.velocity_time_constant),
        reach_(params_.reach_weight, params_.dt),
        smooth_(params_.smooth_weight),
        beyond_(pedestrians_, distance_, params_, steps_),
        states_(steps_) {}

  const std::shared_ptr<const RobotModel>& robot() const { return robot_; }
  const GvoParams& params() const { return params_; }
  const CollisionWorld& world() const { return world_; }
  std::size_t steps() const { return steps_; }

  PlanResult plan(const GvoProblem& problem);

 private:
  void prepare(const GvoProblem& problem);
  // kSearch: abandon early, skip far pedestrians; kReport: the chosen control, in full.
  enum class Mode { kSearch, kReport };
  template <Mode mode>
  void observe_pedestrians(std::size_t k, const RobotState& s, Evaluation& e, double& reach) const;
  template <Mode mode>
  Evaluation evaluate(const Control& u, double best_cost = kInf);
  PlanResult search();
  void report(const Evaluation& e, PlanResult& out) const;

  std::shared_ptr<const RobotModel> robot_;
  GvoParams params_;
  CollisionWorld world_;
  std::size_t steps_;
  BodyDistance distance_;
  Pedestrians pedestrians_;
  Rollout rollout_;
  ComfortConstraint comfort_;
  RetreatConstraint retreat_;
  BrakeCheck brake_;
  ContactConstraint contact_;
  ObstacleConstraint obstacle_;
  VelocityCritic velocity_;
  ReachabilityCritic reach_;
  SmoothnessCritic smooth_;
  BeyondHorizonCritic beyond_;
  const GvoProblem* problem_ = nullptr;
  std::vector<Control> samples_;
  std::vector<RobotState> states_;  // the chosen control's trajectory
};

// Once per cycle: validation, the pedestrians in reach, the walls in reach and the obstacle
// anchor, the braking control, and each critic's view of the problem.
void Pipeline::prepare(const GvoProblem& pb) {
  validate(pb, steps_);
  problem_ = &pb;
  pedestrians_.prepare(pb, *robot_, steps_, params_.dt, params_.contact_distance);
  obstacle_.prepare(pb.robot.position);
  rollout_.prepare(pb);
  retreat_.prepare(pb);
  velocity_.prepare(pb.preferred_velocity);
  reach_.prepare(pb.soft);
  smooth_.prepare(pb.previous_control);
  beyond_.prepare();
}

// Step k's distance to each pedestrian in reach, through the constraints and critics that read
// it. While searching, a disc body skips a pedestrian farther than far_sq.
template <Pipeline::Mode mode>
void Pipeline::observe_pedestrians(std::size_t k, const RobotState& s, Evaluation& e,
                                   double& reach) const {
  if (mode == Mode::kSearch && distance_.disc()) {
    // BodyDistance::within's arithmetic on step k's contiguous row (the same skips, the same
    // distances, in the same order).
    const std::vector<std::size_t>& active = pedestrians_.active();
    const double *x = pedestrians_.active_x(k), *y = pedestrians_.active_y(k);
    const double* far_sq = pedestrians_.active_far_sq();
    for (std::size_t a = 0; a < active.size(); ++a) {
      const double dx = x[a] - s.position.x, dy = y[a] - s.position.y;
      const double d2 = dx * dx + dy * dy;
      if (d2 > far_sq[a]) continue;
      const double d = std::sqrt(d2) - distance_.radius();
      e.min_pedestrian = std::min(e.min_pedestrian, d);
      contact_.observe(k, d, e);
      comfort_.observe(active[a], d, e);
      reach_.observe(active[a], d, reach);
    }
    return;
  }
  for (std::size_t j : pedestrians_.active()) {
    double d;
    if (!distance_.within(s, pedestrians_.at(j, k),
                          mode == Mode::kReport ? kInf : pedestrians_.far_sq(j), d))
      continue;  // far beyond every distance that matters: cannot bind, cost or touch
    e.min_pedestrian = std::min(e.min_pedestrian, d);
    contact_.observe(k, d, e);
    comfort_.observe(j, d, e);
    reach_.observe(j, d, reach);
  }
}

// One sample through every stage. With a finite best_cost, abandoned (incomplete) as soon as it
// violates a hard constraint or its partial cost exceeds best_cost. kReport keeps the states.
template <Pipeline::Mode mode>
Evaluation Pipeline::evaluate(const Control& u, double best_cost) {
  Evaluation e;
  const double smooth = smooth_.cost(u);
  double velocity = 0, reach = 0;  // the critics' sums, in step order
  ObstacleConstraint::Anchor anchor = obstacle_.anchor();
  rollout_.start(u);
  for (std::size_t k = 0; k < steps_; ++k) {
    const RobotState& s = rollout_.next();
    if (mode == Mode::kReport) states_[k] = s;
    if (k == 0) {
      e.first = s;
      e.first_speed = norm(s.velocity);
    }
    if (mode == Mode::kSearch && k < rollout_.hold_steps() && retreat_.violated(s)) {
      e.complete = false;  // backs away faster than max_retreat: not a candidate
      return e;
    }
    velocity += velocity_.step(k, s);
    observe_pedestrians<mode>(k, s, e, reach);
    if (obstacle_.active()) obstacle_.observe(s, anchor, e);
    const double partial = velocity_.cost(velocity) + reach_.cost(reach) + smooth;
    if (std::isfinite(best_cost) && (e.worst < 0 || partial > best_cost)) {
      e.complete = false;
      return e;
    }
  }
  const double later = beyond_.intrusion(rollout_.state());
  e.intrusion += later;  // an intrusion deferred is not an intrusion avoided
  e.cost = velocity_.cost(velocity) + reach_.cost(reach) + smooth + beyond_.cost(later);
  e.velocity_cost = velocity;
  return e;
}

// Every sample: the feasible one of least cost, else the fallback's. Sets control, feasible,
// braking and the sample counts.
PlanResult Pipeline::search() {
  PlanResult out;
  double best_cost = kInf;
  std::size_t best = 0;
  FallbackRanker fallback(params_.fallback_progress_weight);
  for (std::size_t i = 0; i < samples_.size(); ++i) {
    const Evaluation e = evaluate<Mode::kSearch>(samples_[i], best_cost);
    ++out.samples;
    if (!e.complete) continue;
    if (e.worst >= 0) {
      ++out.feasible_samples;
      if (e.cost < best_cost) {
        best_cost = e.cost;
        best = i;
      }
    } else if (!std::isfinite(best_cost) && fallback.better(e) && brake_.safe(e.first)) {
      fallback.take(i, e);  // braking is simulated only for a sample that would be the best
    }
  }
  out.feasible = std::isfinite(best_cost);
  out.braking = !out.feasible;
  // No fallback control the robot can still brake from in time, or contact within
  // contact_horizon whatever it does: stand still (passive safety — a stationary robot is the
  // least harm when someone walks into it).
  out.control = out.feasible                            ? samples_[best]
                : !fallback.any() || fallback.touches() ? rollout_.stop()
                                                        : samples_[fallback.best()];
  return out;
}

// The chosen control's evaluation (complete, every pedestrian in reach measured) into `out`.
void Pipeline::report(const Evaluation& e, PlanResult& out) const {
  const GvoProblem& pb = *problem_;
  out.cost = e.cost;
  out.min_margin = finite_or_none(e.worst);
  out.binding = e.binding;
  out.binding_id = e.binding != Binding::kPedestrian ? -1
                   : pb.ids.empty()                  ? static_cast<long>(e.who)
                                                     : pb.ids[e.who];
  out.min_pedestrian_distance = finite_or_none(e.min_pedestrian);
  out.min_obstacle_clearance = finite_or_none(e.min_obstacle);
  out.trajectory.assign(states_.begin(), states_.end());
}

PlanResult Pipeline::plan(const GvoProblem& pb) {
  prepare(pb);
  // Sampling: the robot's candidates, and first the control that tracks the preferred velocity.
  robot_->sample_controls(pb.robot, params_.control_dt, params_.resolution, samples_);
  samples_.insert(samples_.begin(), robot_->track(pb.robot, pb.preferred_velocity));
  PlanResult out = search();
  report(evaluate<Mode::kReport>(out.control), out);
  return out;
}

}  // namespace gvo

GvoPlanner::GvoPlanner(std::shared_ptr<const RobotModel> robot, const GvoParams& params,
                       const ObstacleMap& obstacles)
    : pipeline_(std::make_unique<gvo::Pipeline>(std::move(robot), params, obstacles)) {}

GvoPlanner::~GvoPlanner() = default;
GvoPlanner::GvoPlanner(GvoPlanner&&) noexcept = default;
GvoPlanner& GvoPlanner::operator=(GvoPlanner&&) noexcept = default;

const GvoParams& GvoPlanner::params() const { return pipeline_->params(); }
const RobotModel& GvoPlanner::robot() const { return *pipeline_->robot(); }
const CollisionWorld& GvoPlanner::world() const { return pipeline_->world(); }
std::size_t GvoPlanner::steps() const { return pipeline_->steps(); }

PlanResult GvoPlanner::plan(const GvoProblem& problem) { return pipeline_->plan(problem); }

}  // namespace emonav
