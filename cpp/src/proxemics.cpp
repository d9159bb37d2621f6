// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/proxemics.hpp"

#include "emonav/error.hpp"

namespace emonav {

const char* to_string(Emotion e) {
  switch (e) {
    case Emotion::kHappy:
      return "happy";
    case Emotion::kAngry:
      return "angry";
    case Emotion::kSad:
      return "sad";
    case Emotion::kNeutral:
    default:
      return "neutral";
  }
}

Emotion emotion_from_string(const std::string& name) {
  for (Emotion e : {Emotion::kHappy, Emotion::kAngry, Emotion::kSad, Emotion::kNeutral})
    if (name == to_string(e)) return e;
  EMONAV_CHECK(false, "unknown emotion '" << name << "': expected happy, angry, sad or neutral");
  return Emotion::kNeutral;
}

}  // namespace emonav
