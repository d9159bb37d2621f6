// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/video.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <filesystem>
#include <fstream>
#include <random>

#include "test_util.hpp"

namespace emonav {
namespace {

namespace fs = std::filesystem;
using testing::error_of;

// A fresh temporary folder, removed with everything in it at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = fs::temp_directory_path() /
            ("emonav_video_" + std::to_string(rd()) + "_" + std::to_string(rd()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::string str() const { return path_.string(); }

 private:
  fs::path path_;
};

cv::Mat grey(int w, int h, int level) { return cv::Mat(h, w, CV_8UC3, cv::Scalar::all(level)); }

// The message of the std::runtime_error (not invalid_argument) that `f` throws.
std::string runtime_error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const invalid_argument& e) {
    return std::string("<invalid_argument> ") + e.what();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(FrameSource, FolderIsReadInNameOrderWithTimesFromFps) {
  TempDir dir;
  // Written out of order, with a file that is not an image among them.
  for (int i : {3, 0, 2, 1})
    cv::imwrite(dir.file("f" + std::to_string(i) + ".png"), grey(40, 30, 10 * i));
  std::ofstream(dir.file("notes.txt")) << "not a frame";
  FrameSource src(dir.str(), 4.0);
  EXPECT_EQ(src.info().width, 40);
  EXPECT_EQ(src.info().height, 30);
  EXPECT_EQ(src.info().frames, 4);
  EXPECT_DOUBLE_EQ(src.info().fps, 4.0);
  EXPECT_EQ(src.info().source, dir.str());
  cv::Mat frame;
  long index = -1;
  double time = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(src.read(frame, index, time));
    EXPECT_EQ(index, i);
    EXPECT_DOUBLE_EQ(time, i / 4.0);
    EXPECT_EQ(frame.type(), CV_8UC3);
    EXPECT_EQ(frame.at<cv::Vec3b>(5, 5)[0], 10 * i);
  }
  EXPECT_FALSE(src.read(frame, index, time));
  EXPECT_TRUE(frame.empty());
  EXPECT_FALSE(src.read(frame, index, time));
}

TEST(FrameSource, MjpgVideoRoundTrip) {
  TempDir dir;
  const std::string path = dir.file("clip.avi");
  {
    cv::VideoWriter writer(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 7.0, {64, 48});
    ASSERT_TRUE(writer.isOpened()) << "this OpenCV cannot write MJPG .avi";
    for (int i = 0; i < 6; ++i) writer.write(grey(64, 48, 30 + 30 * i));
  }
  FrameSource src(path);
  EXPECT_EQ(src.info().width, 64);
  EXPECT_EQ(src.info().height, 48);
  EXPECT_DOUBLE_EQ(src.info().fps, 7.0);
  EXPECT_EQ(src.info().frames, 6);
  cv::Mat frame;
  long index = -1;
  double time = -1;
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(src.read(frame, index, time)) << "frame " << i;
    EXPECT_EQ(index, i);
    EXPECT_DOUBLE_EQ(time, i / 7.0);
    EXPECT_NEAR(cv::mean(frame)[0], 30 + 30 * i, 3);  // JPEG is lossy
  }
  EXPECT_FALSE(src.read(frame, index, time));
  // fps given: it overrides the container's.
  EXPECT_DOUBLE_EQ(FrameSource(path, 25.0).info().fps, 25.0);
}

TEST(FrameSource, OpeningErrorsNameThePath) {
  TempDir dir;
  EXPECT_EQ(error_of([&] { FrameSource(dir.file("missing.mp4")); }),
            "video source '" + dir.file("missing.mp4") + "' does not exist");
  EXPECT_EQ(error_of([&] { FrameSource(dir.str(), 7); }),
            "folder '" + dir.str() + "' holds no image (.jpg, .png, ...)");
  cv::imwrite(dir.file("a.png"), grey(8, 8, 0));
  EXPECT_EQ(error_of([&] { FrameSource(dir.str()); }),
            "folder '" + dir.str() + "' has no frame rate: give fps > 0");
  EXPECT_EQ(error_of([&] { FrameSource(dir.str(), -1); }),
            "fps must be >= 0 (0: the container's), got -1 for '" + dir.str() + "'");
  const std::string text = dir.file("notes.mp4");
  std::ofstream(text) << "this is text, not a video\n";
  EXPECT_EQ(error_of([&] { FrameSource(text, 7); }),
            "'" + text + "' is not a video that OpenCV can read");
}

TEST(FrameSource, FrameOfAnotherSizeMidStreamNamesTheFrame) {
  TempDir dir;
  cv::imwrite(dir.file("000.png"), grey(40, 30, 0));
  cv::imwrite(dir.file("001.png"), grey(40, 30, 0));
  cv::imwrite(dir.file("002.png"), grey(41, 30, 0));
  FrameSource src(dir.str(), 7);
  cv::Mat frame;
  long index;
  double time;
  ASSERT_TRUE(src.read(frame, index, time));
  ASSERT_TRUE(src.read(frame, index, time));
  EXPECT_EQ(runtime_error_of([&] { src.read(frame, index, time); }),
            "'" + dir.str() + "' frame 2 ('" + dir.file("002.png") +
                "') is 41x30, the first frame is 40x30");
  EXPECT_TRUE(frame.empty());  // nothing half-read is handed out
}

TEST(FrameSource, CorruptImageMidFolderNamesTheFile) {
  TempDir dir;
  cv::imwrite(dir.file("000.png"), grey(40, 30, 0));
  std::ofstream(dir.file("001.jpg")) << "garbage, not a JPEG";
  // A truncated PNG: the first half of a valid one.
  std::vector<uchar> png;
  cv::imencode(".png", grey(40, 30, 99), png);
  std::ofstream(dir.file("002.png"), std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()),
             static_cast<std::streamsize>(png.size() / 2));
  FrameSource src(dir.str(), 7);
  cv::Mat frame;
  long index;
  double time;
  ASSERT_TRUE(src.read(frame, index, time));
  EXPECT_EQ(runtime_error_of([&] { src.read(frame, index, time); }),
            "'" + dir.str() + "' frame 1: cannot decode image '" + dir.file("001.jpg") + "'");
  // A corrupt first frame is an opening error.
  TempDir bad;
  std::ofstream(bad.file("000.png"), std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()),
             static_cast<std::streamsize>(png.size() / 2));
  EXPECT_EQ(error_of([&] { FrameSource(bad.str(), 7); }),
            "'" + bad.str() + "' frame 0: cannot decode image '" + bad.file("000.png") + "'");
}

}  // namespace
}  // namespace emonav
