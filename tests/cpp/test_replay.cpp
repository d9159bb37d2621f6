// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/replay.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "emonav/error.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

using testing::error_of;

// A pedestrian standing at `p` from time 0 to 100 s.
PedestrianTracks standing(const Vec2& p, long id = 1) {
  return PedestrianTracks({0.0, 100.0}, {id, id}, {p, p});
}

// A planner that always commands the same velocity (no safety at all), optionally saying that it
// is braking (no feasible control).
class Constant final : public Planner {
 public:
  explicit Constant(Vec2 v, bool braking = false) : v_(v), braking_(braking) {}
  PlannerOutput plan(const PlannerInput&) override { return {v_, braking_}; }
  std::string name() const override { return "constant"; }

 private:
  Vec2 v_;
  bool braking_;
};

TEST(Replay, TracksReproduceTheRecordedPositionsAndInterpolateLinearly) {
  const PedestrianTracks tracks({0.0, 0.0, 0.4, 0.4, 0.8}, {7, 3, 7, 3, 7},
                                {{0, 0}, {5, 5}, {0.4, 0.2}, {5, 4}, {1.0, 0.2}});
  std::vector<long> ids;
  std::vector<Vec2> pos;
  tracks.at(0.4, ids, pos);
  ASSERT_EQ(ids, (std::vector<long>{3, 7}));
  EXPECT_EQ(pos[0], Vec2(5, 4));
  EXPECT_EQ(pos[1], Vec2(0.4, 0.2));
  tracks.at(0.6, ids, pos);  // 3 has left after 0.4 s
  ASSERT_EQ(ids, (std::vector<long>{7}));
  EXPECT_NEAR(pos[0].x, 0.7, 1e-12);
  EXPECT_NEAR(pos[0].y, 0.2, 1e-12);
  Vec2 p;
  EXPECT_FALSE(tracks.position(3, 0.5, p));
  EXPECT_TRUE(tracks.position(7, 0.8, p));
  EXPECT_EQ(p, Vec2(1.0, 0.2));
}

TEST(Replay, PassingAPedestrianAtOneMetreIntrudesOnReachabilityNotComfort) {
  // The robot's body passes 1.0 m from a neutral pedestrian's centre: inside rd = 1.3609 m,
  // outside cd = 0.9203 m (Table III).
  const ReplayParams params;
  const PedestrianTracks tracks = standing({0.0, 1.0 + params.robot.radius});
  auto planner = make_planner("straight");
  const EpisodeResult r =
      run_episode(tracks, ObstacleMap{}, {}, {{-5, 0}, {5, 0}, 0.0, 60.0}, *planner, params);
  const EpisodeMetrics& m = r.metrics;
  EXPECT_TRUE(m.success);
  EXPECT_EQ(m.reachability_intrusions, 1);
  EXPECT_GT(m.reachability_time_s, 0.5);
  EXPECT_EQ(m.comfort_intrusions, 0);
  EXPECT_EQ(m.collisions_moving + m.collisions_standing, 0);
  EXPECT_NEAR(m.min_distance_m, 1.0, 0.01);
  EXPECT_FALSE(m.braked);
  EXPECT_NEAR(m.path_m, 9.5, 0.1);  // stops within the 0.5 m tolerance
  EXPECT_LE(m.max_accel, params.robot.max_accel + 1e-9);
  // A sad pedestrian (cd = 1.1271 m) at the same place is intruded on.
  const EpisodeResult sad = run_episode(tracks, ObstacleMap{}, {{1, Emotion::kSad}},
                                        {{-5, 0}, {5, 0}, 0.0, 60.0}, *planner, params);
  EXPECT_EQ(sad.metrics.comfort_intrusions, 1);
}

