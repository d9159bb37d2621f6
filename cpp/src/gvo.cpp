// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/gvo.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "emonav/error.hpp"
#include "geometry.hpp"

namespace emonav {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kObstacleIntrusionWeight = 10.0;  // fallback: a wall counts 10× a disc
constexpr double kFallbackTie = 1e-3;              // [m·s] fallback scores this close tie
constexpr double kApproachTolerance =
    0.02;  // [m] a pedestrian already too close may come this much closer per plan

// Radius of the largest disc about the position inside the body.
double inscribed_radius(const Footprint& fp) {
  return fp.is_box ? 0.5 * std::min(fp.length, fp.width) : fp.radius;
}

bool finite(const RobotState& s) {
  return is_finite(s.position) && is_finite(s.velocity) && std::isfinite(s.heading) &&
         std::isfinite(s.turn);
}

struct Evaluation {
  double worst = kInf;   // smallest margin
  double intrusion = 0;  // ∫ Σ max(0, −margin) dt, obstacles ×10 (the fallback's criterion)
  Binding binding = Binding::kNone;
  std::size_t who = 0;
  double cost = kInf;
  double velocity_cost = kInf;
  double min_ped = kInf, min_obs = kInf;
  double first_speed = 0;
  double contact = kInf;  // smallest (distance − contact_distance) within contact_horizon
  bool complete = true;
};
}  // namespace

