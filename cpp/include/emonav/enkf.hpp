// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// EnKF-EM motion-parameter estimation (after BRVO, Kim et al., IJRR 2015, and §IV of the IROS
/// paper): one ensemble Kalman filter per tracked pedestrian, all pedestrians of a frame updated
/// in one call, with the process noise re-estimated by EM. docs/model/enkf.md states the model
/// and why each choice was made; docs/experiments/enkf.md keeps the figures that chose them.
///
/// - State x = [p (2), v (2), v_pref (2), τ, r] in the world frame; measurement z = p, H = [I₂ 0],
///   R = σ²I. Reported per pedestrian: P = (τ, r, s = |v_pref|), its covariance, and α.
/// - Transition f: v' = ORCA(p, v, v_pref; τ, r) among the other pedestrians held at their current
///   posterior means (position, velocity; radius: `neighbor_radius`, or their estimated r);
///   p' = p + v'·Δt; v_pref, τ, r a random walk.
///   ORCA's other parameters are fixed (EnkfParams: max_speed, neighbor_dist, max_neighbors;
///   obstacle_time_horizon = τ). The neighbours (the max_neighbors nearest within neighbor_dist)
///   and the obstacle edges (within the largest range any member can have) are selected once
///   per pedestrian, at its mean position, and shared by its members.
/// - Predict x̂ⁱ = f(xⁱ) + qⁱ, qⁱ ~ N(0, Q), the deviations from the mean then scaled by
///   `inflation`; update with perturbed observations xⁱ ← x̂ⁱ + K(z + rⁱ − H x̂ⁱ),
///   K = Σ̂Hᵀ(HΣ̂Hᵀ + R)⁻¹.
/// - EM: Q = mean over the last `em_window` frames of e eᵀ, e = x̄_k − f(x̄_{k−1}) (posterior
///   means), plus diag(floor²) so that it never collapses. Until the window holds two residuals,
///   Q = diag((2 · floor)²). EM re-estimates the kinematic block (p, v and, with `em_pref`,
///   v_pref); τ and r keep a fixed random walk of their floors (chosen on synthetic truth, see
///   docs/experiments/enkf.md).
/// - The random walk of v_pref is anisotropic: its component along each member's preferred
///   direction (the speed) is scaled by `pref_speed_noise_ratio`, the heading's is not.
/// - Manoeuvres: when the forecast's innovation has a normalised square above `maneuver_nis`, the
///   forecast is redone with every other member's v_pref turned to the heading of the observed
///   displacement since the last posterior mean (± maneuver_heading_sigma), each keeping its own
///   preferred speed; the update then picks whichever explains the observation.
/// - Neighbours' observations (with neighbors_estimated_radius): each member m of j's forecast
///   sees its neighbour i with the radius of i's member m (members paired by index); after i's
///   own update, r_i is updated from j's observation through that covariance, for the
///   `neighbor_observations` nearest such j, one after the other (their forecast positions,
///   carried as augmented state, are updated with each observation before the next, so that
///   none counts twice), with the gain × `neighbor_gain`. Only r is updated so.
/// - Bounds: τ, r and |v_pref| are kept inside the paper's Table I ranges widened by
///   `bound_margin` of each range's width on both sides, except that the preferred speed may go
///   down to speed_min: after every predict and every update each member is clamped (|v_pref| by
///   rescaling).
/// - Initialisation from the first two observations: p = z₂, v = (z₂ − z₁)/Δt, v_pref = v rescaled
///   into the speed bounds (direction +x if v = 0); members spread by N(0, σ²) in p, N(0, 2σ²/Δt²)
///   in v, N(0, init_pref_sigma²) in v_pref, τ and r uniform over their bounds (a flat prior).
/// - Convergence: a pedestrian's parameters are reported as converged after `converged_frames`
///   updates.
/// - Tracking confidence α ∈ [0, 1]: with NIS_k = νᵀS⁻¹ν (ν the innovation, S = HΣ̂Hᵀ + R), whose
///   expectation is 2 when observations agree with the model, α = min(1, 2 / mean NIS over the
///   last `em_window` updates); α = 1 until the first update. A track whose innovations are ten
///   times larger than the filter expects has α = 0.1.
/// - τ is observable only through interactions: with nobody within `neighbor_dist`, it follows its
///   random walk and its variance (in the reported covariance) stays near the prior's.
/// - Determinism: each track has its own random stream seeded from (seed, id), so results do not
///   depend on the order of ids in a frame.

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "emonav/obstacles.hpp"
#include "emonav/vec2.hpp"

