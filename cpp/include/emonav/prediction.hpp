// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Path prediction, GLMP-style (after Bera, Kim, Randhavane, Pratapa, Manocha, "GLMP: realtime
/// pedestrian path prediction using global and local movement patterns", ICRA 2016, and
/// DESIGN.md "Prediction"): every pedestrian is rolled forward together with ORCA, each with its
/// own (clamped) motion parameters P = (τ, r, s), and preferred velocities are steered by global
/// movement patterns that the predictor learns online from the tracks seen so far in the scene.
/// docs/model/prediction.md states the model and why; docs/experiments/prediction.md keeps the
/// benchmark's figures and the ablations that chose the defaults.
///
/// Local model (the roll-out), per step of length dt, in lock-step as Crowd::step:
/// - v_pref at the start: (1 − pref_blend) · velocity + pref_blend · pref_velocity (1: the
///   estimator's v_pref alone, 0: constant-velocity intent; default 0, chosen on the ETH/UCY
///   ablations, `emonav bench predict --ablations`).
/// - Each agent's ORCA query (OrcaSolver::solve, RVO2 semantics) sees its `max_neighbors` nearest
///   others within `neighbor_dist`, each counted by its centre plus `neighbor_radius` (as in the
///   EnKF), with time horizon τ against agents and obstacles, max speed `max_speed`. An agent with
///   nobody and no obstacle edge in range takes v_pref clipped to max_speed directly (what ORCA's
///   program returns without half-planes). The reactions are kept although they cost a little
///   ADE: the planner relies on people on a collision course being predicted to avoid each other.
/// - Groups: a neighbour already inside the agent's clearance whose velocity differs from its own
///   by less than `group_speed` is a companion (people walking side by side) and is left out of
///   the agent's query.
/// - Decisions every `orca_interval`: velocities (and the pattern steering) are recomputed every
///   max(1, round(orca_interval / dt)) steps and held in between, p ← p + v·dt every step.
/// - Nothing is allocated per step after the first call with as many agents.
///
/// Global patterns (learnt by observe(), used by predict()):
/// - A heading field over a square grid of `pattern_cell` metres. Each observed track is sampled
///   every time it has moved `pattern_sample_distance` since its last sample; the displacement's
///   unit heading is added to one of 8 direction bins (45° each) of the cell holding the
///   displacement's midpoint and of the 8 cells around it (spatial smoothing at insertion, so a
///   query is one look-up). Only displacements faster than `pattern_min_speed` count (standing
///   people carry no heading). Tracks absent from a frame end; their samples stay.
/// - Exit regions: when a track ends having travelled at least `exit_min_travel` from where it
///   entered, its last position joins the nearest exit region within `exit_radius` (its centre
///   becomes the running mean) or founds a new one (leader clustering, in the order tracks end;
///   tracks ending in the same frame in id order).
/// - In the roll-out, a moving agent (|v_pref| ≥ pattern_min_speed) looks up the cell of its
///   current position and, among the bin of its current preferred heading d and the two next to
///   it, the bin with the most samples whose mean heading m is within `pattern_max_turn` of d and
///   that holds ≥ `pattern_min_samples` samples (confidence). If one exists, d turns towards m:
///   d ← normalise((1 − w) d + w m), w = 1 − exp(−dt / pattern_time), so alignment is
///   independent of the step; the preferred speed is kept.
/// - With `use_exits`, where the field is silent (no qualifying bin), the goal is the exit region
///   ahead that most tracks used: among the regions with ≥ `exit_min_count` exits, farther than
///   2·exit_radius and within `exit_max_angle` of d, the one with the largest count · cos(angle);
///   d turns towards it the same way, m being the unit direction to its centre. No region
///   qualifies: d is unchanged.
/// - Only the past: predict() reads the field and the exits as observe() left them and never
///   changes them (it records its forecast for the adaptation, which changes no answer until a
///   later observe() scores it); frames must be observed in time order (a frame older than the last
///   is an error), so a caller that observes up to t₀ and predicts from t₀ uses nothing after t₀.
///
/// Spread (1-σ per axis of an isotropic Gaussian, in metres) of agent i's predicted position at
/// time t after the start: σ(t) = sqrt(σ₀² + ((spread_rate + spread_speed_rate · s) · t)²), with σ₀
/// the agent's position_sigma and s its initial preferred speed (a heading error of δ rad moves a
/// walker at s by s·δ·t). The defaults are a priori, not fitted (a fit did not transfer between
/// scenes, see docs/experiments/prediction.md).
///
/// Online adaptation (`adapt`, forecast_adapter.hpp): predict() also computes four simpler
/// forecasts beside the roll-out (the roll-out without ORCA's reactions, constant velocity at the
/// given velocity, constant velocity at the track's last observed step, standing still) and
/// outputs their blend
/// Σ w_j(t) p_j(t), with weights per lead time t solved from how well each predicted this scene's
/// recent past; σ(t) is multiplied by a scale tracked from the same past errors so that the 2σ
/// disc holds `coverage_target` of them (adaptive conformal inference). Forecasts are recorded at
/// most every `adapt_interval`, from the last observed frame's time; observe() scores them. Until a
/// lead-time bin has `adapt_min_samples` scored positions, the roll-out alone holds; until it has
/// any, the a priori σ.

