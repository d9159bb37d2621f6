// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The parameter tables (params.hpp): every scalar field of the Params structs, by name, in the
// struct's order, with its documentation — the one list from which the Python classes, their
// docstrings, docs/parameters.md and the CLI's overrides are made.
#include "emonav/params.hpp"

#include "emonav/enkf.hpp"
#include "emonav/gvo.hpp"
#include "emonav/navigator.hpp"
#include "emonav/prediction.hpp"
#include "emonav/spacetime.hpp"

namespace emonav {

template <>
const std::vector<ParamField<EnkfParams>>& param_table<EnkfParams>() {
  using P = EnkfParams;
  static const std::vector<ParamField<P>> table{
      {"members", &P::members, "ensemble size M, ≥ 2"},
      {"measurement_sigma", &P::measurement_sigma, "tracker position noise σ [m], ≥ 0 (R = σ²I)"},
      {"em_window", &P::em_window, "frames in the EM window for Q (and for α), ≥ 1"},
      {"converged_frames", &P::converged_frames, "updates before P counts as converged, ≥ 1"},
      {"floor_position", &P::floor_position,
       "per-frame standard deviation floor of the position noise [m], ≥ 0"},
      {"floor_velocity", &P::floor_velocity, "floor of the velocity noise [m/s], ≥ 0"},
      {"floor_pref", &P::floor_pref, "floor of the preferred-velocity noise [m/s], ≥ 0"},
      {"floor_tau", &P::floor_tau, "floor of the planning-horizon noise [s], ≥ 0"},
      {"floor_radius", &P::floor_radius, "floor of the effective-radius noise [m], ≥ 0"},
      {"inflation", &P::inflation,
       "multiplicative inflation of the predicted ensemble's deviations, in [1, 2] (1: none)"},
      {"em_pref", &P::em_pref,
       "EM re-estimates v_pref's noise too (false: a fixed random walk of floor_pref)"},
      {"pref_speed_noise_ratio", &P::pref_speed_noise_ratio,
       "v_pref's random walk along each member's preferred direction (its speed, a trait) against "
       "across it (its heading), in [0, 1] (1: isotropic)"},
      {"maneuver_nis", &P::maneuver_nis,
       "χ²₂ threshold on the forecast's innovation above which half the members are re-aimed along "
       "the observed displacement, ≥ 0 (0: off)"},
      {"maneuver_heading_sigma", &P::maneuver_heading_sigma,
       "heading spread of re-aimed members [rad], ≥ 0"},
      {"init_pref_sigma", &P::init_pref_sigma, "initial spread of v_pref [m/s], ≥ 0"},
      {"init_uniform_tau_radius", &P::init_uniform_tau_radius,
       "prior of τ, r uniform over the bounds (false: mid-range)"},
      {"tau_min", &P::tau_min, "lower bound of τ [s], > 0 (Table I)"},
      {"tau_max", &P::tau_max, "upper bound of τ [s], > tau_min"},
      {"radius_min", &P::radius_min, "lower bound of r [m], > 0"},
      {"radius_max", &P::radius_max, "upper bound of r [m], > radius_min"},
      {"speed_min", &P::speed_min,
       "lower bound of the preferred speed [m/s], ≥ 0 (0, not Table I's 0.93: people stand)"},
      {"speed_max", &P::speed_max, "upper bound of the preferred speed [m/s], > speed_min"},
      {"bound_margin", &P::bound_margin,
       "widen each range by this fraction of its width per side, ≥ 0"},
      {"max_speed", &P::max_speed, "ORCA's speed limit in the transition [m/s], > 0"},
      {"neighbor_dist", &P::neighbor_dist, "ORCA's neighbour distance in the transition [m], ≥ 0"},
      {"max_neighbors", &P::max_neighbors, "ORCA's neighbour count in the transition, ≥ 0"},
      {"neighbor_radius", &P::neighbor_radius,
       "the others count in the transition by centre plus this [m], > 0"},
      {"neighbors_estimated_radius", &P::neighbors_estimated_radius,
       "the others count by their estimated r instead (ORCA-simulated crowds)"},
      {"neighbor_observations", &P::neighbor_observations,
       "with neighbors_estimated_radius: also update each r from up to this many nearest tracks' "
       "observations, ≥ 0 (0: off)"},
      {"neighbor_gain", &P::neighbor_gain, "factor on those updates' gain, in [0, 1]"},
      {"seed", &P::seed, "random seed"},
  };
  return table;
}

template <>
const std::vector<ParamField<PredictionParams>>& param_table<PredictionParams>() {
  using P = PredictionParams;
  static const std::vector<ParamField<P>> table{
      {"horizon", &P::horizon, "how far ahead [s], > 0"},
      {"dt", &P::dt, "step [s], > 0; steps = round(horizon / dt), at least 1"},
      {"pref_blend", &P::pref_blend,
       "weight of the given preferred velocity against the current velocity in the initial v_pref, "
       "in [0, 1]"},
      {"max_speed", &P::max_speed, "ORCA's speed limit [m/s], > 0"},
      {"neighbor_dist", &P::neighbor_dist, "others farther than this are ignored [m], ≥ 0"},
      {"max_neighbors", &P::max_neighbors, "at most this many nearest others, ≥ 0"},
      {"group_speed", &P::group_speed,
       "others inside the clearance moving within this of the agent's velocity are companions and "
       "ignored [m/s], ≥ 0"},
      {"orca_interval", &P::orca_interval, "time between ORCA decisions [s], ≥ 0 (0: every step)"},
      {"neighbor_radius", &P::neighbor_radius, "others count by centre plus this [m], > 0"},
      {"use_patterns", &P::use_patterns, "steer v_pref with the learnt heading field"},
      {"pattern_cell", &P::pattern_cell, "the field's grid cell [m], > 0"},
      {"pattern_sample_distance", &P::pattern_sample_distance,
       "track displacement per heading sample [m], > 0"},
      {"pattern_min_speed", &P::pattern_min_speed,
       "slower displacements carry no heading [m/s], ≥ 0"},
      {"pattern_min_samples", &P::pattern_min_samples,
       "samples before a direction bin steers anyone, ≥ 1"},
      {"pattern_max_turn", &P::pattern_max_turn,
       "largest turn towards a bin's mean [rad], in (0, π]"},
      {"pattern_time", &P::pattern_time, "time constant of turning into the field [s], > 0"},
      {"use_exits", &P::use_exits, "steer towards learnt exit regions where the field is silent"},
      {"exit_radius", &P::exit_radius, "exit region radius [m], > 0"},
      {"exit_min_travel", &P::exit_min_travel, "shorter tracks mark no exit [m], ≥ 0"},
      {"exit_min_count", &P::exit_min_count, "exits before a region is anyone's goal, ≥ 1"},
      {"exit_max_angle", &P::exit_max_angle,
       "largest angle between heading and goal [rad], in (0, π]"},
      {"spread_rate", &P::spread_rate, "growth of σ per second of horizon [m/s], ≥ 0"},
      {"spread_speed_rate", &P::spread_speed_rate,
       "additional growth of σ per m/s of preferred speed [1/s], ≥ 0"},
      {"adapt", &P::adapt,
       "blend the roll-out with simpler forecasts and calibrate the spread online, from the "
       "scene's own past forecast errors (off by default; the benchmark turns it on)"},
      {"adapt_memory", &P::adapt_memory,
       "forgetting time constant of the online error statistics [s], > 0"},
      {"adapt_min_samples", &P::adapt_min_samples,
       "scored positions before a lead-time bin's weights and scale are used, ≥ 1"},
      {"adapt_lead_bin", &P::adapt_lead_bin, "width of the lead-time bins [s], > 0"},
      {"adapt_interval", &P::adapt_interval,
       "at most one forecast recorded for scoring per this long [s], ≥ 0"},
      {"coverage_target", &P::coverage_target,
       "fraction of errors the calibrated 2σ disc should hold, in (0, 1)"},
      {"calibration_rate", &P::calibration_rate,
       "step of log σ's scale per scored position (adaptive conformal inference), > 0"},
      {"agent_spread_max", &P::agent_spread_max,
       "a track's own spread factor, from its recent surprise, is clamped to [1/this, this], ≥ 1 "
       "(1: off)"},
  };
  return table;
}

template <>
const std::vector<ParamField<GvoParams>>& param_table<GvoParams>() {
  using P = GvoParams;
  static const std::vector<ParamField<P>> table{
      {"horizon", &P::horizon, "forward simulation [s], > 0"},
      {"dt", &P::dt, "simulation step = the forecast's step [s], in (0, horizon]"},
      {"control_dt", &P::control_dt, "the control cycle (the one-cycle sampling window) [s], > 0"},
      {"resolution", &P::resolution, "control sampling density, ≥ 2"},
      {"hold", &P::hold,
       "each control is held this long, then the robot resumes its preferred velocity (resume) or "
       "brakes [s], > 0 (≥ horizon: held throughout)"},
      {"resume", &P::resume, "after hold, track the preferred velocity (false: brake)"},
      {"limit_retreat", &P::limit_retreat,
       "while a control is held, back away from the preferred direction no faster than "
       "max_retreat (false: no such constraint, the paper's GVO)"},
      {"max_retreat", &P::max_retreat,
       "the fastest backing away from the preferred direction while a control is held [m/s], "
       "≥ 0"},
      {"brake_safe", &P::brake_safe,
       "when nothing is feasible, a control is the fallback's only if braking after its first "
       "step brings the robot to rest before any forecast comes within contact_distance + "
       "brake_margin + brake_spread × lead time; none: brake (false: no such check)"},
      {"brake_margin", &P::brake_margin, "added to contact_distance by brake_safe [m], ≥ 0"},
      {"brake_spread", &P::brake_spread,
       "brake_margin grows by this per second of lead time [m/s], ≥ 0"},
      {"rest_speed", &P::rest_speed, "brake_safe: at rest below this speed [m/s], > 0"},
      {"obstacle_margin", &P::obstacle_margin, "clearance kept from static obstacles [m], ≥ 0"},
      {"obstacle_check", &P::obstacle_check,
       "exact FCL queries below this clearance bound [m], > obstacle_margin"},
      {"velocity_time_constant", &P::velocity_time_constant,
       "weight of step k's velocity error ∝ exp(−t_k / this) [s], > 0"},
      {"reach_weight", &P::reach_weight, "cost per m·s of reachability-disc depth × time, ≥ 0"},
      {"smooth_weight", &P::smooth_weight, "cost per unit of control change, ≥ 0"},
      {"extrapolation", &P::extrapolation,
       "beyond the horizon, pedestrians walk on at their last forecast velocity and the robot at "
       "its final one for this long; the intrusion there counts [s], ≥ 0 (0: off)"},
      {"extrapolation_weight", &P::extrapolation_weight,
       "cost per m·s of intrusion beyond the horizon, ≥ 0"},
      {"fallback_progress_weight", &P::fallback_progress_weight,
       "nothing feasible: controls ranked by total intrusion [m·s] + this × velocity cost, ≥ 0"},
      {"contact_distance", &P::contact_distance,
       "pedestrian-centre-to-body distance of physical contact [m], ≥ 0"},
      {"contact_horizon", &P::contact_horizon,
       "the fallback first avoids contact within this, else stops [s], ≥ 0"},
  };
  return table;
}

template <>
const std::vector<ParamField<NavigatorParams>>& param_table<NavigatorParams>() {
  using P = NavigatorParams;
  static const std::vector<ParamField<P>> table{
      {"estimation_period", &P::estimation_period,
       "frames go to the estimator this often [s], > 0"},
      {"max_person_speed", &P::max_person_speed,
       "a track faster than this between calls is a glitch: it skips the estimator and starts "
       "afresh [m/s], > 0"},
      {"label_threshold", &P::label_threshold, "θ of the label rule (Eq. 2), in [0, 1]"},
      {"bound_gamma", &P::bound_gamma, "γ of the emotion bounds (§V-A), in [0, 1)"},
      {"pedestrian_radius", &P::pedestrian_radius, "physical radius with proxemics off [m], > 0"},
      {"comfort_margin", &P::comfort_margin,
       "added to every comfort distance the planner keeps [m], ≥ 0"},
      {"slowdown_distance", &P::slowdown_distance,
       "the preferred speed falls in proportion to the distance within this of the goal [m], > 0"},
      {"running_mean", &P::running_mean,
       "label from the running mean of E_t since convergence (false: this cycle's E_t)"},
      {"constant_velocity_hypothesis", &P::constant_velocity_hypothesis,
       "cautious planning: also keep every distance from where constant velocity puts each "
       "pedestrian"},
      {"look_ahead", &P::look_ahead, "plan beyond the GVO's horizon with the space-time search"},
      {"caution", &P::caution,
       "the comfort-for-time trade, in [0, 1]: hard distance pedestrian_radius + caution × "
       "(comfort − pedestrian_radius), the search's comfort weights × caution²"},
      {"replan_period", &P::replan_period, "a new space-time search at least this often [s], > 0"},
      {"track_lead", &P::track_lead,
       "the preferred velocity aims this far along the search's path [s], > 0"},
      {"detour_margin", &P::detour_margin,
       "the search's path is followed when it costs less than the route's straight line by more "
       "than this [s of cost], ≥ 0"},
      {"stall_time", &P::stall_time, "a stall: this long [s] (> 0) …"},
      {"stall_progress", &P::stall_progress, "… with less progress along the route than this [m]"},
      {"recovery_time", &P::recovery_time,
       "after a stall, caution 0 and half speed for this long [s], ≥ 0"},
      {"negotiate_after", &P::negotiate_after,
       "without the look-ahead, a stall is this long [s] (> 0) …"},
      {"negotiate_progress", &P::negotiate_progress,
       "… without this much progress along the route [m] (> 0)"},
      {"negotiate_ramp", &P::negotiate_ramp,
       "then the caution in force falls by 1/this per second until the robot gets on [s] "
       "(≥ 0; 0: never)"},
      {"negotiate_within", &P::negotiate_within,
       "negotiation only this close to the goal along the route [m], > 0"},

  };
  return table;
}

template <>
const std::vector<ParamField<SpaceTimeParams>>& param_table<SpaceTimeParams>() {
  using P = SpaceTimeParams;
  static const std::vector<ParamField<P>> table{
      {"horizon", &P::horizon, "how far the search looks [s], > 0"},
      {"dt", &P::dt, "layer step = the forecast's step [s], > 0"},
      {"cell", &P::cell, "nodes of a layer closer than this merge [m], > 0"},
      {"directions", &P::directions, "headings of the moves, ≥ 4"},
      {"contact_distance", &P::contact_distance,
       "pedestrian-centre-to-body distance of contact [m], ≥ 0"},
      {"contact_weight", &P::contact_weight, "cost per s of contact, ≥ 0"},
      {"comfort_weight", &P::comfort_weight, "cost per m·s of depth inside a comfort disc, ≥ 0"},
      {"reach_weight", &P::reach_weight, "cost per m·s of depth inside a reachability disc, ≥ 0"},
      {"sigma_scale", &P::sigma_scale, "discs grow by this × the forecast's σ(t), ≥ 0"},
      {"discount_time", &P::discount_time,
       "comfort and reachability costs t ahead weigh exp(−t / this) [s], > 0 (inf: none)"},
      {"clearance", &P::clearance, "kept from static obstacle edges [m], ≥ 0"},
      {"extrapolation", &P::extrapolation, "the straight look beyond the horizon [s], ≥ 0"},
      {"beam", &P::beam, "nodes kept per layer, ≥ 1"},
      {"corridor", &P::corridor,
       "the route's way is scored as the cheapest way within this of it [m], > 0"},
  };
  return table;
}

}  // namespace emonav
