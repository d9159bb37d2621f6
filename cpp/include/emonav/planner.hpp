// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// The planner interface of the replay benchmark, a registry by name, the two baselines
/// `straight` and `orca`, and the GVO planners, each a Navigator (navigator.hpp) for the episode's
/// robot model: `gvo` (physical radii only: the paper's baseline), `proxemic` (distances from each
/// pedestrian's emotion), `proxemic-neutral` (neutral distances for everyone: the ablation that
/// shows what emotion adds), `proxemic-cautious` (proxemic with
/// NavigatorParams::constant_velocity_hypothesis) and `proxemic-oracle` (proxemic planning with
/// the recorded future as its forecast: a diagnostic, the bound of what better prediction could
/// give; replay only).

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "emonav/navigator.hpp"
#include "emonav/obstacles.hpp"
#include "emonav/proxemics.hpp"
#include "emonav/robot.hpp"

namespace emonav {

class PedestrianTracks;  // replay.hpp

/// What a planner sees in one control cycle: only the past and the present (but `recording`).
struct PlannerInput {
  double time = 0;                          ///< [s]
  double dt = 0.1;                          ///< control period [s]
  RobotState robot;                         ///< current state
  HolonomicLimits limits;                   ///< the robot's limits
  Vec2 goal;                                ///< [m]
  std::vector<long> pedestrian_ids;         ///< pedestrians visible now
  std::vector<Vec2> pedestrian_positions;   ///< [m]
  std::vector<Vec2> pedestrian_velocities;  ///< observed over the last control period [m/s]
  const ObstacleMap* obstacles = nullptr;   ///< static map, may be null
  /// The robot model the episode runs (null: a holonomic disc of `limits`). The baselines plan
  /// for a disc of limits.radius and answer a velocity; the GVO planners plan for this model.
  std::shared_ptr<const RobotModel> model;
  /// The whole recording, the future included, when the pedestrians replay it (null with
  /// responding pedestrians): for the `proxemic-oracle` diagnostic only — no real planner has it.
  const PedestrianTracks* recording = nullptr;
};

/// A planner's answer.
struct PlannerOutput {
  PlannerOutput() = default;
  /// A commanded velocity: the robot model tracks it (the baselines answer this way).
  PlannerOutput(const Vec2& v, bool brake = false) : velocity(v), braking(brake) {}
  /// The model's own command, with the velocity it leads to.
  PlannerOutput(const Control& c, const Vec2& v, bool brake)
      : velocity(v), braking(brake), has_control(true), control(c) {}

  Vec2 velocity;             ///< commanded velocity [m/s] (used when has_control is false)
  bool braking = false;      ///< the planner chose to stop for safety
  bool has_control = false;  ///< `control` is the model's own command (else: track `velocity`)
  Control control;
};

class Planner {
 public:
  virtual ~Planner() = default;
  /// Forgets per-episode state.
  virtual void reset() {}
  /// The tracker's frames before the robot sets off (the past): planners that estimate use them.
  virtual void observe(double /*time*/, const std::vector<long>& /*ids*/,
                       const std::vector<Vec2>& /*positions*/) {}
  virtual PlannerOutput plan(const PlannerInput& input) = 0;
  virtual std::string name() const = 0;
};

/// Parameters of the registry's planners: the baselines' fields, and `navigator` for the GVO
/// planners.
struct BaselineParams {
  double pedestrian_radius = 0.25;  ///< body radius assumed for pedestrians [m], > 0
  double brake_horizon = 1.5;  ///< straight: brake when contact is predicted within this [s], > 0
  double time_horizon = 2.0;   ///< orca: τ against pedestrians [s], > 0
  double obstacle_time_horizon = 1.0;  ///< orca: τ against obstacles [s], > 0
  double neighbor_dist = 6.0;          ///< orca: [m], > 0
  int max_neighbors = 10;              ///< orca: ≥ 1
  /// The GVO planners' Navigator (its GvoParams in `navigator.gvo`): each planner sets
  /// `proxemics` and `constant_velocity_hypothesis` from its name, the episode's control period
  /// as `gvo.control_dt`, and keeps the rest — to tune the planners on the benchmark.
  NavigatorParams navigator;
};

void validate(const BaselineParams& params);

/// Names known to make_planner().
std::vector<std::string> planner_names();
/// A new planner by name ("gvo", "orca", "proxemic", "proxemic-cautious", "proxemic-neutral",
/// "proxemic-oracle", "straight"); throws invalid_argument listing the known names.
std::unique_ptr<Planner> make_planner(const std::string& name, const BaselineParams& params = {});
/// Adds a planner to the registry (the GVO planners register here).
void register_planner(const std::string& name,
                      std::function<std::unique_ptr<Planner>(const BaselineParams&)> factory);

}  // namespace emonav
