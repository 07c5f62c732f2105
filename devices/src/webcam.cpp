#include "twinrig/devices/webcam.hpp"

#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "twinrig/devices/device_error.hpp"

namespace twinrig::devices {

perception::CameraIntrinsics nominal_intrinsics(int width, int height, double hfov_deg) {
  const double f = 0.5 * width / std::tan(0.5 * hfov_deg * std::numbers::pi / 180.0);
  return {width, height, f, f, 0.5 * (width - 1), 0.5 * (height - 1), 0.0, 0.0};
}

struct Webcam::Impl {
  WebcamConfig config;
  std::string name;
  cv::VideoCapture capture;
  perception::CameraIntrinsics intrinsics;
  std::optional<perception::ColourImage> first;  // the frame read when opening

  // One frame as 8-bit RGB, or nothing.
  std::optional<perception::ColourImage> read() {
    cv::Mat bgr;
    if (!capture.read(bgr) || bgr.empty()) return std::nullopt;
    if (bgr.type() != CV_8UC3) {
      cv::Mat converted;
      if (bgr.channels() == 1) cv::cvtColor(bgr, converted, cv::COLOR_GRAY2BGR);
      else if (bgr.channels() == 4) cv::cvtColor(bgr, converted, cv::COLOR_BGRA2BGR);
      else return std::nullopt;
      bgr = converted;
    }
    perception::ColourImage out(bgr.cols, bgr.rows, 3);
    cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, out.data.data());
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    return out;
  }
};

Webcam::Webcam(WebcamConfig config) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.config = std::move(config);
  const int timeout_ms = static_cast<int>(std::lround(s.config.timeout_s * 1000));
  if (!s.config.video_file.empty()) {
    s.name = "video " + s.config.video_file.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(s.config.video_file, ec)) throw DeviceError(s.name + ": no such file");
    s.capture.open(s.config.video_file.string(), cv::CAP_ANY);
    if (!s.capture.isOpened()) throw DeviceError(s.name + ": OpenCV cannot read it as a video");
  } else {
    s.name = "webcam /dev/video" + std::to_string(s.config.device_index);
    std::error_code ec;
    if (!std::filesystem::exists("/dev/video" + std::to_string(s.config.device_index), ec))
      throw DeviceError(s.name + ": no such device (no V4L2 camera plugged in?)");
    s.capture.open(s.config.device_index, cv::CAP_V4L2,
                   {cv::CAP_PROP_OPEN_TIMEOUT_MSEC, timeout_ms, cv::CAP_PROP_READ_TIMEOUT_MSEC, timeout_ms});
    if (!s.capture.isOpened()) throw DeviceError(s.name + ": cannot open it (in use, or not a capture device)");
    s.capture.set(cv::CAP_PROP_FRAME_WIDTH, s.config.width);
    s.capture.set(cv::CAP_PROP_FRAME_HEIGHT, s.config.height);
  }
  s.first = s.read();
  if (!s.first) throw DeviceError(s.name + ": no frame (empty video, or the device delivers nothing)");
  s.intrinsics = s.config.intrinsics ? *s.config.intrinsics : nominal_intrinsics(s.first->width, s.first->height);
  if (s.intrinsics.width != s.first->width || s.intrinsics.height != s.first->height)
    throw DeviceError(s.name + ": frames are " + std::to_string(s.first->width) + " x " + std::to_string(s.first->height) +
                      ", the intrinsics say " + std::to_string(s.intrinsics.width) + " x " + std::to_string(s.intrinsics.height));
}

Webcam::~Webcam() = default;

std::optional<perception::ColourImage> Webcam::capture() {
  if (impl_->first) {
    std::optional<perception::ColourImage> f = std::move(impl_->first);
    impl_->first.reset();
    return f;
  }
  return impl_->read();
}

perception::CameraIntrinsics Webcam::intrinsics() const { return impl_->intrinsics; }
const std::string& Webcam::name() const { return impl_->name; }

}  // namespace twinrig::devices
