// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/tracking.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "emonav/error.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

// A person's box [px] at time t: centre (cx + vx t, cy + vy t), fixed size.
Detection walker(double t, double cx, double cy, double vx, double vy, double w = 40,
                 double h = 100, double score = 0.9) {
  return {cx + vx * t - w / 2, cy + vy * t - h / 2, w, h, score};
}

std::vector<long> ids_of(const std::vector<TrackState>& ts) {
  std::vector<long> ids;
  for (const TrackState& s : ts) ids.push_back(s.id);
  return ids;
}

using testing::error_of;

// ---- filters -----------------------------------------------------------------------------------

TEST(BoxFilter, PredictAndUpdateMatchHandComputedValues) {
  const TrackerParams p;  // wp = 1/20, wv = 1/160, frame 1/30 s
  BoxFilter f({90, 50, 20, 100, 0.9}, p);
  // Start: (cx, cy, a, h) = (100, 100, 0.2, 100); stds 2 wp h = 10 px, 10 wv h / (1/30) = 187.5
  // px/s.
  EXPECT_EQ(f.mean()[0], 100);
  EXPECT_EQ(f.mean()[2], 0.2);
  EXPECT_DOUBLE_EQ(f.covariance()[0], 100);
  EXPECT_DOUBLE_EQ(f.covariance()[4 * 8 + 4], 187.5 * 187.5);
  // One frame of 1/30 s: P_xx = 100 + dt² 187.5² + (wp h)² = 100 + 39.0625 + 25,
  // P_x,vx = dt 187.5² = 1171.875, P_vxvx = 187.5² + (wv h / (1/30))² = 35156.25 + 351.5625.
  const double dt = 1.0 / 30;
  f.predict(dt);
  EXPECT_DOUBLE_EQ(f.covariance()[0], 164.0625);
  EXPECT_DOUBLE_EQ(f.covariance()[4], 1171.875);
  EXPECT_DOUBLE_EQ(f.covariance()[4 * 8 + 4], 35507.8125);
  EXPECT_DOUBLE_EQ(f.covariance()[1], 0);
  // Update with cx = 103 (R_xx = (wp h)² = 25): gain K = P[:, x] / (P_xx + 25).
  f.update({93, 50, 20, 100, 0.8});
  const double s = 164.0625 + 25;
  EXPECT_NEAR(f.mean()[0], 100 + 3 * 164.0625 / s, 1e-12);
  EXPECT_NEAR(f.mean()[4], 3 * 1171.875 / s, 1e-12);
  EXPECT_NEAR(f.mean()[1], 100, 1e-12);
  EXPECT_NEAR(f.covariance()[0], 164.0625 * 25 / s, 1e-10);
  EXPECT_NEAR(f.covariance()[4], 1171.875 * 25 / s, 1e-10);
  EXPECT_NEAR(f.covariance()[4 * 8 + 4], 35507.8125 - 1171.875 * 1171.875 / s, 1e-8);
  // Two frames' time at once: the process variance doubles (a random walk), dt² P_vv grows.
  BoxFilter g({90, 50, 20, 100, 0.9}, p);
  g.predict(2 * dt);
  EXPECT_DOUBLE_EQ(g.covariance()[0], 100 + 4 * dt * dt * 187.5 * 187.5 + 2 * 25);
  const Detection b = g.box();
  EXPECT_DOUBLE_EQ(b.x, 90);
  EXPECT_DOUBLE_EQ(b.w, 20);
}

TEST(GroundFilter, TwoPointStartThenExactConstantVelocity) {
  const std::array<double, 4> R = {0.01, 0, 0, 0.01};
  GroundFilter f({1, 2}, R, 0.25, 1.5);
  EXPECT_EQ(f.velocity(), (Vec2{0, 0}));
  f.predict(0.5);
  // P_xx = R + dt² σv² + q dt³ / 3; P_x,vx = dt σv² + q dt² / 2.
  EXPECT_DOUBLE_EQ(f.covariance()[0], 0.01 + 0.25 * 2.25 + 0.25 * 0.125 / 3);
  EXPECT_DOUBLE_EQ(f.covariance()[2], 0.5 * 2.25 + 0.25 * 0.25 / 2);
  f.update({1.5, 2.25}, R, 0.5);
  EXPECT_DOUBLE_EQ(f.velocity().x, 1.0);
  EXPECT_DOUBLE_EQ(f.velocity().y, 0.5);
  EXPECT_DOUBLE_EQ(f.covariance()[3 * 4 + 3], 0.02 / 0.25);
  for (int k = 0; k < 5; ++k) {
    f.predict(0.5);
    f.update({2.0 + 0.5 * k, 2.5 + 0.25 * k}, R, 0.5);
  }
  EXPECT_DOUBLE_EQ(f.position().x, 4.0);
  EXPECT_DOUBLE_EQ(f.velocity().x, 1.0);
  EXPECT_DOUBLE_EQ(f.velocity().y, 0.5);
}

