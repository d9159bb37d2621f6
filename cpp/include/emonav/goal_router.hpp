// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Where to go this cycle: the Navigator's preferred velocity (DESIGN.md "Data flow", step 6).
/// Along the navigation grid's path round static obstacles, at top speed, slowing within
/// `slowdown_distance` of the goal. A goal inside the comfort distance (plus the robot's bounding
/// radius) of someone standing (< 0.3 m/s) is replaced by the nearest point 0.3 m outside it,
/// where the robot waits (it would otherwise circle them). For a car (a model with turning
/// circles) the preferred heading is at most a quarter turn from its heading, so that it turns
/// round forwards instead of see-sawing; and a goal inside its tightest turning circle, deeper
/// than the goal tolerance, cannot be turned into (the car would orbit it): the car drives
/// straight on until the goal is outside the circle, then turns in.
/// Chosen on the replay benchmark, see docs/experiments/gvo.md.

#include <memory>
#include <optional>
#include <vector>

#include "emonav/navgrid.hpp"
#include "emonav/robot.hpp"

namespace emonav {

struct GoalRouterParams {
  NavGridParams grid;              ///< the path round static obstacles (clearance ≥ robot + 0.05)
  double slowdown_distance = 0.6;  ///< preferred speed ∝ distance within this of the goal [m], > 0
  /// The planner's horizon [s]: towards a blocked goal's stand-in, no faster than reaches it
  /// within it (a plan that carries the robot past it into the disc is infeasible).
  double horizon = 3.0;
  bool avoid_blocked_goal = true;  ///< wait outside a standing pedestrian's disc round the goal
};

/// Throws invalid_argument naming the first bad setting.
void validate(const GoalRouterParams& params);

/// Someone the goal may lie too close to: where they are, their velocity, the distance to keep.
struct Bystander {
  Vec2 position, velocity;
  double keep = 0;  ///< comfort distance [m]
};

/// This cycle's preferred velocity and why.
struct Route {
  Vec2 preferred_velocity;    ///< world frame [m/s]; zero without a goal or at the goal
  bool at_goal = false;       ///< within the goal tolerance
  bool goal_blocked = false;  ///< heading for a stand-in outside a standing pedestrian's disc
  Vec2 target;                ///< where it heads: the goal, or its stand-in when blocked
};

class GoalRouter {
 public:
  GoalRouter(std::shared_ptr<const RobotModel> robot, const GoalRouterParams& params,
             const ObstacleMap& obstacles);

  /// Sets the goal and the distance within which it counts as reached [m, > 0].
  void set_goal(const Vec2& goal, double tolerance);
  void clear();
  bool has_goal() const { return has_goal_; }
  double tolerance() const { return tolerance_; }
  /// Path length from `p` to the goal round static obstacles [m] (the straight distance before
  /// the first route(), off the grid, or without a path).
  double cost_to_go(const Vec2& p) const;
  /// The grid's unit preferred direction at `p` (the straight line before the first route()).
  Vec2 direction(const Vec2& p) const;

  /// The route from `robot`'s state, given the people near the goal.
  Route route(const RobotState& robot, const std::vector<Bystander>& bystanders);

 private:
  /// Where to wait instead of a goal blocked by someone standing.
  std::optional<Vec2> stand_in(const std::vector<Bystander>& bystanders) const;
  /// Whether a car should drive straight on rather than turn towards `target` (with hysteresis:
  /// from deeper than the goal tolerance inside its tightest turning circle until outside it).
  bool turning_clear(const RobotState& robot, const TurningCircles& circles, const Vec2& target);
  /// A car's preferred heading towards `target` given the `wanted` one.
  Vec2 steered_heading(const RobotState& robot, const TurningCircles& circles, const Vec2& target,
                       const Vec2& wanted);

  std::shared_ptr<const RobotModel> robot_;
  GoalRouterParams params_;
  NavigationGrid grid_;
  Vec2 goal_;
  double tolerance_ = 0.3;
  bool has_goal_ = false, grid_ready_ = false;
  bool clearing_turn_ = false;  // driving straight on to bring the goal out of a turning circle
};

}  // namespace emonav
