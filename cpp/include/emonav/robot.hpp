// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Robot models behind one interface (DESIGN.md, "GVO planner"): the holonomic disc (Pepper's
/// omnidirectional base), differential drive (unicycle) and car-like (kinematic bicycle). Each has
/// its limits, integrates one control period, samples the controls the GVO planner considers,
/// and measures distances to its body.
///
/// A `Control` is two numbers whose meaning depends on the model:
/// - holonomic: the commanded world-frame velocity (vx, vy) [m/s];
/// - unicycle: forward speed v [m/s] and yaw rate ω [rad/s];
/// - bicycle: forward speed v [m/s] and steering angle δ [rad].
/// The command is a target: the robot moves towards it within its acceleration (and steering
/// rate) limits, so one control period never exceeds what the robot can do. A non-finite command
/// is treated as "stop": a robot never acts on NaN.

#include <memory>
#include <string>
#include <vector>

#include "emonav/vec2.hpp"

namespace emonav {

/// Limits of a holonomic disc robot. Defaults: Pepper-like.
struct HolonomicLimits {
  double radius = 0.3;      ///< body radius [m], > 0
  double max_speed = 0.83;  ///< [m/s] (the IROS paper's Pepper), > 0
  double max_accel = 1.0;   ///< [m/s²], > 0
};

/// Limits of a differential-drive (unicycle) robot with a disc body.
struct UnicycleLimits {
  double radius = 0.3;      ///< body radius [m], > 0
  double max_speed = 0.83;  ///< forward [m/s], > 0
  /// Backward speed allowed [m/s], ≥ 0 (0: never backs up). Backing out is how a robot that
  /// cannot turn on the spot without sweeping its body gets out of a closing gap (0.3 chosen on
  /// the replay benchmark, see docs/experiments/gvo.md).
  double max_reverse = 0.3;
  double max_accel = 1.0;      ///< linear [m/s²], > 0
  double max_yaw_rate = 1.5;   ///< [rad/s], > 0
  double max_yaw_accel = 3.0;  ///< [rad/s²], > 0
};

/// Limits of a car-like robot: a kinematic bicycle referenced at the centre of a rectangular body
/// (rear and front axles at ∓wheelbase/2), so that its heading changes at
/// ω = v·cos β·tan δ / wheelbase with slip angle β = atan(tan δ / 2).
struct BicycleLimits {
  double length = 0.8;          ///< body length [m], > 0
  double width = 0.5;           ///< body width [m], > 0
  double wheelbase = 0.5;       ///< [m], > 0
  double max_speed = 0.83;      ///< forward [m/s], > 0
  double max_reverse = 0.3;     ///< backward speed allowed [m/s], ≥ 0 (see UnicycleLimits)
  double max_accel = 1.0;       ///< [m/s²], > 0
  double max_steer = 0.6;       ///< steering angle |δ| [rad], in (0, π/2)
  double max_steer_rate = 1.5;  ///< [rad/s], > 0
};

/// Each throws invalid_argument naming the first bad field and quoting its value.
void validate(const HolonomicLimits& limits);
void validate(const UnicycleLimits& limits);
void validate(const BicycleLimits& limits);

/// The robot's state. `velocity` is world-frame for every model; `heading` and `turn` are the
/// unicycle's heading and yaw rate, the bicycle's heading and steering angle; the holonomic disc
/// keeps heading along its motion (turn 0).
struct RobotState {
  Vec2 position;       ///< reference point: the body's centre [m], world frame
  Vec2 velocity;       ///< [m/s], world frame
  double heading = 0;  ///< [rad]
  double turn = 0;     ///< unicycle: yaw rate ω [rad/s]; bicycle: steering angle δ [rad]
};

/// See the file comment for what the two numbers mean for each model.
struct Control {
  double u1 = 0;
  double u2 = 0;
};

/// The body as the collision queries see it: a disc of `radius`, or a `length` × `width`
/// rectangle centred on the position and aligned with the heading.
struct Footprint {
  bool is_box = false;
  double radius = 0;  ///< disc radius [m]
  double length = 0;  ///< box along the heading [m]
  double width = 0;   ///< box across [m]
};

/// Where a steered robot's tightest turns go (RobotModel::turning_circles).
struct TurningCircles {
  Vec2 left;          ///< centre of the tightest left turn [m]
  Vec2 right;         ///< centre of the tightest right turn [m]
  double radius = 0;  ///< their radius, at the robot's reference point [m]; 0: turns on the spot
};

/// One interface for every robot model.
class RobotModel {
 public:
  virtual ~RobotModel() = default;
  /// "holonomic", "unicycle", "bicycle".
  virtual std::string name() const = 0;
  virtual double max_speed() const = 0;
  /// Largest acceleration the model can produce [m/s²].
  virtual double max_accel() const = 0;
  virtual Footprint footprint() const = 0;
  /// Radius of the smallest disc about the position that contains the body [m].
  virtual double bounding_radius() const = 0;
  /// Signed distance from `point` to the body at state `s`: to its nearest point outside,
  /// minus the depth inside [m].
  virtual double distance_to_body(const RobotState& s, const Vec2& point) const = 0;
  /// One control period of `dt` seconds (> 0) under `control` (non-finite: stop).
  virtual RobotState step(const RobotState& s, const Control& control, double dt) const = 0;
  /// The control that stops the robot as fast as it can.
  virtual Control stop(const RobotState& s) const = 0;
  /// The control that best tracks a desired world-frame velocity (the preferred control).
  virtual Control track(const RobotState& s, const Vec2& desired_velocity) const = 0;
  /// Candidate controls for one planning cycle of `dt`: dense where the robot can get within the
  /// cycle, coarse over the rest of the command range (so that a slow turn or a stop ahead is
  /// also considered); `resolution` ≥ 2 scales the number of samples. `out` is cleared first.
  virtual void sample_controls(const RobotState& s, double dt, int resolution,
                               std::vector<Control>& out) const = 0;
  /// Whether going from `before` to `after` in `dt` respects every limit (tolerance `tol`).
  virtual bool respects_limits(const RobotState& before, const RobotState& after, double dt,
                               double tol = 1e-9) const = 0;
  /// The tightest left and right turns from `s`: their centres and radius [m]. Radius 0 (both
  /// centres at the position) for a model that turns on the spot (holonomic, unicycle).
  virtual TurningCircles turning_circles(const RobotState& s) const {
    return {s.position, s.position, 0.0};
  }
};

/// The models. Each validates its limits at construction.
std::unique_ptr<RobotModel> make_holonomic(const HolonomicLimits& limits = {});
std::unique_ptr<RobotModel> make_unicycle(const UnicycleLimits& limits = {});
std::unique_ptr<RobotModel> make_bicycle(const BicycleLimits& limits = {});
/// By name ("holonomic", "unicycle", "bicycle") with default limits; throws invalid_argument
/// listing the known names.
std::unique_ptr<RobotModel> make_robot(const std::string& name);
std::vector<std::string> robot_names();

/// One control period of the holonomic disc: the velocity moves towards the commanded one by at
/// most max_accel·dt, is capped at max_speed, and the position integrates it (trapezoid). A
/// non-finite command is treated as "stop" (the robot must never act on NaN).
RobotState step_holonomic(const RobotState& state, const Vec2& command,
                          const HolonomicLimits& limits, double dt);

}  // namespace emonav
