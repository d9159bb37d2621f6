// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// ORCA, Optimal Reciprocal Collision Avoidance (van den Berg, Guy, Lin, Manocha, "Reciprocal
/// n-body collision avoidance", ISRR 2011): emonav's pedestrian motion model. It is the transition
/// function of the EnKF and the engine of prediction.
///
/// Semantics follow RVO2 2.0 exactly (the reference the Python tests compare against): each agent
/// considers its `max_neighbors` nearest agents within `neighbor_dist` and the obstacle edges
/// within `obstacle_time_horizon · max_speed + radius`; builds one half-plane of admissible
/// velocities per neighbour (obstacles first); solves the 2-D linear program for the admissible
/// velocity closest to its preferred one inside the max-speed disc, and when the half-planes are
/// infeasible the 3-D program that minimises the largest violation of the agent half-planes
/// (obstacle half-planes stay hard). Computation is in double precision; RVO2 uses float.

#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

#include "emonav/kdtree.hpp"
#include "emonav/obstacles.hpp"
#include "emonav/vec2.hpp"

namespace emonav {

/// Per-agent ORCA parameters. Defaults describe a walking pedestrian.
struct AgentParams {
  double radius = 0.3;        ///< effective radius r [m], finite, > 0
  double time_horizon = 2.0;  ///< planning horizon τ against other agents [s], finite, > 0
  double obstacle_time_horizon =
      2.0;                     ///< planning horizon against static obstacles [s], finite, > 0
  double max_speed = 2.0;      ///< speed limit [m/s], finite, ≥ 0
  double neighbor_dist = 5.0;  ///< agents farther than this are ignored [m], finite, ≥ 0
  int max_neighbors = 10;      ///< at most this many nearest agents are considered, ≥ 0
};

/// Throws invalid_argument naming the first field outside its range and quoting its value.
void validate(const AgentParams& params);

/// One agent's kinematic state, world frame.
struct AgentState {
  Vec2 position;       ///< [m]
  Vec2 velocity;       ///< current velocity [m/s]
  Vec2 pref_velocity;  ///< preferred velocity, the one it would take alone [m/s]
};

/// Throws invalid_argument when a coordinate of the state is not finite.
void validate(const AgentState& state);

/// Another agent as the ORCA query sees it.
struct Neighbor {
  Vec2 position;  ///< [m]
  Vec2 velocity;  ///< [m/s]
  double radius;  ///< [m], > 0
};

/// Arithmetic of the ORCA computation. kDouble is emonav's; kFloat evaluates the same formulas in
/// single precision, in RVO2's order, and rounds positions to float after each step: RVO2's own
/// numbers, for comparisons with it and with results published from it.
enum class Precision { kDouble, kFloat };

/// A directed line bounding a half-plane of admissible velocities: those on its left.
struct OrcaLine {
  Vec2 point;      ///< a point on the line [m/s]
  Vec2 direction;  ///< unit direction
};

/// Outcome of one ORCA velocity query.
struct OrcaResult {
  Vec2 velocity;         ///< the collision-avoiding velocity [m/s], |v| ≤ max_speed
  bool feasible = true;  ///< every half-plane was satisfied (false: least violation, 3-D LP)
  std::size_t num_agent_lines = 0;     ///< half-planes from neighbouring agents
  std::size_t num_obstacle_lines = 0;  ///< half-planes from obstacle edges
};

/// ORCA velocity queries with reusable scratch buffers: construct once, query many times. One
/// solver must not be used by two threads at once; it holds no state between queries.
class OrcaSolver {
 public:
  explicit OrcaSolver(Precision precision = Precision::kDouble);
  OrcaSolver(const OrcaSolver& other);  // copies the precision, not the scratch buffers
  OrcaSolver& operator=(const OrcaSolver& other);
  OrcaSolver(OrcaSolver&&) noexcept;
  OrcaSolver& operator=(OrcaSolver&&) noexcept;
  ~OrcaSolver();

  Precision precision() const { return precision_; }

