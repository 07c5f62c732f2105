#pragma once
// The part of the webcam that needs OpenCV's video I/O (V4L2 devices, FFmpeg and GStreamer files). It is
// built as a module of its own (twinrig_video_input.so) and opened on the first webcam: OpenCV's videoio
// loads some 240 libraries, which no command that never opens a webcam should pay for.
#include <memory>
#include <optional>
#include <string>

#include "twinrig/devices/webcam.hpp"

namespace twinrig::devices {

class VideoInput {
 public:
  virtual ~VideoInput() = default;
  /// The next frame as 8-bit RGB; nothing at the end of a video or when a device stops delivering.
  virtual std::optional<perception::ColourImage> read() = 0;
};

/// Opens the device or file of `config`. @throws DeviceError naming `name`; also when the module
/// cannot be loaded (with the paths tried).
std::unique_ptr<VideoInput> open_video_input(const WebcamConfig& config, const std::string& name);

}  // namespace twinrig::devices

// The module's entry point: a new VideoInput, or nullptr with `error` set (exceptions do not cross it).
extern "C" twinrig::devices::VideoInput* twinrig_open_video_input(const twinrig::devices::WebcamConfig* config,
                                                                 const std::string* name, std::string* error);
