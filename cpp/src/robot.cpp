// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/robot.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "emonav/error.hpp"

namespace emonav {

namespace {

constexpr double kPi = 3.14159265358979323846;

double clamp_abs(double x, double limit) { return std::clamp(x, -limit, limit); }

// Moves `from` towards `to` by at most `step`.
double approach(double from, double to, double step) { return from + clamp_abs(to - from, step); }

double wrap_angle(double a) { return std::remainder(a, 2 * kPi); }

Vec2 unit(double angle) { return {std::cos(angle), std::sin(angle)}; }

bool finite(const Control& c) { return std::isfinite(c.u1) && std::isfinite(c.u2); }

// `n` evenly spaced values in [lo, hi] (n ≥ 2), always including both ends.
void linspace(double lo, double hi, int n, std::vector<double>& out) {
  out.clear();
  for (int i = 0; i < n; ++i) out.push_back(lo + (hi - lo) * i / (n - 1));
}

// What the two steered models (unicycle, bicycle) share: a forward speed and a turn (yaw rate,
// steering angle), each approaching its command within a rate limit and capped.
struct Steering {
  double max_speed, max_reverse, max_accel;  // forward speed [m/s], its rate [m/s²]
  double turn_max, turn_rate;                // the turn's cap and its rate [per s]

  double next_speed(double v, double command, double dt) const {
    return std::clamp(approach(v, command, max_accel * dt), -max_reverse, max_speed);
  }
  double next_turn(double turn, double command, double dt) const {
    return clamp_abs(approach(turn, command, turn_rate * dt), turn_max);
  }
  bool within(double v0, double v1, double turn0, double turn1, double dt, double tol) const {
    return std::abs(v1 - v0) <= max_accel * dt + tol && v1 <= max_speed + tol &&
           v1 >= -max_reverse - tol && std::abs(turn1 - turn0) <= turn_rate * dt + tol &&
           std::abs(turn1) <= turn_max + tol;
  }
  // A 3 × 3 window of what one cycle reaches around the current (v, turn), and a grid over the
  // whole command range.
  void samples(double v, double turn, double dt, int resolution, std::vector<Control>& out) const {
    out.clear();
    for (int i = -1; i <= 1; ++i)
      for (int j = -1; j <= 1; ++j)
        out.push_back({std::clamp(v + i * max_accel * dt, -max_reverse, max_speed),
                       clamp_abs(turn + j * turn_rate * dt, turn_max)});
    std::vector<double> speeds, turns;
    linspace(0.0, max_speed, std::max(2, resolution / 2 + 1), speeds);  // stopping among them
    if (max_reverse > 0) speeds.push_back(-max_reverse);                // and backing up
    linspace(-turn_max, turn_max, 2 * (resolution / 2) + 1, turns);
    for (double sp : speeds)
      for (double t : turns) out.push_back({sp, t});
  }
};

// Signed distance from p to an axis-aligned box of half sizes (hx, hy) at the origin.
double box_sdf(const Vec2& p, double hx, double hy) {
  const double dx = std::abs(p.x) - hx, dy = std::abs(p.y) - hy;
  const double outside = std::hypot(std::max(dx, 0.0), std::max(dy, 0.0));
  return outside + std::min(std::max(dx, dy), 0.0);
}

class Holonomic final : public RobotModel {
 public:
  explicit Holonomic(const HolonomicLimits& l) : l_(l) { validate(l_); }
  std::string name() const override { return "holonomic"; }
  double max_speed() const override { return l_.max_speed; }
  double max_accel() const override { return l_.max_accel; }
  Footprint footprint() const override { return {false, l_.radius, 0, 0}; }
  double bounding_radius() const override { return l_.radius; }
  double distance_to_body(const RobotState& s, const Vec2& p) const override {
    return norm(p - s.position) - l_.radius;
  }
  RobotState step(const RobotState& s, const Control& c, double dt) const override {
    RobotState n = step_holonomic(s, finite(c) ? Vec2{c.u1, c.u2} : Vec2{}, l_, dt);
    n.heading = norm(n.velocity) > 1e-6 ? std::atan2(n.velocity.y, n.velocity.x) : s.heading;
    n.turn = 0;
    return n;
  }
  Control stop(const RobotState&) const override { return {0, 0}; }
  Control track(const RobotState&, const Vec2& d) const override {
    if (!is_finite(d)) return {0, 0};
    const double n = norm(d);
    const Vec2 v = n > l_.max_speed ? d * (l_.max_speed / n) : d;
    return {v.x, v.y};
  }
  void sample_controls(const RobotState& s, double dt, int resolution,
                       std::vector<Control>& out) const override {
    out.clear();
    const int headings = 2 * std::max(2, resolution);
    const double dv = l_.max_accel * dt;
    Vec2 v = s.velocity;
    if (norm(v) > l_.max_speed) v = v * (l_.max_speed / norm(v));
    out.push_back({v.x, v.y});
    for (double ring : {0.5, 1.0})
      for (int k = 0; k < headings / 2; ++k) {
        const Vec2 w = v + unit(2 * kPi * k / (headings / 2)) * (ring * dv);
        const double n = norm(w);
        const Vec2 c = n > l_.max_speed ? w * (l_.max_speed / n) : w;
        out.push_back({c.x, c.y});
      }
    out.push_back({0, 0});
    const int speeds = std::max(2, resolution / 2);
    for (int i = 1; i <= speeds; ++i)
      for (int k = 0; k < headings; ++k) {
        const Vec2 c = unit(2 * kPi * k / headings) * (l_.max_speed * i / speeds);
        out.push_back({c.x, c.y});
      }
  }
  bool respects_limits(const RobotState& a, const RobotState& b, double dt,
                       double tol) const override {
    return norm(b.velocity - a.velocity) <= l_.max_accel * dt + tol &&
           norm(b.velocity) <= l_.max_speed + tol;
  }

