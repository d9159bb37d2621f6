// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/spacetime.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "emonav/error.hpp"
#include "emonav/limits.hpp"
#include "emonav/params.hpp"
#include "spacetime_internal.hpp"

namespace emonav {

using namespace spacetime;  // the search's constants and index arithmetic

void validate(const SpaceTimeParams& p) {
  check_magnitudes(p, "space-time");
  check_positive(p.horizon, "space-time horizon");
  check_positive(p.dt, "space-time dt");
  check_positive(p.cell, "space-time cell");
  EMONAV_CHECK(p.directions >= 4 && p.directions <= 256,
               "space-time directions must be in [4, 256], got " << p.directions);
  EMONAV_CHECK(p.cell >= 0.01, "space-time cell must be >= 0.01 m, got " << p.cell);
  check_non_negative(p.contact_distance, "space-time contact_distance");
  check_non_negative(p.contact_weight, "space-time contact_weight");
  check_non_negative(p.comfort_weight, "space-time comfort_weight");
  check_non_negative(p.reach_weight, "space-time reach_weight");
  check_non_negative(p.sigma_scale, "space-time sigma_scale");
  check_non_negative(p.clearance, "space-time clearance");
  check_non_negative(p.extrapolation, "space-time extrapolation");
  EMONAV_CHECK(!std::isnan(p.discount_time) && p.discount_time > 0,
               "space-time discount_time must be > 0 (inf: none), got " << p.discount_time);
  EMONAV_CHECK(p.beam >= 1 && p.beam <= 100000,
               "space-time beam must be in [1, 100000], got " << p.beam);
  check_positive(p.corridor, "space-time corridor");
  EMONAV_CHECK(std::round(p.horizon / p.dt) <= 1000,
               "space-time horizon / dt must be at most 1000 layers, got " << p.horizon / p.dt);
}

Vec2 SpaceTimePath::at(double t) const {
  if (positions.empty()) return {};
  if (t <= 0 || positions.size() == 1) return positions.front();
  const double s = t / dt;
  const auto k = static_cast<std::size_t>(std::floor(s));
  if (k + 1 >= positions.size()) return positions.back();
  const double w = s - static_cast<double>(k);
  return positions[k] * (1 - w) + positions[k + 1] * w;
}

SpaceTimePlanner::SpaceTimePlanner(const SpaceTimeParams& params, ObstacleMap obstacles)
    : params_((validate(params), params)), obstacles_(std::move(obstacles)) {
  steps_ =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(params_.horizon / params_.dt)));
  extra_ = static_cast<std::size_t>(std::lround(params_.extrapolation / params_.dt));
  inv_cell_ = 1 / params_.cell;
  moves_.push_back({0, 0});  // wait
  for (double speed : {1.0, 0.5})
    for (int d = 0; d < params_.directions; ++d) {
      const double a = 2 * kPi * d / params_.directions;
      moves_.push_back({speed * std::cos(a), speed * std::sin(a)});
    }
}

