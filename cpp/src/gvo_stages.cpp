// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The GVO planner's stages: what each prepares once per cycle (the per-step work is inline in
// gvo_stages.hpp).
#include "gvo_stages.hpp"

#include "emonav/error.hpp"
#include "emonav/limits.hpp"
#include "geometry.hpp"

namespace emonav::gvo {

namespace {

bool finite(const RobotState& s) {
  return is_finite(s.position) && is_finite(s.velocity) && std::isfinite(s.heading) &&
         std::isfinite(s.turn);
}

// Radius of the largest disc about the position inside the body.
double inscribed_radius(const Footprint& fp) {
  return fp.is_box ? 0.5 * std::min(fp.length, fp.width) : fp.radius;
}

}  // namespace

void validate(const GvoProblem& pb, std::size_t K) {
  const std::size_t n = pb.hard.size();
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
  EMONAV_CHECK(
      limits::in_world(pb.robot.position) && limits::plausible_velocity(pb.robot.velocity) &&
          limits::plausible_velocity(pb.preferred_velocity),
      "gvo robot out of range: position ("
          << pb.robot.position.x << ", " << pb.robot.position.y << ") within +-"
          << limits::kMaxCoordinate << " m, velocity (" << pb.robot.velocity.x << ", "
          << pb.robot.velocity.y << ") and preferred velocity (" << pb.preferred_velocity.x << ", "
          << pb.preferred_velocity.y << ") within +-" << limits::kMaxSpeed << " m/s");
  auto who = [&](std::size_t j) { return pb.ids.empty() ? static_cast<long>(j) : pb.ids[j]; };
  for (std::size_t j = 0; j < n; ++j) {
    EMONAV_CHECK(std::isfinite(pb.hard[j]) && pb.hard[j] >= 0 && std::isfinite(pb.soft[j]) &&
                     pb.soft[j] >= 0,
                 "gvo pedestrian " << who(j) << " has hard distance " << pb.hard[j]
                                   << " and soft distance " << pb.soft[j] << "; both must be >= 0");
    EMONAV_CHECK(pb.hard[j] <= limits::kMaxRadius && pb.soft[j] <= limits::kMaxRadius,
                 "gvo pedestrian " << who(j) << " has hard distance " << pb.hard[j]
                                   << " and soft distance " << pb.soft[j]
                                   << "; both must be <= " << limits::kMaxRadius << " m");
    for (std::size_t k = 0; k < K; ++k) {
      EMONAV_CHECK(is_finite(pb.forecast[j * K + k]),
                   "gvo forecast of pedestrian " << who(j) << " is not finite at step " << k + 1);
      EMONAV_CHECK(limits::in_world(pb.forecast[j * K + k]), "gvo forecast of pedestrian "
                                                                 << who(j) << " is outside +-"
                                                                 << limits::kMaxCoordinate
                                                                 << " m at step " << k + 1);
    }
  }
}

void Pedestrians::prepare(const GvoProblem& pb, const RobotModel& model, std::size_t K, double dt,
                          double contact_distance) {
  const std::size_t n = pb.hard.size();
  forecast_ = &pb.forecast;
  steps_ = K;
  const double bound_r = model.bounding_radius();
  const Vec2 p0 = pb.robot.position;
  active_.clear();
  required_.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    // Where the pedestrian is now: the forecast extrapolated one step back.
    const Vec2 here = K > 1 ? 2.0 * at(j, 0) - at(j, 1) : at(j, 0);
    const double now = model.distance_to_body(pb.robot, here);
    required_[j] = now < pb.hard[j] ? std::max(0.0, now - kApproachTolerance) : pb.hard[j];
    const double reach = std::max(required_[j], pb.soft[j]);
    bool near = false;
    for (std::size_t k = 0; k < K && !near; ++k) {
      const double travel = model.max_speed() * dt * static_cast<double>(k + 1);
      near = norm(at(j, k) - p0) - travel - bound_r < reach;
    }
    if (near) active_.push_back(j);
  }
  const double body_r = model.footprint().radius;
  far_sq_.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double far = std::max({required_[j], pb.soft[j], contact_distance}) + body_r + 1.0;
    far_sq_[j] = far * far;
  }
  const std::size_t A = active_.size();
  active_x_.resize(K * A);
  active_y_.resize(K * A);
  active_far_sq_.resize(A);
  for (std::size_t a = 0; a < A; ++a) {
    active_far_sq_[a] = far_sq_[active_[a]];
    for (std::size_t k = 0; k < K; ++k) {
      active_x_[k * A + a] = at(active_[a], k).x;
      active_y_[k * A + a] = at(active_[a], k).y;
    }
  }
}

