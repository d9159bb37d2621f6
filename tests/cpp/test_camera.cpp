// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/camera.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "emonav/error.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

namespace fs = std::filesystem;

// An oblique camera over a plaza (like PETS09's): pixels → metres, with perspective.
const std::array<double, 9> kH = {0.02, 0.004, -5.0, -0.001, 0.05, -8.0, 0.0001, 0.002, 1.0};

std::string temp_path(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "emonav_test_camera";
  fs::create_directories(dir);
  return (dir / name).string();
}

void write_file(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

using testing::error_of;

std::vector<Vec2> grid_pixels() {
  std::vector<Vec2> px;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 5; ++j) px.push_back({60.0 + 120 * i, 120.0 + 100 * j});
  return px;
}

TEST(Homography, RoundTripAndInverse) {
  const Homography H(kH);
  for (const Vec2& px : grid_pixels()) {
    const Vec2 back = H.to_image(H.to_ground(px));
    EXPECT_NEAR(back.x, px.x, 1e-9);
    EXPECT_NEAR(back.y, px.y, 1e-9);
    const Vec2 g = H.inverse().to_image(px);  // inverse's to_image is the forward map
    EXPECT_NEAR(g.x, H.to_ground(px).x, 1e-12);
    EXPECT_NEAR(g.y, H.to_ground(px).y, 1e-12);
  }
  const Vec2 p = Homography().to_ground({3, 4});
  EXPECT_EQ(p, (Vec2{3, 4}));
}

TEST(Homography, JacobianMatchesFiniteDifferences) {
  const Homography H(kH);
  const Vec2 px{400, 300};
  const auto J = H.jacobian(px);
  const double e = 1e-4;
  const Vec2 du = (H.to_ground({px.x + e, px.y}) - H.to_ground({px.x - e, px.y})) / (2 * e);
  const Vec2 dv = (H.to_ground({px.x, px.y + e}) - H.to_ground({px.x, px.y - e})) / (2 * e);
  EXPECT_NEAR(J[0], du.x, 1e-9);
  EXPECT_NEAR(J[2], du.y, 1e-9);
  EXPECT_NEAR(J[1], dv.x, 1e-9);
  EXPECT_NEAR(J[3], dv.y, 1e-9);
}

TEST(Homography, DegenerateAndHorizonThrow) {
  EXPECT_NE(error_of([] { Homography({1, 2, 3, 2, 4, 6, 0, 0, 1}); }).find("singular"),
            std::string::npos);
  EXPECT_THROW(Homography({1, 0, 0, 0, 1, 0, 0, 0, std::nan("")}), invalid_argument);
  EXPECT_THROW(Homography({0, 0, 0, 0, 0, 0, 0, 0, 0}), invalid_argument);
  // w = 0.0001 u + 0.002 v + 1 vanishes on the horizon line, e.g. at (0, -500).
  EXPECT_NE(error_of([] { Homography(kH).to_ground({0, -500}); }).find("infinity"),
            std::string::npos);
}

TEST(Calibrate, RecoversAKnownHomographyFromExactPoints) {
  const Homography truth(kH);
  const std::vector<Vec2> px = grid_pixels();
  std::vector<Vec2> g;
  for (const Vec2& p : px) g.push_back(truth.to_ground(p));
  const CalibrationResult r = calibrate(px, g);
  const auto& h = r.homography.matrix();
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(h[k], kH[k], 1e-9 * (1 + std::abs(kH[k]))) << k;
  EXPECT_LT(r.max_error_m, 1e-9);
  EXPECT_LT(r.rms_error_px, 1e-6);
  EXPECT_EQ(r.points, 30);
  EXPECT_EQ(r.inliers, 30);
}

TEST(Calibrate, RansacRejectsPlantedOutliers) {
  const Homography truth(kH);
  std::vector<Vec2> px = grid_pixels(), g;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);  // 1 cm
  for (const Vec2& p : px) g.push_back(truth.to_ground(p) + Vec2{noise(rng), noise(rng)});
  for (int k : {2, 9, 17, 25}) g[k] += Vec2{3.0, -2.0};  // 3.6 m off: four outliers
  CalibrationParams lsq;
  const CalibrationResult all = calibrate(px, g, lsq);
  EXPECT_GT(all.median_error_m, 0.1);  // least squares is dragged off
  CalibrationParams p;
  p.method = CalibrationMethod::ransac;
  p.ransac_threshold_m = 0.1;
  const CalibrationResult r = calibrate(px, g, p);
  EXPECT_EQ(r.inliers, 26);
  EXPECT_LT(r.max_error_m, 0.05);
  EXPECT_LT(r.median_error_m, 0.02);
}

