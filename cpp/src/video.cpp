// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/video.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "emonav/error.hpp"

namespace emonav {

namespace {

namespace fs = std::filesystem;

bool is_image(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  static const char* const kExts[] = {".bmp", ".jpeg", ".jpg",  ".png",
                                      ".ppm", ".tif",  ".tiff", ".webp"};
  return std::any_of(std::begin(kExts), std::end(kExts), [&](const char* e) { return ext == e; });
}

bool is_camera_index(const std::string& s) {
  return !s.empty() && s.size() <= 3 &&
         std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
}

[[noreturn]] void fail_read(const std::string& what) { throw std::runtime_error(what); }

}  // namespace

FrameSource::FrameSource(const std::string& source, double fps) {
  info_.source = source;
  EMONAV_CHECK(std::isfinite(fps) && fps >= 0,
               "fps must be >= 0 (0: the container's), got " << fps << " for '" << source << "'");
  std::error_code ec;
  if (is_camera_index(source) && !fs::exists(source, ec)) {
    capture_.open(std::stoi(source));
    EMONAV_CHECK(capture_.isOpened(), "camera " << source << " could not be opened");
    info_.fps = fps > 0 ? fps : capture_.get(cv::CAP_PROP_FPS);
    EMONAV_CHECK(info_.fps > 0, "camera " << source << " reports no frame rate: give fps > 0");
  } else if (fs::is_directory(source, ec)) {
    for (const auto& entry : fs::directory_iterator(source, ec))
      if (entry.is_regular_file() && is_image(entry.path()))
        files_.push_back(entry.path().string());
    std::sort(files_.begin(), files_.end());
    EMONAV_CHECK(!files_.empty(), "folder '" << source << "' holds no image (.jpg, .png, ...)");
    EMONAV_CHECK(fps > 0, "folder '" << source << "' has no frame rate: give fps > 0");
    info_.fps = fps;
    info_.frames = static_cast<long>(files_.size());
  } else {
    EMONAV_CHECK(fs::exists(source, ec), "video source '" << source << "' does not exist");
    const bool opened = capture_.open(source, cv::CAP_ANY);
    EMONAV_CHECK(opened && capture_.isOpened(),
                 "'" << source << "' is not a video that OpenCV can read");
    info_.fps = fps > 0 ? fps : capture_.get(cv::CAP_PROP_FPS);
    EMONAV_CHECK(std::isfinite(info_.fps) && info_.fps > 0,
                 "video '" << source << "' has no frame rate: give fps > 0");
    const double n = capture_.get(cv::CAP_PROP_FRAME_COUNT);
    info_.frames = n > 0 ? static_cast<long>(n) : -1;
  }
  try {
    first_ = decode(0);
  } catch (const std::runtime_error& e) {
    EMONAV_CHECK(false, e.what());
  }
  EMONAV_CHECK(!first_.empty(), "'" << source << "' has no readable frame");
  info_.width = first_.cols;
  info_.height = first_.rows;
}

cv::Mat FrameSource::decode(long index) {
  cv::Mat frame;
  if (!files_.empty()) {
    if (index >= static_cast<long>(files_.size())) return frame;
    const std::string& file = files_[static_cast<std::size_t>(index)];
    frame = cv::imread(file, cv::IMREAD_COLOR);
    if (frame.empty()) {
      std::ostringstream os;
      os << "'" << info_.source << "' frame " << index << ": cannot decode image '" << file << "'";
      fail_read(os.str());
    }
    return frame;
  }
  if (!capture_.read(frame)) return cv::Mat();
  if (frame.type() == CV_8UC1) cv::cvtColor(frame, frame, cv::COLOR_GRAY2BGR);
  return frame;
}

bool FrameSource::read(cv::Mat& frame_bgr, long& index, double& time) {
  frame_bgr.release();
  if (ended_) return false;
  cv::Mat frame = next_ == 0 ? first_ : decode(next_);
  if (next_ == 0) first_.release();
  if (frame.empty()) {
    ended_ = true;
    return false;
  }
  if (frame.cols != info_.width || frame.rows != info_.height || frame.type() != CV_8UC3) {
    std::ostringstream os;
    os << "'" << info_.source << "' frame " << next_;
    if (!files_.empty()) os << " ('" << files_[static_cast<std::size_t>(next_)] << "')";
    os << " is " << frame.cols << "x" << frame.rows << ", the first frame is " << info_.width << "x"
       << info_.height;
    fail_read(os.str());
  }
  frame_bgr = frame;
  index = next_;
  time = static_cast<double>(next_) / info_.fps;
  ++next_;
  return true;
}

}  // namespace emonav