TEST(Replay, CollisionsAreSplitIntoMovingAndStanding) {
  // The robot drives into a standing pedestrian: its collision.
  const PedestrianTracks in_the_way = standing({2.0, 0.0});
  Constant forward({0.8, 0.0});
  EpisodeResult r =
      run_episode(in_the_way, ObstacleMap{}, {}, {{0, 0}, {9, 0}, 0.0, 8.0}, forward, {});
  EXPECT_EQ(r.metrics.collisions_moving, 1) << "one event, however long the contact";
  EXPECT_EQ(r.metrics.collisions_standing, 0);
  // A pedestrian walks into the standing robot: not the robot's fault.
  const PedestrianTracks walker({0.0, 10.0}, {4, 4}, {{-5, 0}, {5, 0}});
  Constant still({0.0, 0.0});
  r = run_episode(walker, ObstacleMap{}, {}, {{0, 0}, {9, 9}, 0.0, 9.0}, still, {});
  EXPECT_EQ(r.metrics.collisions_moving, 0);
  EXPECT_EQ(r.metrics.collisions_standing, 1);
  EXPECT_FALSE(r.metrics.success);
  EXPECT_NEAR(r.metrics.time_s, 9.0, 1e-9);
}

TEST(Replay, EventsAreAttributedToNewTracksBrakingOrPlans) {
  // Into a pedestrian standing there all along: planned (the robot saw them for over 1 s).
  const PedestrianTracks in_the_way = standing({2.0, 0.0});
  Constant forward({0.8, 0.0});
  EpisodeResult r =
      run_episode(in_the_way, ObstacleMap{}, {}, {{0, 0}, {9, 0}, 0.0, 8.0}, forward, {});
  EXPECT_EQ(r.metrics.comfort_intrusions, 1);
  EXPECT_EQ(r.metrics.comfort_appeared + r.metrics.comfort_braking, 0);
  EXPECT_EQ(r.metrics.collisions_moving, 1);
  EXPECT_EQ(r.metrics.collisions_moving_appeared + r.metrics.collisions_moving_braking, 0);
  // The same while the planner says it braked (nothing was feasible): braking.
  Constant stuck({0.8, 0.0}, true);
  r = run_episode(in_the_way, ObstacleMap{}, {}, {{0, 0}, {9, 0}, 0.0, 8.0}, stuck, {});
  EXPECT_EQ(r.metrics.comfort_braking, 1);
  EXPECT_EQ(r.metrics.collisions_moving_braking, 1);
  EXPECT_EQ(r.metrics.comfort_appeared + r.metrics.collisions_moving_appeared, 0);
  // Someone whose track begins 0.4 m ahead of the moving robot: appeared, braking or not.
  const PedestrianTracks sudden({3.0, 100.0}, {7, 7}, {{2.3, 0.0}, {2.3, 0.0}});
  ReplayParams params;
  params.warmup = 0;
  r = run_episode(sudden, ObstacleMap{}, {}, {{0, 0}, {9, 0}, 0.0, 8.0}, stuck, params);
  EXPECT_EQ(r.metrics.comfort_appeared, 1);
  EXPECT_EQ(r.metrics.collisions_moving_appeared, 1);
  EXPECT_EQ(r.metrics.comfort_braking + r.metrics.collisions_moving_braking, 0);
  params.attribution_window = -1;
  EXPECT_NE(error_of([&] {
              run_episode(sudden, ObstacleMap{}, {}, {{0, 0}, {9, 0}, 0.0, 8.0}, stuck, params);
            }).find("attribution_window"),
            std::string::npos);
}

// Stands still and remembers where it saw pedestrian 4, cycle by cycle.
class Watcher final : public Planner {
 public:
  PlannerOutput plan(const PlannerInput& in) override {
    for (std::size_t i = 0; i < in.pedestrian_ids.size(); ++i)
      if (in.pedestrian_ids[i] == 4) seen.push_back({in.time, in.pedestrian_positions[i]});
    return {Vec2{}, false};
  }
  std::string name() const override { return "watcher"; }
  std::vector<std::pair<double, Vec2>> seen;
};

