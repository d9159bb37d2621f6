// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// The whole emonav C++ API: include this, link the `emonav::emonav` CMake target.

#include "emonav/assignment.hpp"
#include "emonav/camera.hpp"
#include "emonav/collision.hpp"
#include "emonav/detection.hpp"
#include "emonav/detection_types.hpp"
#include "emonav/emotion.hpp"
#include "emonav/enkf.hpp"
#include "emonav/error.hpp"
#include "emonav/gvo.hpp"
#include "emonav/kdtree.hpp"
#include "emonav/navgrid.hpp"
#include "emonav/navigator.hpp"
#include "emonav/obstacles.hpp"
#include "emonav/orca.hpp"
#include "emonav/perception.hpp"
#include "emonav/planner.hpp"
#include "emonav/prediction.hpp"
#include "emonav/proxemics.hpp"
#include "emonav/replay.hpp"
#include "emonav/robot.hpp"
#include "emonav/tracking.hpp"
#include "emonav/vec2.hpp"
#include "emonav/version.hpp"
#include "emonav/video.hpp"