 private:
  HolonomicLimits l_;
};

class Unicycle final : public RobotModel {
 public:
  explicit Unicycle(const UnicycleLimits& l)
      : l_((validate(l), l)),
        steering_{l.max_speed, l.max_reverse, l.max_accel, l.max_yaw_rate, l.max_yaw_accel} {}
  std::string name() const override { return "unicycle"; }
  double max_speed() const override { return l_.max_speed; }
  double max_accel() const override { return l_.max_accel; }
  Footprint footprint() const override { return {false, l_.radius, 0, 0}; }
  double bounding_radius() const override { return l_.radius; }
  double distance_to_body(const RobotState& s, const Vec2& p) const override {
    return norm(p - s.position) - l_.radius;
  }
  static double forward(const RobotState& s) { return dot(s.velocity, unit(s.heading)); }
  RobotState step(const RobotState& s, const Control& c0, double dt) const override {
    const Control c = finite(c0) ? c0 : Control{0, 0};
    const double v0 = forward(s), w0 = s.turn;
    const double v1 = steering_.next_speed(v0, c.u1, dt);
    const double w1 = steering_.next_turn(w0, c.u2, dt);
    const double v = 0.5 * (v0 + v1), w = 0.5 * (w0 + w1);
    RobotState n;
    n.heading = wrap_angle(s.heading + w * dt);
    n.position = s.position + unit(s.heading + 0.5 * w * dt) * (v * dt);
    n.velocity = unit(n.heading) * v1;
    n.turn = w1;
    return n;
  }
  Control stop(const RobotState&) const override { return {0, 0}; }
  Control track(const RobotState& s, const Vec2& d) const override {
    if (!is_finite(d) || norm(d) < 1e-9) return {0, 0};
    const double e = wrap_angle(std::atan2(d.y, d.x) - s.heading);
    const double w = clamp_abs(2.0 * e, l_.max_yaw_rate);
    const double v = std::min(norm(d), l_.max_speed) * std::max(0.0, std::cos(e));
    return {v, w};
  }
  void sample_controls(const RobotState& s, double dt, int resolution,
                       std::vector<Control>& out) const override {
    steering_.samples(forward(s), s.turn, dt, std::max(2, resolution), out);
  }
  bool respects_limits(const RobotState& a, const RobotState& b, double dt,
                       double tol) const override {
    const double v0 = forward(a), v1 = forward(b);
    const bool along = norm(b.velocity - unit(b.heading) * v1) <= tol;
    return along && steering_.within(v0, v1, a.turn, b.turn, dt, tol);
  }

