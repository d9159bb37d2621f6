// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Person detection in images (DESIGN.md "Perception"): one `Detector` interface returning boxes
/// with scores, and a registry by name of four detectors:
/// - "hog": OpenCV's HOG people detector (Dalal & Triggs 2005, the default SVM of
///   cv::HOGDescriptor), run on an upscaled image over a range of person heights; its 64×128
///   window is larger than the person in it, so each window is corrected to the body box.
/// - "mog2": background subtraction for a static camera (cv::BackgroundSubtractorMOG2, Zivkovic
///   2004), shadows removed, morphology, connected components filtered by size and shape.
/// - "fused": MOG2 first; HOG only in crops around the foreground blobs (and the last frame's
///   detections, so people who stand still are not lost when the background absorbs them);
///   HOG boxes with foreground support score high, those without lower, and foreground blobs
///   that HOG missed are proposed with a low score (for a tracker's low-score stage); each HOG
///   box's bottom is moved to where the person's foreground ends (the feet), when it does so
///   near the box's own bottom.
/// - "onnx": a user's YOLO-style ONNX model through cv::dnn (letterboxed input, YOLOv5 or
///   YOLOv8 output layouts, the person class only, NMS, boxes mapped back to the image).
/// Sizes are relative (fractions of the image height, person height ranges), so that another
/// camera works without retuning; docs/experiments/detection.md says which data chose each
/// default. Images are BGR CV_8UC3 or grayscale CV_8UC1 (ONNX: BGR only).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "emonav/detection_types.hpp"
#include "emonav/vec2.hpp"