TEST(Replay, ReactivePedestriansGiveWayToTheRobotAndReturnToTheirTrack) {
  // Recorded: 1 m/s along y = 0.1, through the standing robot at the origin.
  const PedestrianTracks walker({0.0, 10.0}, {4, 4}, {{-5, 0.1}, {5, 0.1}});
  const Episode ep{{0, 0}, {9, 9}, 0.0, 9.5};
  Watcher blind;
  EpisodeResult r = run_episode(walker, ObstacleMap{}, {}, ep, blind, {});
  EXPECT_EQ(r.metrics.collisions_standing, 1) << "replayed, they walk into it";
  ReplayParams params;
  params.reactive = true;
  Watcher watching;
  r = run_episode(walker, ObstacleMap{}, {}, ep, watching, params);
  EXPECT_EQ(r.metrics.collisions_standing + r.metrics.collisions_moving, 0);
  // ORCA keeps centres ≥ 0.3 + 0.3 m apart: ≥ 0.3 m from the robot's body (up to ORCA's step).
  EXPECT_GT(r.metrics.min_distance_m, 0.28);
  double aside = 0;
  for (const auto& [t, p] : watching.seen) aside = std::max(aside, std::abs(p.y));
  EXPECT_GT(aside, 0.5) << "they stepped aside";
  ASSERT_FALSE(watching.seen.empty());
  const auto& [t_end, p_end] = watching.seen.back();
  EXPECT_GT(t_end, 9.0);
  EXPECT_NEAR(p_end.y, 0.1, 0.05) << "and went back to their track";
  EXPECT_NEAR(p_end.x, -5.0 + t_end, 0.3);
  params.crowd.follow_time = 0;
  EXPECT_EQ(error_of([&] { run_episode(walker, ObstacleMap{}, {}, ep, watching, params); }),
            "crowd follow_time must be > 0, got 0");
  EXPECT_EQ(error_of([&] { walker.last_time(5); }), "no track with id 5");
  EXPECT_EQ(walker.last_time(4), 10.0);
}

TEST(Replay, TheOracleSeesWhatNoForecastCan) {
  // Someone stands beside the robot's way for 3 s, then walks across it at 1.5 m/s: a forecast
  // from the past says they stay, and the robot is caught in their comfort disc; planning with
  // the recording (proxemic-oracle) it keeps out of it. With responding pedestrians there is no
  // recorded future, and the oracle says so.
  const PedestrianTracks stand_then_cross({0.0, 3.0, 7.0}, {1, 1, 1},
                                          {{3.0, 2.5}, {3.0, 2.5}, {3.0, -3.5}});
  const Episode ep{{-1, 0}, {7, 0}, 0.0, 30.0};
  const std::map<long, Emotion> labels{{1, Emotion::kNeutral}};
  auto proxemic = make_planner("proxemic");
  auto oracle = make_planner("proxemic-oracle");
  const EpisodeResult p = run_episode(stand_then_cross, ObstacleMap{}, labels, ep, *proxemic, {});
  const EpisodeResult o = run_episode(stand_then_cross, ObstacleMap{}, labels, ep, *oracle, {});
  EXPECT_TRUE(p.metrics.success && o.metrics.success);
  const double comfort = proxemic_distances(Emotion::kNeutral).comfort;
  EXPECT_EQ(p.metrics.comfort_intrusions, 1);
  EXPECT_LT(p.metrics.min_distance_m, comfort);
  EXPECT_EQ(o.metrics.comfort_intrusions, 0);
  EXPECT_GT(o.metrics.min_distance_m, comfort);
  ReplayParams reactive;
  reactive.reactive = true;
  EXPECT_EQ(error_of([&] {
              run_episode(stand_then_cross, ObstacleMap{}, labels, ep, *oracle, reactive);
            }),
            "proxemic-oracle plans with the recorded future: it runs on replayed pedestrians "
            "only, not on responding ones");
}