namespace emonav {

/// Parameters of the estimator; every field is checked at construction.
struct EnkfParams {
  int members = 64;                 ///< ensemble size M, ≥ 2
  double measurement_sigma = 0.05;  ///< tracker position noise σ [m], ≥ 0 (R = σ²I)
  int em_window = 10;               ///< frames in the EM window for Q (and for α), ≥ 1
  int converged_frames = 8;         ///< updates before parameters count as converged, ≥ 1
  // Process-noise floor: standard deviation per frame of each state component.
  double floor_position = 0.02;  ///< [m], ≥ 0
  double floor_velocity = 0.05;  ///< [m/s], ≥ 0
  double floor_pref = 0.05;      ///< preferred velocity [m/s], ≥ 0
  double floor_tau = 0.03;       ///< planning horizon τ [s], ≥ 0
  double floor_radius = 0.01;    ///< effective radius r [m], ≥ 0
  /// Multiplicative inflation of the predicted ensemble's deviations from its mean, in [1, 2]
  /// (1: none). Counters the EnKF's tendency to grow over-confident with a small ensemble
  /// (chosen on the coverage of synthetic truth, see docs/experiments/enkf.md).
  double inflation = 1.08;
  /// EM re-estimates v_pref's noise as well (true: real people change pace and heading all the
  /// time, and this follows them; chosen on the real scenes' one-step error, see
  /// docs/experiments/enkf.md). false: v_pref keeps a random walk of floor_pref, the right model
  /// for a crowd whose preferences are constant but for turns (such as `emonav bench enkf`'s
  /// synthetic truth).
  bool em_pref = true;
  /// The preferred speed is a person's trait (Table I's s), the heading follows their goal:
  /// each member's v_pref increment (drawn from Q, EM-estimated or the floor) keeps its
  /// component across the member's preferred direction and has the one along it scaled by
  /// this ratio, in [0, 1] (1: isotropic, 0: only a turn changes the speed, by the update).
  /// 0.5 chosen on `emonav bench enkf`, see docs/experiments/enkf.md; the Navigator keeps 1
  /// (navigator_enkf_params).
  double pref_speed_noise_ratio = 0.5;
  /// Manoeuvre threshold on the forecast's normalised innovation squared (χ² with 2 degrees of
  /// freedom: 9 is exceeded with probability 1.1 % when the model holds), > 0; 0 turns manoeuvre
  /// handling off.
  double maneuver_nis = 9.0;
  double maneuver_heading_sigma = 0.3;  ///< heading spread of re-aimed members [rad], ≥ 0
  double init_pref_sigma = 0.2;         ///< initial spread of v_pref [m/s], ≥ 0
  bool init_uniform_tau_radius =
      true;  ///< prior of τ, r: uniform over bounds (false: at mid-range)
  // Bounds: Table I of the IROS paper.
  double tau_min = 0.09;     ///< [s], > 0
  double tau_max = 2.21;     ///< [s], > tau_min
  double radius_min = 0.30;  ///< [m], > 0
  double radius_max = 0.92;  ///< [m], > radius_min
  /// Lower bound of the preferred speed [m/s], ≥ 0. Table I says 0.93, a statistic of people
  /// walking; real scenes have people standing (the hotel's tram stop), whom a 0.93 m/s floor
  /// drives into motion. 0 admits them (measured on real scenes, see docs/experiments/enkf.md).
  double speed_min = 0.0;
  double speed_max = 2.33;    ///< preferred speed [m/s], > speed_min
  double bound_margin = 0.1;  ///< widen each range by this fraction of its width per side, ≥ 0
  // Fixed ORCA parameters of the transition.
  double max_speed = 3.0;      ///< [m/s], > 0
  double neighbor_dist = 5.0;  ///< [m], ≥ 0
  int max_neighbors = 10;      ///< ≥ 0
  /// The others count in the transition by their centres plus this radius [m], > 0: r is the
  /// clearance a pedestrian keeps (its effective radius), and adding the neighbour's own r as well
  /// would count personal space twice (measured on real scenes, see docs/experiments/enkf.md).
  double neighbor_radius = 0.05;
  /// Use each neighbour's estimated r instead (the model of ORCA-simulated crowds, where the
  /// combined radius is r_i + r_j), e.g. for validation against synthetic truth.
  bool neighbors_estimated_radius = false;
  /// With neighbors_estimated_radius: each track's r is also updated from the observations of
  /// up to this many of the nearest tracks whose forecasts used it (their motion depends on
  /// r_i + r_j as much as its own does), ≥ 0 (0: its own observations only). See the file's
  /// comment ("Neighbours' observations"); chosen on synthetic truth, see docs/experiments/enkf.md.
  int neighbor_observations = 2;
  /// Factor on the gain of those updates, in [0, 1]: their covariances rest on 64 members and a
  /// weak dependence, and at full gain the spurious part shrinks the spread without information
  /// (chosen with neighbor_observations, see docs/experiments/enkf.md).
  double neighbor_gain = 0.7;
  std::uint64_t seed = 0;  ///< random seed
};

/// Throws invalid_argument naming the first field out of range and quoting its value.
void validate(const EnkfParams& params);

/// One tracked position in a frame.
struct Observation {
  long id;        ///< track id (any integer)
  Vec2 position;  ///< [m], world frame
};

/// A pedestrian's current estimate.
struct PedestrianEstimate {
  long id = 0;
  double tau = 0;                      ///< mean planning horizon τ [s]
  double radius = 0;                   ///< mean effective radius r [m]
  double speed = 0;                    ///< mean preferred speed s = |v_pref| [m/s]
  std::array<double, 9> covariance{};  ///< 3×3 ensemble covariance of (τ, r, s), row-major
  double alpha = 1;                    ///< tracking confidence α ∈ [0, 1]
  Vec2 position;                       ///< posterior mean position [m]
  Vec2 velocity;                       ///< posterior mean velocity [m/s]
  Vec2 pref_velocity;                  ///< posterior mean preferred velocity [m/s]
  Vec2 predicted_position;             ///< f(x̄) one more step ahead (Δt of the last frame) [m]
  int updates = 0;                     ///< measurement updates so far
  bool converged = false;              ///< updates ≥ converged_frames
  double last_time = 0;                ///< time of the last observation [s]
};

/// Where the estimator's time went (for `emonav bench perf`): all update() calls, and the part
/// spent in ORCA queries (each member's transition and each track's one-step prediction).
struct EnkfTiming {
  double update_seconds = 0;  ///< wall time inside update()
  double orca_seconds = 0;    ///< of which in ORCA queries (includes one clock read per query)
  std::size_t orca_queries = 0;
};

/// The estimator for a whole scene: call update() once per frame, in time order.
class EnkfEstimator {
 public:
  explicit EnkfEstimator(const EnkfParams& params = {}, ObstacleMap obstacles = {});
  ~EnkfEstimator();
  EnkfEstimator(EnkfEstimator&&) noexcept;
  EnkfEstimator& operator=(EnkfEstimator&&) noexcept;