void validate(const GvoParams& p) {
  check_positive(p.horizon, "gvo horizon");
  EMONAV_CHECK(std::isfinite(p.dt) && p.dt > 0 && p.dt <= p.horizon,
               "gvo dt must be in (0, horizon], got " << p.dt);
  check_positive(p.control_dt, "gvo control_dt");
  check_non_negative(p.fallback_progress_weight, "gvo fallback_progress_weight");
  check_non_negative(p.contact_distance, "gvo contact_distance");
  check_non_negative(p.contact_horizon, "gvo contact_horizon");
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

GvoPlanner::GvoPlanner(std::shared_ptr<const RobotModel> robot, const GvoParams& params,
                       const ObstacleMap& obstacles)
    : robot_(std::move(robot)), params_(params), world_(obstacles) {
  EMONAV_CHECK(robot_ != nullptr, "GvoPlanner needs a robot model");
  validate(params_);
  steps_ = static_cast<std::size_t>(std::max(1L, std::lround(params_.horizon / params_.dt)));
  hold_steps_ = static_cast<std::size_t>(std::max(1L, std::lround(params_.hold / params_.dt)));
  // Velocity-error weights exp(−t_k / velocity_time_constant), normalised to sum to 1.
  double total = 0;
  for (std::size_t k = 0; k < steps_; ++k) {
    weights_.push_back(
        std::exp(-params_.dt * static_cast<double>(k + 1) / params_.velocity_time_constant));
    total += weights_.back();
  }
  for (double& w : weights_) w /= total;
}

GvoPlanner::~GvoPlanner() = default;
GvoPlanner::GvoPlanner(GvoPlanner&&) noexcept = default;
GvoPlanner& GvoPlanner::operator=(GvoPlanner&&) noexcept = default;

PlanResult GvoPlanner::plan(const GvoProblem& pb) {
  const std::size_t n = pb.hard.size(), K = steps_;
  EMONAV_CHECK(pb.soft.size() == n,
               "gvo problem has " << n << " hard distances but " << pb.soft.size() << " soft ones");
  EMONAV_CHECK(pb.ids.empty() || pb.ids.size() == n,
               "gvo problem has " << pb.ids.size() << " ids for " << n << " pedestrians");
  EMONAV_CHECK(pb.forecast.size() == n * K,
               "gvo forecast must hold " << n << " pedestrians x " << K << " steps = " << n * K
                                         << " positions, got " << pb.forecast.size());
  EMONAV_CHECK(finite(pb.robot), "gvo robot state is not finite: position ("
                                     << pb.robot.position.x << ", " << pb.robot.position.y
                                     << "), velocity (" << pb.robot.velocity.x << ", "
                                     << pb.robot.velocity.y << ")");
  EMONAV_CHECK(is_finite(pb.preferred_velocity), "gvo preferred velocity is not finite: ("
                                                     << pb.preferred_velocity.x << ", "
                                                     << pb.preferred_velocity.y << ")");
  auto who = [&](std::size_t j) { return pb.ids.empty() ? static_cast<long>(j) : pb.ids[j]; };
  for (std::size_t j = 0; j < n; ++j) {
    EMONAV_CHECK(std::isfinite(pb.hard[j]) && pb.hard[j] >= 0 && std::isfinite(pb.soft[j]) &&
                     pb.soft[j] >= 0,
                 "gvo pedestrian " << who(j) << " has hard distance " << pb.hard[j]
                                   << " and soft distance " << pb.soft[j] << "; both must be >= 0");
    for (std::size_t k = 0; k < K; ++k)
      EMONAV_CHECK(is_finite(pb.forecast[j * K + k]),
                   "gvo forecast of pedestrian " << who(j) << " is not finite at step " << k + 1);
  }

  const RobotModel& model = *robot_;
  const double dt = params_.dt;
  const Footprint fp = model.footprint();
  const double bound_r = model.bounding_radius();
  const double anchor_offset = bound_r - inscribed_radius(fp);
  const Vec2 p0 = pb.robot.position;

  // Pedestrians that can matter, and their required distances (relaxed for those already inside).
  active_.clear();
  required_.resize(n);
  std::vector<double>& required = required_;
  for (std::size_t j = 0; j < n; ++j) {
    // Where the pedestrian is now: the forecast extrapolated one step back.
    const Vec2 here =
        K > 1 ? 2.0 * pb.forecast[j * K] - pb.forecast[j * K + 1] : pb.forecast[j * K];
    const double now = model.distance_to_body(pb.robot, here);
    required[j] = now < pb.hard[j] ? std::max(0.0, now - kApproachTolerance) : pb.hard[j];
    const double reach = std::max(required[j], pb.soft[j]);
    bool near = false;
    for (std::size_t k = 0; k < K && !near; ++k) {
      const double travel = model.max_speed() * dt * static_cast<double>(k + 1);
      near = norm(pb.forecast[j * K + k] - p0) - travel - bound_r < reach;
    }
    if (near) active_.push_back(j);
  }
  // Obstacles: one anchor query; skipped when nothing reachable comes near them.
  const double d0 = world_.empty() ? kInf : world_.lower_bound(p0, bound_r);
  const bool obstacles_matter =
      std::isfinite(d0) && d0 - model.max_speed() * params_.horizon < params_.obstacle_check;
  // The walls any sample can come near (the broad phase's bound looks at these only).
  local_walls_.clear();
  if (obstacles_matter) {
    const double reach = model.max_speed() * params_.horizon + bound_r + params_.obstacle_check;
    for (const auto& w : world_.walls())
      if (detail::point_segment_distance(p0, w[0], w[1]) < reach) local_walls_.push_back(w);
  }
  auto local_bound = [&](const Vec2& p) {
    if (world_.inside(p)) return 0.0;
    double best = kInf;
    for (const auto& w : local_walls_)
      best = std::min(best, detail::point_segment_distance(p, w[0], w[1]));
    return std::max(0.0, best - bound_r);
  };

  model.sample_controls(pb.robot, params_.control_dt, params_.resolution, samples_);
  samples_.insert(samples_.begin(), model.track(pb.robot, pb.preferred_velocity));

  states_.resize(K);
  const std::size_t contact_steps =
      static_cast<std::size_t>(std::lround(params_.contact_horizon / dt));
  // Disc bodies measure pedestrians inline; a pedestrian more than 1 m beyond its hard, soft and
  // contact distances is skipped while searching (its margin cannot decide anything there).
  const bool disc_body = !fp.is_box;
  const double body_r = fp.radius;
  far_sq_.resize(n);
  std::vector<double>& far_sq = far_sq_;
  for (std::size_t j = 0; j < n; ++j) {
    const double far = std::max({required[j], pb.soft[j], params_.contact_distance}) + body_r + 1.0;
    far_sq[j] = far * far;
  }
  const Control stop = model.stop(pb.robot);  // braking after `hold` (without resume)
  // After the horizon, every pedestrian walks on at its last forecast velocity and the robot at
  // its final velocity for `extrapolation` seconds: Σ max(0, required − distance) dt there.
  const std::size_t later_steps =
      K > 1 ? static_cast<std::size_t>(std::lround(params_.extrapolation / dt)) : 0;
  last_velocity_.resize(n);  // each pedestrian's last forecast velocity (once per plan)
  if (later_steps > 0)
    for (std::size_t j : active_)
      last_velocity_[j] = (pb.forecast[j * K + K - 1] - pb.forecast[j * K + K - 2]) / dt;
  later_robot_.resize(later_steps);
  auto beyond = [&](const RobotState& end) {
    double total = 0;
    if (later_steps == 0) return total;
    // The robot's positions: once per sample, not per pedestrian.
    for (std::size_t i = 1; i <= later_steps; ++i)
      later_robot_[i - 1] = end.position + end.velocity * (dt * static_cast<double>(i));
    RobotState s = end;
    for (std::size_t j : active_) {
      const Vec2& q = pb.forecast[j * K + K - 1];
      for (std::size_t i = 1; i <= later_steps; ++i) {
        s.position = later_robot_[i - 1];
        const Vec2 at = q + last_velocity_[j] * (dt * static_cast<double>(i));
        const double d = disc_body ? norm(at - s.position) - body_r : model.distance_to_body(s, at);
        if (d < required[j]) total += (required[j] - d) * dt;
      }
    }
    return total;
  };
  auto evaluate = [&](const Control& u, double best_cost, bool fill) {
    Evaluation e;
    const double du = std::hypot(u.u1 - pb.previous_control.u1, u.u2 - pb.previous_control.u2);
    const double fixed = params_.smooth_weight * du;
    double vel_sum = 0, reach_sum = 0;
    RobotState s = pb.robot;
    Vec2 anchor = p0;
    double d_anchor = d0;
    for (std::size_t k = 0; k < K; ++k) {
      const Control uk = k < hold_steps_  ? u
                         : params_.resume ? model.track(s, pb.preferred_velocity)
                                          : stop;
      s = model.step(s, uk, dt);
      if (fill) states_[k] = s;
      if (k == 0) e.first_speed = norm(s.velocity);
      vel_sum += weights_[k] * norm(s.velocity - pb.preferred_velocity);
      for (std::size_t j : active_) {
        const Vec2& q = pb.forecast[j * K + k];
        double d;
        if (disc_body) {  // the common case, without a virtual call
          const double dx = q.x - s.position.x, dy = q.y - s.position.y;
          const double d2 = dx * dx + dy * dy;
          // Far beyond every distance that matters: cannot bind, cost or touch.
          if (!fill && d2 > far_sq[j]) continue;
          d = std::sqrt(d2) - body_r;
        } else {
          d = model.distance_to_body(s, q);
        }
        e.min_ped = std::min(e.min_ped, d);
        if (k < contact_steps) e.contact = std::min(e.contact, d - params_.contact_distance);
        const double m = d - required[j];
        if (m < 0) e.intrusion -= m * dt;
        if (m < e.worst) {
          e.worst = m;
          e.binding = Binding::kPedestrian;
          e.who = j;
        }
        if (d < pb.soft[j]) reach_sum += (pb.soft[j] - d) * dt;
      }
      if (obstacles_matter) {
        double clearance = d_anchor - norm(s.position - anchor);
        if (clearance < params_.obstacle_check) {
          // Broad phase: the 2-D bound for the bounding disc; FCL only where that comes close.
          clearance = local_bound(s.position);
          anchor = s.position;
          d_anchor = clearance;
          if (clearance < params_.obstacle_check) {
            clearance = world_.distance(fp, s.position, s.heading);
            d_anchor = clearance - anchor_offset;
          }
        }
        e.min_obs = std::min(e.min_obs, clearance);
        const double m = clearance - params_.obstacle_margin;
        if (m < 0) e.intrusion -= kObstacleIntrusionWeight * m * dt;
        if (m < e.worst) {
          e.worst = m;
          e.binding = Binding::kObstacle;
          e.who = 0;
        }
      }
      // Once something feasible is known, a violating or costlier sample cannot win.
      const double partial = vel_sum + params_.reach_weight * reach_sum + fixed;
      if (std::isfinite(best_cost) && (e.worst < 0 || partial > best_cost)) {
        e.complete = false;
        return e;
      }
    }
    // Beyond the horizon: an intrusion deferred is not an intrusion avoided.
    const double later = beyond(s);
    e.intrusion += later;
    e.cost =
        vel_sum + params_.reach_weight * reach_sum + fixed + params_.extrapolation_weight * later;
    e.velocity_cost = vel_sum;
    return e;
  };

  PlanResult out;
  double best_cost = kInf;
  std::size_t best = 0, fallback = 0;
  double fallback_score = kInf, fallback_speed = kInf;
  bool fallback_touch = true;  // the fallback so far touches someone within contact_horizon
  for (std::size_t i = 0; i < samples_.size(); ++i) {
    const Evaluation e = evaluate(samples_[i], best_cost, false);
    ++out.samples;
    if (!e.complete) continue;
    if (e.worst >= 0) {
      ++out.feasible_samples;
      if (e.cost < best_cost) {
        best_cost = e.cost;
        best = i;
      }
    } else if (!std::isfinite(best_cost)) {
      const bool touch = e.contact < 0;
      const double score = e.intrusion + params_.fallback_progress_weight * e.velocity_cost;
      const bool better =
          (fallback_touch && !touch) ||
          (touch == fallback_touch &&
           (score < fallback_score - kFallbackTie ||
            (score < fallback_score + kFallbackTie && e.first_speed < fallback_speed)));
      if (better) {
        fallback_score = score;
        fallback_speed = e.first_speed;
        fallback_touch = touch;
        fallback = i;
      }
    }
  }
  out.feasible = std::isfinite(best_cost);
  out.braking = !out.feasible;
  const std::size_t chosen = out.feasible ? best : fallback;
  out.control = samples_[chosen];
  // Contact within contact_horizon whatever the robot does: stand still (passive safety — a
  // stationary robot is the least harm when someone walks into it).
  if (!out.feasible && fallback_touch) out.control = stop;
  const Evaluation e = evaluate(out.control, kInf, true);
  out.cost = e.cost;
  auto finite_or_none = [](double v) {
    return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
  };
  out.min_margin = finite_or_none(e.worst);
  out.binding = e.binding;
  out.binding_id = e.binding == Binding::kPedestrian ? who(e.who) : -1;
  out.min_pedestrian_distance = finite_or_none(e.min_ped);
  out.min_obstacle_clearance = finite_or_none(e.min_obs);
  out.trajectory.assign(states_.begin(), states_.end());
  return out;
}

}  // namespace emonav