TEST(Replay, APresetIsItsAlgorithmWithItsParametersSetByHand) {
  // Each Navigator preset against `navigator` with the same fields set by hand, on an episode
  // through a small crowd: the same trajectory, step for step, and the preset's name.
  const PedestrianTracks crowd({0.0, 0.0, 0.0, 8.0, 8.0, 8.0}, {1, 2, 3, 1, 2, 3},
                               {{3, 2.5}, {2, -2}, {6, 0.5}, {3, -3.5}, {2, 3}, {-1, 0.5}});
  const Episode ep{{-1, 0}, {7, 0}, 1.0, 30.0};
  const std::map<long, Emotion> labels{{1, Emotion::kSad}, {2, Emotion::kNeutral}};
  struct ByHand {
    std::string preset;
    Proxemics proxemics;
    bool cautious;
    Forecast forecast;
    bool limit_retreat = true;
    bool brake_safe = true;
  };
  for (const ByHand& h :
       {ByHand{"gvo", Proxemics::kOff, false, Forecast::kPredicted, false, false},
        ByHand{"proxemic", Proxemics::kEmotion, false, Forecast::kPredicted},
        ByHand{"proxemic-neutral", Proxemics::kNeutral, false, Forecast::kPredicted},
        ByHand{"proxemic-cautious", Proxemics::kEmotion, true, Forecast::kPredicted},
        ByHand{"proxemic-oracle", Proxemics::kEmotion, false, Forecast::kRecorded}}) {
    BaselineParams by_hand;
    by_hand.navigator.proxemics = h.proxemics;
    by_hand.navigator.gvo.limit_retreat = h.limit_retreat;
    by_hand.navigator.gvo.brake_safe = h.brake_safe;
    by_hand.navigator.constant_velocity_hypothesis = h.cautious;
    by_hand.forecast = h.forecast;
    auto preset = make_planner(h.preset);
    auto algorithm = make_planner("navigator", by_hand);
    EXPECT_EQ(preset->name(), h.preset);
    EXPECT_EQ(algorithm->name(), "navigator");
    const EpisodeResult a = run_episode(crowd, ObstacleMap{}, labels, ep, *preset, {});
    const EpisodeResult b = run_episode(crowd, ObstacleMap{}, labels, ep, *algorithm, {});
    EXPECT_EQ(a.positions, b.positions) << h.preset;
    EXPECT_EQ(a.metrics.comfort_intrusions, b.metrics.comfort_intrusions) << h.preset;
    EXPECT_EQ(a.metrics.time_s, b.metrics.time_s) << h.preset;
  }
  // A preset sets its fields over the caller's: the caller's proxemics does not count.
  BaselineParams off;
  off.navigator.proxemics = Proxemics::kOff;
  auto mine = make_planner("proxemic", off);
  auto plain = make_planner("proxemic");
  EXPECT_EQ(run_episode(crowd, ObstacleMap{}, labels, ep, *mine, {}).positions,
            run_episode(crowd, ObstacleMap{}, labels, ep, *plain, {}).positions);
}

TEST(Replay, ThePresetTableNamesItsAlgorithmsAndChanges) {
  EXPECT_EQ(algorithm_names(), (std::vector<std::string>{"navigator", "orca", "straight"}));
  EXPECT_EQ(preset_names(),
            (std::vector<std::string>{"straight", "orca", "gvo", "proxemic", "proxemic-neutral",
                                      "proxemic-cautious", "proxemic-oracle", "proxemic-look"}));
  for (const PlannerPreset& p : planner_presets()) {
    EXPECT_FALSE(p.description.empty()) << p.name;
    EXPECT_EQ(p.algorithm == "navigator", !p.changes.empty()) << p.name;
  }
  const BaselineParams neutral = apply_preset(planner_presets()[4], {});
  EXPECT_EQ(neutral.navigator.proxemics, Proxemics::kNeutral);
  EXPECT_EQ(
      error_of([] { apply_preset({"x", "navigator", {{"navigator.proxemics", "loud"}}, ""}, {}); }),
      "preset change navigator.proxemics must be emotion, neutral or off, got 'loud'");
  EXPECT_EQ(error_of([] { register_preset({"x", "navigator", {{"gvo.horizon", "2"}}, ""}); }),
            "unknown preset change 'gvo.horizon': known changes are forecast, "
            "navigator.constant_velocity_hypothesis, navigator.look_ahead, navigator.proxemics, "
            "navigator.gvo.FIELD");
  // navigator.gvo.FIELD: any field of GvoParams' table, read as set_param() reads it.
  EXPECT_FALSE(apply_preset(planner_presets()[2], {}).navigator.gvo.limit_retreat);  // gvo
  EXPECT_TRUE(apply_preset(planner_presets()[3], {}).navigator.gvo.limit_retreat);   // proxemic
  EXPECT_EQ(apply_preset({"x", "navigator", {{"navigator.gvo.max_retreat", "0.2"}}, ""}, {})
                .navigator.gvo.max_retreat,
            0.2);
  EXPECT_EQ(
      error_of([] { apply_preset({"x", "navigator", {{"navigator.gvo.nope", "1"}}, ""}, {}); })
          .rfind("preset change navigator.gvo: unknown field 'nope'; known fields are horizon, dt",
                 0),
      0u);
  EXPECT_EQ(error_of([] { register_preset({"x", "teleport", {}, ""}); }),
            "preset 'x': unknown algorithm 'teleport'");
  EXPECT_EQ(error_of([] {
              register_planner("gvo",
                               [](const BaselineParams& p) { return make_planner("straight", p); });
            }),
            "'gvo' is a preset of the navigator algorithm: register yours under another name");
}

