// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/robot.hpp"

#include <algorithm>
#include <cmath>

#include "emonav/error.hpp"

namespace emonav {

void validate(const HolonomicLimits& l) {
  EMONAV_CHECK(std::isfinite(l.radius) && l.radius > 0,
               "robot radius must be > 0, got " << l.radius);
  EMONAV_CHECK(std::isfinite(l.max_speed) && l.max_speed > 0,
               "robot max_speed must be > 0, got " << l.max_speed);
  EMONAV_CHECK(std::isfinite(l.max_accel) && l.max_accel > 0,
               "robot max_accel must be > 0, got " << l.max_accel);
}

RobotState step_holonomic(const RobotState& s, const Vec2& command, const HolonomicLimits& l,
                          double dt) {
  const Vec2 wanted = is_finite(command) ? command : Vec2{};
  Vec2 dv = wanted - s.velocity;
  const double max_dv = l.max_accel * dt;
  const double n = norm(dv);
  if (n > max_dv) dv = dv * (max_dv / n);
  Vec2 v = s.velocity + dv;
  const double speed = norm(v);
  if (speed > l.max_speed) v = v * (l.max_speed / speed);
  return {s.position + (s.velocity + v) * (0.5 * dt), v};
}

}  // namespace emonav
