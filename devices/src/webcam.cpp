#include "twinrig/devices/webcam.hpp"

#include <cmath>
#include <numbers>

#include "twinrig/devices/device_error.hpp"
#include "twinrig/perception/module_loader.hpp"
#include "video_input.hpp"

namespace twinrig::devices {

perception::CameraIntrinsics nominal_intrinsics(int width, int height, double hfov_deg) {
  const double f = 0.5 * width / std::tan(0.5 * hfov_deg * std::numbers::pi / 180.0);
  return {width, height, f, f, 0.5 * (width - 1), 0.5 * (height - 1), 0.0, 0.0};
}

namespace {

using OpenVideoInput = VideoInput* (*)(const WebcamConfig*, const std::string*, std::string*);

}  // namespace

std::unique_ptr<VideoInput> open_video_input(const WebcamConfig& config, const std::string& name) {
  OpenVideoInput open = nullptr;
  try {
    open = reinterpret_cast<OpenVideoInput>(perception::module_function("twinrig_video_input", "twinrig_open_video_input"));
  } catch (const std::runtime_error& e) {
    throw DeviceError(name + ": " + e.what());
  }
  std::string error;
  VideoInput* input = open(&config, &name, &error);
  if (!input) throw DeviceError(error);
  return std::unique_ptr<VideoInput>(input);
}

struct Webcam::Impl {
  WebcamConfig config;
  std::string name;
  std::unique_ptr<VideoInput> input;
  perception::CameraIntrinsics intrinsics;
  std::optional<perception::ColourImage> first;  // the frame read when opening

  std::optional<perception::ColourImage> read() { return input->read(); }
};

Webcam::Webcam(WebcamConfig config) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.config = std::move(config);
  if (!s.config.video_file.empty()) {
    s.name = "video " + s.config.video_file.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(s.config.video_file, ec)) throw DeviceError(s.name + ": no such file");
  } else {
    s.name = "webcam /dev/video" + std::to_string(s.config.device_index);
    std::error_code ec;
    if (!std::filesystem::exists("/dev/video" + std::to_string(s.config.device_index), ec))
      throw DeviceError(s.name + ": no such device (no V4L2 camera plugged in?)");
  }
  s.input = open_video_input(s.config, s.name);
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
