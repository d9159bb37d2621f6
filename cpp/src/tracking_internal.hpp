// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
// The Eigen views of the tracker's filter states (row-major arrays in tracking.hpp), shared by
// tracking.cpp (the tracker) and tracking_filters.cpp (its two Kalman filters). Private to the
// library.

#include <Eigen/Dense>

namespace emonav::tracking {

using Vec8 = Eigen::Matrix<double, 8, 1>;
using Mat8 = Eigen::Matrix<double, 8, 8, Eigen::RowMajor>;
using Vec4 = Eigen::Matrix<double, 4, 1>;
using Mat4 = Eigen::Matrix<double, 4, 4, Eigen::RowMajor>;
using Mat2 = Eigen::Matrix<double, 2, 2, Eigen::RowMajor>;
using Mat48 = Eigen::Matrix<double, 4, 8, Eigen::RowMajor>;

}  // namespace emonav::tracking
