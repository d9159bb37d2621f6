// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Robot models. This release has the holonomic disc (Pepper's omnidirectional base); the
/// differential-drive and car-like models join with the GVO planner.

#include "emonav/vec2.hpp"

namespace emonav {

/// Limits of a holonomic disc robot. Defaults: Pepper-like.
struct HolonomicLimits {
  double radius = 0.3;      ///< body radius [m], > 0
  double max_speed = 0.83;  ///< [m/s] (the IROS paper's Pepper), > 0
  double max_accel = 1.0;   ///< [m/s²], > 0
};

/// Throws invalid_argument naming the first bad field and quoting its value.
void validate(const HolonomicLimits& limits);

struct RobotState {
  Vec2 position;  ///< [m], world frame
  Vec2 velocity;  ///< [m/s]
};

/// One control period of the holonomic disc: the velocity moves towards the commanded one by at
/// most max_accel·dt, is capped at max_speed, and the position integrates it (trapezoid). A
/// non-finite command is treated as "stop" (the robot must never act on NaN).
RobotState step_holonomic(const RobotState& state, const Vec2& command,
                          const HolonomicLimits& limits, double dt);

}  // namespace emonav