namespace emonav {

/// Greedy non-maximum suppression: boxes by decreasing score (ties: input order), each kept
/// unless, with an already kept box, its IoU exceeds `iou_threshold` or their intersection
/// exceeds `containment` of the smaller box's area (a box nested in another; 1: never). Returns
/// the kept boxes in that order.
std::vector<Detection> non_maximum_suppression(std::vector<Detection> boxes, double iou_threshold,
                                               double containment = 1.0);

/// The HOG window → body box correction: the person fills the middle half of the 64×128 window's
/// width and its middle three quarters of its height (x + 0.25w, 0.5w, y + 0.125h, 0.75h).
Detection hog_window_to_body(const Detection& window);

/// The ground contact row of a person's box from a foreground mask (CV_8UC1, nonzero =
/// foreground, shadows already removed), the mask `scale` mask pixels per image pixel, (0, 1].
/// From the row at (1 − search) of the box's height the scan walks down the mask
/// while a row has foreground within the box's columns; the first row without is where the
/// person's foreground ends, returned in image pixels (the lower edge of the last foreground
/// row). None — keep the box's own bottom — when the start row has no foreground (the person is
/// not in the mask: standing still, or a false box) or the foreground runs on to (1 + search) of
/// the height or the image's bottom edge (another person below, or feet cut off). search in
/// (0, 1).
std::optional<double> foot_from_foreground(const cv::Mat& mask, const Detection& box, double search,
                                           double scale = 1.0);

/// "hog". Score = 1 / (1 + exp(−score_slope · margin)), margin the SVM's decision value
/// (foundWeights): 0.5 at the SVM's own boundary.
struct HogParams {
  /// Smallest person (body box height) searched for, as a fraction of the image height, (0, 1].
  /// It sets the upscale: the 128-px window holds a 96-px body at the first level.
  double min_person_height = 0.104;
  /// Largest person searched for, as a fraction of the image height, > min_person_height; sets
  /// the number of pyramid levels.
  double max_person_height = 0.45;
  /// Image scale factor before detection; 0: derived from min_person_height (96 / (min · H)).
  /// In (0, 8] or 0.
  double upscale = 0;
  double roi_x = 0;  ///< region of interest, left edge as a fraction of the width, [0, 1)
  double roi_y = 0;  ///< region of interest, top edge as a fraction of the height, [0, 1)
  double roi_w = 1;  ///< region of interest width as a fraction of the width, (0, 1 − roi_x]
  double roi_h = 1;  ///< region of interest height as a fraction of the height, (0, 1 − roi_y]
  double hit_threshold = 0;  ///< SVM margin a window needs to count, any finite value
  int win_stride = 8;        ///< window step in upscaled pixels, a multiple of 8 (the cell), ≥ 8
  int padding = 16;          ///< border added around the image [upscaled px], ≥ 0
  double scale_step = 1.05;  ///< pyramid scale ratio between levels, (1, 2]
  double nms_iou = 0.4;      ///< NMS IoU threshold on the body boxes, (0, 1]
  /// NMS also drops a box whose intersection with a better one exceeds this fraction of the
  /// smaller's area (HOG fires on a person at several scales, nested), (0, 1].
  double nms_containment = 0.5;
  /// Raw windows (the kept one included) overlapping a kept box by IoU > nms_iou that it needs:
  /// isolated single windows are mostly false positives (OpenCV's own grouping asks for 3), ≥ 1.
  int min_windows = 2;
  bool body_box = true;      ///< apply hog_window_to_body (false: raw windows)
  double score_slope = 2.0;  ///< slope of the margin → score logistic [1/margin], > 0
  void validate() const;
};

/// "mog2". Score = the fraction of the blob's bounding box that is foreground.
struct Mog2Params {
  int history = 500;          ///< frames the background model remembers, ≥ 1
  double var_threshold = 16;  ///< squared Mahalanobis distance to count as foreground, > 0
  double learning_rate = -1;  ///< background update rate in [0, 1], or −1: 1 / min(frame, history)
  double process_scale = 0.5;  ///< image scale for the subtraction (speed), (0, 1]
  double open_size = 0.005;    ///< opening kernel, a fraction of the image height, ≥ 0 (0: none)
  double close_size = 0.015;   ///< closing kernel (joins a body's parts), fraction of height, ≥ 0
  double min_height = 0.06;    ///< smallest blob height, a fraction of the image height, (0, 1]
  double max_height = 0.6;     ///< largest blob height, a fraction of the image height, ≥ min
  double min_aspect = 0.8;     ///< smallest height / width of a blob, > 0
  double max_aspect = 6.0;     ///< largest height / width of a blob, ≥ min_aspect
  double min_fill = 0.25;      ///< smallest foreground fraction of a blob's box, [0, 1]
  void validate() const;
};

/// "fused": how HOG and foreground combine. A HOG box is confirmed when foreground covers at
/// least support_min of it, or when it overlaps (IoU ≥ history_iou) a confirmed box of the last
/// frame (people standing still fade into the background). Scores: confirmed confirmed_min +
/// (1 − confirmed_min) · s, unconfirmed unconfirmed_max · s, a blob that no HOG box explains
/// proposal_max · fill (s the HOG score, fill the blob's foreground fraction). The first frame
/// after construction or reset() has no background model yet: full-frame HOG, plain HOG scores.
struct FusedParams {
  /// Margin around each foreground blob in which HOG runs, a fraction of the blob's height, ≥ 0.
  double roi_margin = 0.35;
  /// Also run HOG around the last frame's detections scoring ≥ this, in [0, 1]; > 1 disables.
  double keep_score = 0.3;
  /// Foreground fraction of a HOG body box that confirms it, [0, 1].
  double support_min = 0.1;
  /// IoU with a confirmed box of the last frame that confirms a HOG box, (0, 1]; > 1 disables.
  double history_iou = 0.5;
  /// Full-frame HOG every this many frames (catches people the background absorbed before they
  /// were seen; 14: 2 s at PETS09's 7 fps), ≥ 0; 0: only the first frame.
  int full_frame_period = 14;
  double confirmed_min = 0.6;    ///< lowest score of a confirmed HOG box, [0.5, 1]
  double unconfirmed_max = 0.5;  ///< highest score of an unconfirmed HOG box, [0, 1]
  double proposal_max = 0.35;    ///< highest score of a foreground-only proposal, [0, 1]
  /// A blob is explained by a HOG box covering at least this fraction of the smaller of the two,
  /// (0, 1].
  double explained_overlap = 0.4;
  /// A HOG box's bottom is moved to where the foreground ends within ± this fraction of its
  /// height (foot_from_foreground): the feet that the homography projects, rather than the
  /// window's fixed 7/8. 0.1: twice the tracker's box position std (1/20 of the height), HOG's
  /// own placement error; 0.25 (down from the shins) let gaps and neighbours move feet and cost
  /// identities (docs/experiments/tracking.md, "Feet from the foreground"). [0, 1), 0: HOG's boxes.
  double foot_search = 0.1;
  void validate() const;
};

/// "onnx": a YOLO-style detector. Output layouts: "yolov5" [1, N, 5 + C] (cx, cy, w, h,
/// objectness, C class scores; score = objectness · class score), "yolov8" [1, 4 + C, N]
/// (score = class score), "auto": [1, A, B] is yolov8 when A < B, else yolov5. Box coordinates
/// are in input pixels of the letterboxed image. Score = the model's score, clipped to [0, 1].
struct OnnxParams {
  std::string model;               ///< path of the .onnx file, required
  int input_width = 640;           ///< network input width [px], ≥ 1
  int input_height = 640;          ///< network input height [px], ≥ 1
  std::string layout = "auto";     ///< "auto", "yolov5" or "yolov8"
  int person_class = 0;            ///< index of "person" among the classes (COCO: 0), ≥ 0
  double score_threshold = 0.25;   ///< smallest score kept, [0, 1]
  double nms_iou = 0.45;           ///< NMS IoU threshold, (0, 1]
  bool swap_rb = true;             ///< feed RGB (BGR → RGB), as YOLO models are trained
  double pixel_scale = 1.0 / 255;  ///< input = pixel · pixel_scale, > 0
  void validate() const;
};

/// Parameters of every registry detector (each reads its own part; "fused" reads all three of
/// hog, mog2 and fused).
struct DetectorParams {
  HogParams hog;
  Mog2Params mog2;
  FusedParams fused;
  OnnxParams onnx;
};

class Detector {
 public:
  virtual ~Detector() = default;
  /// Persons in one image, BGR CV_8UC3 (or grayscale CV_8UC1; "onnx": CV_8UC3 only).
  virtual std::vector<Detection> detect(const cv::Mat& image_bgr) = 0;
  /// Forgets state carried between frames (background models, the last frame's detections).
  virtual void reset() {}
  virtual std::string name() const = 0;
};

/// Names known to make_detector(): {"fused", "hog", "mog2", "onnx"}.
std::vector<std::string> detector_names();
/// A new detector by name; validates the parameters it reads; throws invalid_argument listing
/// the known names for an unknown one ("onnx": also for a missing or unreadable model, naming it).
std::unique_ptr<Detector> make_detector(const std::string& name, const DetectorParams& params = {});

}  // namespace emonav