TEST(Replay, StraightBrakesForAnOncomingPedestrianAndOrcaGoesAround) {
  const PedestrianTracks oncoming({0.0, 20.0}, {1, 1}, {{6, 0}, {-14, 0}});  // 1 m/s towards it
  auto straight = make_planner("straight");
  const EpisodeResult s =
      run_episode(oncoming, ObstacleMap{}, {}, {{-4, 0}, {4, 0}, 0.0, 40.0}, *straight, {});
  EXPECT_TRUE(s.metrics.braked);
  EXPECT_EQ(s.metrics.collisions_moving, 0);
  auto orca = make_planner("orca");
  const EpisodeResult o =
      run_episode(oncoming, ObstacleMap{}, {}, {{-4, 0.05}, {4, 0.05}, 0.0, 40.0}, *orca, {});
  EXPECT_TRUE(o.metrics.success);
  EXPECT_EQ(o.metrics.collisions_moving, 0);
  EXPECT_GT(o.metrics.min_distance_m, 0.25);
}

TEST(Replay, WithPerceivedTracksThePlannerSeesOnlyThemAndTheRecordingJudges) {
  const PedestrianTracks oncoming({0.0, 20.0}, {1, 1}, {{6, 0}, {-14, 0}});  // 1 m/s towards it
  const Episode ep{{-4, 0.05}, {4, 0.05}, 0.0, 40.0};
  auto orca = make_planner("orca");
  const EpisodeResult truth = run_episode(oncoming, ObstacleMap{}, {}, ep, *orca, {});
  // A perfect tracker (its own ids) changes nothing.
  const PedestrianTracks same({0.0, 20.0}, {42, 42}, {{6, 0}, {-14, 0}});
  const EpisodeResult perfect = run_episode(oncoming, ObstacleMap{}, {}, ep, *orca, {}, &same);
  EXPECT_EQ(perfect.positions, truth.positions);
  EXPECT_EQ(perfect.metrics.collisions_moving, 0);
  // A tracker that misses the pedestrian: the robot drives into them, and the metrics say so.
  const PedestrianTracks nobody = standing({100, 100}, 9);
  const EpisodeResult blind = run_episode(oncoming, ObstacleMap{}, {}, ep, *orca, {}, &nobody);
  EXPECT_EQ(blind.metrics.collisions_moving, 1);
  EXPECT_LT(blind.metrics.min_distance_m, 0.25);
  ReplayParams reactive;
  reactive.reactive = true;
  EXPECT_EQ(error_of([&] { run_episode(oncoming, ObstacleMap{}, {}, ep, *orca, reactive, &same); }),
            "perceived tracks are a recording of the crowd: they cannot follow pedestrians that "
            "respond to the robot (reactive)");
}

TEST(Replay, RobotDynamicsRespectLimitsAndNeverActOnNaN) {
  const HolonomicLimits lim;
  RobotState s{{0, 0}, {0, 0}};
  s = step_holonomic(s, {10.0, 0.0}, lim, 0.1);
  EXPECT_NEAR(s.velocity.x, 0.1, 1e-12);  // 1 m/s² for 0.1 s
  for (int k = 0; k < 50; ++k) s = step_holonomic(s, {10.0, 0.0}, lim, 0.1);
  EXPECT_NEAR(norm(s.velocity), lim.max_speed, 1e-12);
  const RobotState n = step_holonomic(s, {std::nan(""), 0.0}, lim, 0.1);
  EXPECT_TRUE(is_finite(n.position) && is_finite(n.velocity));
  EXPECT_LT(norm(n.velocity), norm(s.velocity)) << "a NaN command brakes";
}