void SpaceTimePlanner::check(const SpaceTimeProblem& pb) const {
  EMONAV_CHECK(is_finite(pb.start) && is_finite(pb.goal),
               "space-time start and goal must be finite, got (" << pb.start.x << ", " << pb.start.y
                                                                 << ") and (" << pb.goal.x << ", "
                                                                 << pb.goal.y << ")");
  check_positive(pb.goal_tolerance, "space-time goal_tolerance");
  check_positive(pb.max_speed, "space-time max_speed");
  EMONAV_CHECK(limits::in_world(pb.start) && limits::in_world(pb.goal),
               "space-time start and goal must be within +-" << limits::kMaxCoordinate << " m");
  // The lattice spans max_speed·horizon each way, `cell` apart, for every layer.
  const double side = 2 * (pb.max_speed * params_.horizon / params_.cell + 2);
  EMONAV_CHECK(side * side * static_cast<double>(steps_) <= kMaxLatticeCells,
               "space-time lattice too large: max_speed " << pb.max_speed << " m/s over "
                                                          << params_.horizon << " s at cell "
                                                          << params_.cell << " m");
  check_non_negative(pb.robot_radius, "space-time robot_radius");
  check_non_negative(pb.comfort_scale, "space-time comfort_scale");
  const std::size_t n = pb.comfort.size(), K = steps_;
  EMONAV_CHECK(pb.reach.size() == n, "space-time problem has " << n << " comfort distances but "
                                                               << pb.reach.size() << " reach ones");
  EMONAV_CHECK(pb.forecast.size() == n * K, "space-time forecast holds "
                                                << pb.forecast.size() << " positions, expected "
                                                << n << " pedestrians x " << K << " steps");
  EMONAV_CHECK(pb.sigma.empty() || pb.sigma.size() == n * K,
               "space-time sigma holds " << pb.sigma.size() << " values, expected 0 or " << n * K);
  for (std::size_t i = 0; i < n; ++i) {
    EMONAV_CHECK(std::isfinite(pb.comfort[i]) && pb.comfort[i] >= 0 && std::isfinite(pb.reach[i]) &&
                     pb.reach[i] >= 0,
                 "space-time pedestrian " << i << " has distances " << pb.comfort[i] << ", "
                                          << pb.reach[i] << " (must be finite and >= 0)");
    for (std::size_t k = 0; k < K; ++k) {
      EMONAV_CHECK(is_finite(pb.forecast[i * K + k]),
                   "space-time forecast of pedestrian " << i << " is not finite at step " << k + 1);
      EMONAV_CHECK(
          pb.sigma.empty() || (std::isfinite(pb.sigma[i * K + k]) && pb.sigma[i * K + k] >= 0),
          "space-time sigma of pedestrian " << i << " at step " << k + 1 << " is "
                                            << pb.sigma[i * K + k]);
    }
  }
  EMONAV_CHECK(std::isfinite(pb.warm_age) && pb.warm_age >= 0,
               "space-time warm_age must be finite and >= 0, got " << pb.warm_age);
  for (const Vec2& w : pb.warm_positions)
    EMONAV_CHECK(is_finite(w), "space-time warm start has a non-finite position");
  for (const Vec2& r : pb.reference)
    EMONAV_CHECK(is_finite(r), "space-time reference has a non-finite position");
}

bool SpaceTimePlanner::clear_in_cell(const Vec2& p, long c) const {
  // The cell centre's distance, once per search; by the triangle inequality it decides for most
  // cells as a whole (their verdict kept), the exact query the rest of the points.
  double& d = wall_distance_[static_cast<std::size_t>(c)];
  std::int8_t& verdict = wall_verdict_[static_cast<std::size_t>(c)];
  const double h = params_.cell;
  const auto centre = [&] {
    return origin_ + Vec2{(static_cast<double>(c / side_) + 0.5) * h,
                          (static_cast<double>(c % side_) + 0.5) * h};
  };
  if (verdict == kCellUnknown) {
    d = obstacles_.distance(centre());
    // Every point of the cell is within half its diagonal (and rounding) of the centre: the
    // tests below then decide alike for all of them.
    const double reach = h * 0.7071067811865476 + 1e-9;
    verdict = d - reach >= params_.clearance  ? kCellClear
              : d + reach < params_.clearance ? kCellBlocked
                                              : kCellSplit;
    if (verdict != kCellSplit) return verdict == kCellClear;
  }
  const double off = norm(p - centre());
  if (d - off >= params_.clearance) return true;
  if (d + off < params_.clearance) return false;
  return obstacles_.distance(p) >= params_.clearance;
}

bool SpaceTimePlanner::score(const SpaceTimeProblem& pb, const std::vector<Vec2>& positions,
                             double age, SpaceTimePath& out) const {
  if (positions.size() < 2) return false;
  SpaceTimePath old;
  old.dt = params_.dt;
  old.positions = positions;
  out = {};
  out.dt = params_.dt;
  out.positions.push_back(pb.start);
  const double step = pb.max_speed * params_.dt * (1 + 1e-6);
  double contact, comfort, reach;
  for (std::size_t k = 1; k <= steps_; ++k) {
    const Vec2 p = old.at(age + static_cast<double>(k) * params_.dt);
    const long c = cell_of(p);
    if (norm(p - out.positions.back()) > step || !move_ok(out.positions.back(), p, c)) return false;
    out.cost += params_.dt * lattice_rate(pb, k, p, c);
    rate(pb, k, p, contact, comfort, reach);
    out.contact_s += params_.dt * contact;
    out.comfort_ms += params_.dt * comfort;
    out.reach_ms += params_.dt * reach;
    out.positions.push_back(p);
    if (norm(p - pb.goal) <= pb.goal_tolerance) {
      out.reaches_goal = true;
      return true;
    }
  }
  out.cost += look(pb, steps_, out.positions.back());
  return true;
}

