// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/look_ahead.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "emonav/error.hpp"

namespace emonav {

void validate(const LookAheadParams& p) {
  validate(p.search);
  check_positive(p.replan_period, "look-ahead replan_period");
  check_positive(p.track_lead, "look-ahead track_lead");
  check_non_negative(p.detour_margin, "look-ahead detour_margin");
  check_positive(p.stall_time, "look-ahead stall_time");
  check_non_negative(p.stall_progress, "look-ahead stall_progress");
  check_non_negative(p.recovery_time, "look-ahead recovery_time");
}

LookAhead::LookAhead(const LookAheadParams& params, const ObstacleMap& obstacles)
    : params_((validate(params), params)), planner_(params.search, obstacles) {}

void LookAhead::clear() {
  path_ = {};
  clearance_.clear();
  has_path_ = following_ = false;
  progress_.clear();
  has_recovery_ = false;
}

bool LookAhead::due(double time) const {
  constexpr double kSlack = 1e-6;
  return !has_path_ || time - path_time_ >= params_.replan_period - kSlack;
}

void LookAhead::replan(double time, SpaceTimeProblem problem, const std::vector<long>& ids) {
  EMONAV_CHECK(ids.size() == problem.comfort.size(), "look-ahead got " << ids.size() << " ids for "
                                                                       << problem.comfort.size()
                                                                       << " pedestrians");
  if (has_path_) {
    problem.warm_positions = path_.positions;
    problem.warm_age = std::max(0.0, time - path_time_);
  }
  path_ = planner_.plan(problem);
  path_time_ = time;
  has_path_ = true;
  const std::size_t K = planner_.steps();
  following_ = path_.reference_cost > path_.cost + params_.detour_margin;
  clearance_.clear();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t k = 1; k < path_.positions.size(); ++k)
      d = std::min(
          d, norm(path_.positions[k] - problem.forecast[i * K + k - 1]) - problem.robot_radius);
    clearance_[ids[i]] = d;
  }
}

double LookAhead::clearance(long id) const {
  const auto it = clearance_.find(id);
  return it == clearance_.end() ? std::numeric_limits<double>::infinity() : it->second;
}

Vec2 LookAhead::preferred_velocity(double time, const Vec2& robot, double max_speed,
                                   const Vec2& route_velocity) const {
  if (!has_path_ || !following_) return route_velocity;
  const double lead = params_.track_lead;
  const Vec2 target = path_.at(time - path_time_ + lead);
  Vec2 v = (target - robot) / lead;
  const double s = norm(v);
  if (s > max_speed) v = v * (max_speed / s);
  return v;
}

bool LookAhead::recovering(double time, double to_goal) {
  if (has_recovery_ && time < recover_until_) return true;
  progress_.emplace_back(time, to_goal);
  while (progress_.size() > 1 && time - progress_[1].first >= params_.stall_time)
    progress_.pop_front();
  const auto& [t0, d0] = progress_.front();
  if (time - t0 >= params_.stall_time && d0 - to_goal < params_.stall_progress) {
    recover_until_ = time + params_.recovery_time;
    has_recovery_ = params_.recovery_time > 0;
    progress_.clear();  // progress is measured afresh after the recovery
    return has_recovery_;
  }
  return false;
}

}  // namespace emonav
