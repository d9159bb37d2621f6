// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// The planner interface of the replay benchmark, a registry of planning algorithms by name, and
/// a table of named presets — parameter sets of those algorithms — which is what the benchmark's
/// `--planners` takes. The algorithms: `straight` and `orca` (the two baselines) and `navigator`
/// (a Navigator, navigator.hpp, for the episode's robot model). The presets: `straight`, `orca`,
/// and the Navigator's `gvo` (physical radii only: the paper's baseline), `proxemic` (distances
/// from each pedestrian's emotion), `proxemic-neutral` (neutral distances for everyone: the
/// ablation that shows what emotion adds), `proxemic-cautious` (proxemic with
/// NavigatorParams::constant_velocity_hypothesis) and `proxemic-oracle` (proxemic planning with
/// the recorded future as its forecast: a diagnostic, the bound of what better prediction could
/// give; replay only).

#include <functional>
#include <memory>
#include <string>
#include <utility>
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

/// Where the `navigator` algorithm's forecast of the pedestrians comes from.
enum class Forecast {
  kPredicted,  ///< its own predictor, from the past and the present only (a real planner)
  kRecorded,   ///< the recorded future (past a track's end, its last velocity): replay only
};

/// Parameters of the registry's algorithms: the baselines' fields, and `navigator` and
/// `forecast` for the Navigator.
struct BaselineParams {
  double pedestrian_radius = 0.25;  ///< body radius assumed for pedestrians [m], > 0
  double brake_horizon = 1.5;  ///< straight: brake when contact is predicted within this [s], > 0
  double time_horizon = 2.0;   ///< orca: τ against pedestrians [s], > 0
  double obstacle_time_horizon = 1.0;  ///< orca: τ against obstacles [s], > 0
  double neighbor_dist = 6.0;          ///< orca: [m], > 0
  int max_neighbors = 10;              ///< orca: ≥ 1
  /// The Navigator's parameters (its GvoParams in `navigator.gvo`); the episode's control period
  /// becomes `gvo.control_dt`. The Navigator presets set `proxemics` and
  /// `constant_velocity_hypothesis` and keep the rest — to tune them on the benchmark.
  NavigatorParams navigator;
  Forecast forecast = Forecast::kPredicted;  ///< navigator: where its forecast comes from
};

void validate(const BaselineParams& params);

/// A named parameter set of a registered algorithm (what make_planner() and the benchmark's
/// `--planners` take, and the name the planner reports).
struct PlannerPreset {
  std::string name;       ///< e.g. "proxemic-neutral"
  std::string algorithm;  ///< the registered algorithm it runs, e.g. "navigator"
  /// Its parameter changes, NAME=VALUE, applied in order over the caller's BaselineParams:
  /// `navigator.proxemics` (emotion, neutral, off), `navigator.constant_velocity_hypothesis`
  /// (true, false), `navigator.look_ahead` (true, false), `navigator.gvo.FIELD` (any field of
  /// GvoParams' table, as set_param() reads it), `forecast` (predicted, recorded).
  std::vector<std::pair<std::string, std::string>> changes;
  std::string description;  ///< one line, for `emonav bench nav --help`
};

/// The registered algorithms: "navigator", "orca", "straight" and any added by
/// register_planner(), sorted.
std::vector<std::string> algorithm_names();
/// The presets, in the table's order (the built-in ones first, then any added by
/// register_preset()).
std::vector<PlannerPreset> planner_presets();
/// The presets' names, in the table's order.
std::vector<std::string> preset_names();
/// Every name make_planner() takes — the presets and the algorithms — sorted.
std::vector<std::string> planner_names();
/// `params` with the preset's changes applied; throws invalid_argument naming a change it cannot
/// apply.
BaselineParams apply_preset(const PlannerPreset& preset, BaselineParams params);
/// A new planner by name: a preset (its algorithm with its changes over `params`), else an
/// algorithm with `params` as given; it reports `name`. Throws invalid_argument listing the known
/// names.
std::unique_ptr<Planner> make_planner(const std::string& name, const BaselineParams& params = {});
/// Adds an algorithm to the registry (or replaces the one of that name). Throws invalid_argument
/// for the name of a preset of another algorithm.
void register_planner(const std::string& name,
                      std::function<std::unique_ptr<Planner>(const BaselineParams&)> factory);
/// Adds a preset to the table (or replaces the one of that name). Throws invalid_argument for an
/// unknown algorithm, a change apply_preset() cannot apply, or the name of another algorithm.
void register_preset(PlannerPreset preset);

}  // namespace emonav
