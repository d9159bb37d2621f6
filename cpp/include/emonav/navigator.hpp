// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// The whole pipeline behind one object (DESIGN.md "Data flow"): the embedded control loop's API.
/// `Navigator::step(time, tracks, faces, robot)` → command, once per control cycle:
/// 1. Estimation: every `estimation_period` seconds (the tracker's 0.4 s of the data sets) the
///    frame goes to the EnKF-EM estimator and to the predictor's pattern learning.
/// 2. Emotion (EmotionStage, emotion.hpp): per visible pedestrian, E_t = TEM(P) (the running mean
///    since convergence), fused with its face; the label, or `unconverged` (default sad, the most
///    cautious) for a pedestrian neither converged nor showing a face; P clamped into its label's
///    bounds and the estimator's physical bounds. The clamped τ, r drive the prediction.
/// 3. Distances by `proxemics`: kEmotion — each pedestrian's comfort (hard) and reachability
///    (soft) distance from its label (Table III); kNeutral — the neutral row for everyone;
///    kOff — the physical radius, no soft cost (plain GVO).
/// 4. Route (GoalRouter, goal_router.hpp): the preferred velocity along the grid path to the goal.
/// 5. Prediction of everyone over the planner's horizon at its step (ORCA roll-out, global
///    patterns); pedestrians the estimator does not track yet (seen once) move at the velocity
///    measured between the navigator's last two calls.
/// 5b. Look-ahead (LookAhead, look_ahead.hpp; `look_ahead`, off by default, not for cars): every
///    `replan_period` a space-time search over the crowd predicted `search.horizon` ahead; the
///    preferred velocity then tracks its path instead of the route's straight line when that
///    path costs less than the line by more than `detour_margin`.
///    `caution` ∈ [0, 1] sets the comfort-for-time trade: the GVO's hard (soft) distance is
///    pedestrian_radius + caution × (comfort (reachability) distance − pedestrian_radius), and
///    the search weighs comfort and reachability depth by caution² (0: a plain GVO that only
///    avoids contact; 1: the comfort discs hard wherever some way keeps them). Where the
///    search's way enters someone's disc (no way keeps it), the GVO keeps what that way keeps
///    from them (look_ahead.hpp). After a stall (no
///    progress for stall_time) the robot recovers for recovery_time at caution 0 and half
///    speed.
/// 5c. Negotiation (Negotiation, negotiation.hpp; without the look-ahead): within
///    `negotiate_within` of the goal along the route, after `negotiate_after` seconds without
///    `negotiate_progress` metres of progress, the caution in force falls by 1/`negotiate_ramp`
///    per second until the robot gets on; it holds while the robot gets on and returns to full
///    outside the final approach. A goal in a stream of people that never leaves a gap is
///    reached by the least intrusive way in.
/// 6. Planning (GvoPlanner, gvo.hpp): the command.
/// The goal is set with set_goal(); without one the robot is told to stop.

#include <map>
#include <memory>
#include <optional>
#include <set>
#include <vector>

#include "emonav/emotion.hpp"
#include "emonav/enkf.hpp"
#include "emonav/goal_router.hpp"
#include "emonav/gvo.hpp"
#include "emonav/look_ahead.hpp"
#include "emonav/navgrid.hpp"
#include "emonav/negotiation.hpp"
#include "emonav/prediction.hpp"
#include "emonav/robot.hpp"

