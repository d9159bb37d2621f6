// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// The replay benchmark (the IROS paper's Table IV, on real crowds): pedestrians follow their
/// recorded tracks (linear interpolation between annotations) and do not react to the robot; the
/// robot follows its dynamics under a planner that sees only the past and present; every metric is
/// computed as the episode runs.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "emonav/obstacles.hpp"
#include "emonav/planner.hpp"
#include "emonav/proxemics.hpp"
#include "emonav/robot.hpp"

namespace emonav {

/// Recorded tracks, interpolated linearly between annotations.
class PedestrianTracks {
 public:
  /// Rows (t[i], id[i], xy[i]) sorted by time; each id's times strictly increasing. Throws
  /// invalid_argument naming the row on unsorted, duplicate or non-finite input.
  PedestrianTracks(const std::vector<double>& t, const std::vector<long>& id,
                   const std::vector<Vec2>& xy);

  /// Pedestrians present at `time` (between their first and last annotation), with positions.
  void at(double time, std::vector<long>& ids, std::vector<Vec2>& positions) const;
  /// Position of pedestrian `id` at `time`; false when it is not present then.
  bool position(long id, double time, Vec2& out) const;
  /// Time of pedestrian `id`'s first annotation; throws invalid_argument for an unknown id.
  double first_time(long id) const;
  /// Time of pedestrian `id`'s last annotation; throws invalid_argument for an unknown id.
  double last_time(long id) const;

  double start_time() const { return start_; }
  double end_time() const { return end_; }
  std::size_t size() const { return tracks_.size(); }

