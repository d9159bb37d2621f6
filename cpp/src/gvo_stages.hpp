// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
// The GVO planner's stages (private to the library; gvo.hpp lists them, docs/model/planner.md
// has their equations): prepare once per cycle (Pedestrians, ObstacleConstraint::prepare and each
// critic's prepare), simulate each sample (Rollout), the hard constraints (ComfortConstraint,
// ObstacleConstraint, ContactConstraint), the critics (VelocityCritic, ReachabilityCritic,
// SmoothnessCritic, BeyondHorizonCritic) and the fallback (FallbackRanker). Concrete classes
// called in a fixed order by Pipeline::evaluate: the per-step, per-pedestrian calls are inline.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "emonav/collision.hpp"
#include "emonav/gvo.hpp"
#include "emonav/robot.hpp"

namespace emonav::gvo {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// [m] a pedestrian already inside its hard distance may come this much closer per plan.
constexpr double kApproachTolerance = 0.02;
/// The fallback's total intrusion counts an obstacle violation 10× a pedestrian's.
constexpr double kObstacleIntrusionWeight = 10.0;
/// [m·s] fallback scores this close tie (then the slower control wins).
constexpr double kFallbackTie = 1e-3;

/// Throws invalid_argument naming the first bad size, pedestrian or value of `problem` for a
/// forecast of `steps` steps per pedestrian.
void validate(const GvoProblem& problem, std::size_t steps);

/// One sample's hard-constraint record; the critics' sums are kept by Pipeline::evaluate.
struct Evaluation {
  double worst = kInf;  ///< smallest margin (distance − required) over steps and constraints [m]
  Binding binding = Binding::kNone;  ///< the constraint of `worst`
  std::size_t who = 0;               ///< its pedestrian's index
  /// ∫ Σ max(0, −margin) dt over the horizon (obstacles × kObstacleIntrusionWeight), plus the
  /// intrusion beyond it: the fallback's criterion [m·s].
  double intrusion = 0;
  double contact = kInf;  ///< smallest (distance − contact_distance) within contact_horizon [m]
  double min_pedestrian = kInf;  ///< smallest pedestrian-centre-to-body distance [m]
  double min_obstacle = kInf;    ///< smallest obstacle clearance [m]
  RobotState first;              ///< the robot's state after the first step
  double first_speed = 0;        ///< its speed [m/s]
  double velocity_cost = kInf;   ///< VelocityCritic's sum (complete samples)
  double cost = kInf;            ///< every critic, weighted (complete samples)
  bool complete = true;          ///< false: abandoned (violating, or costlier than the best)

  /// Records margin `m` of a constraint (the first of equal margins stays binding).
  void margin(double m, Binding b, std::size_t j) {
    if (m < worst) {
      worst = m;
      binding = b;
      who = j;
    }
  }
};

/// Pedestrian-centre-to-body distance: inline for a disc body (no virtual call), the model's for
/// a box.
class BodyDistance {
 public:
  explicit BodyDistance(const RobotModel& model)
      : model_(model), disc_(!model.footprint().is_box), radius_(model.footprint().radius) {}
  double operator()(const RobotState& s, const Vec2& q) const {
    return disc_ ? norm(q - s.position) - radius_ : model_.distance_to_body(s, q);
  }
  /// A disc body (measured from its centre), and its radius.
  bool disc() const { return disc_; }
  double radius() const { return radius_; }
  /// The distance into `d`; false, without measuring, for a disc body whose centre is farther
  /// than √far_sq from `q` (kInf: always measure).
  bool within(const RobotState& s, const Vec2& q, double far_sq, double& d) const {
    if (!disc_) {
      d = model_.distance_to_body(s, q);
      return true;
    }
    const double dx = q.x - s.position.x, dy = q.y - s.position.y;
    const double d2 = dx * dx + dy * dy;
    if (d2 > far_sq) return false;
    d = std::sqrt(d2) - radius_;
    return true;
  }

