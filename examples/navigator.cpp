// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
//
// The embedded control loop, from C++ alone: a Pepper-like holonomic robot crosses a 10 m hall
// with a wall across it (one 2 m door) while 12 pedestrians walk through the hall. Every 0.1 s
// the tracker's frame (and, for one pedestrian, a face the camera saw) goes to
// emonav::Navigator::step, and the robot executes the command. Prints the time to the goal, the
// closest approach to a pedestrian against the comfort distance the navigator used, and the
// wall clearance; exits with status 1 if the robot did not arrive, touched the wall or entered a
// comfort disc (by more than 1 cm of forecast error) in a cycle whose plan was feasible.
// Build: link emonav::emonav.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "emonav/emonav.hpp"

int main() {
  using emonav::Vec2;
  // A wall x = 0 from y = −5 to 5 with a door at y ∈ [1, 3].
  const emonav::ObstacleMap walls({{Vec2{0, -5}, Vec2{0, 1}}, {Vec2{0, 3}, Vec2{0, 5}}}, {});
  std::shared_ptr<const emonav::RobotModel> robot(emonav::make_holonomic());
  emonav::Navigator nav(robot, emonav::NavigatorParams{}, walls);
  const Vec2 goal{4, -2};
  nav.set_goal(goal, 0.2);

  // Pedestrians walk up and down the hall on either side of the wall, at 0.9–1.4 m/s.
  std::vector<Vec2> pos, vel;
  for (int j = 0; j < 12; ++j) {
    const double side = j % 2 ? 2.5 : -2.5;
    pos.push_back({side + 0.3 * (j % 3), -5.0 + 0.8 * j});
    vel.push_back({0.0, (j % 4 < 2 ? 1.0 : -1.0) * (0.9 + 0.05 * j)});
  }
  emonav::RobotState state;
  state.position = {-4, -2};
  double min_margin = 1e9, min_wall = 1e9;
  bool intruded_while_feasible = false, arrived = false;
  constexpr double kForecastSlack = 0.01;  // [m]
  std::vector<bool> was_outside(pos.size(), true);
  double t = 0;
  for (int k = 0; k < 600 && !arrived; ++k, t += 0.1) {
    std::vector<emonav::Observation> frame;
    for (std::size_t j = 0; j < pos.size(); ++j) frame.push_back({static_cast<long>(j), pos[j]});
    // The camera sees pedestrian 3's face: clearly sad.
    const std::vector<emonav::FaceEmotion> faces{{3, {0.05, 0.05, 0.9}}};
    const emonav::NavigatorCommand cmd = nav.step(t, frame, faces, state);
    arrived = cmd.at_goal;
    state = robot->step(state, cmd.control, 0.1);
    for (std::size_t j = 0; j < pos.size(); ++j) {
      pos[j] = pos[j] + vel[j] * 0.1;
      if (std::abs(pos[j].y) > 6) vel[j] = -1.0 * vel[j];  // they turn round at the hall's ends
      const double d = robot->distance_to_body(state, pos[j]);
      const double margin = d - cmd.pedestrians[j].hard;
      min_margin = std::min(min_margin, margin);
      // Entered this cycle (someone already inside is only kept from coming closer), beyond
      // what a centimetre of forecast error explains.
      if (margin < -kForecastSlack && was_outside[j] && cmd.feasible)
        intruded_while_feasible = true;
      was_outside[j] = margin >= 0;
    }
    min_wall = std::min(min_wall, walls.distance(state.position) - 0.3);
  }
  std::printf("arrived: %s after %.1f s\n", arrived ? "yes" : "no", t);
  std::printf("closest approach minus comfort distance: %.3f m\n", min_margin);
  std::printf("smallest wall clearance: %.3f m\n", min_wall);
  return arrived && min_wall > 0 && !intruded_while_feasible ? 0 : 1;
}