TEST(Iou, BoxesOverlapAsExpected) {
  EXPECT_DOUBLE_EQ(iou({0, 0, 10, 10, 1}, {5, 0, 10, 10, 1}), 50.0 / 150.0);
  EXPECT_EQ(iou({0, 0, 10, 10, 1}, {20, 0, 10, 10, 1}), 0);
  EXPECT_DOUBLE_EQ(iou({0, 0, 10, 10, 1}, {0, 0, 10, 10, 0.1}), 1);
}

// ---- tracker scenes ----------------------------------------------------------------------------

TEST(Tracker, TwoPeopleCrossingKeepTheirIds) {
  Tracker tracker;
  const double dt = 0.1;
  long a_id = 0, b_id = 0;
  for (int k = 0; k < 60; ++k) {
    const double t = k * dt;
    // A walks right, B left, B a little lower (nearer the camera, taller); they cross at t = 3 s.
    const std::vector<Detection> dets = {walker(t, 100, 200, 100, 0),
                                         walker(t, 700, 215, -100, 0, 44, 110)};
    const std::vector<TrackState> out = tracker.update(t, dets);
    if (k == 0) {
      EXPECT_TRUE(out.empty());  // min_hits = 2
      continue;
    }
    ASSERT_EQ(out.size(), 2u) << "t = " << t;
    // A's box is 100 px tall, B's 110: the filtered height tells them apart.
    for (const TrackState& s : out) {
      const bool is_a = s.box.h < 105;
      long& id = is_a ? a_id : b_id;
      if (id == 0) id = s.id;
      EXPECT_EQ(s.id, id) << "t = " << t;
    }
  }
  EXPECT_EQ(a_id, 1);
  EXPECT_EQ(b_id, 2);
}

TEST(Tracker, ShortOcclusionKeepsTheIdLongerOneEndsTheTrack) {
  TrackerParams p;
  p.max_coast = 1.0;
  Tracker tracker(p);
  const double dt = 0.1;
  int k = 0;
  for (; k < 20; ++k) tracker.update(k * dt, {walker(k * dt, 100, 200, 60, 10)});
  for (; k < 27; ++k) {  // 0.7 s without detections
    EXPECT_TRUE(tracker.update(k * dt, {}).empty());
    ASSERT_EQ(tracker.tracks().size(), 1u);
    EXPECT_NEAR(tracker.tracks()[0].time_since_update, (k - 19) * dt, 1e-9);
  }
  for (; k < 40; ++k) {
    const std::vector<TrackState> out = tracker.update(k * dt, {walker(k * dt, 100, 200, 60, 10)});
    EXPECT_EQ(ids_of(out), (std::vector<long>{1})) << "frame " << k;
  }
  for (; k < 55; ++k) tracker.update(k * dt, {});  // 1.5 s: the track ends
  EXPECT_TRUE(tracker.tracks().empty());
  tracker.update(k * dt, {{900, 20, 40, 100, 0.9}});  // someone far from where 1 would be
  const std::vector<TrackState> out = tracker.update((k + 1) * dt, {{900, 20, 40, 100, 0.9}});
  EXPECT_EQ(ids_of(out), (std::vector<long>{2}));             // a new id, 1 is never reused
  EXPECT_EQ(ids_of(tracker.lost()), (std::vector<long>{1}));  // 1 was not near: still lost
  tracker.reset();
  EXPECT_TRUE(tracker.tracks().empty());
  tracker.update(0, {walker(0, 100, 200, 0, 0)});
  EXPECT_EQ(tracker.tracks()[0].id, 1);  // after reset, ids start again
}