#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "emonav/enkf.hpp"
#include "emonav/forecast_adapter.hpp"
#include "emonav/kdtree.hpp"
#include "emonav/obstacles.hpp"
#include "emonav/orca.hpp"
#include "emonav/vec2.hpp"

namespace emonav {

/// One pedestrian at the start of the prediction.
struct PredictionAgent {
  long id = 0;                ///< track id (unique among the agents of one call)
  Vec2 position;              ///< [m], world frame
  Vec2 velocity;              ///< current velocity [m/s]
  Vec2 pref_velocity;         ///< preferred velocity [m/s] (e.g. the EnKF's v_pref)
  double tau = 2.0;           ///< planning horizon τ [s] (clamped P from TEM bounds), finite, > 0
  double radius = 0.3;        ///< effective radius r [m], finite, > 0
  double position_sigma = 0;  ///< 1-σ position uncertainty now [m] (e.g. from the EnKF), ≥ 0
};

/// Parameters of the predictor; every field is checked by validate().
struct PredictionParams {
  double horizon = 4.8;  ///< how far ahead [s], finite, > 0
  double dt = 0.4;       ///< step [s], finite, > 0; steps = round(horizon / dt), at least 1
  /// Weight of pref_velocity against velocity in the initial v_pref, in [0, 1].
  double pref_blend = 0.0;
  // Fixed ORCA parameters of the roll-out.
  double max_speed = 3.0;      ///< [m/s], finite, > 0
  double neighbor_dist = 3.0;  ///< others farther than this are ignored [m], finite, ≥ 0
  int max_neighbors = 6;       ///< at most this many nearest others, ≥ 0
  /// Others already inside the agent's clearance (r + neighbor_radius) whose velocity differs
  /// from its own by less than this are walking with it (a group) and are ignored [m/s], ≥ 0
  /// (0: nobody is).
  double group_speed = 0.5;
  double orca_interval = 0.4;  ///< time between ORCA decisions [s], finite, ≥ 0 (0: every step)
  double neighbor_radius = 0.05;  ///< others count by centre plus this [m], finite, > 0
  // Global patterns.
  bool use_patterns = true;              ///< steer v_pref with the learnt heading field
  double pattern_cell = 1.0;             ///< grid cell side [m], finite, > 0
  double pattern_sample_distance = 0.5;  ///< track displacement per heading sample [m], > 0
  double pattern_min_speed = 0.3;        ///< slower displacements carry no heading [m/s], ≥ 0
  int pattern_min_samples = 5;           ///< samples in a bin before it steers anyone, ≥ 1
  double pattern_max_turn = 0.7854;  ///< largest angle between d and a bin's mean [rad], (0, π]
  double pattern_time = 2.0;         ///< time constant of turning into the field [s], > 0
  /// Steer towards exit regions where the field is silent. Off by default: no gain on the ETH/UCY
  /// protocol, see docs/experiments/prediction.md.
  bool use_exits = false;
  double exit_radius = 1.5;        ///< exit region radius [m], finite, > 0
  double exit_min_travel = 3.0;    ///< tracks that travelled less mark no exit [m], finite, ≥ 0
  int exit_min_count = 3;          ///< exits before a region is anyone's goal, ≥ 1
  double exit_max_angle = 0.5236;  ///< largest angle between d and a goal [rad], (0, π]
  // Spread.
  double spread_rate = 0.1;         ///< growth of σ per second of horizon [m/s], finite, ≥ 0
  double spread_speed_rate = 0.15;  ///< additional growth per m/s of preferred speed [1/s], ≥ 0
  // Online adaptation from the scene's own past (forecast_adapter.hpp).
  /// Blend the components and calibrate the spread online. Off by default: the Navigator's
  /// planner treats forecasts as exact and the blend's shrinkage of speeds cost its example a
  /// comfort intrusion (docs/experiments/prediction.md); the benchmark turns it on.
  bool adapt = false;
  double adapt_memory = 120.0;     ///< forgetting time constant of the error statistics [s], > 0
  int adapt_min_samples = 50;      ///< scored positions before a lead-time bin is used, ≥ 1
  double adapt_lead_bin = 0.4;     ///< width of the lead-time bins [s], finite, > 0
  double adapt_interval = 0.4;     ///< at most one forecast recorded per this long [s], ≥ 0
  double coverage_target = 0.865;  ///< fraction the calibrated 2σ disc should hold, in (0, 1)
  double calibration_rate = 0.05;  ///< log-scale step of σ per scored position, finite, > 0
  double agent_spread_max = 3.0;   ///< bound of a track's own spread factor, finite, ≥ 1
};

/// Throws invalid_argument naming the first field out of range and quoting its value.
void validate(const PredictionParams& params);

/// Predicted positions of every agent at t₀ + k·dt, k = 1 … steps, and their spread.
struct Prediction {
  double dt = 0;                ///< step [s]
  std::size_t steps = 0;        ///< number of predicted positions per agent
  std::vector<long> ids;        ///< same order as the input agents
  std::vector<Vec2> positions;  ///< ids.size() × steps, row-major [m]
  std::vector<double> sigma;    ///< same shape: 1-σ per axis of each predicted position [m]

