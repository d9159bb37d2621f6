// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// The timing probes of `emonav bench perf` (perf_probes.hpp), run from C++ alone: they refuse a
// count below one, naming it, and time what they are given.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "emonav/perf_probes.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

using testing::error_of;

TEST(PerfProbes, RefuseACountBelowOneNamingIt) {
  EXPECT_EQ(error_of([] { perf::time_gvo_plans(3, {}, 0); }), "repeats must be >= 1, got 0");
  EXPECT_EQ(error_of([] { perf::time_spacetime_plans(3, {}, -2); }),
            "repeats must be >= 1, got -2");
  EXPECT_EQ(error_of([] { perf::time_navigator_steps(3, {}, 0, false); }),
            "steps must be >= 1, got 0");
  EXPECT_EQ(error_of([] { perf::time_tracker({}, std::nullopt, {}, 0.1, 0); }),
            "repeats must be >= 1, got 0");
  EXPECT_EQ(error_of([] { perf::time_orca_queries({{0, 0}, {1, 0}}, {{0, 0}}, EnkfParams{}, 1); }),
            "velocities must have as many rows as positions (2), got 1");
}

TEST(PerfProbes, TimeWhatTheyAreGiven) {
  // Seconds per call: finite and positive for a small crowd, one pass each.
  for (const double s :
       {perf::time_gvo_plans(4, {}, 1), perf::time_spacetime_plans(4, {}, 1),
        perf::time_navigator_steps(4, {}, 1, false),
        perf::time_orca_queries({{0, 0}, {1, 0}, {0, 2}}, {{1, 0}, {-1, 0}, {0, 1}}, {}, 2)}) {
    EXPECT_TRUE(std::isfinite(s));
    EXPECT_GT(s, 0.0);
  }
  // The tracker's probe: three frames of one box.
  const std::vector<std::vector<Detection>> frames(3, {{100, 100, 40, 90, 0.9}});
  const double s = perf::time_tracker({}, std::nullopt, frames, 0.1, 2);
  EXPECT_TRUE(std::isfinite(s));
  EXPECT_GT(s, 0.0);
}

}  // namespace
}  // namespace emonav
