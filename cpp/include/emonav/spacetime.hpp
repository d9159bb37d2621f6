// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// The look beyond the local planner's horizon (DESIGN.md "GVO planner"; docs/model/planner.md,
/// "The space-time search"): a search over a time-expanded lattice of the robot's positions,
/// planned against the predicted crowd over `horizon` seconds, whose path the GVO then tracks.
/// The robot is a disc moving at up to `max_speed` in any direction (the local planner owns the
/// dynamics).
///
/// - Layers every `dt` (the forecast's step); from a node the robot waits or moves along one of
///   `directions` headings at full or half speed. Nodes of a layer are merged by lattice cell of
///   `cell` metres (the least cost + time to go keeps the cell), and the `beam` of least cost +
///   the straight look's cost (below) goes on to the next layer: dynamic programming over the
///   layers, whose cost does not grow with how hard the crowd is to pass. A beam of one (the
///   greedy path) runs first and its cost prunes the full beam's.
/// - Cost of a step of dt, judged where the robot is at its end: dt × (1 + contact_weight ×
///   [some pedestrian's centre within contact_distance of the body] + comfort_weight × Σ depth
///   inside the comfort discs + reach_weight × Σ depth inside the reachability discs). Weights
///   of orders apart make it lexicographic: contact, then comfort depth × time, then
///   reachability, then time. The search reads the rate of the lattice cell, computed at the
///   cell's centre (contact with its distance grown by half the cell's diagonal, so that a cell
///   that looks contact-free is contact-free everywhere).
/// - Lead time: comfort and reachability costs t seconds ahead are weighed by
///   exp(−t / discount_time) (contact is not discounted).
/// - Uncertainty: a pedestrian's discs at lead time t grow by sigma_scale × σ(t) (the forecast's
///   spread), and their depth is scaled by (d / (d + sigma_scale·σ(t)))², the same intrusion
///   mass spread wider: cautious where the forecast is unsure, exact where it is sure.
/// - The end: a node within `goal_tolerance` of the goal has arrived (its cost is final); a node
///   on the last layer adds the static path length to the goal (`cost_to_go`, e.g. the
///   navigation grid's) ÷ max_speed and the intrusion of going straight on towards the goal at
///   top speed (for at most `extrapolation` seconds) while everyone stays where the forecast
///   ends, with its spread there: waiting in front of a crowd until the horizon ends, or
///   backing away from it, does not look cheaper than crossing it now. The cheapest end wins.
/// - Static obstacles: positions closer than `clearance` to an obstacle edge are never entered,
///   and a move never crosses an edge.
/// - Warm start: a previous path, re-timed to the new start, is scored first; its cost prunes
///   the search, and it is kept when nothing cheaper is found. The cheapest way within
///   `corridor` of a reference (the route's way) is searched too, for the caller to compare
///   with: whether leaving the route is worth it.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "emonav/obstacles.hpp"
#include "emonav/vec2.hpp"

