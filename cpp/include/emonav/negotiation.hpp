// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Negotiating a way through a crowd that leaves none (issue #18: "where none exists the planner
/// takes the least-intrusive way forward, moving slowly rather than stopping for good; detect a
/// stall and recover"). The Navigator's comfort discs are hard constraints; in a stream of people
/// that never leaves a gap (a goal in a busy crossing, a corridor of walkers) the planner keeps
/// them by waiting or circling for good. So the robot watches its progress along the route: once
/// its path length to the goal has not shrunk by `progress` for `after` seconds, the share of the
/// caution in force falls by 1/`ramp` per second — the comfort discs shrink towards the physical
/// radius until a way opens, the least intrusive first — and holds while the robot gets on. Only
/// in the final approach (within `within` of the goal): elsewhere a blocked way opens as the crowd
/// walks on, but a goal does not move. Contact and passive
/// safety stay as they are: only comfort is negotiated. Chosen on the five development scenes:
/// docs/experiments/gvo.md.

namespace emonav {

struct NegotiationParams {
  double after = 4.0;     ///< a stall: this long [s] (> 0) …
  double progress = 0.5;  ///< … without this much progress along the route [m] (> 0)
  double ramp = 2.0;      ///< then the caution falls by 1/ramp per second [s] (≥ 0; 0: never)
  double within = 3.0;    ///< only this close to the goal along the route [m] (> 0)
};

/// Throws invalid_argument naming the first bad setting.
void validate(const NegotiationParams& params);

class Negotiation {
 public:
  explicit Negotiation(const NegotiationParams& params);

  /// Forgets the progress and gives back the full caution (a new goal, or out of the final
  /// approach).
  void clear();
  /// Records the path length to the goal at `time` [s, m] and returns the share of the caution
  /// in force, in [0, 1]: it falls by 1/ramp per second while stalled (no `progress` metres of
  /// progress for more than `after` seconds) and holds while the robot makes progress; farther
  /// than `within` from the goal it is 1 and the progress is forgotten (clear()).
  double update(double time, double to_goal);

 private:
  NegotiationParams params_;
  bool has_reference_ = false;
  double reference_time_ = 0, reference_to_goal_ = 0, last_time_ = 0;
  double share_ = 1.0;
};

}  // namespace emonav
