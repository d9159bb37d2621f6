// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// A rejected Navigator::step changes nothing: two navigators driven with the same good calls, one
// of them also given every kind of bad call (bad faces, a bad forecast, a bad frame, a bad robot
// state, a time not after the last) before each good one — at estimation (feed) times too —
// must answer every good call bit for bit alike.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "emonav/navigator.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

using testing::error_of;

// Three people: one walking towards the robot's way, one crossing it, one standing.
std::vector<Observation> frame_at(double t) {
  return {{11, {6.0 - 0.9 * t, 0.4 + 0.05 * t}},
          {12, {3.0 + 0.1 * t, -3.0 + 1.1 * t}},
          {13, {5.0, 1.5}}};
}

// The same people a little off: what a buggy navigator would have fed its estimator.
std::vector<Observation> shifted(std::vector<Observation> tracks) {
  for (Observation& o : tracks) o.position = o.position + Vec2{0.7, -0.4};
  return tracks;
}

// A valid forecast of `tracks` for `nav`: constant velocity of the first two, in reverse order.
Prediction forecast_of(const Navigator& nav, const std::vector<Observation>& tracks) {
  Prediction f;
  f.dt = nav.params().gvo.dt;
  f.steps = nav.forecast_steps();
  for (auto it = tracks.rbegin(); it != tracks.rend(); ++it) {
    f.ids.push_back(it->id);
    for (std::size_t k = 1; k <= f.steps; ++k)
      f.positions.push_back(it->position + Vec2{-0.5, 0.3} * (f.dt * static_cast<double>(k)));
  }
  return f;
}

// Equality of doubles bit for bit (== would also accept −0 for +0).
bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same(const Vec2& a, const Vec2& b) { return same(a.x, b.x) && same(a.y, b.y); }

// Every field of a command, compared bit for bit; the first difference is named.
std::string difference(const NavigatorCommand& a, const NavigatorCommand& b) {
  if (!same(a.control.u1, b.control.u1) || !same(a.control.u2, b.control.u2)) return "control";
  if (!same(a.velocity, b.velocity)) return "velocity";
  if (!same(a.preferred_velocity, b.preferred_velocity)) return "preferred_velocity";
  if (a.feasible != b.feasible || a.braking != b.braking || a.at_goal != b.at_goal ||
      a.goal_blocked != b.goal_blocked || a.recovering != b.recovering ||
      a.following != b.following)
    return "flags";
  if (!same(a.plan.cost, b.plan.cost) || a.plan.samples != b.plan.samples ||
      a.plan.feasible_samples != b.plan.feasible_samples || a.plan.binding != b.plan.binding ||
      a.plan.binding_id != b.plan.binding_id ||
      a.plan.min_margin.value_or(-1) != b.plan.min_margin.value_or(-1) ||
      a.plan.min_pedestrian_distance.value_or(-1) != b.plan.min_pedestrian_distance.value_or(-1))
    return "plan";
  if (a.plan.trajectory.size() != b.plan.trajectory.size()) return "plan.trajectory size";
  for (std::size_t k = 0; k < a.plan.trajectory.size(); ++k)
    if (!same(a.plan.trajectory[k].position, b.plan.trajectory[k].position) ||
        !same(a.plan.trajectory[k].heading, b.plan.trajectory[k].heading))
      return "plan.trajectory[" + std::to_string(k) + "]";
  if (a.path.positions.size() != b.path.positions.size() || !same(a.path_time, b.path_time))
    return "path";
  for (std::size_t k = 0; k < a.path.positions.size(); ++k)
    if (!same(a.path.positions[k], b.path.positions[k])) return "path[" + std::to_string(k) + "]";
  if (a.pedestrians.size() != b.pedestrians.size()) return "pedestrians size";
  for (std::size_t i = 0; i < a.pedestrians.size(); ++i) {
    const PedestrianState &p = a.pedestrians[i], &q = b.pedestrians[i];
    const std::string who = "pedestrian " + std::to_string(p.id) + ": ";
    if (p.id != q.id || !same(p.position, q.position)) return who + "position";
    if (!same(p.velocity, q.velocity)) return who + "velocity";
    for (int c = 0; c < 3; ++c)
      if (!same(p.e[c], q.e[c])) return who + "emotion";
    if (p.label != q.label || p.converged != q.converged || p.face != q.face) return who + "label";
    if (!same(p.alpha, q.alpha) || !same(p.tau, q.tau) || !same(p.radius, q.radius) ||
        !same(p.speed, q.speed))
      return who + "motion parameters";
    if (!same(p.hard, q.hard) || !same(p.soft, q.soft)) return who + "distances";
  }
  if (a.prediction.ids != b.prediction.ids ||
      a.prediction.positions.size() != b.prediction.positions.size() ||
      a.prediction.sigma.size() != b.prediction.sigma.size())
    return "prediction shape";
  for (std::size_t k = 0; k < a.prediction.positions.size(); ++k)
    if (!same(a.prediction.positions[k], b.prediction.positions[k]))
      return "prediction.positions[" + std::to_string(k) + "]";
  for (std::size_t k = 0; k < a.prediction.sigma.size(); ++k)
    if (!same(a.prediction.sigma[k], b.prediction.sigma[k]))
      return "prediction.sigma[" + std::to_string(k) + "]";
  return "";
}

