// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// The proxemic GVO planner (after Wilkie, van den Berg, Manocha, "Generalized Velocity
/// Obstacles", IROS 2009; DESIGN.md "GVO planner", "Proxemics"), as stages in the manner of
/// Nav2's DWB critics. Each control cycle (equations: docs/model/planner.md):
///
/// 1. Prepare, once: check the problem; select the pedestrians that anything the robot can do
///    within the horizon can reach, each with its required distance (its hard distance; for one
///    already inside it: no closer than now); the walls within reach; one obstacle query at the
///    robot (the anchor).
/// 2. Sample controls (RobotModel::sample_controls), plus the one that tracks the preferred
///    velocity.
/// 3. Simulate each through the robot's dynamics at steps of `dt` over `horizon`: held for
///    `hold`, then tracking the preferred velocity again (`resume`) or braking.
/// 4. Hard constraints at every step: comfort (each pedestrian's required distance from the
///    body) and obstacle (`obstacle_margin` of clearance: a triangle-inequality bound from the
///    last known clearance, then a 2-D bound over the walls in reach, then FCL below
///    `obstacle_check`); over the hold, retreat (`limit_retreat`: backing away from the
///    preferred direction no faster than `max_retreat`; such a sample is not a candidate at all,
///    not even the fallback's).
/// 5. Critics: velocity tracking + reach_weight × reachability + smooth_weight × smoothness +
///    extrapolation_weight × the intrusion beyond the horizon. The feasible sample of least cost
///    wins; a sample is abandoned as soon as it violates a constraint or costs more than the best.
/// 6. Fallback, when nothing is feasible (`braking`): among the controls the robot can still
///    brake from before anyone reaches it (`brake_safe`), one without contact within
///    `contact_horizon`, of least total intrusion + fallback_progress_weight × velocity cost; the
///    robot stops when no control is brake-safe or every one makes contact that soon.
///
/// Never outputs NaN: non-finite inputs raise invalid_argument naming them; a pedestrian exactly
/// on the robot gives finite (negative) margins and the fallback.

#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include "emonav/collision.hpp"
#include "emonav/obstacles.hpp"
#include "emonav/robot.hpp"

namespace emonav {

/// Defaults chosen on the replay benchmark where said; the figures: docs/experiments/gvo.md.
struct GvoParams {
  // Sampling and simulation.
  double horizon = 3.0;     ///< forward simulation [s], > 0
  double dt = 0.1;          ///< simulation step = the forecast's step [s], > 0
  double control_dt = 0.1;  ///< the control cycle (the one-cycle sampling window) [s], > 0
  int resolution = 8;       ///< control sampling density, ≥ 2
  /// Each control is held this long, then the robot resumes its preferred velocity (`resume`)
  /// or brakes, for the rest of the horizon [s], > 0 (≥ horizon: held throughout). Chosen on the
  /// replay benchmark.
  double hold = 1.5;
  bool resume = true;  ///< after `hold`, track the preferred velocity (false: brake)

  // Retreat constraint: in a dense crowd walking at the robot, backing away keeps every comfort
  // disc for the horizon and is feasible where going on is not, so the robot fled the crowd
  // and wandered instead of crossing it. Chosen on the five development scenes, see
  // docs/experiments/gvo.md.
  /// While a control is held, the robot backs away from its preferred direction no faster than
  /// max_retreat (or than it already does); false: no such constraint (the paper's GVO).
  bool limit_retreat = true;
  double max_retreat = 0.0;  ///< [m/s], ≥ 0

  // Passive safety, in the fallback: a robot slower than the people around it cannot always get
  // out of their way, but it can be standing still when they arrive if it keeps the means to
  // stop. Chosen on the five development scenes, see docs/experiments/gvo.md.
  /// When nothing is feasible, a control is the fallback's candidate only if, after its first
  /// step, braking brings the robot to rest (below rest_speed) before any pedestrian's forecast
  /// comes within contact_distance + brake_margin + brake_spread × lead time of its body; with
  /// no such control the robot brakes. false: no such check.
  bool brake_safe = true;
  double brake_margin = 0.0;  ///< [m], ≥ 0
  double brake_spread = 0.3;  ///< brake_margin grows by this per second of lead time [m/s], ≥ 0
  double rest_speed = 0.05;   ///< at rest below this speed [m/s] (the replay's moving_speed), > 0

  // Obstacle constraint.
  double obstacle_margin = 0.05;  ///< clearance kept from static obstacles [m], ≥ 0
  double obstacle_check = 0.1;    ///< exact FCL queries below this bound [m], > obstacle_margin

  // Velocity-tracking critic.
  /// Weight of step k's velocity error ∝ exp(−t_k / this) [s], > 0.
  double velocity_time_constant = 1.0;

