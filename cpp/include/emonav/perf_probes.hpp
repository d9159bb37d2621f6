// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Timing probes of `emonav bench perf` and `emonav bench track`: each times a core loop in C++
/// (so that a caller's overhead, Python's included, does not count) on a problem it makes itself
/// or is given, and returns seconds per call. Throws invalid_argument on a count below 1.

#include <cstddef>
#include <optional>
#include <vector>

#include "emonav/camera.hpp"
#include "emonav/detection_types.hpp"
#include "emonav/enkf.hpp"
#include "emonav/gvo.hpp"
#include "emonav/obstacles.hpp"
#include "emonav/prediction.hpp"
#include "emonav/tracking.hpp"
#include "emonav/vec2.hpp"

namespace emonav::perf {

/// Mean seconds of one SpaceTimePlanner::plan (default parameters) over 10 random problems of
/// `pedestrians` walkers within 6 m (seed 5), each planned `repeats` (≥ 1) times.
double time_spacetime_plans(std::size_t pedestrians, const ObstacleMap& obstacles, int repeats);

/// Mean seconds of one GvoPlanner::plan (holonomic robot, `params`) over 20 random problems of
/// `pedestrians` walkers within 6 m (seed 5), each planned `repeats` (≥ 1) times.
double time_gvo_plans(std::size_t pedestrians, const ObstacleMap& obstacles, int repeats,
                      const GvoParams& params = {});

/// Mean seconds of one Navigator::step (holonomic robot, default parameters but `look_ahead`) with
/// `pedestrians` walkers crossing a 16 m box at 0.8–1.4 m/s (seed 9), over `steps` (≥ 1) steps
/// after 40 untimed ones that warm the estimator up.
double time_navigator_steps(std::size_t pedestrians, const ObstacleMap& obstacles, int steps,
                            bool look_ahead);

/// Seconds per Tracker::update over `frames` (at times 0, dt, 2 dt, …), the fastest of `repeats`
/// (≥ 1) runs of a fresh tracker; dt > 0.
double time_tracker(const TrackerParams& params, const std::optional<Homography>& homography,
                    const std::vector<std::vector<Detection>>& frames, double dt, int repeats);

/// Median seconds of one predictor.predict() of agents at `positions` with `velocities` (also
/// their preferred ones; τ 1.2 s, radius 0.4 m, position σ 0.05 m), over `repeats` (≥ 1) calls
/// after an untimed one.
double time_prediction(Predictor& predictor, const std::vector<Vec2>& positions,
                       const std::vector<Vec2>& velocities, double horizon, double dt, int repeats);

/// Mean seconds of one single-agent ORCA query as the EnKF makes it: each pedestrian among its
/// 2·max_neighbors nearest others as candidates, with the estimator's fixed ORCA parameters, over
/// `repeats` (≥ 1) passes.
double time_orca_queries(const std::vector<Vec2>& positions, const std::vector<Vec2>& velocities,
                         const EnkfParams& params, int repeats);

}  // namespace emonav::perf