 private:
  const RobotModel& model_;
  bool disc_;
  double radius_;
};

/// prepare(): the pedestrians in reach this cycle and the distance each must be kept at.
class Pedestrians {
 public:
  /// Required distance: the hard one, or for a pedestrian already inside it (its position now:
  /// the forecast extrapolated one step back) max(0, now − kApproachTolerance). In reach: some
  /// step k puts its forecast within max(required, soft) + bounding radius + max_speed·t_k of the
  /// robot. far_sq: (max(required, soft, contact_distance) + body radius + 1 m)², beyond which a
  /// disc body skips it while searching (its margin cannot decide anything there).
  void prepare(const GvoProblem& problem, const RobotModel& model, std::size_t steps, double dt,
               double contact_distance);
  /// In index order.
  const std::vector<std::size_t>& active() const { return active_; }
  double required(std::size_t j) const { return required_[j]; }
  double far_sq(std::size_t j) const { return far_sq_[j]; }
  /// Pedestrian j's predicted centre at step k + 1.
  const Vec2& at(std::size_t j, std::size_t k) const { return (*forecast_)[j * steps_ + k]; }
  /// Step k + 1's centres of the active pedestrians (x, then y), in active() order, and their
  /// far_sq: one contiguous row per step for the search's distance cull.
  const double* active_x(std::size_t k) const { return &active_x_[k * active_.size()]; }
  const double* active_y(std::size_t k) const { return &active_y_[k * active_.size()]; }
  const double* active_far_sq() const { return active_far_sq_.data(); }
  std::size_t steps() const { return steps_; }
  /// Every pedestrian of the problem, in reach or not.
  std::size_t size() const { return required_.size(); }

 private:
  const std::vector<Vec2>* forecast_ = nullptr;
  std::size_t steps_ = 0;
  std::vector<std::size_t> active_;
  std::vector<double> required_, far_sq_;
  std::vector<double> active_x_, active_y_, active_far_sq_;
};

/// simulate(): a control through the robot model for `hold` seconds, then the control that
/// tracks the preferred velocity (`resume`) or the one that brakes.
class Rollout {
 public:
  Rollout(const RobotModel& model, const GvoParams& params);
  void prepare(const GvoProblem& problem);
  void start(const Control& u) {
    u_ = u;
    s_ = start_;
    k_ = 0;
  }
  /// The state one step later.
  const RobotState& next() {
    const Control uk = k_ < hold_steps_ ? u_ : resume_ ? model_.track(s_, preferred_) : stop_;
    s_ = model_.step(s_, uk, dt_);
    ++k_;
    return s_;
  }
  /// The state reached by the last next().
  const RobotState& state() const { return s_; }
  /// The states of steps 1…steps under `u`.
  std::vector<RobotState> simulate(const Control& u, std::size_t steps);
  /// The control that brakes from the start state.
  const Control& stop() const { return stop_; }
  std::size_t hold_steps() const { return hold_steps_; }

 private:
  const RobotModel& model_;
  double dt_;
  bool resume_;
  std::size_t hold_steps_;
  RobotState start_, s_;
  Vec2 preferred_;
  Control stop_, u_;
  std::size_t k_ = 0;
};

/// Hard constraint (`max_retreat`): while a control is held the robot backs away from its
/// preferred direction no faster than max_retreat, or than it already does. A sample that does
/// is neither feasible nor the fallback's.
class RetreatConstraint {
 public:
  RetreatConstraint(bool on, double max_retreat) : on_(on), max_(max_retreat) {}
  void prepare(const GvoProblem& pb) {
    const double s = norm(pb.preferred_velocity);
    active_ = on_ && s > 1e-9;
    direction_ = active_ ? pb.preferred_velocity * (1.0 / s) : Vec2{};
    floor_ = std::min(-max_, dot(pb.robot.velocity, direction_)) - 1e-9;
  }
  bool violated(const RobotState& s) const {
    return active_ && dot(s.velocity, direction_) < floor_;
  }

 private:
  bool on_;
  double max_;
  bool active_ = false;
  Vec2 direction_;
  double floor_ = 0;
};

/// Passive safety (`brake_safe`): from the state after a sample's first step, braking as hard as
/// the robot can brings it to rest (below rest_speed) before any pedestrian in reach comes within
/// contact_distance + brake_margin + brake_spread × lead time of its body (their forecast at the
/// same steps). A sample that cannot is not the fallback's candidate; when none can, the robot
/// brakes now.
class BrakeCheck {
 public:
  BrakeCheck(const RobotModel& model, const Pedestrians& pedestrians, const BodyDistance& distance,
             const GvoParams& params, std::size_t steps)
      : model_(model),
        pedestrians_(pedestrians),
        distance_(distance),
        on_(params.brake_safe),
        limit_(params.contact_distance + params.brake_margin),
        rest_speed_(params.rest_speed),
        dt_(params.dt),
        steps_(steps),
        spread_(params.brake_spread),
        far_sq_(std::pow(limit_ + spread_ * params.horizon + model.footprint().radius + 0.01, 2)) {}
  /// `first`: the state after step 1 (forecast index 0).
  bool safe(const RobotState& first) const {
    if (!on_) return true;
    RobotState s = first;
    for (std::size_t k = 0; k < steps_; ++k) {
      if (norm(s.velocity) < rest_speed_) return true;
      for (std::size_t j : pedestrians_.active()) {
        double d;
        if (distance_.within(s, pedestrians_.at(j, k), far_sq_, d) &&
            d < limit_ + spread_ * dt_ * static_cast<double>(k + 1))
          return false;
      }
      if (k + 1 < steps_) s = model_.step(s, model_.stop(s), dt_);
    }
    return true;  // still moving at the horizon: nobody forecast in the way until then
  }