  /// The velocity `agent` takes among `neighbors` (held fixed: their positions, velocities and
  /// radii as given) and the static obstacles, for a step of `time_step` seconds. The same
  /// neighbour selection as a crowd step applies: the `params.max_neighbors` nearest of
  /// `neighbors` within `params.neighbor_dist`. Throws invalid_argument on invalid parameters, a
  /// non-finite state or neighbour, or time_step ≤ 0. `obstacles` may be null.
  OrcaResult velocity(const AgentState& agent, const AgentParams& params, const Neighbor* neighbors,
                      std::size_t num_neighbors, const ObstacleMap* obstacles, double time_step);
  OrcaResult velocity(const AgentState& agent, const AgentParams& params,
                      const std::vector<Neighbor>& neighbors, const ObstacleMap* obstacles,
                      double time_step) {
    return velocity(agent, params, neighbors.data(), neighbors.size(), obstacles, time_step);
  }

  /// The half-planes of the last query, obstacle lines first (for inspection and plots).
  std::vector<OrcaLine> lines() const;

  /// Core of the query, unchecked: `selected` are the agent's neighbours already selected and
  /// sorted by increasing distance, `obstacle_edges` the (distance², edge) pairs of
  /// ObstacleMap::query. Used by Crowd::step; most callers want velocity().
  OrcaResult solve(const AgentState& agent, const AgentParams& params, const Neighbor* selected,
                   std::size_t num_selected, const ObstacleMap* obstacles,
                   const std::vector<std::pair<double, std::size_t>>& obstacle_edges,
                   double time_step);

 private:
  struct Buffers;  // line buffers in both precisions (orca.cpp)
  Precision precision_;
  std::unique_ptr<Buffers> impl_;
  std::vector<std::pair<double, std::size_t>> nearest_;
  std::vector<std::pair<double, std::size_t>> obstacle_edges_;
  std::vector<Neighbor> selected_;
};

/// Crowd-wide parameters.
struct CrowdParams {
  double time_step = 0.1;                    ///< simulation step Δt [s], finite, > 0
  Precision precision = Precision::kDouble;  ///< arithmetic (kFloat: RVO2's numbers)
};

/// A crowd of ORCA agents among static obstacles, advanced in lock-step: every agent's new
/// velocity is computed from the same snapshot, then every position moves by v·Δt.
class Crowd {
 public:
  explicit Crowd(const CrowdParams& params = {}, ObstacleMap obstacles = {});

  /// Adds an agent and returns its index (indices are 0, 1, 2, … in order of addition).
  std::size_t add_agent(const AgentState& state, const AgentParams& params);
  /// Removes every agent.
  void clear();

  std::size_t size() const { return states_.size(); }
  double time() const { return time_; }
  const CrowdParams& params() const { return params_; }
  const ObstacleMap& obstacles() const { return obstacles_; }

  const AgentState& state(std::size_t i) const;
  const AgentParams& agent_params(std::size_t i) const;
  /// Outcome of agent i's query in the last step (default-constructed before the first step).
  const OrcaResult& result(std::size_t i) const;

  void set_state(std::size_t i, const AgentState& state);
  void set_agent_params(std::size_t i, const AgentParams& params);
  void set_position(std::size_t i, const Vec2& position);
  void set_velocity(std::size_t i, const Vec2& velocity);
  void set_pref_velocity(std::size_t i, const Vec2& pref_velocity);

  /// Advances every agent by one time step.
  void step();

  /// The ORCA query agent i would make from the current state (what step() computes for it),
  /// with its half-planes in `lines` (obstacle lines first). For inspection and plots.
  OrcaResult query(std::size_t i, std::vector<OrcaLine>& lines);

 private:
  void check_index(std::size_t i) const;
  void build_tree();
  OrcaResult solve_agent(std::size_t i);

  CrowdParams params_;
  ObstacleMap obstacles_;
  std::vector<AgentState> states_;
  std::vector<AgentParams> agent_params_;
  std::vector<OrcaResult> results_;
  std::vector<Vec2> new_velocities_;
  std::vector<Vec2> positions_;
  PointKdTree tree_;
  std::vector<Neighbor> neighbor_buffer_;
  std::vector<std::pair<double, std::size_t>> nearest_;
  std::vector<std::pair<double, std::size_t>> obstacle_edges_;
  OrcaSolver solver_;
  double time_ = 0.0;
};

}  // namespace emonav
