// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/prediction.hpp"

#include <algorithm>
#include <cmath>
#include <ostream>

#include "emonav/error.hpp"
#include "emonav/limits.hpp"
#include "emonav/params.hpp"

namespace emonav {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::ostream& operator<<(std::ostream& os, const Vec2& v) {
  return os << '(' << v.x << ", " << v.y << ')';
}

// Direction bin (8 of 45°, bin 0 centred on +x) of a non-zero vector.
int bin_of(const Vec2& v) {
  const double a = std::atan2(v.y, v.x);  // (−π, π]
  const int b = static_cast<int>(std::floor(a / (kPi / 4.0) + 0.5));
  return (b % 8 + 8) % 8;
}

std::int64_t cell_index(double coordinate, double cell) {
  return static_cast<std::int64_t>(std::floor(coordinate / cell));
}

}  // namespace

void validate(const PredictionParams& p) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  EMONAV_CHECK(positive(p.horizon), "horizon must be finite and > 0, got " << p.horizon);
  EMONAV_CHECK(positive(p.dt), "dt must be finite and > 0, got " << p.dt);
  check_magnitudes(p, "");
  limits::check_horizon(p.horizon, p.dt, "horizon", "dt");
  EMONAV_CHECK(std::isfinite(p.pref_blend) && p.pref_blend >= 0.0 && p.pref_blend <= 1.0,
               "pref_blend must be in [0, 1], got " << p.pref_blend);
  EMONAV_CHECK(positive(p.max_speed), "max_speed must be finite and > 0, got " << p.max_speed);
  EMONAV_CHECK(non_negative(p.neighbor_dist),
               "neighbor_dist must be finite and >= 0, got " << p.neighbor_dist);
  EMONAV_CHECK(p.max_neighbors >= 0, "max_neighbors must be >= 0, got " << p.max_neighbors);
  EMONAV_CHECK(non_negative(p.group_speed),
               "group_speed must be finite and >= 0, got " << p.group_speed);
  EMONAV_CHECK(non_negative(p.orca_interval),
               "orca_interval must be finite and >= 0, got " << p.orca_interval);
  EMONAV_CHECK(positive(p.neighbor_radius),
               "neighbor_radius must be finite and > 0, got " << p.neighbor_radius);
  EMONAV_CHECK(positive(p.pattern_cell),
               "pattern_cell must be finite and > 0, got " << p.pattern_cell);
  EMONAV_CHECK(positive(p.pattern_sample_distance),
               "pattern_sample_distance must be finite and > 0, got " << p.pattern_sample_distance);
  EMONAV_CHECK(non_negative(p.pattern_min_speed),
               "pattern_min_speed must be finite and >= 0, got " << p.pattern_min_speed);
  EMONAV_CHECK(p.pattern_min_samples >= 1,
               "pattern_min_samples must be >= 1, got " << p.pattern_min_samples);
  EMONAV_CHECK(
      std::isfinite(p.pattern_max_turn) && p.pattern_max_turn > 0.0 && p.pattern_max_turn <= kPi,
      "pattern_max_turn must be in (0, pi], got " << p.pattern_max_turn);
  EMONAV_CHECK(positive(p.pattern_time),
               "pattern_time must be finite and > 0, got " << p.pattern_time);
  EMONAV_CHECK(positive(p.exit_radius),
               "exit_radius must be finite and > 0, got " << p.exit_radius);
  EMONAV_CHECK(non_negative(p.exit_min_travel),
               "exit_min_travel must be finite and >= 0, got " << p.exit_min_travel);
  EMONAV_CHECK(p.exit_min_count >= 1, "exit_min_count must be >= 1, got " << p.exit_min_count);
  EMONAV_CHECK(std::isfinite(p.exit_max_angle) && p.exit_max_angle > 0.0 && p.exit_max_angle <= kPi,
               "exit_max_angle must be in (0, pi], got " << p.exit_max_angle);
  EMONAV_CHECK(non_negative(p.spread_rate),
               "spread_rate must be finite and >= 0, got " << p.spread_rate);
  EMONAV_CHECK(non_negative(p.spread_speed_rate),
               "spread_speed_rate must be finite and >= 0, got " << p.spread_speed_rate);
  EMONAV_CHECK(positive(p.adapt_memory),
               "adapt_memory must be finite and > 0, got " << p.adapt_memory);
  EMONAV_CHECK(p.adapt_min_samples >= 1,
               "adapt_min_samples must be >= 1, got " << p.adapt_min_samples);
  EMONAV_CHECK(positive(p.adapt_lead_bin),
               "adapt_lead_bin must be finite and > 0, got " << p.adapt_lead_bin);
  EMONAV_CHECK(non_negative(p.adapt_interval),
               "adapt_interval must be finite and >= 0, got " << p.adapt_interval);
  EMONAV_CHECK(
      std::isfinite(p.coverage_target) && p.coverage_target > 0.0 && p.coverage_target < 1.0,
      "coverage_target must be in (0, 1), got " << p.coverage_target);
  EMONAV_CHECK(positive(p.calibration_rate),
               "calibration_rate must be finite and > 0, got " << p.calibration_rate);
  EMONAV_CHECK(std::isfinite(p.agent_spread_max) && p.agent_spread_max >= 1.0,
               "agent_spread_max must be finite and >= 1, got " << p.agent_spread_max);
}