SpaceTimePath SpaceTimePlanner::trace(const SpaceTimeProblem& pb, std::int32_t node, bool goal) {
  SpaceTimePath out;
  out.dt = params_.dt;
  out.reaches_goal = goal;
  out.cost = nodes_[static_cast<std::size_t>(node)].g;
  const Node& end = nodes_[static_cast<std::size_t>(node)];
  if (!goal)
    out.cost +=
        static_cast<std::size_t>(end.layer) == steps_ ? look(pb, steps_, end.p) : to_go(pb, end.p);
  for (std::int32_t n = node; n >= 0; n = nodes_[static_cast<std::size_t>(n)].parent)
    out.positions.push_back(nodes_[static_cast<std::size_t>(n)].p);
  std::reverse(out.positions.begin(), out.positions.end());
  double contact, comfort, reach;
  for (std::size_t k = 1; k < out.positions.size(); ++k) {
    rate(pb, k, out.positions[k], contact, comfort, reach);
    out.contact_s += params_.dt * contact;
    out.comfort_ms += params_.dt * comfort;
    out.reach_ms += params_.dt * reach;
  }
  return out;
}

std::int32_t SpaceTimePlanner::layered(const SpaceTimeProblem& pb, std::size_t beam, double& bound,
                                       Search& stats) {
  const auto cells = static_cast<std::size_t>(side_ * side_);
  const double dt = params_.dt, step = pb.max_speed * dt;
  // Every move is shorter than twice the clearance (and than the rounding of its length).
  const bool short_moves = step * (1 + 1e-9) + 1e-9 < 2 * params_.clearance;
  nodes_.clear();
  nodes_.push_back({pb.start, 0.0, -1, 0, to_go(pb, pb.start), cell_of(pb.start)});
  if (norm(pb.start - pb.goal) <= pb.goal_tolerance) {
    bound = 0;
    return 0;
  }
  std::vector<std::int32_t> now{0}, next;
  holder_.assign(cells, -1);
  std::int32_t end = -1;
  for (std::size_t k = 0; k < steps_ && !now.empty(); ++k) {
    next.clear();
    for (const std::int32_t id : now) {
      const Node node = nodes_[static_cast<std::size_t>(id)];
      ++stats.expansions;
      for (const Vec2& m : moves_) {
        const Vec2 q = node.p + m * step;
        const long c = cell_of(q);
        if (c < 0 || (!corridor_.empty() && !corridor_[static_cast<std::size_t>(c)]) ||
            !move_ok(node.p, q, c, short_moves))
          continue;
        const double g = node.g + dt * lattice_rate(pb, k + 1, q, c), rest = to_go(pb, q);
        const double f = g + rest;
        if (f >= bound) continue;
        const Node child{q, g, id, static_cast<std::int32_t>(k + 1), rest, c};
        if (norm(q - pb.goal) <= pb.goal_tolerance) {  // arrived: final
          end = static_cast<std::int32_t>(nodes_.size());
          nodes_.push_back(child);
          bound = g;
          continue;
        }
        // Within a cell the least cost + time to go stays (in free space a layer's costs tie,
        // and the one nearer the goal should stay).
        std::int32_t& held = holder_[static_cast<std::size_t>(c)];
        if (held < 0) {
          held = static_cast<std::int32_t>(nodes_.size());
          nodes_.push_back(child);
          next.push_back(held);
        } else if (const Node& old = nodes_[static_cast<std::size_t>(held)]; f < old.g + old.rest) {
          nodes_[static_cast<std::size_t>(held)] = child;
        }
      }
    }
    now.clear();
    ranked_.clear();
    for (const std::int32_t id : next) {
      const Node& n = nodes_[static_cast<std::size_t>(id)];
      holder_[static_cast<std::size_t>(n.cell)] = -1;
      if (n.g + n.rest < bound) now.push_back(id);
    }
    if (now.size() > beam) {  // the beam: least cost so far + the straight look's
      for (const std::int32_t id : now) {
        const Node& n = nodes_[static_cast<std::size_t>(id)];
        ranked_.push_back({n.g + look(pb, k + 1, n.p), id});
      }
      std::nth_element(ranked_.begin(), ranked_.begin() + static_cast<long>(beam), ranked_.end());
      now.clear();
      for (std::size_t r = 0; r < beam; ++r) now.push_back(ranked_[r].second);
      stats.pruned = true;
    }
  }
  for (const std::int32_t id : now) {  // the last layer ends with the look beyond the horizon
    const Node& n = nodes_[static_cast<std::size_t>(id)];
    if (static_cast<std::size_t>(n.layer) != steps_) continue;
    const double total = n.g + look(pb, steps_, n.p);
    if (total < bound) {
      bound = total;
      end = id;
    }
  }
  return end;
}

