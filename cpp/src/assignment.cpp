// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/assignment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

#include "emonav/error.hpp"

namespace emonav {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Workspace of the shortest augmenting path search on an nr × nc matrix, nr ≤ nc.
struct Lsap {
  int nr, nc;
  const double* cost;
  std::vector<double> u, v, shortest;
  std::vector<int> path, col4row, row4col, remaining;
  std::vector<char> sr, sc;

  Lsap(const double* c, int rows, int cols)
      : nr(rows),
        nc(cols),
        cost(c),
        u(rows, 0.0),
        v(cols, 0.0),
        shortest(cols),
        path(cols, -1),
        col4row(rows, -1),
        row4col(cols, -1),
        remaining(cols),
        sr(rows),
        sc(cols) {}

  // Dijkstra over reduced costs from free row i to the nearest free column (Crouse 2016, Alg. 4).
  // Returns the sink column, or -1 when every remaining column is forbidden (infeasible).
  int augmenting_path(int i, double& min_val) {
    min_val = 0;
    int num_remaining = nc;
    // Reverse order: a constant matrix then gives the identity matching (as scipy does).
    for (int it = 0; it < nc; ++it) remaining[it] = nc - it - 1;
    std::fill(sr.begin(), sr.end(), 0);
    std::fill(sc.begin(), sc.end(), 0);
    std::fill(shortest.begin(), shortest.end(), kInf);
    int sink = -1;
    while (sink == -1) {
      int index = -1;
      double lowest = kInf;
      sr[i] = 1;
      const double* row = cost + static_cast<std::size_t>(i) * nc;
      const double ui = u[i];
      for (int it = 0; it < num_remaining; ++it) {
        const auto j = remaining[it];
        const double r = min_val + row[j] - ui - v[j];
        if (r < shortest[j]) {
          path[j] = i;
          shortest[j] = r;
        }
        // Among equal minima prefer a free column: it ends the search (matters on integer ties).
        if (shortest[j] < lowest || (shortest[j] == lowest && row4col[j] == -1)) {
          lowest = shortest[j];
          index = it;
        }
      }
      min_val = lowest;
      if (min_val == kInf) return -1;
      const int j = remaining[index];
      if (row4col[j] == -1)
        sink = j;
      else
        i = row4col[j];
      sc[j] = 1;
      remaining[index] = remaining[--num_remaining];
    }
    return sink;
  }

  // Rows 0..nr-1 in turn, each by one augmentation with the dual update of Crouse's Alg. 4.
  bool solve() {
    for (int cur = 0; cur < nr; ++cur) {
      double min_val = 0;
      const int sink = augmenting_path(cur, min_val);
      if (sink < 0) return false;
      u[cur] += min_val;
      for (int i = 0; i < nr; ++i)
        if (sr[i] && i != cur) u[i] += min_val - shortest[col4row[i]];
      for (int j = 0; j < nc; ++j)
        if (sc[j]) v[j] -= min_val - shortest[j];
      int j = sink;
      while (true) {
        const int i = path[j];
        row4col[j] = i;
        std::swap(col4row[i], j);
        if (i == cur) break;
      }
    }
    return true;
  }
};

void check_shape(const std::vector<double>& cost, int rows, int cols) {
  EMONAV_CHECK(rows >= 0 && cols >= 0,
               "assignment: rows and cols must be >= 0, got " << rows << " x " << cols);
  EMONAV_CHECK(cost.size() == static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols),
               "assignment: cost has " << cost.size() << " entries, expected rows x cols = " << rows
                                       << " x " << cols);
  for (std::size_t k = 0; k < cost.size(); ++k)
    EMONAV_CHECK(!std::isnan(cost[k]) && cost[k] != -kInf,
                 "assignment: cost[" << k / cols << ", " << k % cols << "] is invalid: " << cost[k]
                                     << " (entries must be finite, or +inf for forbidden)");
}

}  // namespace

