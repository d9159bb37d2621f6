// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Static obstacles on the ground plane: line segments and simple polygons, stored as directed
/// edges the way ORCA needs them (van den Berg et al. 2011, §6: an agent sees an edge only from
/// its right-hand side, so a polygon is listed counter-clockwise and a segment becomes two edges,
/// one per side), indexed by a binary space partition for range queries.
///
/// The partition is RVO2's obstacle k-d tree (van den Berg's RVO2 library, KdTree.cpp): each node
/// is an edge whose supporting line splits the remaining edges, chosen to balance the two sides;
/// an edge that crosses that line is split in two at the crossing, which adds a vertex (flagged
/// convex, as RVO2 does). Building the same partition makes the set and the order of obstacle
/// neighbours, and so every velocity, agree with RVO2.

#include <array>
#include <cstddef>
#include <utility>
#include <vector>

#include "emonav/vec2.hpp"

namespace emonav {

/// One obstacle vertex and the edge that leaves it towards `next`.
struct ObstacleVertex {
  Vec2 point;            ///< vertex position [m], world frame
  Vec2 direction;        ///< unit vector from this vertex to the next one
  std::size_t next;      ///< index of the next vertex of the same obstacle
  std::size_t previous;  ///< index of the previous vertex of the same obstacle
  bool convex;           ///< the polygon is convex at this vertex (always true for a segment)
  Vec2f point_f;         ///< `point` as RVO2 computes it in float (ORCA's float mode)
  Vec2f direction_f;     ///< `direction` as RVO2 computes it in float (ORCA's float mode)
};

/// An immutable set of static obstacles with a spatial index.
class ObstacleMap {
 public:
  using Segment = std::array<Vec2, 2>;

  /// An empty map.
  ObstacleMap() = default;

  /// Builds the map from line segments (each seen from both sides) and simple polygons whose
  /// vertices are listed counter-clockwise (seen from outside). Throws invalid_argument on a
  /// non-finite coordinate, a segment of zero length, a polygon with fewer than three vertices,
  /// two consecutive equal vertices, or a clockwise polygon; the message names the offending
  /// obstacle by index and quotes its coordinates.
  ObstacleMap(const std::vector<Segment>& segments, const std::vector<std::vector<Vec2>>& polygons);

  /// Number of directed edges: a segment contributes two, a polygon one per vertex, and each split
  /// made by the partition one more.
  std::size_t num_edges() const { return vertices_.size(); }
  bool empty() const { return vertices_.empty(); }
  /// Vertex i and the edge leaving it.
  const ObstacleVertex& vertex(std::size_t i) const { return vertices_[i]; }
  /// The input segments and polygons, as given.
  const std::vector<Segment>& segments() const { return segments_; }
  const std::vector<std::vector<Vec2>>& polygons() const { return polygons_; }

  /// Whether p is visible from q: no edge comes closer than `radius` to the segment [p, q]
  /// (RVO2's queryVisibility).
  bool visible(const Vec2& p, const Vec2& q, double radius = 0.0) const;

  /// Appends to `out` every edge whose distance to `p` is below sqrt(range_sq) and that has `p`
  /// strictly on its right-hand side, as (squared distance, edge index), sorted by distance
  /// (the neighbour set and order of RVO2's obstacle query). `out` is cleared first.
  void query(const Vec2& p, double range_sq,
             std::vector<std::pair<double, std::size_t>>& out) const;

  /// Smallest distance from `p` to any obstacle edge [m]; +inf for an empty map.
  double distance(const Vec2& p) const;

  /// True when the closed segment [a, b] intersects some obstacle edge.
  bool intersects(const Vec2& a, const Vec2& b) const;

 private:
  struct Node {
    std::size_t edge;  // the vertex whose outgoing edge splits this node
    long left = -1;    // child subtree on the left of the edge's line, -1 for none
    long right = -1;   // child subtree on the right
    Vec2 lo, hi;       // the bounding box of the subtree's edges (query skips far ones)
    Vec2 a, b;         // the edge's ends, and its squared length abs_sq(b - a), kept beside
    double length_sq;  // the box so that a query reads one node (set by bound())
  };
  void add_closed_chain(const std::vector<Vec2>& points, bool is_segment);
  long build(const std::vector<std::size_t>& edges);
  void bound(long node);  // sets the boxes of node's subtree
  void query(long node, const Vec2& p, double range_sq, double reach_sq,
             std::vector<std::pair<double, std::size_t>>& out) const;
  void nearest(long node, const Vec2& p, double& best_sq, double& reach_sq) const;
  bool visible(long node, const Vec2& p, const Vec2& q, double radius) const;

  std::vector<Segment> segments_;
  std::vector<std::vector<Vec2>> polygons_;
  std::vector<ObstacleVertex> vertices_;
  std::vector<Node> nodes_;
  long root_ = -1;
};

}  // namespace emonav