namespace emonav {

enum class Proxemics { kEmotion = 0, kNeutral = 1, kOff = 2 };

/// The Navigator's estimator: EnkfParams' defaults but for an isotropic random walk of v_pref
/// (pref_speed_noise_ratio 1), since its estimates also start every short-term forecast, which
/// must follow a walker's changes of pace. Chosen on the replay benchmark, see
/// docs/experiments/gvo.md.
inline EnkfParams navigator_enkf_params() {
  EnkfParams p;
  p.pref_speed_noise_ratio = 1.0;
  return p;
}

struct NavigatorParams {
  EnkfParams enkf = navigator_enkf_params();  ///< the estimator
  double estimation_period = 0.4;             ///< frames go to the estimator this often [s], > 0
  /// A track that moved faster than this since the last call [m/s], > 0, is a tracker glitch or
  /// an id switch: it stays out of the estimator and the patterns (its track starts afresh from
  /// the new place) and is planned around standing where it is seen.
  double max_person_speed = 10.0;
  Tem tem;                                   ///< TEM matrix (the paper's by default)
  double label_threshold = kLabelThreshold;  ///< θ, in [0, 1]
  double bound_gamma = kBoundGamma;          ///< γ, in [0, 1)
  Proxemics proxemics = Proxemics::kEmotion;
  double pedestrian_radius = 0.25;  ///< physical radius for kOff [m], > 0
  /// Added to every comfort distance the planner keeps (not to the evaluation's) [m], ≥ 0: room
  /// for the forecast's error.
  double comfort_margin = 0.0;
  PredictionParams prediction;     ///< the predictor (horizon and step are the planner's)
  GvoParams gvo;                   ///< the planner
  NavGridParams grid;              ///< the path round static obstacles (clearance: robot + 0.05)
  double slowdown_distance = 0.6;  ///< preferred speed ∝ distance within this of the goal [m], > 0
  /// Label of a pedestrian whose estimate has not converged and who shows no face: unknown, so by
  /// default the most cautious (sad: the largest comfort distance of Table III).
  Emotion unconverged = Emotion::kSad;
  /// Label from the running mean of E_t over every estimator update since convergence (the
  /// trajectory's emotion so far, fused with the face now) rather than from this cycle's E_t
  /// alone: P converges but wanders, and a label that flips from cycle to cycle helps no one.
  bool running_mean = true;
  /// Cautious planning: also keep every distance from where constant velocity puts each
  /// pedestrian (their displacement between the last two estimator frames, carried on), besides
  /// the forecast. Off by default (fewer intrusions for more time: docs/experiments/gvo.md).
  bool constant_velocity_hypothesis = false;
  /// Plan beyond the GVO's horizon with the space-time search (step 5b). Off by default: on the
  /// five development scenes it cost time and, in the dense plaza, comfort
  /// (docs/experiments/gvo.md).
  bool look_ahead = false;
  /// The comfort-for-time trade, in [0, 1] (step 5b). Chosen on the five development scenes,
  /// see docs/experiments/gvo.md.
  double caution = 1.0;
  SpaceTimeParams search;      ///< the look-ahead's search (its horizon and step)
  double replan_period = 0.5;  ///< a new search at least this often [s], > 0
  double track_lead = 1.0;     ///< the preferred velocity aims this far along the path [s], > 0
  /// The search's path is followed when it costs less than the route's straight line by more
  /// than this [s of cost], ≥ 0.
  double detour_margin = 2.0;
  double stall_time = 4.0;      ///< a stall: this long [s] (> 0) …
  double stall_progress = 0.5;  ///< … with less progress along the route than this [m], ≥ 0
  double recovery_time = 3.0;   ///< then caution 0 and half speed for this long [s], ≥ 0
  /// Negotiating the final approach (negotiation.hpp; without the look-ahead, which has its
  /// own recovery above): within negotiate_within of the goal, after negotiate_after seconds
  /// without negotiate_progress metres of progress along the route, the caution in force falls
  /// by 1/negotiate_ramp per second (0: never) while the robot is stalled. Chosen on the five
  /// development scenes (docs/experiments/gvo.md).
  double negotiate_after = 4.0;     ///< [s], > 0
  double negotiate_progress = 0.5;  ///< [m], > 0
  double negotiate_ramp = 2.0;      ///< [s], ≥ 0
  double negotiate_within = 3.0;    ///< only this close to the goal along the route [m], > 0
};

/// The negotiation's settings from the Navigator's.
NegotiationParams negotiation_params(const NavigatorParams& params);

/// The look-ahead's settings from the Navigator's.
LookAheadParams look_ahead_params(const NavigatorParams& params);

void validate(const NavigatorParams& params);

/// A face seen by the robot's camera, already associated with a track (emonav.face.associate).
struct FaceEmotion {
  long id = 0;        ///< the track's id
  EmotionVector e{};  ///< E_f = (happy, angry, sad)
};

/// What the navigator made of one pedestrian this cycle.
struct PedestrianState {
  long id = 0;
  Vec2 position, velocity;
  EmotionVector e{};  ///< joint emotion
  Emotion label = Emotion::kNeutral;
  bool converged = false;                 ///< the estimate has converged
  bool face = false;                      ///< a face contributed
  double alpha = 1;                       ///< tracking confidence
  double tau = 0, radius = 0, speed = 0;  ///< P after clamping
  double hard = 0, soft = 0;              ///< distances the planner used [m]
};

struct NavigatorCommand {
  Control control;  ///< for the robot model
  Vec2 velocity;    ///< the world velocity the robot will have after this cycle [m/s]
  bool feasible = false;
  bool braking = false;
  bool at_goal = false;  ///< within goal_tolerance (the command is stop)
  /// The goal lies within the comfort distance (plus the robot's bounding radius) of someone
  /// standing (< 0.3 m/s): the robot heads for the nearest point 0.3 m outside it and waits
  /// there, instead of circling them (goal_router.hpp). Never with proxemics off.
  bool goal_blocked = false;
  /// Tracks held back from the estimator this call, sorted: a jump faster than
  /// max_person_speed, or an estimate that became non-finite (dropped, to start afresh).
  std::vector<long> rejected;
  PlanResult plan;
  Vec2 preferred_velocity;
  /// The look-ahead's path the preferred velocity tracks (empty without look-ahead), and when
  /// it was searched [s].
  SpaceTimePath path;
  double path_time = 0;
  bool recovering = false;  ///< recovering from a stall (caution 0, half speed)
  /// The share of the caution in force while negotiating a stall, in [0, 1] (1: not stalled).
  double negotiating = 1.0;
  bool following = false;  ///< the preferred velocity tracks `path` (false: the route)
  std::vector<PedestrianState> pedestrians;  ///< in the order of the input tracks
  Prediction prediction;                     ///< the forecast the plan used
};

class Navigator {
 public:
  Navigator(std::shared_ptr<const RobotModel> robot, const NavigatorParams& params = {},
            const ObstacleMap& obstacles = {});
  ~Navigator();
  Navigator(Navigator&&) noexcept;
  Navigator& operator=(Navigator&&) noexcept;

