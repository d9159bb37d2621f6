// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Optimal assignment (the linear sum assignment problem) on a rectangular cost matrix: the
/// shortest-augmenting-path Jonker–Volgenant method as Crouse describes it ("On implementing 2D
/// rectangular assignment algorithms", IEEE TAES 2016), the algorithm of
/// scipy.optimize.linear_sum_assignment, with its tie-breaking: the same optimal cost on every
/// matrix, and the same matching where the optimum is unique (and, in practice, on ties too).

#include <vector>

namespace emonav {

/// A matching of rows to columns. Every row is matched when rows ≤ cols, every column when
/// cols ≤ rows.
struct Assignment {
  std::vector<int> row_to_col;  ///< column of each row, -1 for an unmatched row
  std::vector<int> col_to_row;  ///< row of each column, -1 for an unmatched column
  double cost = 0;              ///< sum of the matched entries
};

/// Minimum-cost assignment of `cost` (row-major, rows × cols, rows, cols ≥ 0; either may be 0).
/// +inf marks a forbidden pair; NaN or -inf, a negative size, a size that is not rows·cols, or a
/// matrix where no full matching avoids the forbidden pairs throw invalid_argument.
Assignment solve_assignment(const std::vector<double>& cost, int rows, int cols);

/// Minimum-cost partial matching with a cost limit: pairs with cost ≥ `max_cost` (or +inf) are
/// never matched, and the matching minimises Σ (cost − max_cost) over its pairs, i.e. it matches
/// as many pairs as pay off and leaves rows and columns unmatched otherwise (lap.lapjv's
/// `cost_limit`, which ByteTrack's association uses). Solved exactly per connected component of
/// the allowed pairs, so sparse (gated) matrices cost little. NaN or -inf entries, or a
/// non-finite `max_cost`, throw invalid_argument.
Assignment solve_assignment_limited(const std::vector<double>& cost, int rows, int cols,
                                    double max_cost);

}  // namespace emonav