TEST(Tracker, ReacquiresAPersonWhoStoppedWhileOccluded) {
  // 150 px/s for 2 s, hidden 0.5 s while stopping: the predicted box runs 75 px ahead (no IoU
  // with the person), but within the filter's Mahalanobis gate. Without stage 3, a new id.
  for (const double gate : {9.4877, 0.0}) {
    TrackerParams p;
    p.reacquire_gate = gate;
    Tracker tracker(p);
    double x = 100;
    std::vector<long> ids;
    for (int k = 0; k < 30; ++k) {
      x += k < 20 ? 15 : 0;
      const bool hidden = k >= 20 && k < 25;
      const std::vector<TrackState> out =
          tracker.update(k * 0.1, hidden ? std::vector<Detection>{}
                                         : std::vector<Detection>{{x - 20, 150, 40, 100, 0.9}});
      if (k == 29) ids = ids_of(out);
    }
    EXPECT_EQ(ids, (std::vector<long>{gate > 0 ? 1 : 2})) << "gate " << gate;
  }
}

// A walker hidden for 2 s (past max_coast = 1 s) behind an occluder: with re-identification the
// track confirmed when it comes out takes its old id back; without (reid_memory = 0), a new one.
std::vector<long> ids_after_occlusion(const TrackerParams& p, const std::optional<Homography>& H,
                                      double hidden_s, double reappear_dx = 0) {
  Tracker tracker(p, H);
  const double dt = 0.1;
  std::vector<long> ids;
  const int hidden_from = 20, hidden_to = 20 + static_cast<int>(std::lround(hidden_s / dt));
  for (int k = 0; k < hidden_to + 10; ++k) {
    const double t = k * dt;
    const bool hidden = k >= hidden_from && k < hidden_to;
    const double dx = k >= hidden_to ? reappear_dx : 0;
    const std::vector<TrackState> out =
        tracker.update(t, hidden ? std::vector<Detection>{}
                                 : std::vector<Detection>{walker(t, 100 + dx, 300, 60, 8)});
    if (k == hidden_to - 1) {
      EXPECT_TRUE(tracker.tracks().empty());  // ended: not reported, not matched
      EXPECT_EQ(tracker.lost().size(),
                p.reid_memory > 0 && hidden_s <= 1 + p.reid_memory ? 1u : 0u);
    }
    if (k >= hidden_to + 1) {
      const std::vector<long> now = ids_of(out);
      EXPECT_EQ(now.size(), 1u) << "t = " << t;
      if (ids.empty()) ids = now;
      EXPECT_EQ(now, ids) << "t = " << t;  // and the revived id stays
    }
  }
  return ids;
}

TEST(Tracker, ATrackLostBehindAnOccluderComesBackWithItsOldId) {
  const Homography H({0.02, 0.004, -5.0, -0.001, 0.05, -8.0, 0.0001, 0.002, 1.0});
  TrackerParams p;
  EXPECT_EQ(ids_after_occlusion(p, H, 2.0), (std::vector<long>{1}));
  EXPECT_EQ(ids_after_occlusion(p, std::nullopt, 2.0), (std::vector<long>{1}));  // pixels
  EXPECT_TRUE(p.reid_memory < 5.0);
  EXPECT_EQ(ids_after_occlusion(p, H, 5.0), (std::vector<long>{2}));  // forgotten by then
  // Coming out 400 px (about 5 m) from where the walker should be: someone else.
  EXPECT_EQ(ids_after_occlusion(p, H, 2.0, 400), (std::vector<long>{2}));
  p.reid_memory = 0;
  EXPECT_EQ(ids_after_occlusion(p, H, 2.0), (std::vector<long>{2}));
}

TEST(Tracker, TwoLostTracksAreRevivedEachByItsOwnPrediction) {
  // Two walkers 150 px apart, both hidden 2 s, come back where each is predicted: each gets its
  // own id back (the assignment over the gate, not the first lost track that fits).
  Tracker tracker;
  const double dt = 0.1;
  std::vector<TrackState> out;
  for (int k = 0; k < 50; ++k) {
    const double t = k * dt;
    std::vector<Detection> dets;
    if (k < 15 || k >= 35)
      dets = {walker(t, 100, 200, 50, 0), walker(t, 100, 350, 50, -5, 44, 110)};
    out = tracker.update(t, dets);
  }
  ASSERT_EQ(out.size(), 2u);
  for (const TrackState& s : out) EXPECT_EQ(s.id, s.box.h < 105 ? 1 : 2);
  EXPECT_TRUE(tracker.lost().empty());
}