  const EnkfParams& params() const { return params_; }

  /// Processes one frame: every pedestrian seen at `time`. Tracks seen for the first time wait for
  /// a second observation; tracks absent from the frame end (their last estimate moves to
  /// finished()). Throws invalid_argument, changing nothing, on a time or position that is not
  /// finite or outside limits.hpp's bounds, a duplicate id, or a time not after the previous
  /// frame's; the message names the id and value. A track whose state would become non-finite is
  /// dropped whole (its id listed in dropped()); the other tracks go on. After a gap of more
  /// than limits::kMaxDuration (600 s) since the previous frame every track ends and the frame
  /// starts afresh.
  void update(double time, const std::vector<Observation>& frame);
  /// The ids dropped by the last update() because their state became non-finite, sorted.
  const std::vector<long>& dropped() const { return dropped_; }

  /// Estimates of the pedestrians being tracked (initialised), sorted by id.
  std::vector<PedestrianEstimate> estimates() const;
  /// Last estimates of the tracks that ended, in the order they ended.
  const std::vector<PedestrianEstimate>& finished() const { return finished_; }
  /// Ends every track now (moving them to finished()).
  void finish_all();
  /// Forgets the finished tracks' estimates (a long-running loop that never reads finished()
  /// calls this so that memory does not grow with everyone ever seen).
  void clear_finished() {
    finished_.clear();
    finished_.shrink_to_fit();
  }
  /// The ensemble of track `id`: M members of [px, py, vx, vy, vpx, vpy, τ, r], row-major (M × 8).
  /// Throws invalid_argument when no initialised track has this id.
  std::vector<double> members(long id) const;

  /// The bounds in use (after the margin): {τ_min, τ_max, r_min, r_max, s_min, s_max}.
  std::array<double, 6> bounds() const;

  /// Accumulated timing since construction.
  const EnkfTiming& timing() const { return timing_; }

 private:
  struct Track;
  // A frame's stages (enkf.cpp).
  void start_track(const Observation& o, double time, const std::pair<double, Vec2>& first);
  void update_predicted_tracks();
  void drop_non_finite_tracks();
  // The forecast (enkf_forecast.cpp).
  void predict(Track& track, const Vec2& z, double dt);
  void forecast_members(Track& track, double dt);
  void reaim_members(Track& track, const Vec2& z);
  void inflate(Track& track);
  // The update (enkf_update.cpp).
  void update_track(Track& track);
  std::size_t gather_observers(Track& track);
  void update_with_own_observation(Track& track, std::size_t observers);
  void update_radius_from_observers(Track& track, std::size_t observers);
  void reestimate_noise(Track& track);
  bool neighbor_observations_used() const {
    return params_.neighbors_estimated_radius && params_.neighbor_observations > 0;
  }

  void refresh_prediction(Track& track);
  PedestrianEstimate estimate_of(const Track& track) const;

  EnkfParams params_;
  ObstacleMap obstacles_;
  std::map<long, std::unique_ptr<Track>> tracks_;
  std::map<long, std::pair<double, Vec2>> pending_;  // first observation of new ids
  std::vector<PedestrianEstimate> finished_;
  std::vector<long> dropped_;
  double last_time_ = 0;
  bool has_time_ = false;
  EnkfTiming timing_;
  struct Scratch;
  std::unique_ptr<Scratch> scratch_;
};

}  // namespace emonav
