// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/obstacles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "emonav/error.hpp"

namespace emonav {

namespace {

std::ostream& operator<<(std::ostream& os, const Vec2& v) {
  return os << '(' << v.x << ", " << v.y << ')';
}

double signed_area(const std::vector<Vec2>& poly) {
  double a = 0.0;
  for (std::size_t i = 0; i < poly.size(); ++i) a += det(poly[i], poly[(i + 1) % poly.size()]);
  return 0.5 * a;
}

// A squared distance d_sq widened by more than the rounding of the distances it is compared with:
// a subtree whose box lies beyond it cannot hold an edge that compares below d_sq.
double with_slack_sq(double d_sq) {
  const double reach = std::sqrt(d_sq) * (1 + 1e-9) + 1e-9;
  return reach * reach;
}

// The squared distance from p to the box [lo, hi] (0 inside).
double box_gap_sq(const Vec2& lo, const Vec2& hi, const Vec2& p) {
  const double gx = std::max({0.0, lo.x - p.x, p.x - hi.x});
  const double gy = std::max({0.0, lo.y - p.y, p.y - hi.y});
  return gx * gx + gy * gy;
}

bool segments_intersect(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2) {
  const double d1 = left_of(q1, q2, p1);
  const double d2 = left_of(q1, q2, p2);
  const double d3 = left_of(p1, p2, q1);
  const double d4 = left_of(p1, p2, q2);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
    return true;
  auto on_segment = [](const Vec2& a, const Vec2& b, const Vec2& c) {  // c collinear with a, b
    return std::min(a.x, b.x) <= c.x && c.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= c.y &&
           c.y <= std::max(a.y, b.y);
  };
  return (d1 == 0 && on_segment(q1, q2, p1)) || (d2 == 0 && on_segment(q1, q2, p2)) ||
         (d3 == 0 && on_segment(p1, p2, q1)) || (d4 == 0 && on_segment(p1, p2, q2));
}

}  // namespace

ObstacleMap::ObstacleMap(const std::vector<Segment>& segments,
                         const std::vector<std::vector<Vec2>>& polygons)
    : segments_(segments), polygons_(polygons) {
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const Segment& s = segments[i];
    EMONAV_CHECK(
        is_finite(s[0]) && is_finite(s[1]),
        "obstacle segment " << i << " has a non-finite coordinate: " << s[0] << " - " << s[1]);
    EMONAV_CHECK(s[0] != s[1],
                 "obstacle segment " << i << " has zero length: " << s[0] << " - " << s[1]);
    add_closed_chain({s[0], s[1]}, true);
  }
  for (std::size_t i = 0; i < polygons.size(); ++i) {
    const std::vector<Vec2>& poly = polygons[i];
    EMONAV_CHECK(poly.size() >= 3,
                 "obstacle polygon " << i << " needs at least 3 vertices, got " << poly.size());
    for (std::size_t k = 0; k < poly.size(); ++k) {
      EMONAV_CHECK(is_finite(poly[k]),
                   "obstacle polygon " << i << " vertex " << k << " is not finite: " << poly[k]);
      EMONAV_CHECK(poly[k] != poly[(k + 1) % poly.size()],
                   "obstacle polygon " << i << " repeats vertex " << k << " " << poly[k]);
    }
    const double area = signed_area(poly);
    EMONAV_CHECK(area > 0.0, "obstacle polygon "
                                 << i << " must be listed counter-clockwise (signed area " << area
                                 << " ≤ 0)");
    add_closed_chain(poly, false);
  }
  std::vector<std::size_t> edges(vertices_.size());
  for (std::size_t e = 0; e < edges.size(); ++e) edges[e] = e;
  root_ = build(edges);
  bound(root_);
}

void ObstacleMap::bound(long node) {
  if (node < 0) return;
  Node& nd = nodes_[static_cast<std::size_t>(node)];
  const Vec2& a = vertices_[nd.edge].point;
  const Vec2& b = vertices_[vertices_[nd.edge].next].point;
  nd.a = a;
  nd.b = b;
  nd.length_sq = abs_sq(b - a);
  nd.lo = {std::min(a.x, b.x), std::min(a.y, b.y)};
  nd.hi = {std::max(a.x, b.x), std::max(a.y, b.y)};
  for (const long child : {nd.left, nd.right}) {
    if (child < 0) continue;
    bound(child);
    const Node& c = nodes_[static_cast<std::size_t>(child)];
    nd.lo = {std::min(nd.lo.x, c.lo.x), std::min(nd.lo.y, c.lo.y)};
    nd.hi = {std::max(nd.hi.x, c.hi.x), std::max(nd.hi.y, c.hi.y)};
  }
}