  // Reachability critic.
  /// Per m·s of reachability-disc depth × time, ≥ 0. Chosen on the replay benchmark.
  double reach_weight = 1.5;

  // Smoothness critic.
  double smooth_weight = 0.1;  ///< per unit of control change, ≥ 0

  // Beyond-the-horizon critic (also in the fallback's total intrusion).
  /// Each pedestrian walks on at its last forecast velocity and the robot at its final one for
  /// this long after the horizon [s], ≥ 0 (0: off). Chosen on the replay benchmark.
  double extrapolation = 2.0;
  double extrapolation_weight = 0.5;  ///< per m·s of intrusion beyond the horizon, ≥ 0

  // Fallback ranker.
  /// Ranks controls by total intrusion [m·s] + this × the velocity cost [m/s], ≥ 0 (0:
  /// intrusion only). Chosen on the replay benchmark.
  double fallback_progress_weight = 0.3;
  /// Pedestrian-centre-to-body distance of physical contact [m], ≥ 0 (body radius 0.25 + 5 cm).
  double contact_distance = 0.3;
  /// First avoid contact within this [s], ≥ 0; when every control makes contact that soon, the
  /// robot stops instead. Chosen on the replay benchmark.
  double contact_horizon = 1.5;
};

void validate(const GvoParams& params);

/// What limits the chosen control.
enum class Binding { kNone = 0, kPedestrian = 1, kObstacle = 2 };

/// One planning problem. `forecast` holds, for each pedestrian, its predicted centre at steps
/// k = 1…K (K = round(horizon / dt)), row-major (num_pedestrians × K); pedestrians are indexed
/// 0…n−1 in the order of `hard` and `soft`.
struct GvoProblem {
  RobotState robot;
  Vec2 preferred_velocity;     ///< [m/s], world frame
  Control previous_control;    ///< for the smoothness term
  std::vector<Vec2> forecast;  ///< n × K predicted centres [m]
  std::vector<double> hard;    ///< per pedestrian: distance the body must keep [m] (cd_e or radius)
  std::vector<double> soft;    ///< per pedestrian: reachability distance rd_e [m] (0: no cost)
  std::vector<long> ids;       ///< optional, per pedestrian (reported as the binding one)
};

struct PlanResult {
  Control control;                   ///< the command for this cycle
  bool feasible = false;             ///< some sample kept every hard constraint
  bool braking = false;              ///< nothing was feasible: the fallback
  Binding binding = Binding::kNone;  ///< the constraint with the smallest margin on the plan
  long binding_id = -1;              ///< its pedestrian id (or index when ids are absent), −1
  /// Smallest (distance − required) on the plan [m]; empty: no pedestrian or obstacle in reach.
  std::optional<double> min_margin;
  /// Smallest pedestrian-centre-to-body distance on the plan [m]; empty: nobody in reach.
  std::optional<double> min_pedestrian_distance;
  /// Smallest obstacle clearance on the plan (a lower bound where ≥ obstacle_check) [m]; empty:
  /// no obstacle in reach.
  std::optional<double> min_obstacle_clearance;
  double cost = 0;
  std::size_t samples = 0;  ///< controls evaluated
  /// Of which found feasible. Once one is feasible, a sample is abandoned as soon as it violates
  /// a constraint or costs more than the best so far, so this counts the feasible samples that
  /// improved on the best when they were evaluated, not every feasible one.
  std::size_t feasible_samples = 0;
  std::vector<RobotState> trajectory;  ///< the chosen control's simulated states, k = 1…K
};

namespace gvo {
class Pipeline;  // the stages (cpp/src/gvo_stages.hpp)
}

class GvoPlanner {
 public:
  /// `robot` is shared (the Navigator and the benchmark keep theirs); `obstacles` is copied into
  /// an FCL world.
  GvoPlanner(std::shared_ptr<const RobotModel> robot, const GvoParams& params = {},
             const ObstacleMap& obstacles = {});
  ~GvoPlanner();
  GvoPlanner(GvoPlanner&&) noexcept;
  GvoPlanner& operator=(GvoPlanner&&) noexcept;

  const GvoParams& params() const;
  const RobotModel& robot() const;
  const CollisionWorld& world() const;
  /// Steps per forecast row: round(horizon / dt).
  std::size_t steps() const;

  /// Plans one cycle. Throws invalid_argument on a forecast of the wrong size, non-finite
  /// numbers, or negative distances; the message names the pedestrian and value.
  PlanResult plan(const GvoProblem& problem);

 private:
  std::unique_ptr<gvo::Pipeline> pipeline_;
};

}  // namespace emonav
