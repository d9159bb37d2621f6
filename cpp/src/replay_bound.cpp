// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The omniscient reference of the replay benchmark (intrusion_free_arrival, replay.hpp): the set
// of places reachable without intrusion, grown on a grid every dt.
#include <algorithm>
#include <cmath>
#include <utility>

#include "emonav/error.hpp"
#include "emonav/replay.hpp"
#include "geometry.hpp"

namespace emonav {

namespace {

void check_bound(const ReplayParams& params, const BoundParams& bound, const Episode& ep) {
  validate(params);
  check_positive(bound.cell, "bound cell");
  check_non_negative(bound.border, "bound border");
  EMONAV_CHECK(bound.max_cells >= 1, "bound max_cells must be >= 1");
  EMONAV_CHECK(is_finite(ep.start) && is_finite(ep.goal) && std::isfinite(ep.start_time),
               "episode start, goal and start_time must be finite");
  EMONAV_CHECK(std::isfinite(ep.timeout) && ep.timeout > 0,
               "episode timeout must be > 0, got " << ep.timeout);
}

// Cells [i0, i1] × [j0, j1]; empty when i1 < i0.
struct CellBox {
  long i0, i1, j0, j1;
};

// The grid over the box round start and goal: cells of side h from lo, nx × ny of them, the start
// on a cell centre (so that every path of the grid begins where the robot is).
class BoundGrid {
 public:
  BoundGrid(const Episode& ep, double h, const BoundParams& bound) : h_(h) {
    const double b = bound.border;
    lo_ = {ep.start.x - h * std::ceil((ep.start.x - std::min(ep.start.x, ep.goal.x) + b) / h),
           ep.start.y - h * std::ceil((ep.start.y - std::min(ep.start.y, ep.goal.y) + b) / h)};
    nx_ = static_cast<long>(std::ceil((std::max(ep.start.x, ep.goal.x) + b - lo_.x) / h)) + 1;
    ny_ = static_cast<long>(std::ceil((std::max(ep.start.y, ep.goal.y) + b - lo_.y) / h)) + 1;
    EMONAV_CHECK(
        static_cast<double>(nx_) * static_cast<double>(ny_) <= static_cast<double>(bound.max_cells),
        "bound grid of " << nx_ << " x " << ny_ << " cells exceeds max_cells " << bound.max_cells
                         << " (raise cell or max_cells)");
  }
  long nx() const { return nx_; }
  long ny() const { return ny_; }
  std::size_t cells() const { return static_cast<std::size_t>(nx_ * ny_); }
  std::size_t index(long i, long j) const { return static_cast<std::size_t>(i * ny_ + j); }
  Vec2 centre(long i, long j) const {
    return Vec2{lo_.x + static_cast<double>(i) * h_, lo_.y + static_cast<double>(j) * h_};
  }
  std::pair<long, long> cell_of(const Vec2& p) const {
    return {std::lround((p.x - lo_.x) / h_), std::lround((p.y - lo_.y) / h_)};
  }
  // The cells whose centres may lie within [a.x, b.x] × [a.y, b.y], clipped to `clip`.
  CellBox span(const Vec2& a, const Vec2& b, const CellBox& clip) const {
    return {std::max(clip.i0, static_cast<long>(std::floor((a.x - lo_.x) / h_))),
            std::min(clip.i1, static_cast<long>(std::ceil((b.x - lo_.x) / h_))),
            std::max(clip.j0, static_cast<long>(std::floor((a.y - lo_.y) / h_))),
            std::min(clip.j1, static_cast<long>(std::ceil((b.y - lo_.y) / h_)))};
  }
  CellBox all() const { return {0, nx_ - 1, 0, ny_ - 1}; }