void ObstacleMap::add_closed_chain(const std::vector<Vec2>& points, bool is_segment) {
  const std::size_t first = vertices_.size();
  const std::size_t n = points.size();
  for (std::size_t k = 0; k < n; ++k) {
    ObstacleVertex v;
    v.point = points[k];
    const Vec2& next = points[(k + 1) % n];
    const Vec2& prev = points[(k + n - 1) % n];
    v.direction = normalized(next - points[k]);
    v.point_f = Vec2f(points[k]);
    v.direction_f = normalized(Vec2f(next) - v.point_f);
    v.next = first + (k + 1) % n;
    v.previous = first + (k + n - 1) % n;
    // RVO2's convexity rule: a vertex is convex when the previous vertex is not to the right of
    // the turn; a segment's two ends are always convex.
    v.convex = is_segment || left_of(prev, points[k], next) >= 0.0;
    vertices_.push_back(v);
  }
}

namespace {
constexpr double kSplitEpsilon = 1e-5;  // RVO2's RVO_EPSILON: the "on the line" tolerance
}  // namespace

namespace {

// The splitting edge: the index into `edges` whose line minimises (larger side, smaller side), as
// in RVO2, and the sizes of its sides. The scan over j stops as soon as edge i cannot beat the
// best so far.
struct Split {
  std::size_t best = 0, left = 0, right = 0;
};

Split best_split(const std::vector<ObstacleVertex>& vertices,
                 const std::vector<std::size_t>& edges) {
  auto key = [](std::size_t l, std::size_t r) {
    return std::make_pair(std::max(l, r), std::min(l, r));
  };
  Split out{0, edges.size(), edges.size()};
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const Vec2& i1 = vertices[edges[i]].point;
    const Vec2& i2 = vertices[vertices[edges[i]].next].point;
    std::size_t left = 0;
    std::size_t right = 0;
    for (std::size_t j = 0; j < edges.size(); ++j) {
      if (j == i) continue;
      const double j1 = left_of(i1, i2, vertices[edges[j]].point);
      const double j2 = left_of(i1, i2, vertices[vertices[edges[j]].next].point);
      if (j1 >= -kSplitEpsilon && j2 >= -kSplitEpsilon) {
        ++left;
      } else if (j1 <= kSplitEpsilon && j2 <= kSplitEpsilon) {
        ++right;
      } else {
        ++left;
        ++right;
      }
      if (key(left, right) >= key(out.left, out.right)) break;
    }
    if (key(left, right) < key(out.left, out.right)) out = {i, left, right};
  }
  return out;
}

// The vertex where the splitting line (of the edge from `split_edge`) cuts the edge e1 → e2, in
// double and in float (RVO2's arithmetic), linked between them.
ObstacleVertex cut_vertex(const std::vector<ObstacleVertex>& vertices, std::size_t split_edge,
                          std::size_t e1, std::size_t e2) {
  const Vec2 i1 = vertices[split_edge].point;
  const Vec2 i2 = vertices[vertices[split_edge].next].point;
  const Vec2 p1 = vertices[e1].point;
  const Vec2 p2 = vertices[e2].point;
  const double t = det(i2 - i1, p1 - i1) / det(i2 - i1, p1 - p2);
  ObstacleVertex split;
  split.point = p1 + t * (p2 - p1);
  split.direction = vertices[e1].direction;
  const Vec2f i1f = vertices[split_edge].point_f;
  const Vec2f i2f = vertices[vertices[split_edge].next].point_f;
  const Vec2f p1f = vertices[e1].point_f;
  const Vec2f p2f = vertices[e2].point_f;
  const float tf = det(i2f - i1f, p1f - i1f) / det(i2f - i1f, p1f - p2f);
  split.point_f = p1f + tf * (p2f - p1f);
  split.direction_f = vertices[e1].direction_f;
  split.next = e2;
  split.previous = e1;
  split.convex = true;
  return split;
}

}  // namespace

long ObstacleMap::build(const std::vector<std::size_t>& edges) {
  if (edges.empty()) return -1;
  const Split best = best_split(vertices_, edges);
  std::vector<std::size_t> left_edges;
  std::vector<std::size_t> right_edges;
  left_edges.reserve(best.left);
  right_edges.reserve(best.right);
  const std::size_t split_edge = edges[best.best];
  const Vec2 i1 = vertices_[split_edge].point;
  const Vec2 i2 = vertices_[vertices_[split_edge].next].point;
  for (std::size_t j = 0; j < edges.size(); ++j) {
    if (j == best.best) continue;
    const std::size_t e1 = edges[j];
    const std::size_t e2 = vertices_[e1].next;
    const double j1 = left_of(i1, i2, vertices_[e1].point);
    const double j2 = left_of(i1, i2, vertices_[e2].point);
    if (j1 >= -kSplitEpsilon && j2 >= -kSplitEpsilon) {
      left_edges.push_back(e1);
    } else if (j1 <= kSplitEpsilon && j2 <= kSplitEpsilon) {
      right_edges.push_back(e1);
    } else {
      // Edge j crosses the splitting line: cut it there into e1 → s and s → e2.
      const std::size_t s = vertices_.size();
      vertices_.push_back(cut_vertex(vertices_, split_edge, e1, e2));
      vertices_[e1].next = s;
      vertices_[e2].previous = s;
      (j1 > 0.0 ? left_edges : right_edges).push_back(e1);
      (j1 > 0.0 ? right_edges : left_edges).push_back(s);
    }
  }
  const long node = static_cast<long>(nodes_.size());
  nodes_.push_back({split_edge, -1, -1, {}, {}, {}, {}, 0.0});
  const long l = build(left_edges);
  const long r = build(right_edges);
  nodes_[static_cast<std::size_t>(node)].left = l;
  nodes_[static_cast<std::size_t>(node)].right = r;
  return node;
}