namespace emonav {

struct SpaceTimeParams {
  double horizon = 8.0;           ///< how far the search looks [s], > 0
  double dt = 0.4;                ///< layer step = the forecast's step [s], > 0
  double cell = 0.2;              ///< nodes closer than this merge [m], > 0
  int directions = 16;            ///< headings of the moves, ≥ 4
  double contact_distance = 0.3;  ///< pedestrian-centre-to-body distance of contact [m], ≥ 0
  double contact_weight = 1000;   ///< per s of contact, ≥ 0
  double comfort_weight = 100;    ///< per m·s of depth inside a comfort disc, ≥ 0
  double reach_weight = 1;        ///< per m·s of depth inside a reachability disc, ≥ 0
  double sigma_scale = 1;         ///< discs grow by this × the forecast's σ(t), ≥ 0
  /// Comfort and reachability costs at lead time t are weighed by exp(−t / this) [s], > 0
  /// (inf: not at all): far-off conflicts of a forecast that is often wrong there count less,
  /// and the search is run again before they come; but a discount also makes crossing later
  /// look cheaper than crossing now, so none by default.
  double discount_time = std::numeric_limits<double>::infinity();
  double clearance = 0.35;      ///< kept from static obstacle edges [m], ≥ 0
  double extrapolation = 30.0;  ///< the straight look beyond the horizon [s], ≥ 0 (0: off)
  /// Nodes kept per layer, those of least cost + time to go, ≥ 1 (the lattice holds at most
  /// about π·(max_speed·horizon / cell)² per layer).
  std::size_t beam = 300;
  /// The problem's reference (the route's way) is scored as the cheapest way within this of it
  /// [m], > 0: the route with the local planner's small dodges.
  double corridor = 0.6;
};

/// Throws invalid_argument naming the first field out of range and quoting its value.
void validate(const SpaceTimeParams& params);

/// One search: where the robot is, where it goes, and the crowd's forecast at the layers.
struct SpaceTimeProblem {
  Vec2 start;                   ///< robot position now [m]
  Vec2 goal;                    ///< [m]
  double goal_tolerance = 0.3;  ///< arrived within this of the goal [m], > 0
  double max_speed = 0.83;      ///< [m/s], > 0
  double robot_radius = 0.3;    ///< distances are to the body: centre distance − this [m], ≥ 0
  /// n × K predicted centres, K = round(horizon / dt), row-major; pedestrian i's row is i.
  std::vector<Vec2> forecast;
  std::vector<double> sigma;    ///< same shape, 1-σ per axis [m], ≥ 0; empty: none
  std::vector<double> comfort;  ///< per pedestrian: comfort distance from the body [m], ≥ 0
  std::vector<double> reach;    ///< per pedestrian: reachability distance [m], ≥ 0 (0: none)
  /// Multiplies comfort_weight and reach_weight for this search (the Navigator's caution²), ≥ 0.
  double comfort_scale = 1;
  /// Path length from a point to the goal round static obstacles [m] (empty: straight line).
  std::function<double(const Vec2&)> cost_to_go;
  /// The previous search's path to warm-start from (times relative to its own start; empty:
  /// none) and how long ago that start was [s].
  std::vector<Vec2> warm_positions;
  double warm_age = 0;
  /// A way to compare with (e.g. the route's way every dt from the start): the cheapest path
  /// within `corridor` of it costs reference_cost. Empty: none.
  std::vector<Vec2> reference;
};

/// The path found: the robot's positions at the layers, from the start.
struct SpaceTimePath {
  double dt = 0;                ///< layer step [s]
  std::vector<Vec2> positions;  ///< positions[k] at k·dt after the start; [0] is the start
  bool reaches_goal = false;    ///< ends within the goal tolerance
  bool warm = false;            ///< the warm start was kept
  bool pruned = false;          ///< the beam dropped nodes on some layer
  double cost = 0;              ///< the objective, time to go beyond the end included
  double contact_s = 0;         ///< time in contact along it [s]
  double comfort_ms = 0;        ///< comfort-disc depth × time along it [m·s] (widened discs)
  double reach_ms = 0;          ///< reachability depth × time along it [m·s]
  std::size_t expansions = 0;   ///< nodes expanded
  /// The cost of the cheapest way within `corridor` of the problem's reference (+inf without a
  /// reference, or when no way stays in the corridor).
  double reference_cost = 0;

  /// Position `t` seconds after the start (linear between layers; the last beyond the end).
  Vec2 at(double t) const;
};

class SpaceTimePlanner {
 public:
  explicit SpaceTimePlanner(const SpaceTimeParams& params = {}, ObstacleMap obstacles = {});

  const SpaceTimeParams& params() const { return params_; }
  /// Layers after the start: round(horizon / dt).
  std::size_t steps() const { return steps_; }

  /// Searches. Throws invalid_argument on a forecast of the wrong size, non-finite numbers or
  /// negative distances, naming the pedestrian and value.
  SpaceTimePath plan(const SpaceTimeProblem& problem);

 private:
  struct Node {
    Vec2 p;
    double g = 0;
    std::int32_t parent = -1;
    std::int32_t layer = 0;
    double rest = 0;  // to_go() from p, kept for the merges and the beam
    long cell = -1;   // cell_of(p)
  };
  /// The crowd at one layer, bucketed for look-ups.
  struct Layer {
    Vec2 origin;
    double bucket = 1, inv_bucket = 1;  // inv: 1 / bucket, once per layer
    long nx = 0, ny = 0;
    std::vector<std::uint32_t> start;           // bucket b's entries: items[start[b] .. start[b+1])
    std::vector<std::uint32_t> items;           // pedestrian indices
    std::vector<double> comfort, reach, scale;  // per pedestrian: widened distances, depth scale
    std::vector<double> far_sq;  // per pedestrian: (largest distance + body + slack)², beyond: 0
    // The last layer only (the look beyond the horizon reads it most): sx × sy squares of
    // `square` m over the buckets, each with the pedestrians that can add to a rate in it
    // (list_near): square q's are square_items[square_start[q] .. square_start[q+1]).
    double square = 0, inv_square = 0;
    long sx = 0, sy = 0;
    std::vector<std::uint32_t> square_start, square_items;
  };

