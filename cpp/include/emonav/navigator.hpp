// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// The whole pipeline behind one object (DESIGN.md "Data flow"): the embedded control loop's API.
/// `Navigator::step(time, tracks, faces, robot)` → command, once per control cycle:
/// 1. Estimation: every `estimation_period` seconds (the tracker's 0.4 s of the data sets) the
///    frame goes to the EnKF-EM estimator and to the predictor's pattern learning.
/// 2. Emotion per visible pedestrian: E_t = TEM(P) from its estimate (by default the running mean
///    of E_t over the estimator's updates since convergence), fused with its face's E_f when one
///    is given (Eq. 3); the label (Eq. 2). A pedestrian whose estimate has not converged and who
///    shows no face gets `unconverged` (default sad, the most cautious: an unconverged P is
///    noise, not emotion).
/// 3. P clamped into its label's bounds (§V-A, computed from the unclipped M·P — DESIGN.md says
///    from E, but the paper's happy row is ≤ 0 for every physical P, so E's happy component is
///    clipped to 0 and inverting the scaled E lands at the corners of the physical range, τ ≈ 0;
///    from M·P the bounds are the ±γ band round P that §V-A intends) and into the estimator's
///    physical bounds; the clamped τ, r drive the prediction.
/// 4. Prediction of everyone over the planner's horizon at its step (ORCA roll-out, global
///    patterns); pedestrians the estimator does not track yet (seen once) move at the velocity
///    measured between the navigator's last two calls.
/// 5. Distances by `proxemics`: kEmotion — each pedestrian's comfort (hard) and reachability
///    (soft) distance from its label (Table III); kNeutral — the neutral row for everyone;
///    kOff — the physical radius, no soft cost (plain GVO).
/// 6. Preferred velocity: along the navigation grid's path round static obstacles, at top speed,
///    slowing within `slowdown_distance` of the goal. For a car (a model with turning circles):
///    the preferred heading is at most a quarter turn from the car's heading, so that it turns
///    round forwards instead of see-sawing between that and backing towards a goal behind it;
///    and a goal inside its tightest turning circle on that side, deeper than the goal tolerance,
///    cannot be turned into (the car would orbit it): the car drives straight on until the goal
///    is outside the circle, then turns in. GVO plans the command.
/// The goal is set with set_goal(); without one the robot is told to stop.

#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "emonav/emotion.hpp"
#include "emonav/enkf.hpp"
#include "emonav/gvo.hpp"
#include "emonav/navgrid.hpp"
#include "emonav/prediction.hpp"
#include "emonav/robot.hpp"

namespace emonav {

enum class Proxemics { kEmotion = 0, kNeutral = 1, kOff = 2 };

/// The Navigator's estimator: EnkfParams' defaults but for an isotropic random walk of v_pref
/// (pref_speed_noise_ratio 1). Its estimates also start every short-term forecast, which must
/// follow a walker's changes of pace; the estimator's default (0.5) holds the preferred speed as
/// a trait, which is better for P (synthetic crowds) but not for planning: replay benchmark,
/// 150 episodes of hotel / eth / zara01, proxemic's comfort intrusions 153 / 172 / 114 with 1,
/// 161 / 176 / 112 with 0.5 (`emonav bench nav --navigator enkf.pref_speed_noise_ratio=0.5`).
inline EnkfParams navigator_enkf_params() {
  EnkfParams p;
  p.pref_speed_noise_ratio = 1.0;
  return p;
}

struct NavigatorParams {
  EnkfParams enkf = navigator_enkf_params();  ///< the estimator
  double estimation_period = 0.4;             ///< frames go to the estimator this often [s], > 0
  Tem tem;                                    ///< TEM matrix (the paper's by default)
  double label_threshold = kLabelThreshold;   ///< θ, in [0, 1]
  double bound_gamma = kBoundGamma;           ///< γ, in [0, 1)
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
  /// the forecast. Off by default (the replay benchmark's `proxemic-cautious` has it on): 150
  /// episodes per scene, hotel / eth / zara01, it gave 124 / 141 / 71 comfort intrusions against
  /// 153 / 172 / 114 and 19 / 9 / 1 moving collisions against 16 / 12 / 0, for +37 / +33 / +40 %
  /// time against +31 / +24 / +31 %.
  bool constant_velocity_hypothesis = false;
};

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
  /// there, instead of circling them (replay: hotel episode 0, 20.5 m of path before, 6.9 m
  /// now). Never with proxemics off.
  bool goal_blocked = false;
  PlanResult plan;
  Vec2 preferred_velocity;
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
  void feed(double time, const std::vector<Observation>& tracks);
  /// A given forecast checked against the tracks (step()'s contract): its row of each track.
  std::map<long, std::size_t> forecast_rows(const Prediction& forecast,
                                            const std::vector<Observation>& tracks) const;
  /// A given forecast's rows in the order of the tracks (sigma 0 when it has none).
  Prediction in_track_order(const Prediction& forecast, const std::map<long, std::size_t>& row_of,
                            const std::vector<Observation>& tracks) const;
  /// Where to wait instead of a goal blocked by someone standing (NavigatorCommand::goal_blocked).
  std::optional<Vec2> blocked_goal_stand_in(const std::vector<PedestrianState>& pedestrians) const;
  /// Whether a car should drive straight on rather than turn towards `target`: it lies inside
  /// the tightest turning circle on its side, where turning in would orbit it (with hysteresis:
  /// from deeper than the goal tolerance until outside the circle).
  bool turning_clear(const RobotState& robot, const TurningCircles& circles, const Vec2& target);
  /// A car's preferred heading towards `target` given the `wanted` one (step 6 above).
  Vec2 steered_heading(const RobotState& robot, const TurningCircles& circles, const Vec2& target,
                       const Vec2& wanted);
  /// NavigatorParams::constant_velocity_hypothesis: the second forecast rows of `pb`.
  void add_constant_velocity_rows(const std::vector<Observation>& tracks, GvoProblem& pb) const;

  std::shared_ptr<const RobotModel> robot_;
  NavigatorParams params_;
  ObstacleMap obstacles_;
  std::unique_ptr<EnkfEstimator> estimator_;
  std::unique_ptr<Predictor> predictor_;
  GvoPlanner planner_;
  NavigationGrid grid_;
  Vec2 goal_;
  double tolerance_ = 0.3;
  bool has_goal_ = false, grid_ready_ = false;
  double last_time_ = 0, last_fed_ = 0;
  bool has_time_ = false, has_fed_ = false;
  std::map<long, Vec2> last_positions_;
  // The estimator's last two frames (constant_velocity_hypothesis): positions and times.
  std::map<long, Vec2> fed_now_, fed_before_;
  double fed_now_time_ = 0, fed_before_time_ = 0;
  struct EmotionSum {
    EmotionVector sum{};
    int count = 0;
    int last_update = -1;  // the estimator update count last added
  };
  std::map<long, EmotionSum> emotion_sums_;
  Control previous_;
  bool clearing_turn_ = false;  // driving straight on to bring the goal out of a turning circle
};

}  // namespace emonav
