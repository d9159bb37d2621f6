// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/spacetime.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "emonav/error.hpp"
#include "emonav/limits.hpp"
#include "emonav/params.hpp"

namespace emonav {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kSlack = 1e-9;
constexpr double kMaxLatticeCells = 1e8;  // cells × layers (0.4 GB of costs)
// [m] a pedestrian this much farther than every one of its distances costs nothing: the culls
// below skip it without changing a sum (rounding errors are some 1e-15 m).
constexpr double kCullSlack = 1e-6;
constexpr long kSquaresPerBucket = 4;  // the last layer's squares per bucket side (list_near)

// std::floor(x) as a long, for finite x within long's range, without libm's call.
long floor_index(double x) {
  const auto i = static_cast<long>(x);
  return x < static_cast<double>(i) ? i - 1 : i;
}

// floor(a / h) as a long, given inv_h = 1 / h: a·inv_h is within 4e-16 (relative) of a / h, so
// unless it lies within 1e-9 (relative) of an integer both floor alike; there, the division.
long floor_quotient(double a, double h, double inv_h) {
  const double t = a * inv_h;
  const long i = floor_index(t);
  const double frac = t - static_cast<double>(i), margin = 1e-9 * std::max(1.0, std::abs(t));
  return frac > margin && frac < 1 - margin ? i : floor_index(a / h);
}
}  // namespace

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
  const double inv_bucket = 1 / L.bucket, inv_square = 1 / L.square;
  const long bx = floor_quotient(p.x - L.origin.x, L.bucket, inv_bucket);
  const long by = floor_quotient(p.y - L.origin.y, L.bucket, inv_bucket);
  const long sx = L.sx > 0 ? floor_quotient(p.x - L.origin.x, L.square, inv_square) : -1;
  const long sy = L.sx > 0 ? floor_quotient(p.y - L.origin.y, L.square, inv_square) : -1;
  if (sx >= 0 && sy >= 0 && sx < L.sx && sy < L.sy && sx / kSquaresPerBucket == bx &&
      sy / kSquaresPerBucket == by) {  // p's square lists who can add something, in order
    const auto q = static_cast<std::size_t>(sx * L.sy + sy);
    for (std::uint32_t e = L.square_start[q]; e < L.square_start[q + 1]; ++e)
      add(L.square_items[e]);
  } else {
    visit_bucket_items(L, bx, by, add);
  }
  return 1.0 + params_.contact_weight * contact +
         pb.comfort_scale * (params_.comfort_weight * comfort + params_.reach_weight * reach);
}

double SpaceTimePlanner::to_go(const SpaceTimeProblem& pb, const Vec2& p) const {
  const double d = pb.cost_to_go ? pb.cost_to_go(p) : norm(pb.goal - p);
  return std::max(0.0, d - pb.goal_tolerance) / pb.max_speed;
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

long SpaceTimePlanner::cell_of(const Vec2& p) const {
  const long cx = floor_quotient(p.x - origin_.x, params_.cell, inv_cell_);
  const long cy = floor_quotient(p.y - origin_.y, params_.cell, inv_cell_);
  if (cx < 0 || cy < 0 || cx >= side_ || cy >= side_) return -1;
  return cx * side_ + cy;
}

double SpaceTimePlanner::lattice_rate(const SpaceTimeProblem& pb, std::size_t k, const Vec2& p,
                                      long c) const {
  k = std::min(k, steps_);  // beyond the horizon, everyone stays where the forecast ends
  if (c < 0) {
    double contact, comfort, reach;
    return rate(pb, k, p, contact, comfort, reach);
  }
  return 1.0 + static_cast<double>(lattice_cost_[(k - 1) * static_cast<std::size_t>(side_ * side_) +
                                                 static_cast<std::size_t>(c)]);
}

double SpaceTimePlanner::look(const SpaceTimeProblem& pb, std::size_t k, const Vec2& p) const {
  double cost = to_go(pb, p);
  const Vec2 way = pb.goal - p;
  const double length = norm(way);
  const double left = length - pb.goal_tolerance, step = pb.max_speed * params_.dt;
  if (left <= 0) return cost;
  const std::size_t last = std::max(k, steps_) + extra_;
  for (std::size_t j = 1; k + j <= last && static_cast<double>(j - 1) * step < left; ++j) {
    const Vec2 q = p + way * (std::min(left, static_cast<double>(j) * step) / length);
    cost += params_.dt * (lattice_rate(pb, k + j, q, cell_of(q)) - 1.0);
  }
  return cost;
}

bool SpaceTimePlanner::clear_of_walls(const Vec2& p, long c) const {
  if (obstacles_.empty()) return true;
  if (c < 0) return obstacles_.distance(p) >= params_.clearance;
  // The cell centre's distance, once per search; by the triangle inequality it decides for most
  // points of the cell, the exact query the rest.
  double& d = wall_distance_[static_cast<std::size_t>(c)];
  const double h = params_.cell;
  const auto centre = [&] {
    return origin_ + Vec2{(static_cast<double>(c / side_) + 0.5) * h,
                          (static_cast<double>(c % side_) + 0.5) * h};
  };
  if (std::isnan(d)) d = obstacles_.distance(centre());
  // Every point of the cell is within half its diagonal (and rounding) of the centre: the
  // tests below then decide alike for all of them.
  const double reach = h * 0.7071067811865476 + 1e-9;
  if (d - reach >= params_.clearance) return true;
  if (d + reach < params_.clearance) return false;
  const double off = norm(p - centre());
  if (d - off >= params_.clearance) return true;
  if (d + off < params_.clearance) return false;
  return obstacles_.distance(p) >= params_.clearance;
}

bool SpaceTimePlanner::move_ok(const Vec2& a, const Vec2& b, long cell_b, bool short_move) const {
  if (obstacles_.empty()) return true;
  if (!clear_of_walls(b, cell_b)) return false;
  // Two free ends closer than twice the clearance cannot straddle an edge.
  return short_move || norm(b - a) < 2 * params_.clearance || !obstacles_.intersects(a, b);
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