  /// Agent `agent`'s position after step + 1 steps; step in [0, steps). Throws when out of range.
  const Vec2& position(std::size_t agent, std::size_t step) const;
};

/// The predictor of one scene: observe() every frame as it comes, predict() whenever needed.
/// predict() reuses internal buffers: one Predictor must not be used by two threads at once.
class Predictor {
 public:
  explicit Predictor(const PredictionParams& params = {}, ObstacleMap obstacles = {});

  const PredictionParams& params() const { return params_; }

  /// Learns the scene's global movement patterns online from one frame of tracks (past only).
  /// Throws invalid_argument, changing nothing, on a non-finite time or position, a duplicate id,
  /// or a time not after the previous frame's.
  void observe(double time, const std::vector<Observation>& frame);

  /// Rolls every agent forward together with ORCA over params.horizon at params.dt, steering
  /// preferred velocities with the global patterns. Throws invalid_argument on non-finite input,
  /// an out-of-range τ, r or position_sigma, or duplicate ids.
  Prediction predict(const std::vector<PredictionAgent>& agents);
  /// Same with an explicit horizon and step (the planner uses 0.1 s).
  Prediction predict(const std::vector<PredictionAgent>& agents, double horizon, double dt);

  /// Forgets the learnt patterns (and the tracks being sampled); the next observe() may have any
  /// time.
  void reset();

  /// Heading samples learnt so far (each counted once, not per smoothed cell).
  std::size_t pattern_samples() const { return samples_; }

  /// An exit region: centre [m] and the number of tracks that ended in it.
  struct ExitRegion {
    Vec2 center;
    std::size_t count = 0;
  };
  /// The exit regions learnt so far, in order of foundation.
  const std::vector<ExitRegion>& exit_regions() const { return exits_; }

  /// The online adaptation's state: blend weights and spread scale by lead time.
  const ForecastAdapter& adapter() const { return adapter_; }

  /// The goal direction from `position` for an agent heading along `heading`: true with the unit
  /// direction to the chosen exit region in `out` when one qualifies (see above).
  bool exit_direction(const Vec2& position, const Vec2& heading, Vec2& out) const;

  /// The learnt heading at `position` for an agent heading along `heading` (any non-zero
  /// vector): true with the bin's mean unit heading in `out` when a bin qualifies (see above).
  bool pattern_heading(const Vec2& position, const Vec2& heading, Vec2& out) const;

 private:
  struct Bin {
    Vec2 sum;  // sum of unit headings
    std::uint32_t count = 0;
  };
  struct Cell {
    Bin bins[8];
  };
  struct TrackSample {
    Vec2 first;   // where the track entered
    Vec2 anchor;  // position at the last sample
    double anchor_time = 0;
    Vec2 last;  // last observed position
    double last_time = 0;
    Vec2 prev;  // the position observed before the last (= last when none)
    double prev_time = 0;
  };
  static std::int64_t cell_key(std::int64_t cx, std::int64_t cy);
  void add_sample(const Vec2& midpoint, const Vec2& heading);
  void add_exit(const Vec2& position);
  void check_agents(const std::vector<PredictionAgent>& agents);
  void start_roll_out(const std::vector<PredictionAgent>& agents);
  void roll_out(std::size_t steps, double dt, bool interact, Vec2* out);
  void orca_velocities(bool interact, double decision_dt);
  Vec2 last_step_velocity(const PredictionAgent& a) const;
  void blend(const std::vector<PredictionAgent>& agents, Prediction& out);

  PredictionParams params_;
  ObstacleMap obstacles_;
  double cos_max_turn_;  // cos(pattern_max_turn), once
  std::unordered_map<std::int64_t, Cell> cells_;
  std::unordered_map<long, TrackSample> tracks_;
  std::vector<ExitRegion> exits_;
  std::size_t samples_ = 0;
  double last_time_ = 0;
  bool has_time_ = false;

  // Roll-out buffers, reused between calls.
  std::vector<AgentState> states_;
  std::vector<AgentParams> agent_params_;
  std::vector<double> pref_speed_;
  std::vector<Vec2> positions_;
  std::vector<Vec2> new_velocities_;
  PointKdTree tree_;
  std::vector<std::pair<double, std::size_t>> nearest_;
  std::vector<std::pair<double, std::size_t>> obstacle_edges_;
  std::vector<Neighbor> neighbors_;
  std::vector<long> sorted_ids_;
  std::vector<long> ended_;
  OrcaSolver solver_;
  ForecastAdapter adapter_;
  std::vector<Vec2> components_;     // kForecastComponents × agents × steps
  std::vector<double> sigma_prior_;  // agents × steps, before calibration
  std::vector<double> factors_;      // each agent's spread factor (forecast_adapter.hpp)
};

}  // namespace emonav
