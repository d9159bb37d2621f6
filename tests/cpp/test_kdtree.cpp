// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/kdtree.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace emonav {
namespace {

TEST(PointKdTree, NearestAgreesWithBruteForce) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-30.0, 30.0);
  for (std::size_t n : {0u, 1u, 7u, 8u, 9u, 100u, 1000u}) {
    std::vector<Vec2> pts;
    for (std::size_t i = 0; i < n; ++i) pts.push_back({u(rng), u(rng)});
    if (n > 10) pts[3] = pts[4] = pts[5];  // duplicates must not break the split
    PointKdTree tree;
    tree.build(pts);
    std::vector<std::pair<double, std::size_t>> got;
    for (int q = 0; q < 50; ++q) {
      const std::size_t exclude = n > 0 ? static_cast<std::size_t>(q) % n : PointKdTree::kNone;
      const Vec2 p = n > 0 && q % 2 == 0 ? pts[exclude] : Vec2{u(rng), u(rng)};
      const double range = 1.0 + std::fabs(u(rng)) / 3.0;
      const std::size_t k = static_cast<std::size_t>(q % 12);
      tree.nearest(p, range * range, k, exclude, got);
      std::vector<std::pair<double, std::size_t>> all;
      for (std::size_t i = 0; i < n; ++i) {
        const double d = abs_sq(pts[i] - p);
        if (i != exclude && d < range * range) all.emplace_back(d, i);
      }
      std::sort(all.begin(), all.end());
      all.resize(std::min(all.size(), k));
      ASSERT_EQ(got.size(), all.size()) << "n " << n << " query " << q;
      for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].first, all[i].first);
    }
  }
}

}  // namespace
}  // namespace emonav