Assignment solve_assignment(const std::vector<double>& cost, int rows, int cols) {
  check_shape(cost, rows, cols);
  Assignment out;
  out.row_to_col.assign(rows, -1);
  out.col_to_row.assign(cols, -1);
  if (rows == 0 || cols == 0) return out;
  // A tall matrix is solved transposed: the search augments from the shorter side.
  const bool transpose = cols < rows;
  std::vector<double> transposed;
  const double* c = cost.data();
  int nr = rows, nc = cols;
  if (transpose) {
    transposed.resize(cost.size());
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j)
        transposed[static_cast<std::size_t>(j) * rows + i] =
            cost[static_cast<std::size_t>(i) * cols + j];
    c = transposed.data();
    std::swap(nr, nc);
  }
  Lsap lsap(c, nr, nc);
  EMONAV_CHECK(lsap.solve(), "assignment: the " << rows << " x " << cols
                                                << " cost matrix is infeasible (+inf forbids "
                                                   "every complete matching)");
  for (int i = 0; i < nr; ++i) {
    const int j = lsap.col4row[i];
    const int r = transpose ? j : i, k = transpose ? i : j;
    out.row_to_col[r] = k;
    out.col_to_row[k] = r;
  }
  for (int r = 0; r < rows; ++r) {
    const int k = out.row_to_col[r];
    if (k >= 0) out.cost += cost[static_cast<std::size_t>(r) * cols + k];
  }
  return out;
}

Assignment solve_assignment_limited(const std::vector<double>& cost, int rows, int cols,
                                    double max_cost) {
  check_shape(cost, rows, cols);
  EMONAV_CHECK(std::isfinite(max_cost), "assignment: max_cost must be finite, got " << max_cost);
  Assignment out;
  out.row_to_col.assign(rows, -1);
  out.col_to_row.assign(cols, -1);
  const auto at = [&](int i, int j) { return cost[static_cast<std::size_t>(i) * cols + j]; };
  // Connected components of the allowed pairs (union-find over rows 0..R-1, columns R..R+C-1).
  std::vector<int> parent(rows + cols);
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](int a) {
    while (parent[a] != a) {
      parent[a] = parent[parent[a]];
      a = parent[a];
    }
    return a;
  };
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j)
      if (at(i, j) < max_cost) parent[find(i)] = find(rows + j);
  // Nodes grouped by component root; a group with one row and one column is a single allowed
  // pair (the common case once gated), larger ones are solved on lap.lapjv's extended matrix.
  std::vector<std::pair<int, int>> by_root(rows + cols);  // (root, node)
  for (int k = 0; k < rows + cols; ++k) by_root[k] = {find(k), k};
  std::sort(by_root.begin(), by_root.end());
  std::vector<int> cr, cc;
  std::vector<double> ext;
  for (std::size_t g = 0; g < by_root.size();) {
    cr.clear();
    cc.clear();
    const int root = by_root[g].first;
    for (; g < by_root.size() && by_root[g].first == root; ++g) {
      const int node = by_root[g].second;
      if (node < rows)
        cr.push_back(node);
      else
        cc.push_back(node - rows);
    }
    if (cr.empty() || cc.empty()) continue;  // a lone row or column: nothing to match
    if (cr.size() == 1 && cc.size() == 1) {
      out.row_to_col[cr[0]] = cc[0];
      out.col_to_row[cc[0]] = cr[0];
      continue;
    }
    // The extended square matrix [[C, L/2], [L/2, 0]] with the forbidden pairs at +inf: a real
    // pair (cost c) competes with leaving both of its ends unmatched (L/2 + L/2).
    const int r = static_cast<int>(cr.size()), c = static_cast<int>(cc.size()), n = r + c;
    ext.assign(static_cast<std::size_t>(n) * n, 0.0);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        double& e = ext[static_cast<std::size_t>(i) * n + j];
        if (i < r && j < c) {
          const double v = at(cr[i], cc[j]);
          e = v < max_cost ? v : kInf;
        } else if (i < r || j < c) {
          e = max_cost / 2;
        }
      }
    Lsap lsap(ext.data(), n, n);
    lsap.solve();  // always feasible: the dummy blocks are finite
    for (int i = 0; i < r; ++i) {
      const int j = lsap.col4row[i];
      if (j < c) {
        out.row_to_col[cr[i]] = cc[j];
        out.col_to_row[cc[j]] = cr[i];
      }
    }
  }
  for (int i = 0; i < rows; ++i) {
    const int j = out.row_to_col[i];
    if (j >= 0) out.cost += at(i, j);
  }
  return out;
}

}  // namespace emonav