void ObstacleMap::query(const Vec2& p, double range_sq,
                        std::vector<std::pair<double, std::size_t>>& out) const {
  out.clear();
  // A subtree whose box is farther than this has no edge in range, so skipping it changes
  // nothing in `out`.
  if (root_ >= 0 && range_sq > 0.0) query(root_, p, range_sq, with_slack_sq(range_sq), out);
}

void ObstacleMap::query(long node, const Vec2& p, double range_sq, double reach_sq,
                        std::vector<std::pair<double, std::size_t>>& out) const {
  if (node < 0) return;
  const Node& nd = nodes_[static_cast<std::size_t>(node)];
  if (box_gap_sq(nd.lo, nd.hi, p) > reach_sq) return;
  const double side = left_of(nd.a, nd.b, p);
  query(side >= 0.0 ? nd.left : nd.right, p, range_sq, reach_sq, out);
  if (side * side / nd.length_sq >= range_sq) return;  // the far side is out of range
  if (side < 0.0) {  // p is on the right-hand side: the edge faces it
    const double d = dist_sq_point_segment(nd.a, nd.b, p);
    if (d < range_sq) {
      out.emplace_back(d, nd.edge);
      std::size_t j = out.size() - 1;
      while (j > 0 && d < out[j - 1].first) {
        out[j] = out[j - 1];
        --j;
      }
      out[j] = {d, nd.edge};
    }
  }
  query(side >= 0.0 ? nd.right : nd.left, p, range_sq, reach_sq, out);
}

bool ObstacleMap::visible(const Vec2& p, const Vec2& q, double radius) const {
  return visible(root_, p, q, radius);
}

bool ObstacleMap::visible(long node, const Vec2& p, const Vec2& q, double radius) const {
  if (node < 0) return true;
  const Node& nd = nodes_[static_cast<std::size_t>(node)];
  const Vec2& a = vertices_[nd.edge].point;
  const Vec2& b = vertices_[vertices_[nd.edge].next].point;
  const double p_side = left_of(a, b, p);
  const double q_side = left_of(a, b, q);
  const double inv_len_sq = 1.0 / abs_sq(b - a);
  const double r_sq = radius * radius;
  const bool clear_of_line =
      p_side * p_side * inv_len_sq >= r_sq && q_side * q_side * inv_len_sq >= r_sq;
  if (p_side >= 0.0 && q_side >= 0.0)
    return visible(nd.left, p, q, radius) && (clear_of_line || visible(nd.right, p, q, radius));
  if (p_side <= 0.0 && q_side <= 0.0)
    return visible(nd.right, p, q, radius) && (clear_of_line || visible(nd.left, p, q, radius));
  if (p_side >= 0.0 && q_side <= 0.0)  // crossing from the left: edges are one-sided
    return visible(nd.left, p, q, radius) && visible(nd.right, p, q, radius);
  const double a_side = left_of(p, q, a);
  const double b_side = left_of(p, q, b);
  const double inv_pq_sq = 1.0 / abs_sq(q - p);
  return a_side * b_side >= 0.0 && a_side * a_side * inv_pq_sq > r_sq &&
         b_side * b_side * inv_pq_sq > r_sq && visible(nd.left, p, q, radius) &&
         visible(nd.right, p, q, radius);
}

double ObstacleMap::distance(const Vec2& p) const {
  // The least squared distance over every edge (each is one node's), visiting the nearer child
  // first and skipping a subtree whose box lies beyond the best so far by more than any rounding
  // (the same slack as query's): a skipped edge cannot come out below the minimum, so the
  // minimum, which does not depend on the order it is taken in, is the scan's to the bit.
  double best_sq = std::numeric_limits<double>::infinity(), reach_sq = best_sq;
  nearest(root_, p, best_sq, reach_sq);
  return std::sqrt(best_sq);
}

void ObstacleMap::nearest(long node, const Vec2& p, double& best_sq, double& reach_sq) const {
  if (node < 0) return;
  const Node& nd = nodes_[static_cast<std::size_t>(node)];
  if (box_gap_sq(nd.lo, nd.hi, p) > reach_sq) return;
  const double d = dist_sq_point_segment(nd.a, nd.b, p);
  if (d < best_sq) {
    best_sq = d;
    reach_sq = with_slack_sq(d);
  }
  const bool left_first = left_of(nd.a, nd.b, p) >= 0.0;
  nearest(left_first ? nd.left : nd.right, p, best_sq, reach_sq);
  nearest(left_first ? nd.right : nd.left, p, best_sq, reach_sq);
}

bool ObstacleMap::intersects(const Vec2& a, const Vec2& b) const {
  for (const ObstacleVertex& v : vertices_)
    if (segments_intersect(a, b, v.point, vertices_[v.next].point)) return true;
  return false;
}

}  // namespace emonav