const Vec2& Prediction::position(std::size_t agent, std::size_t step) const {
  EMONAV_CHECK(agent < ids.size() && step < steps,
               "position(" << agent << ", " << step << ") out of range for " << ids.size()
                           << " agents × " << steps << " steps");
  return positions[agent * steps + step];
}

Predictor::Predictor(const PredictionParams& params, ObstacleMap obstacles)
    : params_((validate(params), params)),
      obstacles_(std::move(obstacles)),
      cos_max_turn_(std::cos(params_.pattern_max_turn)),
      adapter_(params_) {}

std::int64_t Predictor::cell_key(std::int64_t cx, std::int64_t cy) {
  // Cells within ±2³¹ of the origin map one-to-one (2 147 km at 1 m cells).
  return static_cast<std::int64_t>((static_cast<std::uint64_t>(cx) << 32) ^
                                   (static_cast<std::uint64_t>(cy) & 0xffffffffULL));
}

void Predictor::add_sample(const Vec2& midpoint, const Vec2& heading) {
  const std::int64_t cx = cell_index(midpoint.x, params_.pattern_cell);
  const std::int64_t cy = cell_index(midpoint.y, params_.pattern_cell);
  const int b = bin_of(heading);
  for (std::int64_t dx = -1; dx <= 1; ++dx)
    for (std::int64_t dy = -1; dy <= 1; ++dy) {
      Bin& bin = cells_[cell_key(cx + dx, cy + dy)].bins[b];
      bin.sum += heading;
      ++bin.count;
    }
  ++samples_;
}

