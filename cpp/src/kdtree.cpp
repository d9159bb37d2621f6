// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/kdtree.hpp"

#include <algorithm>
#include <numeric>

namespace emonav {

void PointKdTree::build(const Vec2* points, std::size_t n) {
  points_.assign(points, points + n);
  index_.resize(n);
  std::iota(index_.begin(), index_.end(), std::size_t{0});
  nodes_.clear();
  if (n == 0) return;
  nodes_.resize(2 * n);  // a binary tree with at most n leaves has < 2n nodes
  build_recursive(0, n, 0);
}

void PointKdTree::build_recursive(std::size_t begin, std::size_t end, std::size_t node) {
  Node& nd = nodes_[node];
  nd.begin = begin;
  nd.end = end;
  nd.min_x = nd.max_x = points_[begin].x;
  nd.min_y = nd.max_y = points_[begin].y;
  for (std::size_t i = begin + 1; i < end; ++i) {
    nd.min_x = std::min(nd.min_x, points_[i].x);
    nd.max_x = std::max(nd.max_x, points_[i].x);
    nd.min_y = std::min(nd.min_y, points_[i].y);
    nd.max_y = std::max(nd.max_y, points_[i].y);
  }
  if (end - begin <= kLeafSize) return;

  // Split the longer side of the bounding box at its middle (RVO2's rule: cheap and balanced
  // enough for crowds); fall back to one point on the left if all coordinates are equal.
  const bool split_x = nd.max_x - nd.min_x > nd.max_y - nd.min_y;
  const double split = 0.5 * (split_x ? nd.max_x + nd.min_x : nd.max_y + nd.min_y);
  std::size_t left = begin;
  std::size_t right = end;
  while (left < right) {
    const Vec2& pl = points_[left];
    if ((split_x ? pl.x : pl.y) < split) {
      ++left;
    } else {
      --right;
      std::swap(points_[left], points_[right]);
      std::swap(index_[left], index_[right]);
    }
  }
  if (left == begin || left == end) left = begin + (end - begin) / 2;

  const std::size_t left_node = node + 1;
  const std::size_t right_node = node + 2 * (left - begin);
  nodes_[node].left = left_node;
  nodes_[node].right = right_node;
  build_recursive(begin, left, left_node);
  build_recursive(left, end, right_node);
}

namespace {
inline double box_dist_sq(double min_x, double max_x, double min_y, double max_y, const Vec2& p) {
  const double dx = std::max({0.0, min_x - p.x, p.x - max_x});
  const double dy = std::max({0.0, min_y - p.y, p.y - max_y});
  return dx * dx + dy * dy;
}
}  // namespace

void PointKdTree::nearest(const Vec2& p, double range_sq, std::size_t k, std::size_t exclude,
                          std::vector<std::pair<double, std::size_t>>& out) const {
  out.clear();
  if (k == 0 || points_.empty()) return;
  query_recursive(0, p, range_sq, k, exclude, out);
}

void PointKdTree::query_recursive(std::size_t node, const Vec2& p, double& range_sq, std::size_t k,
                                  std::size_t exclude,
                                  std::vector<std::pair<double, std::size_t>>& out) const {
  const Node& nd = nodes_[node];
  if (nd.end - nd.begin <= kLeafSize) {
    for (std::size_t i = nd.begin; i < nd.end; ++i) {
      const double d = abs_sq(points_[i] - p);
      if (d >= range_sq || index_[i] == exclude) continue;
      // Insertion into the sorted list of at most k; once full, the range shrinks to the k-th.
      if (out.size() < k) out.emplace_back(d, index_[i]);
      std::size_t j = out.size() - 1;
      while (j > 0 && d < out[j - 1].first) {
        out[j] = out[j - 1];
        --j;
      }
      out[j] = {d, index_[i]};
      if (out.size() == k) range_sq = out.back().first;
    }
    return;
  }
  const Node& l = nodes_[nd.left];
  const Node& r = nodes_[nd.right];
  const double dl = box_dist_sq(l.min_x, l.max_x, l.min_y, l.max_y, p);
  const double dr = box_dist_sq(r.min_x, r.max_x, r.min_y, r.max_y, p);
  const std::size_t first = dl < dr ? nd.left : nd.right;
  const std::size_t second = dl < dr ? nd.right : nd.left;
  const double d_first = std::min(dl, dr);
  const double d_second = std::max(dl, dr);
  if (d_first < range_sq) {
    query_recursive(first, p, range_sq, k, exclude, out);
    if (d_second < range_sq) query_recursive(second, p, range_sq, k, exclude, out);
  }
}

}  // namespace emonav