TEST(Tracker, ADetectionBeyondTheGroundGateDoesNotUpdateTheTrack) {
  // Someone standing; then a box that overlaps theirs (IoU 0.7) but whose bottom is 30 px (about
  // 1 m on the ground) nearer the camera: a person in front, not this one having jumped.
  const Homography H({0.02, 0.004, -5.0, -0.001, 0.05, -8.0, 0.0001, 0.002, 1.0});
  for (const double gate : {TrackerParams{}.ground_gate, 0.0}) {
    TrackerParams p;
    p.ground_gate = gate;
    Tracker tracker(p, H);
    for (int k = 0; k < 10; ++k) tracker.update(k * 0.1, {{80, 150, 40, 100, 0.9}});
    const std::vector<TrackState> out = tracker.update(1.0, {{80, 150, 44, 130, 0.9}});
    if (gate > 0) {
      EXPECT_TRUE(out.empty());  // 1 coasts; the box starts a tentative track
      ASSERT_EQ(tracker.tracks().size(), 2u);
      EXPECT_NEAR(tracker.tracks()[0].time_since_update, 0.1, 1e-12);
    } else {
      EXPECT_EQ(ids_of(out), (std::vector<long>{1}));  // without the gate, 1 takes it
    }
  }
  // Walking at 1.4 m/s the gate keeps up (the ground filter's prediction moves with the walker).
  Tracker tracker({}, H);
  for (int k = 0; k < 30; ++k) {
    const double t = k * 0.1;
    const Vec2 foot = H.to_image({0.5 + 1.4 * t, 1.0});
    const auto out = tracker.update(t, {{foot.x - 20, foot.y - 100, 40, 100, 0.9}});
    if (k > 0) {
      EXPECT_EQ(ids_of(out), (std::vector<long>{1})) << "t = " << t;
    }
  }
}

TEST(DirectionConsistency, IsOcSortsAngleTerm) {
  const Vec2 v{1.4, 0}, from{2, 3};
  EXPECT_DOUBLE_EQ(direction_consistency(v, from, {3, 3}), 0.5);     // straight ahead
  EXPECT_DOUBLE_EQ(direction_consistency(v, from, {1, 3}), -0.5);    // straight back
  EXPECT_NEAR(direction_consistency(v, from, {2, 5}), 0.0, 1e-14);   // sideways
  EXPECT_NEAR(direction_consistency(v, from, {3, 4}), 0.25, 1e-14);  // 45°: (π/2 − π/4) / π
  EXPECT_NEAR(direction_consistency({-1, -1}, from, {2 + std::sqrt(3.0), 4}), -5.0 / 12, 1e-12);
  EXPECT_EQ(direction_consistency({0, 0}, from, {3, 3}), 0.0);  // no velocity: no direction
  EXPECT_EQ(direction_consistency(v, from, from), 0.0);         // no displacement
}

TEST(Tracker, DirectionTermPrefersTheDetectionAheadOverTheBetterOverlapBehind) {
  // A 100 × 100 px box walking at 1.4 m/s to the right (1 px = 1 cm on the ground); at t = 1 s
  // two boxes: one 26 px ahead of the nominal position (IoU 0.59) and one 20 px behind it
  // (IoU 0.67), that is 6 px behind the last measurement. IoU takes the one behind; with the
  // direction term (weight 0.2) the track takes the one ahead: ±0.2 · 0.9 · 0.5 moves the two
  // costs (0.40 and 0.47) past each other.
  const Homography H({0.01, 0, 0, 0, 0.01, 0, 0, 0, 1});
  for (const double weight : {0.0, 0.2}) {  // 0.2: OC-SORT's
    TrackerParams p;
    p.direction_weight = weight;
    p.ground_gate = 0;  // both boxes within reach: only the cost decides
    Tracker tracker(p, H);
    for (int k = 0; k < 10; ++k)
      tracker.update(k * 0.1, {walker(k * 0.1, 100, 200, 140, 0, 100, 100)});
    const double predicted_cx = 100 + 140 * 1.0;
    const Detection ahead = walker(0, predicted_cx + 26, 200, 0, 0, 100, 100);
    const Detection behind = walker(0, predicted_cx - 20, 200, 0, 0, 100, 100);
    const std::vector<TrackState> out = tracker.update(1.0, {ahead, behind});
    ASSERT_EQ(ids_of(out), (std::vector<long>{1})) << "weight " << weight;
    const double cx = out[0].box.x + out[0].box.w / 2;  // filtered: between prediction and box
    if (weight > 0)
      EXPECT_GT(cx, predicted_cx) << "weight " << weight;
    else
      EXPECT_LT(cx, predicted_cx) << "weight " << weight;
  }
}

