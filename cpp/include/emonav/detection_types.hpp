// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// The detection record shared by the detectors (detection.hpp) and the tracker (tracking.hpp).

#include "emonav/vec2.hpp"

namespace emonav {

/// A person detection: axis-aligned box in image pixels (x right, y down, origin top-left corner
/// of the image), score in [0, 1] (higher = more certain; each detector documents its mapping).
struct Detection {
  double x = 0;      ///< left edge [px]
  double y = 0;      ///< top edge [px]
  double w = 0;      ///< width [px], ≥ 0
  double h = 0;      ///< height [px], ≥ 0
  double score = 0;  ///< confidence in [0, 1]
  /// The ground contact point (feet) that a tracker projects to the ground plane.
  Vec2 bottom_centre() const { return {x + w / 2, y + h}; }
};

/// Intersection over union of two boxes (0 when either is empty).
double iou(const Detection& a, const Detection& b);

}  // namespace emonav
