// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/emotion.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "emonav/error.hpp"

namespace emonav {

namespace {
double determinant(const std::array<double, 9>& m) {
  return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
         m[2] * (m[3] * m[7] - m[4] * m[6]);
}
}  // namespace

void validate(const Tem& t) {
  for (double v : t.matrix)
    EMONAV_CHECK(std::isfinite(v), "TEM matrix has a non-finite entry " << v);
  for (double v : t.intercept)
    EMONAV_CHECK(std::isfinite(v), "TEM intercept has a non-finite entry " << v);
  EMONAV_CHECK(std::abs(determinant(t.matrix)) > 1e-12,
               "TEM matrix is singular (determinant " << determinant(t.matrix) << ")");
}

EmotionVector Tem::raw(const MotionParams& p) const {
  EmotionVector e{};
  for (int i = 0; i < 3; ++i)
    e[i] =
        matrix[3 * i] * p[0] + matrix[3 * i + 1] * p[1] + matrix[3 * i + 2] * p[2] + intercept[i];
  return e;
}

EmotionVector Tem::operator()(const MotionParams& p) const {
  EmotionVector e = raw(p);
  for (double& v : e) v = std::clamp(v, 0.0, 1.0);
  return e;
}

MotionParams Tem::inverse(const EmotionVector& e) const {
  const auto& m = matrix;
  const double det = determinant(m);
  EMONAV_CHECK(std::abs(det) > 1e-12, "TEM matrix is singular (determinant " << det << ")");
  const double b[3] = {e[0] - intercept[0], e[1] - intercept[1], e[2] - intercept[2]};
  // Cramer's rule.
  MotionParams p{};
  for (int c = 0; c < 3; ++c) {
    std::array<double, 9> mc = m;
    for (int r = 0; r < 3; ++r) mc[3 * r + c] = b[r];
    p[c] = determinant(mc) / det;
  }
  return p;
}

Emotion label(const EmotionVector& e, double theta) {
  for (int i = 0; i < 3; ++i) {
    const double a = e[(i + 1) % 3], b = e[(i + 2) % 3];
    if (e[i] > a && e[i] > b && e[i] > theta) return static_cast<Emotion>(i);
  }
  return Emotion::kNeutral;
}

double face_weight(const EmotionVector* face) {
  return face == nullptr ? 0.0 : std::floor(std::max({(*face)[0], (*face)[1], (*face)[2]}) + 0.5);
}

EmotionVector fuse(const EmotionVector& t, double alpha, const EmotionVector* face,
                   double confidence) {
  if (face == nullptr) return t;
  const double wf = confidence * face_weight(face);
  if (alpha + wf <= 0) return t;
  EmotionVector e{};
  for (int i = 0; i < 3; ++i) e[i] = (alpha * t[i] + wf * (*face)[i]) / (alpha + wf);
  return e;
}

std::array<MotionParams, 2> bounds(const EmotionVector& e, Emotion lab, const Tem& tem,
                                   double gamma) {
  EMONAV_CHECK(std::isfinite(gamma) && gamma >= 0 && gamma < 1,
               "gamma must be in [0, 1), got " << gamma);
  EmotionVector up{}, down{};
  for (int i = 0; i < 3; ++i) {
    const bool mine = static_cast<int>(lab) == i;
    up[i] = e[i] * (1 + (mine ? gamma : gamma / 3));
    down[i] = e[i] * (1 - (mine ? gamma : gamma / 3));
  }
  const MotionParams pu = tem.inverse(up), pd = tem.inverse(down);
  std::array<MotionParams, 2> out{};
  for (int i = 0; i < 3; ++i) {
    out[0][i] = std::min(pu[i], pd[i]);
    out[1][i] = std::max(pu[i], pd[i]);
  }
  return out;
}

MotionParams clamp(const MotionParams& p, const MotionParams& lo, const MotionParams& hi) {
  MotionParams out{};
  for (int i = 0; i < 3; ++i) out[i] = std::clamp(p[i], std::min(lo[i], hi[i]), hi[i]);
  return out;
}

void validate(const EmotionStageParams& p) {
  validate(p.tem);
  EMONAV_CHECK(std::isfinite(p.label_threshold) && p.label_threshold >= 0 && p.label_threshold <= 1,
               "label_threshold must be in [0, 1], got " << p.label_threshold);
  EMONAV_CHECK(std::isfinite(p.bound_gamma) && p.bound_gamma >= 0 && p.bound_gamma < 1,
               "bound_gamma must be in [0, 1), got " << p.bound_gamma);
}

EmotionStage::EmotionStage(const EmotionStageParams& params) : params_(params) {
  validate(params_);
}

EmotionVector EmotionStage::trajectory_emotion(const EmotionInput& in) {
  EmotionVector et = params_.tem(in.p);
  if (!(in.converged && params_.running_mean)) return et;
  Sum& acc = sums_[in.id];
  if (acc.last_update != in.updates) {  // one term per estimator update
    for (int i = 0; i < 3; ++i) acc.sum[i] += et[i];
    ++acc.count;
    acc.last_update = in.updates;
  }
  for (int i = 0; i < 3; ++i) et[i] = acc.sum[i] / acc.count;
  return et;
}

EmotionReading EmotionStage::read(const EmotionInput& in, const MotionParams& lower,
                                  const MotionParams& upper) {
  EmotionReading out;
  out.p = in.p;
  out.e = fuse(trajectory_emotion(in), in.converged ? in.alpha : 0.0, in.face);
  out.face = face_weight(in.face) > 0;
  if (in.converged || out.face) {
    out.label = label(out.e, params_.label_threshold);
    const auto band = bounds(params_.tem.raw(in.p), out.label, params_.tem, params_.bound_gamma);
    out.p = clamp(out.p, band[0], band[1]);
  } else {
    out.label = params_.unconverged;
  }
  out.p = clamp(out.p, lower, upper);
  return out;
}

void EmotionStage::keep_only(const std::set<long>& ids) {
  for (auto it = sums_.begin(); it != sums_.end();)
    it = ids.count(it->first) ? std::next(it) : sums_.erase(it);
}

}  // namespace emonav