  const NavigatorParams& params() const { return params_; }
  const RobotModel& robot() const { return *robot_; }
  /// Steps of a forecast given to step(): round(gvo.horizon / gvo.dt), one every gvo.dt.
  std::size_t forecast_steps() const { return planner_.steps(); }

  /// Sets the goal and the distance within which it counts as reached [m, > 0].
  void set_goal(const Vec2& goal, double tolerance = 0.3);
  /// Only feeds the estimator and the patterns (e.g. the tracker's frames before the robot moves).
  void observe(double time, const std::vector<Observation>& tracks);
  /// One control cycle. Throws invalid_argument, changing nothing, on a time not after the last
  /// call's, a non-finite or duplicate track, a face for an id not in `tracks` or with E_f outside
  /// [0, 1], a non-finite robot state, or a bad `forecast`.
  ///
  /// `forecast` (optional): plan with these predicted positions instead of the predictor's — a
  /// predictor of your own, or (in the replay benchmark's `proxemic-oracle`) the recorded
  /// future. Its dt must be the planner's (params().gvo.dt), its steps round(horizon / dt), its
  /// ids every track's (any order; others are ignored) and its positions finite; sigma may be
  /// empty. The estimator, the emotions and the distances work as always.
  NavigatorCommand step(double time, const std::vector<Observation>& tracks,
                        const std::vector<FaceEmotion>& faces, const RobotState& robot,
                        const Prediction* forecast = nullptr);
  /// Forgets every pedestrian, the patterns and the goal.
  void reset();

 private:
  /// A call's input, checked (step()'s contract) before anything changes.
  struct CheckedInput {
    std::set<long> ids;
    std::map<long, const EmotionVector*> face_of;
    std::map<long, std::size_t> forecast_row;  ///< a given forecast's row of each track
    std::set<long> jumped;  ///< tracks faster than max_person_speed since the last call
  };
  /// What the emotion stage and the distances made of the tracks, with the prediction's agents.
  struct Assessment {
    std::vector<PedestrianState> pedestrians;
    std::vector<PredictionAgent> agents;
  };