 private:
  const RobotModel& model_;
  const Pedestrians& pedestrians_;
  const BodyDistance& distance_;
  bool on_;
  double limit_, rest_speed_, dt_;
  std::size_t steps_;
  double spread_;
  double far_sq_;  // a disc body's centre farther than √far_sq_ is beyond limit_
};

/// Hard constraint: each pedestrian's required distance (comfort cd_e, or the physical radius).
class ComfortConstraint {
 public:
  ComfortConstraint(const Pedestrians& pedestrians, double dt)
      : pedestrians_(pedestrians), dt_(dt) {}
  void observe(std::size_t j, double d, Evaluation& e) const {
    const double m = d - pedestrians_.required(j);
    if (m < 0) e.intrusion -= m * dt_;
    e.margin(m, Binding::kPedestrian, j);
  }

 private:
  const Pedestrians& pedestrians_;
  double dt_;
};

/// The fallback's first criterion: contact_distance from every pedestrian's centre for the
/// first contact_horizon seconds.
class ContactConstraint {
 public:
  ContactConstraint(double distance, std::size_t steps) : distance_(distance), steps_(steps) {}
  void observe(std::size_t k, double d, Evaluation& e) const {
    if (k < steps_) e.contact = std::min(e.contact, d - distance_);
  }

 private:
  double distance_;
  std::size_t steps_;
};

/// Hard constraint: obstacle_margin from the static obstacles. A clearance known at an anchor
/// bounds every clearance near it (triangle inequality); below obstacle_check the 2-D bound over
/// the walls in reach is taken (the broad phase), and below obstacle_check again FCL's exact
/// distance (the narrow phase), which moves the anchor.
class ObstacleConstraint {
 public:
  struct Anchor {
    Vec2 at;           ///< where the clearance is known
    double clearance;  ///< a lower bound of the bounding disc's clearance there [m]
  };
  ObstacleConstraint(const RobotModel& model, const CollisionWorld& world, const GvoParams& params);
  /// One anchor query at the robot; the walls any sample can come near.
  void prepare(const Vec2& robot);
  /// False: nothing the robot can reach within the horizon comes near an obstacle.
  bool active() const { return active_; }
  Anchor anchor() const { return anchor_; }
  /// The clearance at `s` (exact below obstacle_check), updating `a` where it queried.
  double clearance(const RobotState& s, Anchor& a) const {
    double clearance = a.clearance - norm(s.position - a.at);
    if (clearance < check_) {
      clearance = broad_phase(s.position);
      a = {s.position, clearance};
      if (clearance < check_) {
        clearance = world_.distance(footprint_, s.position, s.heading);
        a.clearance = clearance - anchor_offset_;
      }
    }
    return clearance;
  }
  void observe(const RobotState& s, Anchor& a, Evaluation& e) const {
    const double clear = clearance(s, a);
    e.min_obstacle = std::min(e.min_obstacle, clear);
    const double m = clear - margin_;
    if (m < 0) e.intrusion -= kObstacleIntrusionWeight * m * dt_;
    e.margin(m, Binding::kObstacle, 0);
  }
  /// The bounding disc's 2-D clearance to the walls in reach (0 inside a polygon).
  double broad_phase(const Vec2& p) const;
  const std::vector<ObstacleMap::Segment>& walls_in_reach() const { return walls_; }

