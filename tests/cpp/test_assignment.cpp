// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/assignment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include "emonav/error.hpp"

namespace emonav {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The least cost over every injective map of the shorter side into the longer (brute force).
double brute_force(const std::vector<double>& c, int rows, int cols) {
  const bool wide = rows <= cols;
  const int n = wide ? rows : cols, m = wide ? cols : rows;
  std::vector<int> perm(m);
  std::iota(perm.begin(), perm.end(), 0);
  double best = kInf;
  do {  // the first n entries of each permutation of the longer side (repeats are harmless)
    double s = 0;
    for (int i = 0; i < n; ++i) s += wide ? c[i * cols + perm[i]] : c[perm[i] * cols + i];
    best = std::min(best, s);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

void expect_valid(const Assignment& a, const std::vector<double>& c, int rows, int cols) {
  ASSERT_EQ(a.row_to_col.size(), static_cast<std::size_t>(rows));
  ASSERT_EQ(a.col_to_row.size(), static_cast<std::size_t>(cols));
  int matched = 0;
  double s = 0;
  for (int i = 0; i < rows; ++i) {
    const int j = a.row_to_col[i];
    if (j < 0) continue;
    ++matched;
    EXPECT_EQ(a.col_to_row[j], i);
    s += c[i * cols + j];
  }
  EXPECT_EQ(matched, std::min(rows, cols));
  EXPECT_DOUBLE_EQ(a.cost, s);
}

TEST(Assignment, MatchesBruteForceOnSmallMatrices) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> real(0.0, 10.0);
  std::uniform_int_distribution<int> small(0, 3);  // integer ties
  for (int trial = 0; trial < 300; ++trial) {
    const int rows = 1 + trial % 6, cols = 1 + (trial / 6) % 6;
    std::vector<double> c(static_cast<std::size_t>(rows * cols));
    for (double& v : c) v = trial % 2 ? real(rng) : small(rng);
    const Assignment a = solve_assignment(c, rows, cols);
    expect_valid(a, c, rows, cols);
    EXPECT_NEAR(a.cost, brute_force(c, rows, cols), 1e-9) << rows << " x " << cols;
  }
}

TEST(Assignment, KnownSquareWideAndTall) {
  // scipy's docstring example: rows (0, 1, 2) → cols (1, 0, 2), cost 5.
  const std::vector<double> c = {4, 1, 3, 2, 0, 5, 3, 2, 2};
  const Assignment a = solve_assignment(c, 3, 3);
  EXPECT_EQ(a.row_to_col, (std::vector<int>{1, 0, 2}));
  EXPECT_DOUBLE_EQ(a.cost, 5);
  const std::vector<double> wide = {5, 1, 9, 9, 9, 1};  // 2 x 3
  EXPECT_EQ(solve_assignment(wide, 2, 3).row_to_col, (std::vector<int>{1, 2}));
  const std::vector<double> tall = {5, 9, 1, 9, 9, 1};  // 3 x 2
  const Assignment t = solve_assignment(tall, 3, 2);
  EXPECT_EQ(t.row_to_col, (std::vector<int>{-1, 0, 1}));
  EXPECT_EQ(t.col_to_row, (std::vector<int>{1, 2}));
}

TEST(Assignment, ConstantMatrixGivesIdentityAndEmptyGivesNothing) {
  const Assignment a = solve_assignment(std::vector<double>(16, 1.0), 4, 4);
  EXPECT_EQ(a.row_to_col, (std::vector<int>{0, 1, 2, 3}));
  const Assignment e = solve_assignment({}, 0, 5);
  EXPECT_TRUE(e.row_to_col.empty());
  EXPECT_EQ(e.col_to_row, (std::vector<int>(5, -1)));
  EXPECT_EQ(solve_assignment({}, 3, 0).row_to_col, (std::vector<int>(3, -1)));
}

TEST(Assignment, InfinityForbidsAndInfeasibleThrows) {
  const std::vector<double> c = {kInf, 1, 2, kInf};
  EXPECT_EQ(solve_assignment(c, 2, 2).row_to_col, (std::vector<int>{1, 0}));
  EXPECT_THROW(solve_assignment({kInf, kInf, 1, 2}, 2, 2), invalid_argument);
  EXPECT_THROW(solve_assignment({1, std::nan(""), 1, 2}, 2, 2), invalid_argument);
  EXPECT_THROW(solve_assignment({1, -kInf, 1, 2}, 2, 2), invalid_argument);
  EXPECT_THROW(solve_assignment({1, 2, 3}, 2, 2), invalid_argument);
  EXPECT_THROW(solve_assignment({}, -1, 0), invalid_argument);
  try {
    solve_assignment({1, std::nan(""), 1, 2}, 2, 2);
  } catch (const invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cost[0, 1]"), std::string::npos) << e.what();
  }
}

// Brute force of the limited problem: every partial matching of allowed pairs.
double limited_brute(const std::vector<double>& c, int rows, int cols, double limit, int row,
                     std::vector<char>& used) {
  if (row == rows) return 0;
  double best = limited_brute(c, rows, cols, limit, row + 1, used);  // row left unmatched
  for (int j = 0; j < cols; ++j) {
    const double v = c[row * cols + j];
    if (used[j] || !(v < limit)) continue;
    used[j] = 1;
    best = std::min(best, v - limit + limited_brute(c, rows, cols, limit, row + 1, used));
    used[j] = 0;
  }
  return best;
}

TEST(Assignment, LimitedMatchesBruteForce) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 300; ++trial) {
    const int rows = trial % 6, cols = (trial / 6) % 6;
    std::vector<double> c(static_cast<std::size_t>(rows * cols));
    for (double& v : c) v = u(rng) < 0.3 ? kInf : u(rng);
    const double limit = 0.6;
    const Assignment a = solve_assignment_limited(c, rows, cols, limit);
    double objective = 0;
    for (int i = 0; i < rows; ++i)
      if (a.row_to_col[i] >= 0) {
        const double v = c[i * cols + a.row_to_col[i]];
        EXPECT_LT(v, limit);
        objective += v - limit;
      }
    std::vector<char> used(static_cast<std::size_t>(cols), 0);
    EXPECT_NEAR(objective, limited_brute(c, rows, cols, limit, 0, used), 1e-12);
  }
}

TEST(Assignment, LimitedLeavesExpensivePairsOut) {
  // The full optimum crosses (0.3 + 0.3); under the limit 0.4 one pair at 0.1 gains more
  // (0.1 - 0.4 < 2 (0.3 - 0.4)), and (1, 1) is not allowed.
  const std::vector<double> c = {0.1, 0.3, 0.3, 1.0};
  EXPECT_EQ(solve_assignment(c, 2, 2).row_to_col, (std::vector<int>{1, 0}));
  const Assignment a = solve_assignment_limited(c, 2, 2, 0.4);
  EXPECT_EQ(a.row_to_col, (std::vector<int>{0, -1}));
  EXPECT_DOUBLE_EQ(a.cost, 0.1);
  const Assignment b = solve_assignment_limited({0.9, 0.95}, 1, 2, 0.4);
  EXPECT_EQ(b.row_to_col, (std::vector<int>{-1}));
  EXPECT_THROW(solve_assignment_limited({0.1}, 1, 1, kInf), invalid_argument);
}

}  // namespace
}  // namespace emonav
