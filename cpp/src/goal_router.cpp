// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/goal_router.hpp"

#include <algorithm>
#include <cmath>

#include "emonav/error.hpp"

namespace emonav {

namespace {
constexpr double kGoalClearance = 0.3;    // [m] a blocked goal's stand-in lies this far outside
constexpr double kBlockedApproach = 3.0;  // [m] within this of the stand-in, head straight for it
constexpr double kStandingSpeed = 0.3;    // [m/s] slower pedestrians can block the goal

NavGridParams grid_params(NavGridParams p, const RobotModel& robot) {
  p.clearance = std::max(p.clearance, robot.bounding_radius() + 0.05);
  return p;
}
}  // namespace

GoalRouter::GoalRouter(std::shared_ptr<const RobotModel> robot, const GoalRouterParams& params,
                       const ObstacleMap& obstacles)
    : robot_(std::move(robot)),
      params_(params),
      grid_(obstacles, grid_params(params.grid, *robot_)) {
  validate(params_);
}

void validate(const GoalRouterParams& p) {
  validate(p.grid);
  check_positive(p.slowdown_distance, "slowdown_distance");
  check_positive(p.horizon, "goal router horizon");
}

void GoalRouter::set_goal(const Vec2& goal, double tolerance) {
  EMONAV_CHECK(is_finite(goal),
               "navigator goal must be finite, got (" << goal.x << ", " << goal.y << ")");
  check_positive(tolerance, "navigator goal tolerance");
  goal_ = goal;
  tolerance_ = tolerance;
  has_goal_ = true;
  grid_ready_ = false;
  clearing_turn_ = false;
}

double GoalRouter::cost_to_go(const Vec2& p) const {
  return grid_ready_ ? grid_.cost_to_go(p) : norm(goal_ - p);
}

Vec2 GoalRouter::direction(const Vec2& p) const {
  if (grid_ready_) return grid_.direction(p);
  const double d = norm(goal_ - p);
  return d > 1e-12 ? (goal_ - p) / d : Vec2{};
}

void GoalRouter::clear() { has_goal_ = grid_ready_ = clearing_turn_ = false; }

Route GoalRouter::route(const RobotState& robot, const std::vector<Bystander>& bystanders) {
  Route out;
  if (!has_goal_) return out;
  if (!grid_ready_) {
    grid_.set_goal(goal_, robot.position);
    grid_ready_ = true;
  }
  const std::optional<Vec2> stand_in_goal = stand_in(bystanders);
  out.goal_blocked = stand_in_goal.has_value();
  const Vec2 reachable = stand_in_goal.value_or(goal_);
  out.target = reachable;
  const double approach = norm(reachable - robot.position);
  // Near a blocked goal, straight for its stand-in (the grid's path leads into the disc).
  Vec2 heading = out.goal_blocked && approach < kBlockedApproach && approach > 1e-9
                     ? (reachable - robot.position) / approach
                     : grid_.direction(robot.position);
  const TurningCircles circles = robot_->turning_circles(robot);
  if (circles.radius > 0) heading = steered_heading(robot, circles, reachable, heading);
  double speed = robot_->max_speed() * std::min(1.0, approach / params_.slowdown_distance);
  if (out.goal_blocked) speed = std::min(speed, approach / params_.horizon);
  out.at_goal = norm(goal_ - robot.position) <= tolerance_;
  if (!out.at_goal) out.preferred_velocity = heading * speed;
  return out;
}

std::optional<Vec2> GoalRouter::stand_in(const std::vector<Bystander>& bystanders) const {
  if (!params_.avoid_blocked_goal) return std::nullopt;
  Vec2 reachable = goal_;
  bool blocked = false;
  const double body = robot_->bounding_radius() + kGoalClearance;
  for (int pass = 0; pass < 3; ++pass)  // pushed out of one disc, the point may enter another
    for (const Bystander& b : bystanders) {
      if (norm(b.velocity) > kStandingSpeed) continue;  // will walk on
      const Vec2 away = reachable - b.position;
      const double need = b.keep + body, d = norm(away);
      if (d >= need) continue;
      reachable = b.position + (d > 1e-9 ? away / d : Vec2{1.0, 0.0}) * need;
      blocked = true;
    }
  return blocked ? std::optional<Vec2>(reachable) : std::nullopt;
}

Vec2 GoalRouter::steered_heading(const RobotState& robot, const TurningCircles& circles,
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

bool GoalRouter::turning_clear(const RobotState& robot, const TurningCircles& tc,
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

}  // namespace emonav
