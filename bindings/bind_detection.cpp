// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/typing.h>

#include <memory>

#include "arrays.hpp"
#include "emonav/detection.hpp"
#include "emonav/video.hpp"
#include "perception_arrays.hpp"

namespace emonav::bindings {

namespace {

void bind_detector_params(py::module_& m) {
  py::class_<HogParams>(m, "HogParams", "HOG people detector parameters (see detection.hpp).")
      .def(py::init<>())
      .def_readwrite("min_person_height", &HogParams::min_person_height)
      .def_readwrite("max_person_height", &HogParams::max_person_height)
      .def_readwrite("upscale", &HogParams::upscale)
      .def_readwrite("roi_x", &HogParams::roi_x)
      .def_readwrite("roi_y", &HogParams::roi_y)
      .def_readwrite("roi_w", &HogParams::roi_w)
      .def_readwrite("roi_h", &HogParams::roi_h)
      .def_readwrite("hit_threshold", &HogParams::hit_threshold)
      .def_readwrite("win_stride", &HogParams::win_stride)
      .def_readwrite("padding", &HogParams::padding)
      .def_readwrite("scale_step", &HogParams::scale_step)
      .def_readwrite("nms_iou", &HogParams::nms_iou)
      .def_readwrite("nms_containment", &HogParams::nms_containment)
      .def_readwrite("min_windows", &HogParams::min_windows)
      .def_readwrite("body_box", &HogParams::body_box)
      .def_readwrite("score_slope", &HogParams::score_slope)
      .def("validate", &HogParams::validate);

  py::class_<Mog2Params>(m, "Mog2Params", "MOG2 foreground detector parameters (detection.hpp).")
      .def(py::init<>())
      .def_readwrite("history", &Mog2Params::history)
      .def_readwrite("var_threshold", &Mog2Params::var_threshold)
      .def_readwrite("learning_rate", &Mog2Params::learning_rate)
      .def_readwrite("process_scale", &Mog2Params::process_scale)
      .def_readwrite("open_size", &Mog2Params::open_size)
      .def_readwrite("close_size", &Mog2Params::close_size)
      .def_readwrite("min_height", &Mog2Params::min_height)
      .def_readwrite("max_height", &Mog2Params::max_height)
      .def_readwrite("min_aspect", &Mog2Params::min_aspect)
      .def_readwrite("max_aspect", &Mog2Params::max_aspect)
      .def_readwrite("min_fill", &Mog2Params::min_fill)
      .def("validate", &Mog2Params::validate);

  py::class_<FusedParams>(m, "FusedParams", "How the fused detector combines HOG and MOG2.")
      .def(py::init<>())
      .def_readwrite("roi_margin", &FusedParams::roi_margin)
      .def_readwrite("keep_score", &FusedParams::keep_score)
      .def_readwrite("support_min", &FusedParams::support_min)
      .def_readwrite("history_iou", &FusedParams::history_iou)
      .def_readwrite("full_frame_period", &FusedParams::full_frame_period)
      .def_readwrite("confirmed_min", &FusedParams::confirmed_min)
      .def_readwrite("unconfirmed_max", &FusedParams::unconfirmed_max)
      .def_readwrite("proposal_max", &FusedParams::proposal_max)
      .def_readwrite("explained_overlap", &FusedParams::explained_overlap)
      .def_readwrite("foot_search", &FusedParams::foot_search)
      .def("validate", &FusedParams::validate);

  py::class_<OnnxParams>(m, "OnnxParams", "YOLO-style ONNX detector parameters (detection.hpp).")
      .def(py::init<>())
      .def_readwrite("model", &OnnxParams::model)
      .def_readwrite("input_width", &OnnxParams::input_width)
      .def_readwrite("input_height", &OnnxParams::input_height)
      .def_readwrite("layout", &OnnxParams::layout)
      .def_readwrite("person_class", &OnnxParams::person_class)
      .def_readwrite("score_threshold", &OnnxParams::score_threshold)
      .def_readwrite("nms_iou", &OnnxParams::nms_iou)
      .def_readwrite("swap_rb", &OnnxParams::swap_rb)
      .def_readwrite("pixel_scale", &OnnxParams::pixel_scale)
      .def("validate", &OnnxParams::validate);

  py::class_<DetectorParams>(m, "DetectorParams", "Parameters of every registry detector.")
      .def(py::init<>())
      .def_readwrite("hog", &DetectorParams::hog)
      .def_readwrite("mog2", &DetectorParams::mog2)
      .def_readwrite("fused", &DetectorParams::fused)
      .def_readwrite("onnx", &DetectorParams::onnx)
      .def("validate", [](const DetectorParams& p) {
        p.hog.validate();
        p.mog2.validate();
        p.fused.validate();
      });
}

void bind_detector(py::module_& m) {
  py::class_<Detector>(m, "Detector", "A person detector from make_detector (detection.hpp).")
      .def(
          "detect",
          [](Detector& d, const py::array& image) {
            const cv::Mat view = image_view(image);
            std::vector<Detection> dets;
            {
              py::gil_scoped_release release;
              dets = d.detect(view);
            }
            return detections_array(dets);
          },
          py::arg("image"),
          "Persons in an (H, W, 3) BGR or (H, W) uint8 image:\n"
          "(N, 5) float64 [x, y, w, h, score], pixels, by decreasing score.")
      .def("reset", &Detector::reset)
      .def_property_readonly("name", &Detector::name);

  m.def("make_detector", &make_detector, py::arg("name"), py::arg("params") = DetectorParams{},
        "A new detector by name (detector_names()).");
  m.def("detector_names", &detector_names);
  m.def(
      "set_opencv_threads",
      [](int threads) {
        EMONAV_CHECK(threads >= 1, "threads must be >= 1, got " << threads);
        cv::setNumThreads(threads);
      },
      py::arg("threads"), "Threads OpenCV may use (cv::setNumThreads); 1 for one-core timings.");
  m.def("opencv_threads", &cv::getNumThreads, "Threads OpenCV uses (cv::getNumThreads).");
  m.def(
      "hog_window_to_body",
      [](const DoubleArray& boxes) {
        EMONAV_CHECK(boxes.ndim() == 2 && boxes.shape(1) == 5,
                     "boxes must have shape (N, 5), got " << shape_of(boxes));
        auto r = boxes.unchecked<2>();
        std::vector<Detection> out;
        for (py::ssize_t i = 0; i < boxes.shape(0); ++i)
          out.push_back(hog_window_to_body({r(i, 0), r(i, 1), r(i, 2), r(i, 3), r(i, 4)}));
        return detections_array(out);
      },
      py::arg("boxes"), "HOG windows (N, 5) [x, y, w, h, score] → body boxes (N, 5).");
}

void bind_video(py::module_& m) {
  py::class_<VideoInfo>(m, "VideoInfo", "A frame source's size, rate and length (video.hpp).")
      .def_readonly("width", &VideoInfo::width)
      .def_readonly("height", &VideoInfo::height)
      .def_readonly("fps", &VideoInfo::fps)
      .def_readonly("frames", &VideoInfo::frames)
      .def_readonly("source", &VideoInfo::source);

  py::class_<FrameSource>(m, "FrameSource",
                          "Frames of a video file, an image folder or a camera (video.hpp).")
      .def(py::init<const std::string&, double>(), py::arg("source"), py::arg("fps") = 0.0)
      .def(
          "read",
          [](FrameSource& s)
              -> py::typing::Optional<py::typing::Tuple<py::int_, py::float_, ImageArray>> {
            cv::Mat frame;
            long index = 0;
            double time = 0;
            bool ok = false;
            {
              py::gil_scoped_release release;
              ok = s.read(frame, index, time);
            }
            if (!ok) return py::none();
            return py::make_tuple(index, time, frame_array(std::move(frame)));
          },
          "The next frame as (index, time [s], (H, W, 3) uint8 BGR image), or None at the end.")
      .def_property_readonly("info", &FrameSource::info, py::return_value_policy::copy);
}

}  // namespace

void bind_detection(py::module_& m) {
  bind_detector_params(m);
  bind_detector(m);
  bind_video(m);
}

}  // namespace emonav::bindings
