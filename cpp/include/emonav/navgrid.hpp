// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// The preferred velocity around static obstacles (DESIGN.md, "GVO planner"): an 8-connected grid
/// over the map, obstacles inflated by the robot's clearance, and a Dijkstra cost-to-go from the
/// goal. The preferred direction at a point aims at the farthest point of its descending path
/// (within `lookahead`) that is in plain view (ObstacleMap::visible with the robot's radius), so
/// the robot cuts corners the grid would staircase. With nothing between the robot and the goal the
/// direction is the straight line. Within an obstacle's inflated band (corner cutting can lead
/// there) the robot rejoins the path at the nearest cell that has one, on its side of the walls;
/// with no path (goal walled off, or no such cell within the clearance) it is the straight line
/// too, and `has_path()` says so.

#include <cstddef>
#include <vector>

#include "emonav/obstacles.hpp"
#include "emonav/vec2.hpp"

namespace emonav {

struct NavGridParams {
  double resolution = 0.1;  ///< cell size [m], > 0
  double clearance = 0.35;  ///< obstacles inflated by this (robot radius + margin) [m], ≥ 0
  double border = 3.0;      ///< the grid covers the obstacles, goal and robot plus this [m], ≥ 0
  double lookahead = 4.0;   ///< farthest path point aimed at [m], > 0
  std::size_t max_cells = 4'000'000;  ///< refuses a bigger grid (invalid_argument), ≥ 1
};

void validate(const NavGridParams& params);

class NavigationGrid {
 public:
  NavigationGrid(const ObstacleMap& obstacles, const NavGridParams& params = {});

  /// Computes the cost-to-go from `goal` over a grid that also covers `robot`.
  void set_goal(const Vec2& goal, const Vec2& robot);
  const Vec2& goal() const { return goal_; }
  /// Unit preferred direction at `p` (zero at the goal).
  Vec2 direction(const Vec2& p) const;
  /// Path length to the goal along the grid from `p` [m]; the straight distance when off the grid
  /// or without a path.
  double cost_to_go(const Vec2& p) const;
  /// Whether `p` has a grid path to the goal.
  bool has_path(const Vec2& p) const;
  /// Grid size (columns, rows) of the last set_goal.
  std::size_t cols() const { return nx_; }
  std::size_t rows() const { return ny_; }

 private:
  // The steps of set_goal: the grid over goal, robot and walls; the cells within the clearance
  // of a wall or inside a polygon; Dijkstra from the goal's cell.
  void fit_grid(const Vec2& goal, const Vec2& robot);
  void block_walls();
  void block_segment(const Vec2& a, const Vec2& b);
  void plan_from(const Vec2& goal);
  long cell_of(const Vec2& p) const;
  /// The cell nearest `p` within the clearance (plus a cell) that has a path and is in plain
  /// view of `p`, or −1.
  long nearest_with_path(const Vec2& p) const;
  Vec2 centre(std::size_t cell) const;

  ObstacleMap obstacles_;
  NavGridParams params_;
  Vec2 goal_, origin_;
  bool has_goal_ = false;
  std::size_t nx_ = 0, ny_ = 0;
  std::vector<double> cost_;  // cost-to-go per cell, +inf when blocked or unreachable
  std::vector<long> next_;    // next cell towards the goal, -1 at the goal / none
  std::vector<unsigned char> blocked_;
};

}  // namespace emonav
