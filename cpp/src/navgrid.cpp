// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/navgrid.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>

#include "emonav/error.hpp"
#include "geometry.hpp"

namespace emonav {

using detail::inside_polygon;
using detail::point_segment_distance;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

void validate(const NavGridParams& p) {
  check_positive(p.resolution, "navigation grid resolution");
  check_non_negative(p.clearance, "navigation grid clearance");
  check_non_negative(p.border, "navigation grid border");
  check_positive(p.lookahead, "navigation grid lookahead");
  EMONAV_CHECK(p.max_cells >= 1, "navigation grid max_cells must be >= 1, got " << p.max_cells);
}

NavigationGrid::NavigationGrid(const ObstacleMap& obstacles, const NavGridParams& params)
    : obstacles_(obstacles), params_(params) {
  validate(params_);
}

long NavigationGrid::cell_of(const Vec2& p) const {
  if (!has_goal_) return -1;
  const double fx = (p.x - origin_.x) / params_.resolution;
  const double fy = (p.y - origin_.y) / params_.resolution;
  if (!(fx >= 0 && fy >= 0 && fx < static_cast<double>(nx_) && fy < static_cast<double>(ny_)))
    return -1;
  return static_cast<long>(static_cast<std::size_t>(fy) * nx_ + static_cast<std::size_t>(fx));
}

Vec2 NavigationGrid::centre(std::size_t c) const {
  return {origin_.x + (static_cast<double>(c % nx_) + 0.5) * params_.resolution,
          origin_.y + (static_cast<double>(c / nx_) + 0.5) * params_.resolution};
}

void NavigationGrid::set_goal(const Vec2& goal, const Vec2& robot) {
  EMONAV_CHECK(is_finite(goal) && is_finite(robot),
               "navigation grid goal (" << goal.x << ", " << goal.y << ") and robot (" << robot.x
                                        << ", " << robot.y << ") must be finite");
  goal_ = goal;
  has_goal_ = false;
  nx_ = ny_ = 0;
  cost_.clear();
  next_.clear();
  blocked_.clear();
  if (obstacles_.empty()) return;
  fit_grid(goal, robot);
  has_goal_ = true;
  block_walls();
  plan_from(goal);
}

void NavigationGrid::fit_grid(const Vec2& goal, const Vec2& robot) {
  Vec2 lo{std::min(goal.x, robot.x), std::min(goal.y, robot.y)};
  Vec2 hi{std::max(goal.x, robot.x), std::max(goal.y, robot.y)};
  for (const auto& s : obstacles_.segments())
    for (const Vec2& p : s) {
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
    }
  for (const auto& poly : obstacles_.polygons())
    for (const Vec2& p : poly) {
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
    }
  const double res = params_.resolution, border = params_.border;
  origin_ = {lo.x - border, lo.y - border};
  nx_ = static_cast<std::size_t>(std::ceil((hi.x - lo.x + 2 * border) / res)) + 1;
  ny_ = static_cast<std::size_t>(std::ceil((hi.y - lo.y + 2 * border) / res)) + 1;
  EMONAV_CHECK(nx_ * ny_ <= params_.max_cells,
               "navigation grid of " << nx_ << " x " << ny_ << " cells exceeds max_cells "
                                     << params_.max_cells << "; raise the resolution");
}

void NavigationGrid::block_segment(const Vec2& a, const Vec2& b) {
  // Only the cells of the segment's bounding box, inflated by the clearance.
  const double res = params_.resolution, c = params_.clearance;
  const long x0 = std::max(0L, static_cast<long>((std::min(a.x, b.x) - c - origin_.x) / res));
  const long x1 = std::min(static_cast<long>(nx_) - 1,
                           static_cast<long>((std::max(a.x, b.x) + c - origin_.x) / res) + 1);
  const long y0 = std::max(0L, static_cast<long>((std::min(a.y, b.y) - c - origin_.y) / res));
  const long y1 = std::min(static_cast<long>(ny_) - 1,
                           static_cast<long>((std::max(a.y, b.y) + c - origin_.y) / res) + 1);
  for (long y = y0; y <= y1; ++y)
    for (long x = x0; x <= x1; ++x) {
      const std::size_t cell = static_cast<std::size_t>(y) * nx_ + static_cast<std::size_t>(x);
      if (point_segment_distance(centre(cell), a, b) < c) blocked_[cell] = 1;
    }
}

void NavigationGrid::block_walls() {
  const std::size_t n = nx_ * ny_;
  blocked_.assign(n, 0);
  for (const auto& s : obstacles_.segments()) block_segment(s[0], s[1]);
  for (const auto& poly : obstacles_.polygons()) {
    for (std::size_t i = 0; i < poly.size(); ++i)
      block_segment(poly[i], poly[(i + 1) % poly.size()]);
    Vec2 plo = poly[0], phi = poly[0];
    for (const Vec2& p : poly) {
      plo = {std::min(plo.x, p.x), std::min(plo.y, p.y)};
      phi = {std::max(phi.x, p.x), std::max(phi.y, p.y)};
    }
    for (std::size_t cell = 0; cell < n; ++cell) {
      const Vec2 q = centre(cell);
      if (q.x >= plo.x && q.x <= phi.x && q.y >= plo.y && q.y <= phi.y && inside_polygon(poly, q))
        blocked_[cell] = 1;
    }
  }
}

void NavigationGrid::plan_from(const Vec2& goal) {
  const std::size_t n = nx_ * ny_;
  const double res = params_.resolution;
  cost_.assign(n, kInf);
  next_.assign(n, -1);
  const long g = cell_of(goal);
  if (g < 0 || blocked_[static_cast<std::size_t>(g)]) return;
  using Item = std::pair<double, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  cost_[static_cast<std::size_t>(g)] = 0;
  open.push({0.0, static_cast<std::size_t>(g)});
  const double diag = std::sqrt(2.0) * res;
  while (!open.empty()) {
    const auto [d, cell] = open.top();
    open.pop();
    if (d > cost_[cell]) continue;
    const long cx = static_cast<long>(cell % nx_), cy = static_cast<long>(cell / nx_);
    for (long dy = -1; dy <= 1; ++dy)
      for (long dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const long x = cx + dx, y = cy + dy;
        if (x < 0 || y < 0 || x >= static_cast<long>(nx_) || y >= static_cast<long>(ny_)) continue;
        const std::size_t nb = static_cast<std::size_t>(y) * nx_ + static_cast<std::size_t>(x);
        if (blocked_[nb]) continue;
        const double nd = d + (dx != 0 && dy != 0 ? diag : res);
        if (nd < cost_[nb]) {
          cost_[nb] = nd;
          next_[nb] = static_cast<long>(cell);
          open.push({nd, nb});
        }
      }
  }
}

long NavigationGrid::nearest_with_path(const Vec2& p) const {
  const long c = cell_of(p);
  if (c < 0) return -1;
  const long reach = static_cast<long>(std::ceil(params_.clearance / params_.resolution)) + 1;
  const long cx = c % static_cast<long>(nx_), cy = c / static_cast<long>(nx_);
  long best = -1;
  double best_d = kInf;
  for (long y = std::max(0L, cy - reach); y <= std::min(static_cast<long>(ny_) - 1, cy + reach);
       ++y)
    for (long x = std::max(0L, cx - reach); x <= std::min(static_cast<long>(nx_) - 1, cx + reach);
         ++x) {
      const std::size_t cell = static_cast<std::size_t>(y) * nx_ + static_cast<std::size_t>(x);
      if (!std::isfinite(cost_[cell])) continue;
      const double d = norm(centre(cell) - p);
      if (d < best_d && !obstacles_.intersects(p, centre(cell))) {
        best_d = d;
        best = static_cast<long>(cell);
      }
    }
  return best;
}

bool NavigationGrid::has_path(const Vec2& p) const {
  if (!has_goal_) return true;  // no obstacles: the straight line is the path
  const long c = cell_of(p);
  return c >= 0 && std::isfinite(cost_[static_cast<std::size_t>(c)]);
}

double NavigationGrid::cost_to_go(const Vec2& p) const {
  if (!has_path(p) || !has_goal_) return norm(goal_ - p);
  return cost_[static_cast<std::size_t>(cell_of(p))];
}

Vec2 NavigationGrid::direction(const Vec2& p) const {
  const Vec2 to_goal = goal_ - p;
  const double dist = norm(to_goal);
  if (dist < 1e-9) return {};
  const Vec2 straight = to_goal / dist;
  const double radius = params_.clearance;
  if (!has_goal_ || obstacles_.visible(p, goal_, radius)) return straight;
  // Within a wall's inflated band (where corner cutting can lead): rejoin the path at the
  // nearest cell that has one, on this side of the wall.
  const long c0 = has_path(p) ? cell_of(p) : nearest_with_path(p);
  if (c0 < 0) return straight;
  // Walk the descending path; aim at the farthest point still in view.
  long c = c0;
  Vec2 target = centre(static_cast<std::size_t>(c));
  const double max_steps = params_.lookahead / params_.resolution;
  for (int k = 0; k < static_cast<int>(max_steps) && c >= 0; ++k) {
    const long nxt = next_[static_cast<std::size_t>(c)];
    if (nxt < 0) {
      if (obstacles_.visible(p, goal_, 0.5 * radius)) target = goal_;
      break;
    }
    const Vec2 q = centre(static_cast<std::size_t>(nxt));
    if (!obstacles_.visible(p, q, 0.5 * radius)) break;
    target = q;
    c = nxt;
  }
  const Vec2 d = target - p;
  const double n = norm(d);
  return n > 1e-9 ? d / n : straight;
}

}  // namespace emonav