Rollout::Rollout(const RobotModel& model, const GvoParams& p)
    : model_(model),
      dt_(p.dt),
      resume_(p.resume),
      hold_steps_(static_cast<std::size_t>(std::max(1L, std::lround(p.hold / p.dt)))) {}

void Rollout::prepare(const GvoProblem& pb) {
  start_ = pb.robot;
  preferred_ = pb.preferred_velocity;
  stop_ = model_.stop(pb.robot);
}

std::vector<RobotState> Rollout::simulate(const Control& u, std::size_t steps) {
  std::vector<RobotState> states;
  start(u);
  for (std::size_t k = 0; k < steps; ++k) states.push_back(next());
  return states;
}

ObstacleConstraint::ObstacleConstraint(const RobotModel& model, const CollisionWorld& world,
                                       const GvoParams& p)
    : world_(world),
      footprint_(model.footprint()),
      bounding_radius_(model.bounding_radius()),
      anchor_offset_(bounding_radius_ - inscribed_radius(footprint_)),
      reach_(model.max_speed() * p.horizon),
      margin_(p.obstacle_margin),
      check_(p.obstacle_check),
      dt_(p.dt) {}

void ObstacleConstraint::prepare(const Vec2& p0) {
  const double d0 = world_.empty() ? kInf : world_.lower_bound(p0, bounding_radius_);
  anchor_ = {p0, d0};
  active_ = std::isfinite(d0) && d0 - reach_ < check_;
  walls_.clear();
  if (!active_) return;
  const double reach = reach_ + bounding_radius_ + check_;
  for (const auto& w : world_.walls())
    if (detail::point_segment_distance(p0, w[0], w[1]) < reach) walls_.push_back(w);
}

double ObstacleConstraint::broad_phase(const Vec2& p) const {
  if (world_.inside(p)) return 0.0;
  double best = kInf;
  for (const auto& w : walls_) best = std::min(best, detail::point_segment_distance(p, w[0], w[1]));
  return std::max(0.0, best - bounding_radius_);
}

VelocityCritic::VelocityCritic(std::size_t steps, double dt, double time_constant) {
  double total = 0;
  for (std::size_t k = 0; k < steps; ++k) {
    weights_.push_back(std::exp(-dt * static_cast<double>(k + 1) / time_constant));
    total += weights_.back();
  }
  for (double& w : weights_) w /= total;
}

BeyondHorizonCritic::BeyondHorizonCritic(const Pedestrians& pedestrians,
                                         const BodyDistance& distance, const GvoParams& p,
                                         std::size_t K)
    : pedestrians_(pedestrians),
      distance_(distance),
      weight_(p.extrapolation_weight),
      dt_(p.dt),
      steps_(K > 1 ? static_cast<std::size_t>(std::lround(p.extrapolation / p.dt)) : 0),
      robot_(steps_) {}

void BeyondHorizonCritic::prepare() {
  const std::size_t K = pedestrians_.steps();
  velocity_.resize(pedestrians_.size());
  if (steps_ == 0) return;
  for (std::size_t j : pedestrians_.active())
    velocity_[j] = (pedestrians_.at(j, K - 1) - pedestrians_.at(j, K - 2)) / dt_;
}

double BeyondHorizonCritic::intrusion(const RobotState& end) {
  double total = 0;
  if (steps_ == 0) return total;
  // The robot's positions: once per sample, not per pedestrian.
  for (std::size_t i = 1; i <= steps_; ++i)
    robot_[i - 1] = end.position + end.velocity * (dt_ * static_cast<double>(i));
  const std::size_t K = pedestrians_.steps();
  RobotState s = end;
  for (std::size_t j : pedestrians_.active()) {
    const Vec2& q = pedestrians_.at(j, K - 1);
    const double required = pedestrians_.required(j);
    for (std::size_t i = 1; i <= steps_; ++i) {
      s.position = robot_[i - 1];
      const double d = distance_(s, q + velocity_[j] * (dt_ * static_cast<double>(i)));
      if (d < required) total += (required - d) * dt_;
    }
  }
  return total;
}

}  // namespace emonav::gvo