 private:
  UnicycleLimits l_;
  Steering steering_;
};

class Bicycle final : public RobotModel {
 public:
  explicit Bicycle(const BicycleLimits& l)
      : l_((validate(l), l)),
        steering_{l.max_speed, l.max_reverse, l.max_accel, l.max_steer, l.max_steer_rate} {}
  std::string name() const override { return "bicycle"; }
  double max_speed() const override { return l_.max_speed; }
  double max_accel() const override { return l_.max_accel; }
  Footprint footprint() const override { return {true, 0, l_.length, l_.width}; }
  double bounding_radius() const override { return 0.5 * std::hypot(l_.length, l_.width); }
  double distance_to_body(const RobotState& s, const Vec2& p) const override {
    const Vec2 d = p - s.position;
    const double c = std::cos(s.heading), sn = std::sin(s.heading);
    return box_sdf({c * d.x + sn * d.y, -sn * d.x + c * d.y}, 0.5 * l_.length, 0.5 * l_.width);
  }
  static double slip(double steer) { return std::atan(0.5 * std::tan(steer)); }
  static double forward(const RobotState& s) {
    return dot(s.velocity, unit(s.heading + slip(s.turn)));
  }
  RobotState step(const RobotState& s, const Control& c0, double dt) const override {
    const Control c = finite(c0) ? c0 : Control{0, 0};
    const double v0 = forward(s);
    const double v1 = steering_.next_speed(v0, c.u1, dt);
    const double d1 = steering_.next_turn(s.turn, c.u2, dt);
    const double v = 0.5 * (v0 + v1), d = 0.5 * (s.turn + d1);
    const double beta = slip(d);
    const double w = v * std::cos(beta) * std::tan(d) / l_.wheelbase;
    RobotState n;
    n.heading = wrap_angle(s.heading + w * dt);
    n.position = s.position + unit(s.heading + beta + 0.5 * w * dt) * (v * dt);
    n.turn = d1;
    n.velocity = unit(n.heading + slip(d1)) * v1;
    return n;
  }
  Control stop(const RobotState& s) const override { return {0, s.turn}; }
  Control track(const RobotState& s, const Vec2& d) const override {
    if (!is_finite(d) || norm(d) < 1e-9) return {0, s.turn};
    const double e = wrap_angle(std::atan2(d.y, d.x) - s.heading);
    const double steer = clamp_abs(e, l_.max_steer);
    // A car turns only while moving: keep some forward speed while the heading is far off.
    const double v = std::min(norm(d), l_.max_speed) * std::max(0.2, 0.5 * (1 + std::cos(e)));
    return {v, steer};
  }
  void sample_controls(const RobotState& s, double dt, int resolution,
                       std::vector<Control>& out) const override {
    steering_.samples(forward(s), s.turn, dt, std::max(2, resolution), out);
  }
  // At full lock δ the reference point moves along a circle of radius L / (cos β tan δ), its
  // velocity at heading + β, the centre a quarter turn from that.
  TurningCircles turning_circles(const RobotState& s) const override {
    const double beta = slip(l_.max_steer);
    const double r = l_.wheelbase / (std::cos(beta) * std::tan(l_.max_steer));
    return {s.position + unit(s.heading + beta + 0.5 * kPi) * r,
            s.position + unit(s.heading - beta - 0.5 * kPi) * r, r};
  }
  bool respects_limits(const RobotState& a, const RobotState& b, double dt,
                       double tol) const override {
    const double v0 = forward(a), v1 = forward(b);
    const bool along = norm(b.velocity - unit(b.heading + slip(b.turn)) * v1) <= tol;
    return along && steering_.within(v0, v1, a.turn, b.turn, dt, tol);
  }

 private:
  BicycleLimits l_;
  Steering steering_;
};

}  // namespace

void validate(const HolonomicLimits& l) {
  check_positive(l.radius, "robot radius");
  check_positive(l.max_speed, "robot max_speed");
  check_positive(l.max_accel, "robot max_accel");
}

void validate(const UnicycleLimits& l) {
  check_positive(l.radius, "robot radius");
  check_positive(l.max_speed, "robot max_speed");
  check_non_negative(l.max_reverse, "robot max_reverse");
  check_positive(l.max_accel, "robot max_accel");
  check_positive(l.max_yaw_rate, "robot max_yaw_rate");
  check_positive(l.max_yaw_accel, "robot max_yaw_accel");
}

void validate(const BicycleLimits& l) {
  check_positive(l.length, "robot length");
  check_positive(l.width, "robot width");
  check_positive(l.wheelbase, "robot wheelbase");
  check_positive(l.max_speed, "robot max_speed");
  check_non_negative(l.max_reverse, "robot max_reverse");
  check_positive(l.max_accel, "robot max_accel");
  EMONAV_CHECK(std::isfinite(l.max_steer) && l.max_steer > 0 && l.max_steer < 0.5 * kPi,
               "robot max_steer must be in (0, pi/2), got " << l.max_steer);
  check_positive(l.max_steer_rate, "robot max_steer_rate");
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
  RobotState out = s;
  out.position = s.position + (s.velocity + v) * (0.5 * dt);
  out.velocity = v;
  return out;
}

std::unique_ptr<RobotModel> make_holonomic(const HolonomicLimits& l) {
  return std::make_unique<Holonomic>(l);
}
std::unique_ptr<RobotModel> make_unicycle(const UnicycleLimits& l) {
  return std::make_unique<Unicycle>(l);
}
std::unique_ptr<RobotModel> make_bicycle(const BicycleLimits& l) {
  return std::make_unique<Bicycle>(l);
}

std::vector<std::string> robot_names() { return {"holonomic", "unicycle", "bicycle"}; }

std::unique_ptr<RobotModel> make_robot(const std::string& name) {
  if (name == "holonomic") return make_holonomic();
  if (name == "unicycle") return make_unicycle();
  if (name == "bicycle") return make_bicycle();
  EMONAV_CHECK(
      false, "unknown robot model '" << name << "': known models are holonomic, unicycle, bicycle");
  return nullptr;
}

}  // namespace emonav
