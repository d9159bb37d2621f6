// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// The proxemic GVO planner (after Wilkie, van den Berg, Manocha, "Generalized Velocity
/// Obstacles", IROS 2009; DESIGN.md "GVO planner", "Proxemics").
///
/// Each control cycle:
/// 1. Sample controls (RobotModel::sample_controls: dense within what the robot reaches in one
///    cycle, coarse over its whole command range), plus the control that tracks the preferred
///    velocity exactly.
/// 2. Forward-simulate each through the robot's own dynamics (so acceleration and steering limits
///    shape every trajectory) for `horizon` seconds at steps of `dt`: the control held for `hold`
///    seconds (1.5), then — with `resume` (default) — the control that tracks the preferred
///    velocity again, so that every sample is a manoeuvre that returns to the route (a sidestep,
///    a pause); without it the robot brakes after `hold` (hold ≥ horizon: held throughout, as in
///    the original GVO). Replay benchmark, against holding each control for the whole 3 s: 10 %
///    fewer comfort intrusions and 1–3 points less additional time (hold 1.0: fewer still on
///    eth but more moving collisions; 2.0: between); braking after a short hold measured worse —
///    a robot that plans to stop in a moving crowd is walked into.
/// 3. At every step k = 1…K: the distance from each pedestrian's predicted centre (step k of the
///    forecast) to the robot's body, and the clearance to the static obstacles (FCL, through
///    CollisionWorld). A control is infeasible when some step puts the body within a pedestrian's
///    hard distance (comfort cd_e, or the physical radius when proxemics are off) or within
///    `obstacle_margin` of an obstacle. A pedestrian already inside its hard distance now (its
///    position now taken as the forecast extrapolated one step back) only
///    constrains the robot not to come closer than it is (it walked up; the robot should get away,
///    not freeze because nothing is "feasible").
/// 4. Cost = weighted mean over the steps of |v_k − v_pref| (world-frame velocities; weights
///    ∝ exp(−t_k / velocity_time_constant): what the robot does soon matters most, and a steered
///    robot is not pushed to hold one arc for the whole horizon) + reach_weight ×
///    Σ depth inside reachability discs × dt + smooth_weight × |u − u_prev| (control change)
///    + extrapolation_weight × the intrusion beyond the horizon: each pedestrian walks on at its
///    last forecast velocity, the robot at its final one, for `extrapolation` seconds, and
///    ∫ Σ max(0, required − distance) dt there counts (an intrusion deferred is not avoided).
///    The feasible control of least cost wins.
/// 5. Nothing feasible: above all a control that keeps `contact_distance` from everyone for
///    `contact_horizon` seconds; among those, the least total intrusion — ∫ Σ max(0, required −
///    distance) dt over the horizon and every pedestrian, obstacle violations ×10 — plus
///    fallback_progress_weight × the velocity cost of step 4, preferring the slower of near ties.
///    A total, not the worst margin, and one that includes the intrusion beyond the horizon
///    (step 4): fleeing ahead of someone faster, or of a group too wide to go round in time,
///    keeps the worst margin large for a while and pushes the intrusion past the horizon, cycle
///    after cycle, until they catch up (and walk into the robot); stepping aside intrudes
///    briefly, or not at all, and is then clear (replay benchmark: see README, "GVO"). When
///    every control makes contact that soon, the robot stops (a stationary robot does the least
///    harm to someone who walks into it). The result says `braking`.
///
/// Static obstacles: a clearance known at one point bounds the clearance of every position near it
/// by the triangle inequality, so most steps need no query. Where that bound falls below
/// `obstacle_check`, a cheap 2-D point-to-wall bound for the body's bounding disc is taken
/// (CollisionWorld::lower_bound, the broad phase), and only where that too is below
/// `obstacle_check` does FCL compute the body's exact distance (the narrow phase; each FCL query
/// costs about 4 µs). So each reported clearance below `obstacle_check` is FCL's exact value.
/// For a disc body the 2-D bound is already the exact clearance, and FCL confirms it near
/// contact; for a box body (the car) FCL's box-to-wall distance is what decides.
/// Pedestrians whose forecast never comes within reach of anything the robot can do within the
/// horizon are skipped.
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

