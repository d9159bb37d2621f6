// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// TEM, the label, the bounds, clamping and fusion (emotion.hpp) over arrays of rows: the one
// implementation behind emonav.tem and emonav.emotion. Shapes are checked in Python.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "emonav/emotion.hpp"

namespace emonav::bindings {

namespace {

Tem tem_of(const std::array<double, 9>& matrix, const std::array<double, 3>& intercept) {
  Tem t;
  t.matrix = matrix;
  t.intercept = intercept;
  return t;
}

std::size_t rows_of(const DoubleArray& a, const char* name, py::ssize_t width = 3) {
  EMONAV_CHECK(a.ndim() == 2 && a.shape(1) == width,
               name << " must have shape (N, " << width << "), got " << shape_of(a));
  return static_cast<std::size_t>(a.shape(0));
}

std::array<double, 3> row(const DoubleArray& a, std::size_t i) {
  const double* d = a.data() + 3 * i;
  return {d[0], d[1], d[2]};
}

// (N, 3) rows, each f(row i).
template <class F>
py::array_t<double> map_rows(std::size_t n, F f) {
  py::array_t<double> out({static_cast<py::ssize_t>(n), py::ssize_t{3}});
  double* w = out.mutable_data();
  for (std::size_t i = 0; i < n; ++i) {
    const std::array<double, 3> r = f(i);
    for (int c = 0; c < 3; ++c) w[3 * i + c] = r[c];
  }
  return out;
}

// TEM (Eq. 1) and its inverse, row by row.
void bind_tem(py::module_& m) {
  m.def(
      "tem_raw",
      [](const DoubleArray& p, const std::array<double, 9>& matrix,
         const std::array<double, 3>& intercept) {
        const Tem t = tem_of(matrix, intercept);
        return map_rows(rows_of(p, "P"), [&](std::size_t i) { return t.raw(row(p, i)); });
      },
      py::arg("P"), py::arg("matrix"), py::arg("intercept"), "(N, 3) M·P + b, unclipped.");
  m.def(
      "tem_inverse",
      [](const DoubleArray& e, const std::array<double, 9>& matrix,
         const std::array<double, 3>& intercept) {
        const Tem t = tem_of(matrix, intercept);
        return map_rows(rows_of(e, "E"), [&](std::size_t i) { return t.inverse(row(e, i)); });
      },
      py::arg("E"), py::arg("matrix"), py::arg("intercept"),
      "(N, 3) P = M⁻¹(E − b); ValueError for a singular M.");
}

// The label (Eq. 2), the bounds (§V-A), clamping and fusion (Eq. 3), row by row.
void bind_labels_and_fusion(py::module_& m) {
  m.def(
      "emotion_labels",
      [](const DoubleArray& e, double theta) {
        const std::size_t n = rows_of(e, "E");
        py::array_t<int> out(static_cast<py::ssize_t>(n));
        int* w = out.mutable_data();
        for (std::size_t i = 0; i < n; ++i) w[i] = static_cast<int>(label(row(e, i), theta));
        return out;
      },
      py::arg("E"), py::arg("theta"), "(N,) label codes of Eq. 2 (0 happy … 3 neutral).");
  m.def(
      "emotion_bounds",
      [](const DoubleArray& e, const py::array_t<int>& labels, const std::array<double, 9>& matrix,
         const std::array<double, 3>& intercept, double gamma) {
        const std::size_t n = rows_of(e, "E");
        EMONAV_CHECK(labels.ndim() == 1 && static_cast<std::size_t>(labels.shape(0)) == n,
                     "labels must have shape (" << n << ",), got " << shape_of(labels));
        const Tem t = tem_of(matrix, intercept);
        std::vector<std::array<MotionParams, 2>> b(n);
        for (std::size_t i = 0; i < n; ++i)
          b[i] = bounds(row(e, i), static_cast<Emotion>(labels.at(i)), t, gamma);
        return py::make_tuple(map_rows(n, [&](std::size_t i) { return b[i][0]; }),
                              map_rows(n, [&](std::size_t i) { return b[i][1]; }));
      },
      py::arg("E"), py::arg("labels"), py::arg("matrix"), py::arg("intercept"), py::arg("gamma"),
      "(P_lb, P_ub), each (N, 3), of §V-A.");
  m.def(
      "clamp_params",
      [](const DoubleArray& p, const DoubleArray& lower, const DoubleArray& upper) {
        const std::size_t n = rows_of(p, "P");
        const bool each = rows_of(lower, "lower") == n;  // else one row for all
        EMONAV_CHECK(rows_of(upper, "upper") == rows_of(lower, "lower"),
                     "lower and upper must have the same rows");
        return map_rows(n, [&](std::size_t i) {
          return clamp(row(p, i), row(lower, each ? i : 0), row(upper, each ? i : 0));
        });
      },
      py::arg("P"), py::arg("lower"), py::arg("upper"), "(N, 3) P clamped per component.");
  m.def(
      "fuse_emotions",
      [](const DoubleArray& trajectory, const DoubleArray& alpha, const DoubleArray& face,
         const py::array_t<bool>& has_face, const DoubleArray& face_confidence) {
        const std::size_t n = rows_of(trajectory, "trajectory_emotion");
        const auto is_column = [n](const auto& a) {
          return a.ndim() == 1 && static_cast<std::size_t>(a.shape(0)) == n;
        };
        EMONAV_CHECK(rows_of(face, "face_emotion") == n && is_column(alpha) &&
                         is_column(has_face) && is_column(face_confidence),
                     "fuse_emotions needs " << n << " rows of every argument");
        return map_rows(n, [&](std::size_t i) {
          const EmotionVector f = row(face, i);
          return fuse(row(trajectory, i), alpha.at(i), has_face.at(i) ? &f : nullptr,
                      face_confidence.at(i));
        });
      },
      py::arg("trajectory_emotion"), py::arg("alpha"), py::arg("face_emotion"), py::arg("has_face"),
      py::arg("face_confidence"),
      "(N, 3) joint emotions of Eq. 3, each face weighted by its confidence (1: Eq. 3).");
}

}  // namespace

void bind_emotion(py::module_& m) {
  py::enum_<Emotion>(m, "Emotion")
      .value("HAPPY", Emotion::kHappy)
      .value("ANGRY", Emotion::kAngry)
      .value("SAD", Emotion::kSad)
      .value("NEUTRAL", Emotion::kNeutral);
  bind_tem(m);
  bind_labels_and_fusion(m);
}

}  // namespace emonav::bindings
