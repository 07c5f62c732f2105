#pragma once
#include <optional>

#include "twinrig/perception/camera_intrinsics.hpp"
#include "twinrig/perception/image.hpp"

namespace twinrig::perception {

/// A colour camera as perception sees it (the card rig's gesture webcam): a live device, the simulated
/// webcam or a video file. Perception code takes a ColourCamera and never knows which one it has.
class ColourCamera {
 public:
  virtual ~ColourCamera() = default;
  /// The newest frame (8-bit RGB), or nothing when the camera has none (unplugged, end of a video).
  virtual std::optional<ColourImage> capture() = 0;
  virtual CameraIntrinsics intrinsics() const = 0;
};

}  // namespace twinrig::perception