TEST(Tracker, MaxCoastIsInSecondsNotFrames) {
  // The same 0.7 s gap at 30 fps (21 frames) keeps the id as it does at 10 fps (7 frames).
  Tracker tracker;
  const double dt = 1.0 / 30;
  int k = 0;
  for (; k < 30; ++k) tracker.update(k * dt, {walker(k * dt, 100, 200, 60, 0)});
  for (; k < 51; ++k) tracker.update(k * dt, {});
  EXPECT_EQ(ids_of(tracker.update(k * dt, {walker(k * dt, 100, 200, 60, 0)})),
            (std::vector<long>{1}));
}

TEST(Tracker, BirthOnlyAfterMinHitsConsecutive) {
  TrackerParams p;
  p.min_hits = 3;
  Tracker tracker(p);
  EXPECT_TRUE(tracker.update(0.0, {walker(0.0, 100, 200, 50, 0)}).empty());
  EXPECT_TRUE(tracker.update(0.1, {walker(0.1, 100, 200, 50, 0)}).empty());
  EXPECT_EQ(tracker.tracks().size(), 1u);
  EXPECT_FALSE(tracker.tracks()[0].confirmed);
  EXPECT_EQ(tracker.tracks()[0].hits, 2);
  tracker.update(0.2, {});  // a miss before confirmation ends the tentative track
  EXPECT_TRUE(tracker.tracks().empty());
  for (int k = 3; k < 5; ++k)
    EXPECT_TRUE(tracker.update(k * 0.1, {walker(k * 0.1, 100, 200, 50, 0)}).empty());
  const std::vector<TrackState> out = tracker.update(0.5, {walker(0.5, 100, 200, 50, 0)});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].id, 2);
  EXPECT_TRUE(out[0].confirmed);
  EXPECT_EQ(out[0].hits, 3);
}

TEST(Tracker, LowScoreDetectionsContinueButNeverStart) {
  Tracker tracker;
  for (int k = 0; k < 5; ++k) tracker.update(k * 0.1, {walker(k * 0.1, 100, 200, 50, 0)});
  for (int k = 5; k < 15; ++k) {
    const auto out =
        tracker.update(k * 0.1, {walker(k * 0.1, 100, 200, 50, 0, 40, 100, 0.3),
                                 walker(k * 0.1, 500, 200, 0, 0, 40, 100, 0.3)});  // a stranger
    EXPECT_EQ(ids_of(out), (std::vector<long>{1})) << "frame " << k;
    EXPECT_EQ(out[0].box.score, 0.3);
  }
  EXPECT_EQ(tracker.tracks().size(), 1u);  // the low-score stranger never became a track
  // Below low_score a detection is ignored altogether: the track coasts.
  EXPECT_TRUE(tracker.update(1.5, {walker(1.5, 100, 200, 50, 0, 40, 100, 0.05)}).empty());
}

TEST(Tracker, GroundPositionAndVelocityExactForAConstantVelocityWalker) {
  const Homography H({0.02, 0.004, -5.0, -0.001, 0.05, -8.0, 0.0001, 0.002, 1.0});
  Tracker tracker({}, H);
  const Vec2 p0{0.5, 1.0}, v{0.6, 0.25};  // m, m/s
  double t = 0;
  const double steps[] = {0.1, 0.15, 0.1, 0.2, 0.1, 0.12, 0.1, 0.1};  // a varying frame rate
  for (int k = 0; k <= 8; ++k) {
    const Vec2 g = p0 + v * t;
    const Vec2 foot = H.to_image(g);
    const std::vector<Detection> dets = {{foot.x - 20, foot.y - 100, 40, 100, 0.9}};
    const std::vector<TrackState> out = tracker.update(t, dets);
    if (k >= 1) {
      ASSERT_EQ(out.size(), 1u) << "frame " << k;
      EXPECT_NEAR(out[0].position.x, g.x, 1e-9);
      EXPECT_NEAR(out[0].position.y, g.y, 1e-9);
      EXPECT_NEAR(out[0].velocity.x, v.x, 1e-9);
      EXPECT_NEAR(out[0].velocity.y, v.y, 1e-9);
    }
    if (k < 8) t += steps[k];
  }
  // Coasting, the ground filter predicts on at the same velocity.
  tracker.update(t + 0.5, {});
  const TrackState& s = tracker.tracks()[0];
  EXPECT_NEAR(s.position.x, p0.x + v.x * (t + 0.5), 1e-9);
  EXPECT_NEAR(s.time_since_update, 0.5, 1e-12);
}

