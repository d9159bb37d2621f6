// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// The detection record shared by the detectors (detection.hpp) and the tracker (tracking.hpp).

#include "emonav/vec2.hpp"

namespace emonav {

/// A person detection: axis-aligned box in image pixels (x right, y down, origin top-left corner
/// of the image), score in [0, 1] (higher = more certain; each detector documents its mapping).
struct Detection {
  double x = 0, y = 0, w = 0, h = 0;
  double score = 0;
  Vec2 bottom_centre() const { return {x + w / 2, y + h}; }
};

}  // namespace emonav