struct GvoParams {
  double horizon = 3.0;     ///< forward simulation [s], > 0
  double dt = 0.1;          ///< simulation step = the forecast's step [s], > 0
  double control_dt = 0.1;  ///< the control cycle (the one-cycle sampling window) [s], > 0
  /// Each control is held this long, then the robot resumes its preferred velocity (`resume`)
  /// or brakes, for the rest of the horizon [s], > 0 (≥ horizon: held throughout).
  double hold = 1.5;
  bool resume = true;  ///< after `hold`, track the preferred velocity (false: brake)
  int resolution = 8;  ///< control sampling density, ≥ 2
  double velocity_time_constant =
      1.0;  ///< weight of step k's velocity error ∝ exp(−t_k / this) [s], > 0
  /// Per m·s of reachability-disc depth × time, ≥ 0. Replay benchmark, 150 episodes of hotel /
  /// eth / zara01, proxemic's comfort intrusions and additional time: 1.0: 171 / 192 / 123,
  /// +31.4 / +22.0 / +28.8 %; 1.5: 153 / 172 / 114, +31.3 / +23.6 / +30.9 %; 2.0: 155 / 161 /
  /// 101, +31.9 / +25.9 / +33.8 %; 3.0: 147 / 144 / 76, +33.7 / +28.3 / +36.9 % (keeping further
  /// from everyone leaves fewer cycles with nothing feasible, for longer paths).
  double reach_weight = 1.5;
  double smooth_weight = 0.1;     ///< per unit of control change, ≥ 0
  double obstacle_margin = 0.05;  ///< clearance kept from static obstacles [m], ≥ 0
  /// The fallback ranks controls by total intrusion [m·s] + this × the velocity cost [m/s], ≥ 0
  /// (0: intrusion only). Replay benchmark (hotel, eth, zara01) against 0: 1.0 saves 6–8 points
  /// of additional time for 3–21 % more comfort intrusions, 0.3 saves 2–5 points for −4 to +12 %.
  double fallback_progress_weight = 0.3;
  /// Pedestrian-centre-to-body distance of physical contact [m], ≥ 0 (body radius 0.25 + 5 cm).
  double contact_distance = 0.3;
  /// The fallback first avoids contact within this [s], ≥ 0; when every control makes contact
  /// that soon, the robot stops instead. Replay benchmark, 150 episodes of hotel / eth / zara01,
  /// proxemic: 1.5 s against 1 s: collisions while moving within a second of braking 4 / 9 / 1 →
  /// 2 / 5 / 0, comfort intrusions 168 / 196 / 121 → 171 / 192 / 123, additional time +31.3 /
  /// +21.5 / +29.1 % → +31.4 / +22.7 / +29.1 % (2 s: 3 / 6 / 0 such collisions).
  double contact_horizon = 1.5;
  double obstacle_check = 0.1;  ///< exact FCL queries below this bound [m], > obstacle_margin
  /// Beyond the horizon [s], ≥ 0 (0: off): each pedestrian walks on at its last forecast
  /// velocity and the robot at its final one for this long, and the intrusion there (∫ Σ
  /// max(0, required − distance) dt) counts in the fallback's total and, × extrapolation_weight,
  /// in every plan's cost. Without it a robot ahead of a wider, faster group flees before them
  /// (the intrusion stays just beyond the horizon) instead of stepping aside. Only pedestrians
  /// that can come within reach during the horizon take part (the ones whose intrusion a plan
  /// can defer); also checking those that could reach the robot only afterwards cost 12 % more
  /// per plan and changed the replay benchmark by nothing beyond noise (150 episodes per scene:
  /// 473 comfort intrusions in all against 474).
  double extrapolation = 2.0;
  double extrapolation_weight = 0.5;  ///< per m·s of intrusion beyond the horizon, ≥ 0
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

class GvoPlanner {
 public:
  /// `robot` is shared (the Navigator and the benchmark keep theirs); `obstacles` is copied into
  /// an FCL world.
  GvoPlanner(std::shared_ptr<const RobotModel> robot, const GvoParams& params = {},
             const ObstacleMap& obstacles = {});
  ~GvoPlanner();
  GvoPlanner(GvoPlanner&&) noexcept;
  GvoPlanner& operator=(GvoPlanner&&) noexcept;

  const GvoParams& params() const { return params_; }
  const RobotModel& robot() const { return *robot_; }
  const CollisionWorld& world() const { return world_; }
  /// Steps per forecast row: round(horizon / dt).
  std::size_t steps() const { return steps_; }

  /// Plans one cycle. Throws invalid_argument on a forecast of the wrong size, non-finite
  /// numbers, or negative distances; the message names the pedestrian and value.
  PlanResult plan(const GvoProblem& problem);

 private:
  std::shared_ptr<const RobotModel> robot_;
  GvoParams params_;
  CollisionWorld world_;
  std::size_t steps_ = 0;
  std::size_t hold_steps_ = 0;
  std::vector<Control> samples_;
  std::vector<std::size_t> active_;
  std::vector<RobotState> states_;
  std::vector<double> weights_;
  std::vector<double> far_sq_;
  std::vector<double> required_;
  std::vector<Vec2> last_velocity_;  // beyond the horizon: each pedestrian's last velocity
  std::vector<Vec2> later_robot_;    // and the robot's positions there
  std::vector<ObstacleMap::Segment> local_walls_;
};

}  // namespace emonav