void Predictor::observe(double time, const std::vector<Observation>& frame) {
  EMONAV_CHECK(std::isfinite(time), "time must be finite, got " << time);
  limits::check_time(time, "time");
  EMONAV_CHECK(!has_time_ || time > last_time_,
               "frames must come in time order: time " << time << " is not after " << last_time_);
  sorted_ids_.clear();
  for (const Observation& o : frame) {
    EMONAV_CHECK(is_finite(o.position),
                 "position of id " << o.id << " must be finite, got " << o.position);
    EMONAV_CHECK(limits::in_world(o.position), "position of id " << o.id << " must be within +-"
                                                                 << limits::kMaxCoordinate
                                                                 << " m, got " << o.position);
    sorted_ids_.push_back(o.id);
  }
  std::sort(sorted_ids_.begin(), sorted_ids_.end());
  const auto dup = std::adjacent_find(sorted_ids_.begin(), sorted_ids_.end());
  EMONAV_CHECK(dup == sorted_ids_.end(), "id " << *dup << " appears twice in the frame");

  // Tracks absent from this frame end; those that went somewhere mark an exit. They end in id
  // order, so the clustering does not depend on the hash map's order.
  ended_.clear();
  for (const auto& [id, track] : tracks_)
    if (!std::binary_search(sorted_ids_.begin(), sorted_ids_.end(), id)) ended_.push_back(id);
  std::sort(ended_.begin(), ended_.end());
  for (long id : ended_) {
    const TrackSample& t = tracks_.at(id);
    if (norm(t.last - t.first) >= params_.exit_min_travel) add_exit(t.last);
    tracks_.erase(id);
  }
  const double d_min = params_.pattern_sample_distance;
  for (const Observation& o : frame) {
    auto it = tracks_.find(o.id);
    if (it == tracks_.end()) {
      tracks_.emplace(
          o.id, TrackSample{o.position, o.position, time, o.position, time, o.position, time});
      continue;
    }
    TrackSample& t = it->second;
    t.prev = t.last;
    t.prev_time = t.last_time;
    t.last = o.position;
    t.last_time = time;
    const Vec2 d = o.position - t.anchor;
    const double len = norm(d);
    if (len < d_min) continue;
    const double elapsed = time - t.anchor_time;
    if (len >= params_.pattern_min_speed * elapsed) add_sample(t.anchor + 0.5 * d, d / len);
    t.anchor = o.position;
    t.anchor_time = time;
  }
  if (params_.adapt) adapter_.score(time, frame);
  last_time_ = time;
  has_time_ = true;
}

void Predictor::add_exit(const Vec2& position) {
  ExitRegion* nearest = nullptr;
  double best = params_.exit_radius * params_.exit_radius;
  for (ExitRegion& e : exits_) {
    const double d = abs_sq(e.center - position);
    if (d <= best) {
      best = d;
      nearest = &e;
    }
  }
  if (nearest == nullptr) {
    exits_.push_back({position, 1});
    return;
  }
  ++nearest->count;
  nearest->center += (position - nearest->center) / static_cast<double>(nearest->count);
}

bool Predictor::exit_direction(const Vec2& position, const Vec2& heading, Vec2& out) const {
  if (exits_.empty() || !(abs_sq(heading) > 0.0)) return false;
  const Vec2 d = normalized(heading);
  const double cos_max = std::cos(params_.exit_max_angle);
  const double near_sq = 4.0 * params_.exit_radius * params_.exit_radius;
  double best = 0.0;
  for (const ExitRegion& e : exits_) {
    if (e.count < static_cast<std::size_t>(params_.exit_min_count)) continue;
    const Vec2 to = e.center - position;
    const double len_sq = abs_sq(to);
    if (len_sq <= near_sq) continue;
    const Vec2 u = to / std::sqrt(len_sq);
    const double c = dot(u, d);
    if (c < cos_max) continue;
    const double score = static_cast<double>(e.count) * c;
    if (score > best) {
      best = score;
      out = u;
    }
  }
  return best > 0.0;
}

void Predictor::reset() {
  exits_.clear();
  cells_.clear();
  tracks_.clear();
  samples_ = 0;
  adapter_.reset();
  has_time_ = false;
  last_time_ = 0;
}

bool Predictor::pattern_heading(const Vec2& position, const Vec2& heading, Vec2& out) const {
  if (cells_.empty() || !(abs_sq(heading) > 0.0)) return false;
  const auto it = cells_.find(cell_key(cell_index(position.x, params_.pattern_cell),
                                       cell_index(position.y, params_.pattern_cell)));
  if (it == cells_.end()) return false;
  const Vec2 d = normalized(heading);
  const double cos_max = cos_max_turn_;
  const int b = bin_of(d);
  std::uint32_t best = 0;
  for (int k = -1; k <= 1; ++k) {
    const Bin& bin = it->second.bins[(b + k + 8) % 8];
    if (bin.count < static_cast<std::uint32_t>(params_.pattern_min_samples) || bin.count <= best)
      continue;
    const double n = norm(bin.sum);
    if (!(n > 0.0)) continue;
    const Vec2 m = bin.sum / n;
    if (dot(m, d) < cos_max) continue;
    best = bin.count;
    out = m;
  }
  return best > 0;
}

}  // namespace emonav