TEST(Replay, BadInputIsRejectedNamingIt) {
  EXPECT_EQ(error_of([] { make_planner("teleport"); }),
            "unknown planner 'teleport': known planners are gvo, navigator, orca, proxemic, "
            "proxemic-cautious, proxemic-look, proxemic-neutral, proxemic-oracle, straight");
  EXPECT_EQ(error_of([] { PedestrianTracks({0.4, 0.0}, {1, 1}, {{0, 0}, {1, 1}}); }),
            "track rows must be sorted by time: row 1 has 0 after 0.4");
  EXPECT_EQ(error_of([] { PedestrianTracks({0.0, 0.0}, {1, 1}, {{0, 0}, {1, 1}}); }),
            "pedestrian 1 appears twice at time 0 (row 1)");
  auto p = make_planner("straight");
  EXPECT_EQ(error_of([&] {
              run_episode(standing({0, 0}), ObstacleMap{}, {}, {{0, 0}, {1, 0}, 0.0, 0.0}, *p, {});
            }),
            "episode timeout must be > 0, got 0");
  EXPECT_EQ(error_of([] { emotion_from_string("furious"); }),
            "unknown emotion 'furious': expected happy, angry, sad or neutral");
}

TEST(Bound, InFreeSpaceItIsTheStraightLineAtTopSpeed) {
  // 7.5 m to the edge of the goal's 0.5 m tolerance at 0.083 m a step: 91 steps. Along an axis
  // the grid is exact; at a slant it is late by up to 5.5 %, never early.
  const ReplayParams params;
  const PedestrianTracks nobody = standing({100, 100});
  const double d = 8.0;
  const BoundResult axis =
      intrusion_free_arrival(nobody, ObstacleMap{}, {}, {{0, 0}, {d, 0}, 0.0, 60.0}, params);
  ASSERT_TRUE(axis.reachable);
  EXPECT_NEAR(axis.time_s, 9.1, 1e-9);
  for (double degrees : {10.0, 22.5, 30.0, 45.0}) {
    const double a = degrees * M_PI / 180.0;
    const BoundResult slant = intrusion_free_arrival(
        nobody, ObstacleMap{}, {}, {{0, 0}, {d * std::cos(a), d * std::sin(a)}, 0.0, 60.0}, params);
    ASSERT_TRUE(slant.reachable);
    EXPECT_GE(slant.time_s, 9.1 - 1e-9) << degrees;
    EXPECT_LE(slant.time_s, 9.1 * 1.055 + 1e-9) << degrees;
  }
}

TEST(Bound, AStandingPedestrianIsPassedOnTheShortestPathRoundTheirComfortDisc) {
  // A neutral pedestrian midway: the robot's centre keeps cd + radius = 1.2203 m. The shortest
  // path to the goal's edge is tangent, arc, tangent, less the 0.5 m tolerance: 7.875 m, 95
  // steps at 0.083 m.
  const ReplayParams params;
  const double R = 0.9203 + params.robot.radius, half = 4.0;
  const double tangent = std::sqrt(half * half - R * R);
  const double arc = R * (M_PI - 2.0 * std::acos(R / half));
  const double length = 2.0 * tangent + arc - params.goal_tolerance;
  const double steps = std::ceil(length / (params.robot.max_speed * params.dt));
  const BoundResult r = intrusion_free_arrival(standing({half, 0}), ObstacleMap{}, {},
                                               {{0, 0}, {2 * half, 0}, 0.0, 60.0}, params);
  ASSERT_TRUE(r.reachable);
  EXPECT_GE(r.time_s, steps * params.dt - 1e-9);
  EXPECT_LE(r.time_s, steps * params.dt * 1.055 + 1e-9);
  // Sad (cd = 1.1271 m): a longer way round.
  const BoundResult sad =
      intrusion_free_arrival(standing({half, 0}), ObstacleMap{}, {{1, Emotion::kSad}},
                             {{0, 0}, {2 * half, 0}, 0.0, 60.0}, params);
  ASSERT_TRUE(sad.reachable);
  EXPECT_GT(sad.time_s, r.time_s);
  // A wall across the way, leaving no gap wider than the robot: walled off.
  const ObstacleMap wall({{{Vec2{4, -20}, Vec2{4, 20}}}}, {});
  EXPECT_FALSE(
      intrusion_free_arrival(standing({100, 100}), wall, {}, {{0, 0}, {8, 0}, 0.0, 60.0}, params)
          .reachable);
}

TEST(Bound, NoPathWhenSomeoneStandsAtTheGoalOrWalksIntoTheRobot) {
  const ReplayParams params;
  EXPECT_FALSE(intrusion_free_arrival(standing({8, 0}), ObstacleMap{}, {},
                                      {{0, 0}, {8, 0}, 0.0, 20.0}, params)
                   .reachable);
  // Someone faster than the robot runs it down from behind.
  const PedestrianTracks runner({0.0, 10.0}, {1, 1}, {{-2, 0}, {18, 0}});
  EXPECT_FALSE(
      intrusion_free_arrival(runner, ObstacleMap{}, {}, {{0, 0}, {30, 0}, 0.0, 60.0}, params)
          .reachable);
}