 private:
  struct Track {
    long id;
    std::vector<double> t;
    std::vector<Vec2> xy;
  };
  static Vec2 interpolate(const Track& tr, double time);
  const Track& track(long id) const;  // throws invalid_argument for an unknown id
  std::vector<Track> tracks_;         // sorted by id
  double start_ = 0, end_ = 0;
};

/// One robot task.
struct Episode {
  Vec2 start;         ///< [m]
  Vec2 goal;          ///< [m]
  double start_time;  ///< scene time at which the robot sets off [s]
  double timeout;     ///< the episode fails if the goal is not reached within this [s], > 0
};

/// Pedestrians who respond to the robot (ReplayParams::reactive): each walks its recorded track
/// as an ORCA agent — its preferred velocity heads for where its recording is `follow_time`
/// ahead, so it returns to its track after giving way — and avoids the robot (a disc of the
/// robot's bounding radius at its current velocity) and the static obstacles, taking half the
/// avoidance as ORCA's reciprocity assumes. They do not avoid one another (their recordings
/// already do). A pedestrian enters at its first recorded position and leaves at the end of its
/// recording, wherever it has got to.
struct ReactiveCrowd {
  double radius = 0.3;        ///< pedestrian radius against the robot [m], > 0
  double time_horizon = 2.0;  ///< ORCA horizon against the robot [s], > 0
  double follow_time = 1.0;   ///< the preferred velocity aims this far ahead on the track [s], > 0
  double max_speed = 2.5;     ///< [m/s], > 0
};

struct ReplayParams {
  double dt = 0.1;                  ///< control period [s], > 0
  double goal_tolerance = 0.5;      ///< success within this distance of the goal [m], > 0
  double pedestrian_radius = 0.25;  ///< pedestrian body radius for collisions [m], > 0
  double moving_speed = 0.05;       ///< a collision counts as the robot's above this speed [m/s]
  /// The planner observes the scene (Planner::observe, every dt) for this long before the robot
  /// sets off: the tracker runs before the robot moves, so estimators start warm [s], ≥ 0.
  double warmup = 4.0;
  /// Attribution of intrusion and collision events [s], ≥ 0: an event counts as "appeared" when
  /// the pedestrian's track is younger than this (the robot had less time to see them), else
  /// as "braking" when the planner found no feasible control (braked) within this before it.
  double attribution_window = 1.0;
  HolonomicLimits robot;  ///< the robot's radius, top speed and acceleration
  /// "holonomic" (a disc of `robot`), "unicycle" (a disc of robot.radius, with robot's speed and
  /// acceleration and the default turn limits) or "bicycle" (the default car body, with robot's
  /// speed and acceleration).
  std::string robot_model = "holonomic";
  /// false: pedestrians replay their recordings and never react to the robot (the IROS paper's
  /// protocol); true: they give way to it (`crowd`).
  bool reactive = false;
  ReactiveCrowd crowd;  ///< the responding pedestrians' model, with `reactive`
};

void validate(const ReplayParams& params);

/// The robot model an episode of `params` runs; throws invalid_argument on an unknown name.
std::shared_ptr<const RobotModel> replay_robot(const ReplayParams& params);

/// Metrics of one episode (DESIGN.md "Replay benchmark"). Distances are from a pedestrian's
/// centre to the nearest point of the robot's body; comfort and reachability distances come from
/// each pedestrian's evaluation label.
struct EpisodeMetrics {
  bool success = false;
  double time_s = 0;            ///< time to goal, or the time spent when it failed [s]
  double path_m = 0;            ///< path length [m]
  int collisions_moving = 0;    ///< contact events while the robot moved
  int collisions_standing = 0;  ///< contact events with the robot standing (walked into it)
  int comfort_intrusions = 0;   ///< events of entering a comfort disc
  /// Of comfort_intrusions / collisions_moving: by pedestrians whose track is younger than
  /// ReplayParams::attribution_window ("appeared"), and of the others those within that window
  /// after the planner braked (no feasible control: "braking"); the rest came with feasible plans.
  int comfort_appeared = 0;
  int comfort_braking = 0;             ///< see comfort_appeared
  int collisions_moving_appeared = 0;  ///< see comfort_appeared
  int collisions_moving_braking = 0;   ///< see comfort_appeared
  double comfort_time_s = 0;           ///< time inside comfort discs (summed over pedestrians) [s]
  int reachability_intrusions = 0;     ///< events of entering a reachability disc
  double reachability_time_s = 0;      ///< [s]
  double min_distance_m = 1e9;         ///< smallest pedestrian-centre-to-robot-body distance [m]
  double mean_accel = 0, max_accel = 0;  ///< [m/s²]
  double mean_jerk = 0, max_jerk = 0;    ///< [m/s³]
  bool braked = false;                   ///< the planner braked at least once
};

struct EpisodeResult {
  EpisodeMetrics metrics;
  std::vector<double> times;    ///< robot trajectory: times [s]
  std::vector<Vec2> positions;  ///< and positions [m]
};

/// Runs one episode. `labels` maps pedestrian ids to their evaluation emotion (others: neutral).
/// With params.reactive the planner sees, and the metrics measure, the responding pedestrians;
/// the warm-up still observes the recordings (the robot is not there yet). `perceived` (not with
/// reactive): what a tracker made of the same crowd (its own ids, misses and false tracks): the
/// planner sees only these, while the metrics are judged against `tracks` — the cost of
/// perception to the robot.
EpisodeResult run_episode(const PedestrianTracks& tracks, const ObstacleMap& obstacles,
                          const std::map<long, Emotion>& labels, const Episode& episode,
                          Planner& planner, const ReplayParams& params = {},
                          const PedestrianTracks* perceived = nullptr);

/// The omniscient reference of the benchmark (`emonav bench nav --bound`): how soon a disc robot
/// of params.robot.radius that knows the recorded future, moves at up to params.robot.max_speed in
/// any direction with no acceleration limit, and never enters anyone's comfort disc (the
/// evaluation labels, checked every params.dt as the metrics do) nor comes within its radius of
/// an obstacle, can be within the goal tolerance.
///
/// The set of places reachable without intrusion is grown every dt by one step's travel on a
/// grid (`cell`, shrunk so that a step is a whole number of cells) over the box round start and
/// goal padded by `border`, and the places inside someone's comfort disc then are removed. Every
/// path the grid holds is a real one (cell centre to cell centre at no more than top speed,
/// checked where the robot is at each dt), so each arrival is achievable; the grid only loses
/// speed where the set's edge meets the cells at a slant: free space, 7.5 m, exact along the
/// axes, up to 5.5 % late at 1 cm (2.2 % at 5 mm; tests). An episode the grid finds no path for
/// may still have one that threads a gap narrower than that loss.
struct BoundParams {
  double cell = 0.01;   ///< grid cell [m], > 0
  double border = 5.0;  ///< the box round start and goal is padded by this [m], ≥ 0
  std::size_t max_cells = 20'000'000;  ///< refuses a bigger grid (invalid_argument), ≥ 1
};

struct BoundResult {
  bool reachable = false;  ///< an intrusion-free path reaches the goal within the timeout
  double time_s = 0;       ///< its arrival time after the start [s] (0 when not reachable)
};

BoundResult intrusion_free_arrival(const PedestrianTracks& tracks, const ObstacleMap& obstacles,
                                   const std::map<long, Emotion>& labels, const Episode& episode,
                                   const ReplayParams& params = {}, const BoundParams& bound = {});

}  // namespace emonav
