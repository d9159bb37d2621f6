// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// A 2-D kd-tree over points for k-nearest-neighbour queries within a radius (ORCA's neighbour
/// search). Points are copied into tree order so that leaves are scanned from contiguous memory.

#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

#include "emonav/vec2.hpp"

namespace emonav {

class PointKdTree {
 public:
  /// Index meaning "exclude no point" in nearest().
  static constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

  /// Rebuilds the tree over points[0 .. n-1]; indices in query results refer to this array.
  void build(const Vec2* points, std::size_t n);
  void build(const std::vector<Vec2>& points) { build(points.data(), points.size()); }

  std::size_t size() const { return points_.size(); }

  /// The at most `k` points nearest to `p` with squared distance < `range_sq`, other than point
  /// `exclude`, as (squared distance, index) sorted by increasing distance (ties: the one found
  /// first stays first). `out` is cleared first.
  void nearest(const Vec2& p, double range_sq, std::size_t k, std::size_t exclude,
               std::vector<std::pair<double, std::size_t>>& out) const;

 private:
  struct Node {
    std::size_t begin = 0, end = 0;   // range of points_ in this subtree
    std::size_t left = 0, right = 0;  // child node indices (inner nodes only)
    double min_x = 0, max_x = 0, min_y = 0, max_y = 0;
  };
  static constexpr std::size_t kLeafSize = 8;

  void build_recursive(std::size_t begin, std::size_t end, std::size_t node);
  void query_recursive(std::size_t node, const Vec2& p, double& range_sq, std::size_t k,
                       std::size_t exclude, std::vector<std::pair<double, std::size_t>>& out) const;

  std::vector<Node> nodes_;
  std::vector<Vec2> points_;        // in tree order
  std::vector<std::size_t> index_;  // tree order → caller's index
};

}  // namespace emonav
