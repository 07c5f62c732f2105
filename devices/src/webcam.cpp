#include "twinrig/devices/webcam.hpp"

#include <dlfcn.h>

#include <cmath>
#include <cstdlib>
#include <mutex>
#include <numbers>
#include <vector>

#include "twinrig/devices/device_error.hpp"
#include "video_input.hpp"

namespace twinrig::devices {

perception::CameraIntrinsics nominal_intrinsics(int width, int height, double hfov_deg) {
  const double f = 0.5 * width / std::tan(0.5 * hfov_deg * std::numbers::pi / 180.0);
  return {width, height, f, f, 0.5 * (width - 1), 0.5 * (height - 1), 0.0, 0.0};
}

namespace {

using OpenVideoInput = VideoInput* (*)(const WebcamConfig*, const std::string*, std::string*);

// The video-input module: $TWINRIG_MODULE_DIR, then the build tree, then the install tree.
OpenVideoInput video_input_module() {
  static std::once_flag once;
  static OpenVideoInput entry = nullptr;
  static std::string failure;
  std::call_once(once, [] {
    std::vector<std::string> tried;
    if (const char* dir = std::getenv("TWINRIG_MODULE_DIR"); dir && *dir) tried.push_back(std::string(dir) + "/libtwinrig_video_input.so");
    tried.push_back(TWINRIG_BUILD_MODULE_DIR "/libtwinrig_video_input.so");
    tried.push_back(TWINRIG_INSTALL_MODULE_DIR "/libtwinrig_video_input.so");
    for (const std::string& path : tried) {
      std::error_code ec;
      if (!std::filesystem::exists(path, ec)) continue;
      void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!h) {
        failure = path + ": " + dlerror();
        return;
      }
      entry = reinterpret_cast<OpenVideoInput>(dlsym(h, "twinrig_open_video_input"));
      if (!entry) failure = path + ": no twinrig_open_video_input";
      return;
    }
    failure = "the video-input module is not installed (tried";
    for (const std::string& path : tried) failure += " " + path;
    failure += ")";
  });
  if (!entry) throw DeviceError(failure);
  return entry;
}

}  // namespace

std::unique_ptr<VideoInput> open_video_input(const WebcamConfig& config, const std::string& name) {
  std::string error;
  VideoInput* input = video_input_module()(&config, &name, &error);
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
