// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// The Navigator's look beyond the local planner's horizon (DESIGN.md "Data flow", step 5b):
/// every `replan_period` it searches the predicted crowd over the next seconds (SpaceTimePlanner,
/// warm-started from its last path) and hands the GVO a preferred velocity that tracks that path:
/// towards where the path is `track_lead` seconds from now, at the speed that gets there then
/// (so a path that waits slows the robot, and one that detours steers it). The route's own
/// way (the problem's reference) is scored by the same search costs; the robot keeps to the route
/// unless the search's path costs less than it by more than `detour_margin` (a forecast 8 s out is
/// often wrong, and the local planner handles what is near).
///
/// Where the search found no way that keeps someone's comfort disc (its path comes closer to
/// them than their comfort distance), the GVO's hard distance for that pedestrian drops to what
/// the path keeps (`clearance`), never below the physical radius: the discs stay hard where a
/// way keeps them, and where none does the robot takes the search's least intrusive way
/// instead of braking in front of the crowd.
///
/// Stalls: when the robot's path length to the goal has shrunk by less than `stall_progress`
/// over the last `stall_time` seconds, it is stalled; for the next `recovery_time` seconds the
/// Navigator plans with comfort as a soft cost only (Navigator.hpp), so that the robot edges
/// forward through the least intrusive way instead of waiting for good.

#include <deque>
#include <map>
#include <utility>
#include <vector>

#include "emonav/spacetime.hpp"
#include "emonav/vec2.hpp"

namespace emonav {

struct LookAheadParams {
  SpaceTimeParams search;      ///< the space-time search
  double replan_period = 0.5;  ///< a new search at least this often [s], > 0
  double track_lead = 1.0;     ///< the preferred velocity aims this far along the path [s], > 0
  /// The search's path is followed when it costs less than the route's straight line by more
  /// than this [s of cost], ≥ 0 (0: whenever it is cheaper).
  double detour_margin = 2.0;
  double stall_time = 4.0;      ///< a stall: this long [s] (> 0) …
  double stall_progress = 0.5;  ///< … with less progress towards the goal than this [m], ≥ 0
  double recovery_time = 3.0;   ///< then comfort is a soft cost for this long [s], ≥ 0
};

/// Throws invalid_argument naming the first bad setting.
void validate(const LookAheadParams& params);

class LookAhead {
 public:
  LookAhead(const LookAheadParams& params, const ObstacleMap& obstacles);

  const LookAheadParams& params() const { return params_; }
  /// Layers of a search: the forecast it needs has this many steps of params.search.dt.
  std::size_t steps() const { return planner_.steps(); }
  /// Forgets the path and the progress history.
  void clear();

  /// Whether a new search is due at `time` (none yet, or replan_period since the last).
  bool due(double time) const;
  /// Searches at `time` (its warm start filled in here from the last path); `ids`: the
  /// pedestrians of the problem's rows; the problem's reference is the route's way (the search's
  /// path is followed when it costs less than it by more than detour_margin).
  void replan(double time, SpaceTimeProblem problem, const std::vector<long>& ids);
  /// Whether the last search's path is being followed (false: the route is).
  bool following() const { return following_; }
  /// The smallest distance from the body [m] that the last path keeps from pedestrian `id` over
  /// the search's horizon; +inf for someone not in the last search.
  double clearance(long id) const;
  /// The last search's path and when it started; empty before the first.
  const SpaceTimePath& path() const { return path_; }
  double path_time() const { return path_time_; }

  /// The preferred velocity at `time` from `robot`: the path's (towards where it is track_lead
  /// on, at most `max_speed`) when following it, else `route_velocity`.
  Vec2 preferred_velocity(double time, const Vec2& robot, double max_speed,
                          const Vec2& route_velocity) const;

  /// Records the path length to the goal at `time`; true while recovering from a stall.
  bool recovering(double time, double to_goal);

 private:
  LookAheadParams params_;
  SpaceTimePlanner planner_;
  SpaceTimePath path_;
  std::map<long, double> clearance_;
  double path_time_ = 0;
  bool has_path_ = false, following_ = false;
  std::deque<std::pair<double, double>> progress_;  // (time, path length to the goal)
  double recover_until_ = -1;
  bool has_recovery_ = false;
};

}  // namespace emonav