  CheckedInput check(double time, const std::vector<Observation>& tracks,
                     const std::vector<FaceEmotion>& faces, const RobotState& robot,
                     const Prediction* forecast) const;
  void check_time(double time) const;
  /// The tracks that moved faster than max_person_speed since the last call.
  std::set<long> jumps(double time, const std::vector<Observation>& tracks) const;
  /// Feeds the estimator and the predictor (when due) with the tracks not in `held_back`; returns
  /// the tracks held back and those the estimator dropped, sorted.
  std::vector<long> feed(double time, const std::vector<Observation>& tracks,
                         const std::set<long>& held_back);
  /// Estimates → emotion → clamped P and distances, for every track (steps 2–3).
  Assessment assess(double time, const std::vector<Observation>& tracks, const CheckedInput& input);
  /// One track's estimate (or, untracked, its measured velocity) as the emotion stage's input.
  EmotionInput emotion_input(const Observation& o, const PedestrianEstimate* est, double dt_seen,
                             PedestrianState& ps, Vec2& pref) const;
  /// The comfort (hard) and reachability (soft) distances of a label, by `proxemics`.
  void set_distances(PedestrianState& ps) const;
  /// Remembers this call's positions and time; forgets the emotions of tracks that ended.
  void remember(double time, const std::vector<Observation>& tracks, const std::set<long>& ids);
  /// A given forecast checked against the tracks (step()'s contract): its row of each track.
  std::map<long, std::size_t> forecast_rows(const Prediction& forecast,
                                            const std::vector<Observation>& tracks) const;
  /// A given forecast's rows in the order of the tracks (sigma 0 when it has none).
  Prediction in_track_order(const Prediction& forecast, const std::map<long, std::size_t>& row_of,
                            const std::vector<Observation>& tracks) const;
  /// The planning problem of this cycle (step 6).
  GvoProblem problem(const RobotState& robot, const NavigatorCommand& out,
                     const std::vector<Observation>& tracks) const;
  /// Step 5b: the preferred velocity along the look-ahead's path (re-searched when due).
  void look_ahead(double time, const RobotState& robot, const Route& route, const Assessment& seen,
                  NavigatorCommand& out);
  /// Negotiation (negotiation.hpp): the share of the caution in force this cycle.
  void negotiate(double time, const RobotState& robot, NavigatorCommand& out);
  /// The route's way for the look-ahead to compare with: along the grid's directions at the
  /// route's speed, every search step.
  std::vector<Vec2> route_way(const RobotState& robot, const Route& route, const Vec2& goal,
                              double tolerance) const;
  /// The caution in force: params.caution, or 0 while recovering from a stall.
  double caution(bool recovering) const;
  /// The GVO's hard distances by the caution in force.
  void apply_caution(NavigatorCommand& out) const;
  /// NavigatorParams::constant_velocity_hypothesis: the second forecast rows of `pb`.
  void add_constant_velocity_rows(const std::vector<Observation>& tracks, GvoProblem& pb) const;

  std::shared_ptr<const RobotModel> robot_;
  NavigatorParams params_;
  ObstacleMap obstacles_;
  std::unique_ptr<EnkfEstimator> estimator_;
  // estimator_->estimates() as of its last update: it changes only when fed, not every step.
  std::vector<PedestrianEstimate> estimates_;
  std::unique_ptr<Predictor> predictor_;
  EmotionStage emotion_;
  GoalRouter router_;
  GvoPlanner planner_;
  LookAhead look_;
  Negotiation negotiation_;
  double last_time_ = 0, last_fed_ = 0;
  bool has_time_ = false, has_fed_ = false;
  std::map<long, Vec2> last_positions_;
  // The estimator's last two frames (constant_velocity_hypothesis): positions and times.
  std::map<long, Vec2> fed_now_, fed_before_;
  double fed_now_time_ = 0, fed_before_time_ = 0;
  Control previous_;
};

}  // namespace emonav