// Every kind of call step() must refuse at time `t` (the last good call was at `last`), each
// with other people's positions than the good call's.
std::vector<std::function<void(Navigator&)>> bad_calls(double t, double last,
                                                       const RobotState& robot) {
  const std::vector<Observation> off = shifted(frame_at(t));
  std::vector<std::function<void(Navigator&)>> calls;
  auto with_faces = [&](std::vector<FaceEmotion> faces) {
    calls.push_back([=](Navigator& n) { n.step(t, off, faces, robot); });
  };
  with_faces({{99, {0.1, 0.1, 0.8}}});                         // a face of nobody in the frame
  with_faces({{12, {0.1, 0.1, 0.8}}, {11, {0.0, 1.5, 0.0}}});  // E_f outside [0, 1]
  with_faces({{13, {NAN, 0.2, 0.2}}});                         // E_f not finite
  with_faces({{11, {-0.1, 0.5, 0.5}}});                        // E_f negative
  std::vector<Observation> twice = off;
  twice.push_back({12, {1.0, 1.0}});
  calls.push_back([=](Navigator& n) { n.step(t, twice, {}, robot); });  // a duplicate track
  std::vector<Observation> nan = off;
  nan.push_back({14, {2.0, NAN}});
  calls.push_back([=](Navigator& n) { n.step(t, nan, {{11, {1, 0, 0}}}, robot); });
  std::vector<Observation> inf = off;
  inf.insert(inf.begin(), {15, {INFINITY, 0.0}});
  calls.push_back([=](Navigator& n) { n.step(t, inf, {}, robot); });
  RobotState lost = robot;
  lost.velocity.y = NAN;
  calls.push_back([=](Navigator& n) { n.step(t, off, {}, lost); });  // a bad robot state
  calls.push_back([=](Navigator& n) { n.step(last, off, {}, robot); });
  calls.push_back([=](Navigator& n) { n.step(NAN, off, {}, robot); });
  // Bad forecasts: wrong dt, wrong steps, a missing row, a non-finite position.
  calls.push_back([=](Navigator& n) {
    Prediction f = forecast_of(n, off);
    f.dt *= 2;
    n.step(t, off, {{11, {0.9, 0.05, 0.05}}}, robot, &f);
  });
  calls.push_back([=](Navigator& n) {
    Prediction f = forecast_of(n, off);
    f.steps -= 1;
    f.positions.resize(f.ids.size() * f.steps);
    n.step(t, off, {}, robot, &f);
  });
  calls.push_back([=](Navigator& n) {
    Prediction f = forecast_of(n, off);
    f.ids.back() = 77;
    n.step(t, off, {}, robot, &f);
  });
  calls.push_back([=](Navigator& n) {
    Prediction f = forecast_of(n, off);
    f.positions[f.positions.size() / 2].x = INFINITY;
    n.step(t, off, {}, robot, &f);
  });
  return calls;
}

void drive_twins(const NavigatorParams& params) {
  std::shared_ptr<const RobotModel> robot(make_holonomic());
  Navigator clean(robot, params), hit(robot, params);
  clean.set_goal({8, 0.3});
  hit.set_goal({8, 0.3});
  RobotState s;
  const double dt = 0.1;  // four control cycles per estimation period (0.4 s)
  int refused = 0;
  for (int k = 0; k < 36; ++k) {
    const double t = dt * k;
    if (k > 0) {
      for (const auto& call : bad_calls(t, dt * (k - 1), s)) {
        const std::string e = error_of([&] { call(hit); });
        ASSERT_NE(e, "<no error>") << "a bad call was accepted at t = " << t;
        ++refused;
      }
    }
    const std::vector<Observation> tracks = frame_at(t);
    // A face now and then, and on every third cycle a forecast of the caller's own.
    std::vector<FaceEmotion> faces;
    if (k % 5 == 2) faces.push_back({12, {0.8, 0.1, 0.1}});
    NavigatorCommand a, b;
    if (k % 3 == 1) {
      const Prediction f = forecast_of(clean, tracks);
      a = clean.step(t, tracks, faces, s, &f);
      b = hit.step(t, tracks, faces, s, &f);
    } else {
      a = clean.step(t, tracks, faces, s);
      b = hit.step(t, tracks, faces, s);
    }
    ASSERT_EQ(difference(a, b), "") << "at t = " << t << " (cycle " << k << ")";
    s = robot->step(s, a.control, dt);
  }
  EXPECT_GT(norm(s.position), 1.0) << "the robot went somewhere";
  EXPECT_EQ(refused, 35 * 14);
}

TEST(NavigatorTwin, RejectedCallsLeaveEveryLaterCommandBitIdentical) {
  drive_twins(NavigatorParams{});
}

TEST(NavigatorTwin, RejectedCallsChangeNothingWithLookAheadAndCautiousPlanning) {
  NavigatorParams p;
  p.look_ahead = true;
  p.constant_velocity_hypothesis = true;
  drive_twins(p);
}

TEST(NavigatorTwin, RejectedCallsBeforeTheFirstGoodOneChangeNothing) {
  // A rejected first call must not start the clock or the estimator either.
  std::shared_ptr<const RobotModel> robot(make_holonomic());
  Navigator clean(robot), hit(robot);
  clean.set_goal({8, 0.3});
  hit.set_goal({8, 0.3});
  for (const auto& call : bad_calls(0.4, NAN, RobotState{}))
    ASSERT_NE(error_of([&] { call(hit); }), "<no error>") << "a bad first call was accepted";
  for (int k = 0; k < 6; ++k) {
    const double t = 0.1 * k;  // the bad calls were at 0.4: earlier good times must still pass
    EXPECT_EQ(difference(clean.step(t, frame_at(t), {}, {}), hit.step(t, frame_at(t), {}, {})), "")
        << "t = " << t;
  }
}

}  // namespace
}  // namespace emonav