double SpaceTimePlanner::corridor_cost(const SpaceTimeProblem& pb, Search& stats) {
  corridor_.clear();
  if (pb.reference.size() < 2) return kInf;
  // The lattice cells within `corridor` of the reference's polyline.
  const auto cells = static_cast<std::size_t>(side_ * side_);
  std::vector<unsigned char> mask(cells, 0);
  const double h = params_.cell, w = params_.corridor;
  for (std::size_t j = 0; j + 1 < pb.reference.size(); ++j) {
    const Vec2 a = pb.reference[j], b = pb.reference[j + 1];
    const long x0 =
        std::max(0L, static_cast<long>(std::floor((std::min(a.x, b.x) - w - origin_.x) / h)));
    const long x1 = std::min(
        side_ - 1, static_cast<long>(std::floor((std::max(a.x, b.x) + w - origin_.x) / h)));
    const long y0 =
        std::max(0L, static_cast<long>(std::floor((std::min(a.y, b.y) - w - origin_.y) / h)));
    const long y1 = std::min(
        side_ - 1, static_cast<long>(std::floor((std::max(a.y, b.y) + w - origin_.y) / h)));
    const Vec2 ab = b - a;
    const double len2 = dot(ab, ab);
    for (long x = x0; x <= x1; ++x)
      for (long y = y0; y <= y1; ++y) {
        const Vec2 c =
            origin_ + Vec2{(static_cast<double>(x) + 0.5) * h, (static_cast<double>(y) + 0.5) * h};
        const double u = len2 > 0 ? std::clamp(dot(c - a, ab) / len2, 0.0, 1.0) : 0.0;
        if (norm(c - (a + ab * u)) <= w) mask[static_cast<std::size_t>(x * side_ + y)] = 1;
      }
  }
  corridor_ = std::move(mask);
  double bound = kInf;
  for (const std::size_t beam : {std::size_t{1}, params_.beam}) layered(pb, beam, bound, stats);
  corridor_.clear();
  return bound;
}

SpaceTimePath SpaceTimePlanner::plan(const SpaceTimeProblem& pb) {
  check(pb);
  prepare_layers(pb);
  rasterize(pb);
  // Candidates, cheapest kept: the warm start, the greedy path (a beam of one), the beam's.
  SpaceTimePath best;
  double bound = kInf;
  Search stats;
  const double reference_cost = corridor_cost(pb, stats);
  if (score(pb, pb.warm_positions, pb.warm_age, best)) {
    best.warm = true;
    bound = best.cost;
  }
  for (const std::size_t beam : {std::size_t{1}, params_.beam}) {
    const double before = bound;
    const std::int32_t end = layered(pb, beam, bound, stats);
    if (end >= 0 && bound < before)
      best = trace(pb, end,
                   norm(nodes_[static_cast<std::size_t>(end)].p - pb.goal) <= pb.goal_tolerance);
  }
  if (best.positions.empty()) best = trace(pb, 0, false);  // nowhere to go: stay
  best.pruned = stats.pruned;
  best.reference_cost = reference_cost;
  best.expansions = stats.expansions;
  return best;
}

}  // namespace emonav