 private:
  const CollisionWorld& world_;
  Footprint footprint_;
  double bounding_radius_, anchor_offset_, reach_, margin_, check_, dt_;
  bool active_ = false;
  Anchor anchor_{};
  std::vector<ObstacleMap::Segment> walls_;
};

/// Critic: Σ_k w_k |v_k − v_pref|, w_k ∝ exp(−t_k / velocity_time_constant), Σ w_k = 1.
class VelocityCritic {
 public:
  VelocityCritic(std::size_t steps, double dt, double time_constant);
  void prepare(const Vec2& preferred_velocity) { preferred_ = preferred_velocity; }
  /// Step k's term.
  double step(std::size_t k, const RobotState& s) const {
    return weights_[k] * norm(s.velocity - preferred_);
  }
  double cost(double sum) const { return sum; }  // weight 1: the unit of cost
  const std::vector<double>& weights() const { return weights_; }

 private:
  std::vector<double> weights_;
  Vec2 preferred_;
};

/// Critic: reach_weight × Σ_k Σ_j max(0, soft_j − d_jk) dt (reachability-disc depth × time).
class ReachabilityCritic {
 public:
  ReachabilityCritic(double weight, double dt) : weight_(weight), dt_(dt) {}
  void prepare(const std::vector<double>& soft) { soft_ = &soft; }
  void observe(std::size_t j, double d, double& sum) const {
    const double soft = (*soft_)[j];
    if (d < soft) sum += (soft - d) * dt_;
  }
  double cost(double sum) const { return weight_ * sum; }

 private:
  double weight_, dt_;
  const std::vector<double>* soft_ = nullptr;
};

/// Critic: smooth_weight × |u − u_prev|.
class SmoothnessCritic {
 public:
  explicit SmoothnessCritic(double weight) : weight_(weight) {}
  void prepare(const Control& previous) { previous_ = previous; }
  double cost(const Control& u) const {
    return weight_ * std::hypot(u.u1 - previous_.u1, u.u2 - previous_.u2);
  }

 private:
  double weight_;
  Control previous_;
};

/// Critic: extrapolation_weight × the intrusion beyond the horizon — each pedestrian in reach
/// walks on at its last forecast velocity, the robot at its final one, for `extrapolation`
/// seconds: ∫ Σ max(0, required − distance) dt (an intrusion deferred is not avoided).
class BeyondHorizonCritic {
 public:
  BeyondHorizonCritic(const Pedestrians& pedestrians, const BodyDistance& distance,
                      const GvoParams& params, std::size_t steps);
  void prepare();
  /// The intrusion after the horizon from the final state `end` [m·s].
  double intrusion(const RobotState& end);
  double cost(double intrusion) const { return weight_ * intrusion; }

 private:
  const Pedestrians& pedestrians_;
  const BodyDistance& distance_;
  double weight_, dt_;
  std::size_t steps_;           // 0: off (also when the forecast has one step)
  std::vector<Vec2> velocity_;  // each pedestrian in reach: its last forecast velocity
  std::vector<Vec2> robot_;     // the robot's positions there
};

/// The fallback when nothing is feasible: first a control without contact, then the least
/// intrusion + progress_weight × velocity cost, the slower of ties within kFallbackTie.
class FallbackRanker {
 public:
  explicit FallbackRanker(double progress_weight) : progress_weight_(progress_weight) {}
  /// Sample `i` (complete, infeasible) ranks above the best so far.
  bool better(const Evaluation& e) const {
    const bool touch = e.contact < 0;
    const double score = e.intrusion + progress_weight_ * e.velocity_cost;
    return (touch_ && !touch) ||
           (touch == touch_ && (score < score_ - kFallbackTie ||
                                (score < score_ + kFallbackTie && e.first_speed < speed_)));
  }
  /// Takes sample `i` as the best (where better(e)).
  void take(std::size_t i, const Evaluation& e) {
    score_ = e.intrusion + progress_weight_ * e.velocity_cost;
    speed_ = e.first_speed;
    touch_ = e.contact < 0;
    best_ = i;
  }
  /// Considers sample `i` (complete, infeasible).
  void consider(std::size_t i, const Evaluation& e) {
    if (better(e)) take(i, e);
  }
  /// The best sample so far (0 before any).
  std::size_t best() const { return best_; }
  /// Some sample was taken.
  bool any() const { return std::isfinite(speed_); }
  /// The best sample touches someone within contact_horizon (so does every sample): stop.
  bool touches() const { return touch_; }

 private:
  double progress_weight_;
  double score_ = kInf, speed_ = kInf;
  bool touch_ = true;
  std::size_t best_ = 0;
};

}  // namespace emonav::gvo
