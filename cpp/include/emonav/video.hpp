// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Frames from a video file (cv::VideoCapture), a folder of images read in name order (.bmp,
/// .jpeg, .jpg, .png, .ppm, .tif, .tiff, .webp; other files are ignored), or a camera given by
/// its index as a digit string ("0"). Frames are BGR CV_8UC3, all of the first frame's size;
/// frame i has time i / fps.

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include <string>
#include <vector>

namespace emonav {

struct VideoInfo {
  int width = 0;       ///< frame width [px]
  int height = 0;      ///< frame height [px]
  double fps = 0;      ///< frames per second, > 0
  long frames = -1;    ///< number of frames (folder: exact; video: the container's; −1 unknown)
  std::string source;  ///< the source as given
};

class FrameSource {
 public:
  /// Opens `source`; `fps` > 0 overrides the container's rate, 0 takes it (a folder has none:
  /// it needs fps > 0). Throws invalid_argument naming the path for a missing path, an empty
  /// folder, a file that is not a readable video, an unknown rate, or a first frame that cannot
  /// be read (its size is the stream's).
  explicit FrameSource(const std::string& source, double fps = 0);

  /// The next frame: false at the end (frame_bgr left empty). `index` counts from 0, `time` =
  /// index / fps [s]. Throws std::runtime_error naming the source, the file and the frame index
  /// for an unreadable or corrupt image in a folder and for a frame whose size differs from the
  /// first one. A video whose decoder stops early (a truncated file) ends there: OpenCV's
  /// VideoCapture does not tell a damaged stream from its end.
  bool read(cv::Mat& frame_bgr, long& index, double& time);

  const VideoInfo& info() const { return info_; }

 private:
  cv::Mat decode(long index);  // frame `index` of the folder, or the capture's next frame

  VideoInfo info_;
  std::vector<std::string> files_;  // a folder's images, sorted by name
  cv::VideoCapture capture_;
  cv::Mat first_;  // read by the constructor, returned by the first read()
  long next_ = 0;
  bool ended_ = false;
};

}  // namespace emonav
