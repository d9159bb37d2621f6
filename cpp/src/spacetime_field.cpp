// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The space-time search's cost field (spacetime.hpp): each layer's pedestrians, bucketed and
// rasterized where the robot can be, and the cost rate, look-ahead and cell of a point.
#include <algorithm>
#include <cmath>
#include <limits>

#include "emonav/spacetime.hpp"
#include "spacetime_internal.hpp"

namespace emonav {

using namespace spacetime;  // the search's constants and index arithmetic

void SpaceTimePlanner::prepare_layers(const SpaceTimeProblem& pb) {
  const std::size_t n = pb.comfort.size(), K = steps_, W = steps_;
  crowd_ = pb.forecast;
  layers_.resize(W + 1);
  for (std::size_t k = 1; k <= W; ++k) {
    Layer& L = layers_[k];
    L.comfort.assign(n, 0);
    L.reach.assign(n, 0);
    L.scale.assign(n, 1);
    L.far_sq.assign(n, 0);
    double reach_max = 0;
    Vec2 lo{kInf, kInf}, hi{-kInf, -kInf};
    for (std::size_t i = 0; i < n; ++i) {
      const double sigma = pb.sigma.empty() ? 0.0 : pb.sigma[i * K + k - 1];
      const double widen = params_.sigma_scale * sigma;
      const double c = pb.comfort[i];
      L.comfort[i] = c + widen;
      L.reach[i] = pb.reach[i] > 0 ? pb.reach[i] + widen : 0.0;
      L.scale[i] = c + widen > 0 ? (c / (c + widen)) * (c / (c + widen)) : 1.0;
      reach_max = std::max({reach_max, L.comfort[i], L.reach[i], params_.contact_distance});
      const double far =
          std::max({L.comfort[i], L.reach[i], params_.contact_distance}) + pb.robot_radius;
      L.far_sq[i] = (far + kCullSlack) * (far + kCullSlack);
      const Vec2& q = crowd_[i * W + k - 1];
      lo = {std::min(lo.x, q.x), std::min(lo.y, q.y)};
      hi = {std::max(hi.x, q.x), std::max(hi.y, q.y)};
    }
    L.bucket = reach_max + pb.robot_radius + 1e-6;
    L.inv_bucket = 1 / L.bucket;
    L.origin = n ? lo : Vec2{};
    L.nx = n ? static_cast<long>(std::floor((hi.x - lo.x) / L.bucket)) + 1 : 0;
    L.ny = n ? static_cast<long>(std::floor((hi.y - lo.y) / L.bucket)) + 1 : 0;
    // Counting sort of the pedestrians into buckets.
    const auto buckets = static_cast<std::size_t>(L.nx * L.ny);
    L.start.assign(buckets + 1, 0);
    L.items.assign(n, 0);
    std::vector<std::size_t> of(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2& q = crowd_[i * W + k - 1];
      const long bx = static_cast<long>((q.x - L.origin.x) / L.bucket);
      const long by = static_cast<long>((q.y - L.origin.y) / L.bucket);
      of[i] = static_cast<std::size_t>(std::min(bx, L.nx - 1) * L.ny + std::min(by, L.ny - 1));
      ++L.start[of[i] + 1];
    }
    for (std::size_t b = 0; b < buckets; ++b) L.start[b + 1] += L.start[b];
    std::vector<std::uint32_t> fill(L.start.begin(), L.start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) L.items[fill[of[i]]++] = static_cast<std::uint32_t>(i);
    L.sx = L.sy = 0;
    if (k == W) list_near(L, k);
  }
}

void SpaceTimePlanner::list_near(Layer& L, std::size_t k) const {
  // Squares of 1/kSquaresPerBucket of a bucket over the buckets. A square's list: the pedestrians
  // of its bucket's 3 × 3 neighbourhood, in the order rate() visits them, whose far_sq disc (grown
  // by the slack once more) reaches into the square; the others add nothing anywhere in it.
  const std::size_t W = steps_;
  L.square = L.bucket / kSquaresPerBucket;
  L.inv_square = 1 / L.square;
  L.sx = L.nx * kSquaresPerBucket;
  L.sy = L.ny * kSquaresPerBucket;
  L.square_start.assign(1, 0);
  L.square_items.clear();
  for (long x = 0; x < L.sx; ++x)
    for (long y = 0; y < L.sy; ++y) {
      const double lx = L.origin.x + static_cast<double>(x) * L.square;
      const double ly = L.origin.y + static_cast<double>(y) * L.square;
      visit_bucket_items(L, x / kSquaresPerBucket, y / kSquaresPerBucket, [&](std::uint32_t i) {
        const Vec2& c = crowd_[i * W + k - 1];
        const double reach = std::sqrt(L.far_sq[i]) + kCullSlack;
        const double dx = std::max({0.0, lx - c.x, c.x - (lx + L.square)});
        const double dy = std::max({0.0, ly - c.y, c.y - (ly + L.square)});
        if (dx * dx + dy * dy < reach * reach) L.square_items.push_back(i);
      });
      L.square_start.push_back(static_cast<std::uint32_t>(L.square_items.size()));
    }
}

template <class Visit>
void SpaceTimePlanner::visit_bucket_items(const Layer& L, long bx, long by, Visit&& visit) {
  for (long x = std::max(0L, bx - 1); x <= std::min(L.nx - 1, bx + 1); ++x)
    for (long y = std::max(0L, by - 1); y <= std::min(L.ny - 1, by + 1); ++y) {
      const auto b = static_cast<std::size_t>(x * L.ny + y);
      for (std::uint32_t e = L.start[b]; e < L.start[b + 1]; ++e) visit(L.items[e]);
    }
}

double SpaceTimePlanner::rate(const SpaceTimeProblem& pb, std::size_t k, const Vec2& p,
                              double& contact, double& comfort, double& reach) const {
  contact = comfort = reach = 0;
  k = std::min(k, steps_);  // beyond the horizon, everyone stays where the forecast ends
  const Layer& L = layers_[k];
  if (L.nx == 0) return 1.0;
  const std::size_t W = steps_;
  const auto add = [&](std::uint32_t i) {
    const double d2 = abs_sq(p - crowd_[i * W + k - 1]);
    if (d2 > L.far_sq[i]) return;  // beyond every distance: adds nothing
    const double d = std::sqrt(d2) - pb.robot_radius;
    if (d < params_.contact_distance) contact = 1;
    if (d < L.comfort[i]) comfort += (L.comfort[i] - d) * L.scale[i];
    if (d < L.reach[i]) reach += (L.reach[i] - d) * L.scale[i];
  };
  const long sx = L.sx > 0 ? floor_quotient(p.x - L.origin.x, L.square, L.inv_square) : -1;
  const long sy = L.sx > 0 ? floor_quotient(p.y - L.origin.y, L.square, L.inv_square) : -1;
  if (sx >= 0 && sy >= 0 && sx < L.sx && sy < L.sy) {
    // p's square lists who can add something, in order. Its bucket is (sx, sy) / 4: a square is
    // a quarter bucket exactly (a power of two), so the rounded quotients scale alike and
    // floor(a / square) / 4 = floor(a / bucket) (floor_quotient is floor of the rounded one).
    const auto q = static_cast<std::size_t>(sx * L.sy + sy);
    for (std::uint32_t e = L.square_start[q]; e < L.square_start[q + 1]; ++e)
      add(L.square_items[e]);
  } else {
    const long bx = floor_quotient(p.x - L.origin.x, L.bucket, L.inv_bucket);
    const long by = floor_quotient(p.y - L.origin.y, L.bucket, L.inv_bucket);
    visit_bucket_items(L, bx, by, add);
  }
  return 1.0 + params_.contact_weight * contact +
         pb.comfort_scale * (params_.comfort_weight * comfort + params_.reach_weight * reach);
}

void SpaceTimePlanner::rasterize(const SpaceTimeProblem& pb) {
  // The lattice: every position reachable within the horizon, `cell` apart.
  const double h = params_.cell, span = pb.max_speed * params_.horizon + h;
  side_ = 2 * static_cast<long>(std::ceil(span / h)) + 2;
  origin_ = pb.start - Vec2{span + h / 2, span + h / 2};  // the start at a cell's centre
  const auto cells = static_cast<std::size_t>(side_ * side_);
  const std::size_t n = pb.comfort.size(), W = steps_;
  lattice_cost_.assign(cells * W, 0.0F);
  wall_distance_.assign(obstacles_.empty() ? 0 : cells, std::numeric_limits<double>::quiet_NaN());
  wall_verdict_.assign(obstacles_.empty() ? 0 : cells, kCellUnknown);
  // A cell's rate is judged at its centre, contact with the distance grown by half the cell's
  // diagonal: no point of a cell that looks contact-free is in contact.
  const double grow = h * 0.7071067811865476;
  const double comfort_weight = params_.comfort_weight * pb.comfort_scale;
  const double reach_weight = params_.reach_weight * pb.comfort_scale;
  for (std::size_t k = 1; k <= W; ++k) {
    const Layer& L = layers_[k];
    float* cost = &lattice_cost_[(k - 1) * cells];
    const double discount = std::exp(-static_cast<double>(k) * params_.dt / params_.discount_time);
    const double comfort_w = comfort_weight * discount, reach_w = reach_weight * discount;
    // Layer k < W is read only where the robot can be by then, within k steps of the start (a
    // warm start's steps may be 1e-6 longer); the last layer is read beyond the horizon too.
    long sx0 = 0, sx1 = side_ - 1, sy0 = 0, sy1 = side_ - 1;
    if (k < W) {
      const double reach = static_cast<double>(k) * pb.max_speed * params_.dt * (1 + 1e-5) + h;
      sx0 = std::max(0L, floor_index((pb.start.x - reach - origin_.x) / h));
      sx1 = std::min(side_ - 1, floor_index((pb.start.x + reach - origin_.x) / h));
      sy0 = std::max(0L, floor_index((pb.start.y - reach - origin_.y) / h));
      sy1 = std::min(side_ - 1, floor_index((pb.start.y + reach - origin_.y) / h));
    }
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2& c = crowd_[i * W + k - 1];
      const double far =
          std::max({L.comfort[i], L.reach[i], params_.contact_distance + grow}) + pb.robot_radius;
      const long x0 = std::max(sx0, floor_index((c.x - far - origin_.x) / h));
      const long x1 = std::min(sx1, floor_index((c.x + far - origin_.x) / h));
      const double far_culled = far + kCullSlack;
      for (long x = x0; x <= x1; ++x) {
        // The column's cells within far of c (the others are skipped below anyway).
        const double dx = origin_.x + (static_cast<double>(x) + 0.5) * h - c.x;
        const double half = std::sqrt(std::max(0.0, far_culled * far_culled - dx * dx));
        const long y0 = std::max(sy0, floor_index((c.y - half - origin_.y) / h));
        const long y1 = std::min(sy1, floor_index((c.y + half - origin_.y) / h));
        for (long y = y0; y <= y1; ++y) {
          const Vec2 centre = origin_ + Vec2{(static_cast<double>(x) + 0.5) * h,
                                             (static_cast<double>(y) + 0.5) * h};
          const double d = norm(centre - c) - pb.robot_radius;
          if (d >= far - pb.robot_radius) continue;
          double r = 0;
          if (d < params_.contact_distance + grow) r += params_.contact_weight;
          if (d < L.comfort[i]) r += comfort_w * (L.comfort[i] - d) * L.scale[i];
          if (d < L.reach[i]) r += reach_w * (L.reach[i] - d) * L.scale[i];
          cost[x * side_ + y] += static_cast<float>(r);
        }
      }
    }
  }
}

double SpaceTimePlanner::look(const SpaceTimeProblem& pb, std::size_t k, const Vec2& p) const {
  double cost = to_go(pb, p);
  const Vec2 way = pb.goal - p;
  const double length = norm(way);
  const double left = length - pb.goal_tolerance, step = pb.max_speed * params_.dt;
  if (left <= 0) return cost;
  const std::size_t last = std::max(k, steps_) + extra_;
  // The points move monotonically in x and y (a rounded product and sum are monotone), so once
  // one has left the lattice (a box of cells) every later one is outside too: cell −1.
  bool was_inside = false, left_lattice = false;
  for (std::size_t j = 1; k + j <= last && static_cast<double>(j - 1) * step < left; ++j) {
    const Vec2 q = p + way * (std::min(left, static_cast<double>(j) * step) / length);
    const long c = left_lattice ? -1 : cell_of(q);
    was_inside = was_inside || c >= 0;
    left_lattice = was_inside && c < 0;
    cost += params_.dt * (lattice_rate(pb, k + j, q, c) - 1.0);
  }
  return cost;
}

}  // namespace emonav
