#pragma once
// The card rig's gesture webcam through OpenCV's VideoCapture: a V4L2 device by number (/dev/videoN) or a
// video file, as a perception::ColourCamera delivering 8-bit RGB.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "twinrig/perception/colour_camera.hpp"

namespace twinrig::devices {

/// Which webcam and how to read it.
struct WebcamConfig {
  int device_index = 0;          ///< /dev/video<N>, used when `video_file` is empty
  std::filesystem::path video_file;  ///< non-empty: read this video instead of a device
  int width = 640, height = 480;  ///< requested frame size of a device (a file keeps its own)
  double timeout_s = 3.0;        ///< a device that delivers no frame within this fails to open
  /// Intrinsics of the stream; empty: a nominal pinhole for the frame size, principal point at the
  /// centre and a 60 degree horizontal field of view (calibrate for anything metric).
  std::optional<perception::CameraIntrinsics> intrinsics;
};

/// A webcam or video file as a ColourCamera. capture() returns the next frame, nothing at the end of a
/// video or when a device stops delivering.
class Webcam : public perception::ColourCamera {
 public:
  /// @throws DeviceError naming the device or file: cannot open it, or no first frame.
  explicit Webcam(WebcamConfig config = {});
  ~Webcam() override;
  Webcam(const Webcam&) = delete;
  Webcam& operator=(const Webcam&) = delete;

  std::optional<perception::ColourImage> capture() override;
  perception::CameraIntrinsics intrinsics() const override;
  /// "webcam /dev/video0" or "video <file>".
  const std::string& name() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// A nominal pinhole for a `width` x `height` image with horizontal field of view `hfov_deg`.
perception::CameraIntrinsics nominal_intrinsics(int width, int height, double hfov_deg = 60.0);

}  // namespace twinrig::devices