TEST(Bound, BadInputIsRejectedNamingIt) {
  const PedestrianTracks tracks = standing({4, 0});
  BoundParams coarse;
  coarse.cell = 0;
  EXPECT_EQ(error_of([&] {
              intrusion_free_arrival(tracks, ObstacleMap{}, {}, {{0, 0}, {8, 0}, 0.0, 60.0}, {},
                                     coarse);
            }),
            "bound cell must be > 0, got 0");
  EXPECT_EQ(error_of([&] {
              intrusion_free_arrival(tracks, ObstacleMap{}, {}, {{0, 0}, {8, 0}, 0.0, -1.0});
            }),
            "episode timeout must be > 0, got -1");
  BoundParams small;
  small.max_cells = 1000;
  EXPECT_EQ(error_of([&] {
              intrusion_free_arrival(tracks, ObstacleMap{}, {}, {{0, 0}, {8, 0}, 0.0, 60.0}, {},
                                     small);
            }),
            "bound grid of 1954 x 1087 cells exceeds max_cells 1000 (raise cell or max_cells)");
}

}  // namespace
}  // namespace emonav

namespace emonav {
namespace {

class EveryRobotReplays : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryRobotReplays, TheProxemicPlannerPassesAStandingPedestrianWithoutIntruding) {
  ReplayParams params;
  params.robot_model = GetParam();
  const PedestrianTracks tracks = standing({0.0, 0.1});  // on the robot's line
  auto planner = make_planner("proxemic");
  // Evaluated as neutral: whatever label the navigator estimates online, TEM's happy row is
  // never positive, so the comfort distance it keeps is at least the neutral one.
  const EpisodeResult r =
      run_episode(tracks, ObstacleMap{}, {}, {{-5, 0}, {5, 0}, 0.0, 60.0}, *planner, params);
  EXPECT_TRUE(r.metrics.success) << GetParam();
  EXPECT_EQ(r.metrics.comfort_intrusions, 0) << GetParam();
  EXPECT_GE(r.metrics.min_distance_m, proxemic_distances(Emotion::kNeutral).comfort) << GetParam();
  EXPECT_EQ(r.metrics.collisions_moving + r.metrics.collisions_standing, 0) << GetParam();
  // World-frame acceleration: for the steered models it includes the centripetal part, which
  // their (linear) acceleration limit does not bound.
  if (GetParam() == "holonomic") {
    EXPECT_LE(r.metrics.max_accel, params.robot.max_accel + 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(Models, EveryRobotReplays,
                         ::testing::Values("holonomic", "unicycle", "bicycle"));

TEST(Replay, AnUnknownRobotModelIsRejectedNamingIt) {
  ReplayParams params;
  params.robot_model = "hovercraft";
  EXPECT_EQ(testing::error_of([&] { replay_robot(params); }),
            "unknown robot model 'hovercraft': known models are holonomic, unicycle, bicycle");
}

TEST(Replay, AUserAlgorithmAndItsPresetsRegister) {
  // Last in this file: it adds to the registry every later test would see.
  register_planner("test-constant", [](const BaselineParams& p) {
    return std::make_unique<Constant>(Vec2{p.pedestrian_radius, 0.0});
  });
  register_preset({"test-constant-slow", "test-constant", {}, "the constant planner, slowly"});
  auto algorithm = make_planner("test-constant");
  auto preset = make_planner("test-constant-slow");
  EXPECT_EQ(algorithm->name(), "test-constant");
  EXPECT_EQ(preset->name(), "test-constant-slow");
  const PedestrianTracks nobody = standing({100, 100});
  const Episode ep{{0, 0}, {1, 0}, 0.0, 10.0};
  EXPECT_EQ(run_episode(nobody, ObstacleMap{}, {}, ep, *preset, {}).positions,
            run_episode(nobody, ObstacleMap{}, {}, ep, *algorithm, {}).positions);
  const std::vector<std::string> names = planner_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "test-constant"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "test-constant-slow"), names.end());
}

}  // namespace
}  // namespace emonav
