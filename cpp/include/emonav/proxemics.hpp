// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Proxemic distances by emotion (IROS paper Table III, after Ruggiero et al. 2017, cm → m).
/// A distance is measured from the pedestrian's centre to the nearest point of the robot's body:
/// the robot intrudes on comfort space below cd_e (a hard constraint for planning) and on
/// peripersonal (reachability) space below rd_e (soft).

#include <string>

namespace emonav {

enum class Emotion { kHappy = 0, kAngry = 1, kSad = 2, kNeutral = 3 };

struct ProxemicDistances {
  double comfort;       ///< cd_e [m]
  double reachability;  ///< rd_e [m]
};

/// Table III of the IROS paper.
constexpr ProxemicDistances proxemic_distances(Emotion e) {
  switch (e) {
    case Emotion::kHappy:
      return {0.9004, 1.2738};
    case Emotion::kSad:
      return {1.1271, 1.4897};
    case Emotion::kAngry:
      return {0.9975, 1.3838};
    case Emotion::kNeutral:
    default:
      return {0.9203, 1.3609};
  }
}

/// "happy", "angry", "sad", "neutral".
const char* to_string(Emotion e);
/// Inverse of to_string; throws invalid_argument quoting an unknown name.
Emotion emotion_from_string(const std::string& name);

}  // namespace emonav