 private:
  Vec2 lo_;
  double h_;
  long nx_ = 0, ny_ = 0;
};

// Static: 0 for the cells within `radius` of an obstacle edge, 1 elsewhere.
std::vector<unsigned char> free_of_walls(const BoundGrid& g, const ObstacleMap& obstacles,
                                         double radius) {
  std::vector<unsigned char> free_static(g.cells(), 1);
  std::vector<ObstacleMap::Segment> edges = obstacles.segments();
  for (const auto& poly : obstacles.polygons())
    for (std::size_t v = 0; v < poly.size(); ++v)
      edges.push_back({poly[v], poly[(v + 1) % poly.size()]});
  for (const auto& e : edges) {
    const CellBox b =
        g.span({std::min(e[0].x, e[1].x) - radius, std::min(e[0].y, e[1].y) - radius},
               {std::max(e[0].x, e[1].x) + radius, std::max(e[0].y, e[1].y) + radius}, g.all());
    for (long i = b.i0; i <= b.i1; ++i)
      for (long j = b.j0; j <= b.j1; ++j)
        if (detail::point_segment_distance(g.centre(i, j), e[0], e[1]) < radius)
          free_static[g.index(i, j)] = 0;
  }
  return free_static;
}

// The cell offsets within `reach` cells (one step's travel) of a cell.
std::vector<std::pair<long, long>> step_disc(double reach) {
  const long rmax = static_cast<long>(std::floor(reach));
  std::vector<std::pair<long, long>> disc;
  for (long a = -rmax; a <= rmax; ++a)
    for (long b = -rmax; b <= rmax; ++b)
      if (static_cast<double>(a * a + b * b) <= reach * reach + 1e-9) disc.emplace_back(a, b);
  return disc;
}

std::vector<std::size_t> goal_cells(const BoundGrid& g, const Vec2& goal, double tolerance) {
  std::vector<std::size_t> out;
  for (long i = 0; i < g.nx(); ++i)
    for (long j = 0; j < g.ny(); ++j)
      if (norm(g.centre(i, j) - goal) <= tolerance) out.push_back(g.index(i, j));
  return out;
}

// One step of growth: `next` gets every cell of the step's disc round each cell of `now` in the
// box `from`. Inside the set (all four neighbours reachable) a cell's disc adds nothing its
// neighbours' do not, but for the cell itself.
void grow(const BoundGrid& g, const std::vector<unsigned char>& now, const CellBox& from,
          const std::vector<std::pair<long, long>>& disc, std::vector<unsigned char>& next) {
  const long nx = g.nx(), ny = g.ny();
  for (long i = from.i0; i <= from.i1; ++i)
    for (long j = from.j0; j <= from.j1; ++j) {
      if (!now[g.index(i, j)]) continue;
      const bool inner = i > 0 && j > 0 && i + 1 < nx && j + 1 < ny && now[g.index(i - 1, j)] &&
                         now[g.index(i + 1, j)] && now[g.index(i, j - 1)] && now[g.index(i, j + 1)];
      if (inner) {
        next[g.index(i, j)] = 1;
        continue;
      }
      for (const auto& [da, db] : disc) {
        const long a = i + da, b = j + db;
        if (a >= 0 && b >= 0 && a < nx && b < ny) next[g.index(a, b)] = 1;
      }
    }
}

// Removes from `next` (within `window`) the cells inside someone's comfort disc, grown by the
// robot's radius, at time t.
void remove_comfort_discs(const BoundGrid& g, const PedestrianTracks& tracks,
                          const std::map<long, Emotion>& labels, double t, double radius,
                          const CellBox& window, std::vector<unsigned char>& next) {
  std::vector<long> ids;
  std::vector<Vec2> pos;
  tracks.at(t, ids, pos);
  for (std::size_t p = 0; p < ids.size(); ++p) {
    const auto lab = labels.find(ids[p]);
    const double rr =
        proxemic_distances(lab == labels.end() ? Emotion::kNeutral : lab->second).comfort + radius;
    const CellBox b =
        g.span({pos[p].x - rr, pos[p].y - rr}, {pos[p].x + rr, pos[p].y + rr}, window);
    for (long i = b.i0; i <= b.i1; ++i)
      for (long j = b.j0; j <= b.j1; ++j)
        if (norm(g.centre(i, j) - pos[p]) < rr) next[g.index(i, j)] = 0;
  }
}

// Keeps of `next` (within `window`) only the cells free of walls; returns the box of those left.
CellBox keep_free(const BoundGrid& g, const std::vector<unsigned char>& free_static,
                  const CellBox& window, std::vector<unsigned char>& next) {
  CellBox box{g.nx(), -1, g.ny(), -1};
  for (long i = window.i0; i <= window.i1; ++i)
    for (long j = window.j0; j <= window.j1; ++j) {
      unsigned char& c = next[g.index(i, j)];
      c &= free_static[g.index(i, j)];
      if (!c) continue;
      box.i0 = std::min(box.i0, i);
      box.i1 = std::max(box.i1, i);
      box.j0 = std::min(box.j0, j);
      box.j1 = std::max(box.j1, j);
    }
  return box;
}

}  // namespace

BoundResult intrusion_free_arrival(const PedestrianTracks& tracks, const ObstacleMap& obstacles,
                                   const std::map<long, Emotion>& labels, const Episode& ep,
                                   const ReplayParams& params, const BoundParams& bound) {
  check_bound(params, bound, ep);
  const double dt = params.dt, radius = params.robot.radius;
  // The cell, shrunk so that a step's travel is a whole number of cells: along the axes the
  // growth is then exact (with 1 cm and 8.3 cells a step it lost 3.6 %).
  const double travel = params.robot.max_speed * dt;
  const double h = travel / std::ceil(travel / bound.cell - 1e-9);
  const BoundGrid g(ep, h, bound);
  const std::vector<unsigned char> free_static = free_of_walls(g, obstacles, radius);
  const double reach = travel / h;
  const long rmax = static_cast<long>(std::floor(reach));
  const std::vector<std::pair<long, long>> disc = step_disc(reach);
  const std::vector<std::size_t> goals = goal_cells(g, ep.goal, params.goal_tolerance);

  std::vector<unsigned char> now(g.cells(), 0), next(g.cells(), 0);
  const auto [si, sj] = g.cell_of(ep.start);
  now[g.index(si, sj)] = 1;
  CellBox box{si, si, sj, sj};  // bounding box of the reachable set (in `now`)
  CellBox old{0, -1, 0, -1};    // and of what `next` still holds
  BoundResult out;
  const int max_steps = static_cast<int>(std::ceil(ep.timeout / dt));
  for (int k = 1; k <= max_steps; ++k) {
    const CellBox window{std::max(0L, box.i0 - rmax - 1), std::min(g.nx() - 1, box.i1 + rmax + 1),
                         std::max(0L, box.j0 - rmax - 1), std::min(g.ny() - 1, box.j1 + rmax + 1)};
    for (long i = old.i0; i <= old.i1; ++i)  // the set of two steps ago
      std::fill(next.begin() + static_cast<std::ptrdiff_t>(g.index(i, old.j0)),
                next.begin() + static_cast<std::ptrdiff_t>(g.index(i, old.j1)) + 1, 0);
    grow(g, now, box, disc, next);
    // Now remove where the robot may not be at t.
    remove_comfort_discs(g, tracks, labels, ep.start_time + k * dt, radius, window, next);
    const CellBox grown = keep_free(g, free_static, window, next);
    if (grown.i1 < 0) return out;  // caught: every place is inside someone's disc
    // What the growth wrote outside the new set's box was removed again, so the box holds it.
    now.swap(next);
    old = box;
    box = grown;
    for (std::size_t c : goals)
      if (now[c]) {
        out.reachable = true;
        out.time_s = k * dt;
        return out;
      }
  }
  return out;
}

}  // namespace emonav
