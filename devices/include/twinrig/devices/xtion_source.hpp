#pragma once
// The ASUS Xtion (Pro Live) through OpenNI2, as an RgbdSource: 640 x 480 RGB and metric depth registered
// to colour by the device (DepthFormat::kMetres, from OpenNI2's 1 mm depth; 0 = no reading).
#include <memory>
#include <optional>
#include <string>

#include "twinrig/perception/rgbd_source.hpp"

namespace twinrig::devices {

/// Which Xtion and how long to wait for its frames.
struct XtionConfig {
  /// OpenNI2 device URI (a USB path, or an .oni recording); empty: the first device found.
  std::string uri;
  double timeout_s = 3.0;  ///< no frame within this: the constructor throws; next() returns nothing
  /// Intrinsics reported for the frames (default: the parallel-manipulator paper's Table 1 calibration).
  perception::CameraIntrinsics intrinsics = perception::xtion_table1_intrinsics();
  double rate_hz = 30.0;   ///< frame index = round(device time * rate)
};

/// An Xtion as an RgbdSource: device registration depth-to-colour and frame sync on; timestamp = the
/// depth frame's device time (OpenNI2's microseconds, in s).
class XtionSource : public perception::RgbdSource {
 public:
  /// @throws DeviceError naming the device: OpenNI2 cannot start, no device, no 640 x 480 modes, no frame
  /// within the timeout, or a build without OpenNI2.
  explicit XtionSource(XtionConfig config = {});
  ~XtionSource() override;
  XtionSource(const XtionSource&) = delete;
  XtionSource& operator=(const XtionSource&) = delete;

  std::optional<perception::RgbdFrame> next() override;
  perception::CameraIntrinsics intrinsics() const override;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace twinrig::devices
