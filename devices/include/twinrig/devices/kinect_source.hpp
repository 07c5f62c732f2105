#pragma once
// The Kinect v1 through libfreenect, as an RgbdSource: 640 x 480 RGB and 640 x 480 raw 11-bit depth codes
// (DepthFormat::kRaw11, kRawNoReading = 2047 where the device has no depth), the format the simulated
// Kinect delivers and perception::raw_code_to_metres (eq. 14) reads. The same backend plays a fakenect dump
// (fakenect.hpp) through libfreenect's own fakenect library in place of the device.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>

#include <Eigen/Core>

#include "twinrig/perception/rgbd_source.hpp"

namespace twinrig::devices {

/// Where the Kinect's frames come from and how long to wait for them.
struct KinectConfig {
  int device_index = 0;         ///< libfreenect's device number (0 = the first Kinect on USB)
  /// No colour + depth pair within this (s): the constructor throws (device not streaming); next()
  /// returns nothing. Keeps an unplugged or stalled device from hanging the caller.
  double timeout_s = 3.0;
  /// Non-empty: play this fakenect dump (INDEX.txt, r-/d-/a- files) instead of a device, through
  /// `fakenect_library` (the process's FAKENECT_PATH is set to it).
  std::filesystem::path fakenect_dump;
  /// libfreenect's fakenect replacement library (Debian: libfreenect-dev / libfreenect0.5).
  std::filesystem::path fakenect_library = "/usr/lib/x86_64-linux-gnu/fakenect/libfreenect.so";
  /// Intrinsics reported for the frames (default: the TUM benchmark's Kinect v1).
  perception::CameraIntrinsics intrinsics = perception::kinect_v1_intrinsics();
  double rate_hz = 30.0;        ///< nominal frame rate; frame index = round(device time * rate)
};

/// The Kinect's accelerometer and tilt motor as libfreenect reports them.
struct KinectTilt {
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();  ///< device axes, m/s^2
  double tilt_deg = 0.0;                                 ///< motor angle from the horizon
};

/// A Kinect v1 (or a fakenect dump) as an RgbdSource. Frames pair one colour and one depth image whose
/// device timestamps lie within half a frame; timestamp = the depth image's device time in seconds
/// (60 MHz clock, unwrapped past 2^32 ticks). The depth codes are delivered as libfreenect's
/// FREENECT_DEPTH_11BIT stream gives them, on the depth camera's pixel grid (see docs/devices.md).
/// Frames are read on the caller's thread inside next(); one fakenect playback per process at a time.
class KinectSource : public perception::RgbdSource {
 public:
  /// Opens the device (or the dump), starts both streams and waits for the first frame.
  /// @throws DeviceError naming the device or dump: no Kinect on USB, cannot open it, no frame within
  /// the timeout, a malformed dump, no libfreenect at run time, or a build without libfreenect.
  explicit KinectSource(KinectConfig config = {});
  ~KinectSource() override;
  KinectSource(const KinectSource&) = delete;
  KinectSource& operator=(const KinectSource&) = delete;

  /// The next colour + depth pair; nothing at the end of a dump or when none arrives within the timeout.
  std::optional<perception::RgbdFrame> next() override;
  perception::CameraIntrinsics intrinsics() const override;
  /// The latest accelerometer / tilt reading (a dump's a-*.dump files), if any was seen.
  std::optional<KinectTilt> tilt() const;
  /// Frames delivered so far.
  std::int64_t frames_delivered() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace twinrig::devices