TEST(Calibrate, DegenerateInputsThrowClearly) {
  const std::vector<Vec2> three = {{0, 0}, {1, 0}, {0, 1}};
  EXPECT_NE(error_of([&] { calibrate(three, three); }).find("at least 4"), std::string::npos);
  const std::vector<Vec2> line = {{0, 0}, {1, 1}, {2, 2}, {3, 3}, {5, 5}};
  const std::vector<Vec2> square = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.5}};
  EXPECT_NE(error_of([&] { calibrate(line, square); }).find("one line"), std::string::npos);
  EXPECT_NE(error_of([&] { calibrate(square, line); }).find("ground points"), std::string::npos);
  EXPECT_NE(error_of([&] { calibrate(square, three); }).find("3 ground points"), std::string::npos);
  std::vector<Vec2> bad = square;
  bad[2].x = std::nan("");
  EXPECT_NE(error_of([&] { calibrate(bad, square); }).find("image_px[2]"), std::string::npos);
  CalibrationParams p;
  p.ransac_threshold_m = -1;
  EXPECT_NE(error_of([&] { calibrate(square, square, p); }).find("ransac_threshold_m"),
            std::string::npos);
}

TEST(Calibration, SaveLoadRoundTrip) {
  const Homography truth(kH);
  std::vector<Vec2> g;
  for (const Vec2& p : grid_pixels()) g.push_back(truth.to_ground(p) + Vec2{0.001, -0.002});
  const CalibrationResult r = calibrate(grid_pixels(), g);
  const std::string path = temp_path("calib.json");
  save_calibration(path, r);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const CalibrationResult back = load_calibration(path);
  for (int k = 0; k < 9; ++k) EXPECT_EQ(back.homography.matrix()[k], r.homography.matrix()[k]);
  EXPECT_EQ(back.rms_error_m, r.rms_error_m);
  EXPECT_EQ(back.median_error_m, r.median_error_m);
  EXPECT_EQ(back.max_error_m, r.max_error_m);
  EXPECT_EQ(back.rms_error_px, r.rms_error_px);
  EXPECT_EQ(back.points, r.points);
  EXPECT_EQ(back.inliers, r.inliers);
}

TEST(Calibration, LoadsPlainHtxtAndEthRowCol) {
  const std::string path = temp_path("H.txt");
  write_file(path, "0.02 0.004 -5.0\n-0.001 0.05 -8.0\n0.0001   0.002 1.0\n");
  const CalibrationResult r = load_calibration(path);
  EXPECT_EQ(r.homography.matrix(), kH);
  EXPECT_TRUE(std::isnan(r.rms_error_m));
  EXPECT_EQ(r.points, 0);
  // The same camera written as ETH does: H_rc · [row, col, 1] = H_uv · [u, v, 1].
  write_file(path, "0.004 0.02 -5.0\n0.05 -0.001 -8.0\n0.002 0.0001 1.0\n");
  const Homography eth = load_calibration(path, PixelOrder::row_col).homography;
  const Vec2 a = eth.to_ground({123, 456}), b = Homography(kH).to_ground({123, 456});
  EXPECT_NEAR(a.x, b.x, 1e-12);
  EXPECT_NEAR(a.y, b.y, 1e-12);
}

TEST(Calibration, BadFilesNameTheFileAndTheProblem) {
  const auto expect_error = [](const std::string& name, const std::string& text,
                               const std::string& problem) {
    const std::string path = temp_path(name);
    write_file(path, text);
    const std::string msg = error_of([&] { load_calibration(path); });
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find(problem), std::string::npos) << msg;
  };
  expect_error("short.txt", "1 0 0 0 1 0 0 0", "8 numbers, expected 9");
  expect_error("word.txt", "1 0 0 0 one 0 0 0 1", "not a number: 'one'");
  expect_error("singular.txt", "1 2 3 2 4 6 0 0 1", "singular");
  expect_error("empty.txt", "  \n", "empty");
  expect_error("trunc.json", "{\"image_to_ground\": [[1, 0, 0], [0, 1", "malformed JSON");
  expect_error("nokey.json", "{\"rms_error_m\": 0.1}", "no \"image_to_ground\"");
  expect_error("shape.json", "{\"image_to_ground\": [[1, 0], [0, 1]]}", "3 rows of 3 numbers");
  expect_error("count.json",
               "{\"image_to_ground\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], \"points\": -2}",
               "\"points\" must be a count");
  const std::string missing = temp_path("does_not_exist.json");
  EXPECT_NE(error_of([&] { load_calibration(missing); }).find(missing), std::string::npos);
  const std::string nodir = temp_path("no_such_dir/calib.json");
  CalibrationResult r;
  EXPECT_NE(error_of([&] { save_calibration(nodir, r); }).find(nodir), std::string::npos);
}

}  // namespace
}  // namespace emonav
