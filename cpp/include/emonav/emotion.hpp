// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// TEM, fusion, labels and bounds in C++ (the same numbers as emonav.tem and emonav.emotion, for
/// the embedded control loop): E_t = clip(M·P + b, 0, 1) with P = (τ, r, s) and E = (happy,
/// angry, sad) (IROS paper Eq. 1); the label of Eq. 2; the joint emotion of Eq. 3; the bounds of
/// §V-A, clamped per component (DESIGN.md "Bounds and clamping").

#include <array>
#include <map>
#include <set>

#include "emonav/proxemics.hpp"

namespace emonav {

/// (happy, angry, sad), each in [0, 1].
using EmotionVector = std::array<double, 3>;
/// Motion parameters (τ [s], r [m], s [m/s]).
using MotionParams = std::array<double, 3>;

struct Tem {
  /// Rows (happy, angry, sad), columns (τ, r, s), row-major: the paper's matrix by default.
  std::array<double, 9> matrix{-0.15, 0.00, -0.12, 0.24, -0.61, 0.20, -0.02, 0.79, 0.11};
  std::array<double, 3> intercept{0, 0, 0};

  /// E_t = clip(M·P + b, 0, 1).
  EmotionVector operator()(const MotionParams& p) const;
  /// M·P + b before clipping (what bounds() should scale: inverting a clipped E lands far from P,
  /// since the paper's happy row is ≤ 0 for every physical P and clips to 0).
  EmotionVector raw(const MotionParams& p) const;
  /// P = M⁻¹(E − b), ignoring the clip; throws invalid_argument when M is singular.
  MotionParams inverse(const EmotionVector& e) const;
};

/// Throws invalid_argument when a coefficient is not finite or M is singular.
void validate(const Tem& tem);

constexpr double kLabelThreshold = 0.55;  ///< θ of Eq. 2
constexpr double kBoundGamma = 0.05;      ///< γ of §V-A

/// Eq. 2: the emotion whose component is strictly larger than the other two and than θ;
/// otherwise (ties included) neutral.
Emotion label(const EmotionVector& e, double theta = kLabelThreshold);

/// w_f of Eq. 3: ⌊max(E_f) + ½⌋ — 1 when the face's most probable emotion has probability ≥ 0.5,
/// else 0; 0 without a face (`face` null).
double face_weight(const EmotionVector* face);

/// Eq. 3: (α·E_t + w_f·E_f) / (α + w_f), w_f = confidence · face_weight(face); `face` null (no
/// face) or α + w_f = 0 gives E_t. `confidence` ∈ [0, 1]: the face's own (e.g. smoothed over
/// time, emonav.face.FaceSmoother); 1 is the paper's Eq. 3.
EmotionVector fuse(const EmotionVector& trajectory, double alpha, const EmotionVector* face,
                   double confidence = 1.0);

/// §V-A: (P_lb, P_ub), the element-wise min and max of M⁻¹(E_lb) and M⁻¹(E_ub).
std::array<MotionParams, 2> bounds(const EmotionVector& e, Emotion label, const Tem& tem = {},
                                   double gamma = kBoundGamma);

/// Each component of p clamped into [lower, upper].
MotionParams clamp(const MotionParams& p, const MotionParams& lower, const MotionParams& upper);

/// The emotion chain's settings (the Navigator's, NavigatorParams).
struct EmotionStageParams {
  Tem tem;                                   ///< TEM (the paper's matrix by default)
  double label_threshold = kLabelThreshold;  ///< θ, in [0, 1]
  double bound_gamma = kBoundGamma;          ///< γ, in [0, 1)
  /// Label of a pedestrian whose estimate has not converged and who shows no face.
  Emotion unconverged = Emotion::kSad;
  /// Label from the running mean of E_t over the estimator's updates since convergence.
  bool running_mean = true;
};

/// Throws invalid_argument naming the first bad setting.
void validate(const EmotionStageParams& params);

/// One pedestrian as the emotion chain sees it this cycle.
struct EmotionInput {
  long id = 0;
  MotionParams p{};                     ///< the estimate's P = (τ, r, s)
  bool converged = false;               ///< the estimate has converged
  double alpha = 0;                     ///< tracking confidence in [0, 1]
  int updates = 0;                      ///< the estimator's update count for this pedestrian
  const EmotionVector* face = nullptr;  ///< E_f, or null without a face
};

/// What the emotion chain made of one pedestrian.
struct EmotionReading {
  EmotionVector e{};  ///< joint emotion (Eq. 3)
  Emotion label = Emotion::kNeutral;
  bool face = false;  ///< a face contributed (w_f = 1)
  MotionParams p{};   ///< P clamped into its label's bounds and the physical bounds
};

/// The emotion chain, per pedestrian and cycle (DESIGN.md "Data flow", steps 2–3): E_t = TEM(P)
/// — by default the running mean of E_t over the estimator's updates since convergence — fused
/// with the face (Eq. 3); the label (Eq. 2), or `unconverged` for a pedestrian neither converged
/// nor showing a face; P clamped into the ±γ band of its label (§V-A, from the unclipped M·P: of
/// a clipped E the bounds pin P to a corner of the physical range) and into the physical bounds.
class EmotionStage {
 public:
  explicit EmotionStage(const EmotionStageParams& params = {});

  const EmotionStageParams& params() const { return params_; }
  /// One pedestrian this cycle; `lower`, `upper`: the physical bounds of P.
  EmotionReading read(const EmotionInput& in, const MotionParams& lower, const MotionParams& upper);
  /// Forgets the running means of every pedestrian not in `ids` (their tracks ended).
  void keep_only(const std::set<long>& ids);
  void reset() { sums_.clear(); }

 private:
  struct Sum {
    EmotionVector sum{};
    int count = 0;
    int last_update = -1;  // the estimator update count last added
  };
  /// E_t, or its running mean since convergence.
  EmotionVector trajectory_emotion(const EmotionInput& in);

  EmotionStageParams params_;
  std::map<long, Sum> sums_;
};

}  // namespace emonav
