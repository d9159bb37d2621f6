// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Physical ranges of every input: finiteness is not enough (a tracker glitch of 1e160 m is
/// finite, and its square is not). Each entry point checks its inputs against these bounds
/// before it changes anything, and the message names the argument, its value and the range.
/// The bounds are generous for a robot among people (a city-sized map, a car's speed) and tight
/// enough that no product or square of accepted values overflows or loses all precision.

#include <cmath>

#include "emonav/error.hpp"
#include "emonav/vec2.hpp"

namespace emonav::limits {

inline constexpr double kMaxCoordinate = 1e6;  ///< |x|, |y| of any position given [m] (1000 km)
/// |x|, |y| of a position inside the models (ORCA's agents, the estimator's members): inputs
/// within kMaxCoordinate plus what the models add (noise, roll-outs at kMaxSpeed for
/// kMaxDuration) stay far inside it.
inline constexpr double kMaxModelCoordinate = 1e7;
inline constexpr double kMaxTime = 1e10;       ///< |t| of any time stamp [s] (Unix time fits)
inline constexpr double kMaxSpeed = 100.0;     ///< any speed or velocity component given [m/s]
inline constexpr double kMaxRadius = 100.0;    ///< any body or disc radius [m]
inline constexpr double kMaxDistance = 1e4;    ///< any distance parameter (neighbour range) [m]
inline constexpr double kMaxDuration = 600.0;  ///< any horizon, τ or period [s]
inline constexpr double kMinStep = 1e-3;       ///< the smallest simulation or planning step [s]
inline constexpr double kMaxSteps = 1e5;       ///< the most steps a horizon may take (horizon/dt)
inline constexpr int kMaxMembers = 10000;      ///< the largest ensemble (EnKF members)
inline constexpr int kMaxCount = 1000000;      ///< any other count parameter (samples, neighbours)

/// Throws invalid_argument "<what> must be in [lo, hi], got v" unless lo ≤ v ≤ hi (NaN fails).
inline void check_range(double v, double lo, double hi, const char* what) {
  EMONAV_CHECK(v >= lo && v <= hi, what << " must be in [" << lo << ", " << hi << "], got " << v);
}

/// True when both coordinates are finite and within ±kMaxCoordinate.
inline bool in_world(const Vec2& p) {
  return std::abs(p.x) <= kMaxCoordinate && std::abs(p.y) <= kMaxCoordinate;
}

/// True when both coordinates are finite and within ±kMaxModelCoordinate.
inline bool in_model(const Vec2& p) {
  return std::abs(p.x) <= kMaxModelCoordinate && std::abs(p.y) <= kMaxModelCoordinate;
}

/// True when both components are finite and within ±kMaxSpeed.
inline bool plausible_velocity(const Vec2& v) {
  return std::abs(v.x) <= kMaxSpeed && std::abs(v.y) <= kMaxSpeed;
}

/// Throws invalid_argument unless `time` is within ±kMaxTime.
inline void check_time(double time, const char* what) {
  EMONAV_CHECK(std::abs(time) <= kMaxTime,
               what << " must be finite and within +-" << kMaxTime << " s, got " << time);
}

/// Throws unless horizon ∈ (0, kMaxDuration], dt ∈ [kMinStep, horizon] (or any dt ≥ kMinStep when
/// dt > horizon is allowed) and horizon / dt ≤ kMaxSteps.
inline void check_horizon(double horizon, double dt, const char* horizon_name,
                          const char* dt_name) {
  EMONAV_CHECK(horizon > 0 && horizon <= kMaxDuration,
               horizon_name << " must be in (0, " << kMaxDuration << "] s, got " << horizon);
  EMONAV_CHECK(dt >= kMinStep && dt <= kMaxDuration,
               dt_name << " must be in [" << kMinStep << ", " << kMaxDuration << "] s, got " << dt);
  EMONAV_CHECK(horizon / dt <= kMaxSteps, horizon_name << " / " << dt_name
                                                       << " must be <= " << kMaxSteps
                                                       << " steps, got " << horizon << " / " << dt);
}

}  // namespace emonav::limits