TEST(Tracker, WithoutHomographyPositionIsTheBottomCentrePixel) {
  Tracker tracker;
  tracker.update(0.0, {{100, 50, 40, 100, 0.9}});
  const auto out = tracker.update(0.1, {{100, 50, 40, 100, 0.9}});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].position.x, 120, 1e-9);
  EXPECT_NEAR(out[0].position.y, 150, 1e-9);
}

TEST(Tracker, BadInputThrowsNamingTheProblem) {
  Tracker tracker;
  tracker.update(1.0, {});
  std::string msg = error_of([&] { tracker.update(1.0, {}); });
  EXPECT_NE(msg.find("t = 1 after t = 1"), std::string::npos) << msg;
  msg = error_of([&] { tracker.update(0.5, {}); });
  EXPECT_NE(msg.find("t = 0.5 after t = 1"), std::string::npos) << msg;
  msg = error_of([&] { tracker.update(2.0, {{0, 0, 10, 10, 0.9}, {0, std::nan(""), 10, 10, 1}}); });
  EXPECT_NE(msg.find("detection 1 is not finite"), std::string::npos) << msg;
  msg = error_of([&] { tracker.update(2.0, {{0, 0, 0, 10, 0.9}}); });
  EXPECT_NE(msg.find("detection 0 has an empty box"), std::string::npos) << msg;
  msg = error_of([&] { tracker.update(2.0, {{0, 0, 10, 10, 1.5}}); });
  EXPECT_NE(msg.find("outside [0, 1]: 1.5"), std::string::npos) << msg;
  TrackerParams p;
  p.max_coast = -1;
  EXPECT_NE(error_of([&] { Tracker bad(p); }).find("max_coast must be >= 0, got -1"),
            std::string::npos);
  p = TrackerParams();
  p.low_score = 0.7;
  EXPECT_NE(error_of([&] { Tracker bad(p); }).find("low_score"), std::string::npos);
  p = TrackerParams();
  p.reid_memory = -2;
  EXPECT_NE(error_of([&] { Tracker bad(p); }).find("reid_memory must be >= 0, got -2"),
            std::string::npos);
  p = TrackerParams();
  p.reid_gate = 0;
  EXPECT_NE(error_of([&] { Tracker bad(p); }).find("reid_gate must be > 0, got 0"),
            std::string::npos);
  p = TrackerParams();
  p.ground_gate = -1;
  EXPECT_NE(error_of([&] { Tracker bad(p); }).find("ground_gate must be >= 0, got -1"),
            std::string::npos);
  msg = error_of([&] { tracker.set_image_size(std::nan(""), 480); });
  EXPECT_NE(msg.find("image size must be finite"), std::string::npos) << msg;
}

TEST(Tracker, ALostTrackPredictedOutOfTheImageIsForgotten) {
  // A walker leaves through the right edge of a 640-px image; someone enters there 2 s later,
  // walking back: with the image size known the first is gone (walked out) and the newcomer
  // gets a new id; without it the lost track would still be remembered.
  for (const bool sized : {true, false}) {
    Tracker tracker;
    if (sized) tracker.set_image_size(640, 480);
    for (int k = 0; k < 20; ++k) tracker.update(k * 0.1, {walker(k * 0.1, 500, 200, 60, 0)});
    for (int k = 20; k < 40; ++k) tracker.update(k * 0.1, {});
    EXPECT_EQ(tracker.lost().size(), sized ? 0u : 1u);
  }
}

}  // namespace
}  // namespace emonav