  struct Search {
    std::size_t expansions = 0;
    bool pruned = false;
  };
  void check(const SpaceTimeProblem& pb) const;
  /// The dynamic programme over the layers with `beam` nodes a layer, keeping only what costs
  /// less than `bound` (lowered to the cost found): the end node, or −1 when nothing beat it.
  std::int32_t layered(const SpaceTimeProblem& pb, std::size_t beam, double& bound, Search& stats);
  void prepare_layers(const SpaceTimeProblem& pb);
  void list_near(Layer& L, std::size_t k) const;
  /// Calls visit(i) for each pedestrian of the buckets round bucket (bx, by), in rate()'s order.
  template <class Visit>
  static void visit_bucket_items(const Layer& L, long bx, long by, Visit&& visit);
  /// Cost rate [1/s] at `p` on layer k ≥ 1, and its parts.
  double rate(const SpaceTimeProblem& pb, std::size_t k, const Vec2& p, double& contact,
              double& comfort, double& reach) const;
  /// The cost still to come from `p` on layer k by the straight look: time to go and the
  /// intrusion of going straight on towards the goal at top speed, up to `extrapolation`
  /// seconds past the horizon. On the last layer it is a terminal's remaining cost; before it,
  /// what ranks the beam (a node that has crossed the crowd is not dropped for one that has it
  /// still to cross).
  double look(const SpaceTimeProblem& pb, std::size_t k, const Vec2& p) const;
  /// The lattice round the start (every position reachable within the horizon) and the cost
  /// rate of each of its cells on each layer, from the cell's centre (what the search uses).
  void rasterize(const SpaceTimeProblem& pb);
  long cell_of(const Vec2& p) const;  // −1 outside the lattice
  /// The search's cost rate at `p` (in cell `c` = cell_of(p)) on layer k: its cell's, or rate()
  /// outside the lattice.
  double lattice_rate(const SpaceTimeProblem& pb, std::size_t k, const Vec2& p, long c) const;
  double to_go(const SpaceTimeProblem& pb, const Vec2& p) const;
  bool clear_of_walls(const Vec2& p, long c) const;  // c = cell_of(p)
  bool clear_in_cell(const Vec2& p, long c) const;   // the same, for c ≥ 0 not yet decided
  /// short_move: |b − a| is known to be below 2·clearance.
  bool move_ok(const Vec2& a, const Vec2& b, long cell_b, bool short_move = false) const;
  /// Scores the warm start; false when it is not a valid path from the start.
  /// The cost of the cheapest way within `corridor` of the problem's reference (+inf without
  /// one, or when none stays in it).
  double corridor_cost(const SpaceTimeProblem& pb, Search& stats);
  /// Scores `positions` (a path every dt, re-timed by `age` seconds and started at the
  /// problem's start) into `out`; false when it is not a valid path from the start (too fast,
  /// or too close to a wall).
  bool score(const SpaceTimeProblem& pb, const std::vector<Vec2>& positions, double age,
             SpaceTimePath& out) const;
  SpaceTimePath trace(const SpaceTimeProblem& pb, std::int32_t node, bool goal);

  SpaceTimeParams params_;
  ObstacleMap obstacles_;
  std::size_t steps_ = 0, extra_ = 0;  // layers within the horizon; the look's steps beyond it
  double inv_cell_ = 1;                // 1 / cell
  std::vector<Vec2> crowd_;            // n × steps_ centres, the forecast
  std::vector<Vec2> moves_;            // unit-less offsets per layer, at full speed and half
  std::vector<Layer> layers_;
  Vec2 origin_;    // the lattice's lower corner
  long side_ = 0;  // cells per side
  mutable std::vector<double>
      wall_distance_;  // per cell: its centre's obstacle distance, NaN: not yet
  // Per cell, what that distance says of all its points: kCellUnknown, kCellClear, kCellBlocked,
  // or kCellSplit (each point on its own).
  mutable std::vector<std::int8_t> wall_verdict_;
  std::vector<float> lattice_cost_;  // steps_ × side_² cost rates − 1 [1/s]
  std::vector<Node> nodes_;
  std::vector<unsigned char> corridor_;  // per lattice cell: allowed (empty: everywhere)
  std::vector<std::int32_t> holder_;     // per cell: its node on the layer built
  std::vector<std::pair<double, std::int32_t>> ranked_;  // the beam's ranking
};

}  // namespace emonav
