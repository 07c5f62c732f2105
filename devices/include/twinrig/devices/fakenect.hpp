#pragma once
// libfreenect's fakenect dump layout (libfreenect 0.5, fakenect/README and fakenect.c), what
// `fakenect-record DIR` writes and libfreenect's fakenect library plays back in place of a Kinect:
//   INDEX.txt                        one file name per line, in playback order
//   r-<time>-<timestamp>.ppm         "P6 640 480 255\n" then 640 x 480 x 3 bytes RGB
//   d-<time>-<timestamp>.pgm         "P5 640 480 65535\n" then 640 x 480 uint16 11-bit codes, little-endian
//                                    (the device buffer as libfreenect delivers it, not PGM's big-endian)
//   a-<time>-<timestamp>.dump        a freenect_raw_tilt_state (12 bytes: int16 accelerometer x, y, z in
//                                    counts, 819 per g; int8 tilt angle in half degrees; pad; int32 status)
// <time> is the host clock in seconds ("%f", 6 decimals); fakenect sleeps by its differences to replay
// the recording's pace. <timestamp> is the device clock ("%u", 60 MHz ticks, wrapping at 2^32), which
// fakenect hands to the frame callbacks.
#include <cstdint>
#include <filesystem>
#include <memory>

#include <Eigen/Core>

#include "twinrig/perception/rgbd_frame.hpp"

namespace twinrig::devices {

/// The Kinect v1's frame clock: timestamps count 60 MHz ticks in 32 bits.
inline constexpr double kKinectClockHz = 60e6;
/// Accelerometer counts per g of the Kinect v1 (libfreenect's FREENECT_COUNTS_PER_G).
inline constexpr double kKinectCountsPerG = 819.0;
/// Standard gravity (m/s^2), as libfreenect converts counts to m/s^2.
inline constexpr double kStandardGravity = 9.80665;
/// The only frame size fakenect plays back (FREENECT_RESOLUTION_MEDIUM).
inline constexpr int kFakenectWidth = 640, kFakenectHeight = 480;

/// The 32-bit device timestamp of a time in seconds on the device clock (modulo 2^32 ticks).
std::uint32_t kinect_ticks(double t_s);

/// Writes frames in the fakenect layout under `folder` (created). Frames must be 640 x 480 with raw
/// 11-bit depth (DepthFormat::kRaw11), as a Kinect delivers them; each frame's colour and depth share its
/// timestamp, which is both the <time> and (as 60 MHz ticks) the device <timestamp>. Every file is written
/// atomically; INDEX.txt is rewritten every 30 frames and on close(), naming only complete files.
class FakenectRecorder {
 public:
  /// @throws std::runtime_error when the folder cannot be created.
  explicit FakenectRecorder(std::filesystem::path folder);
  ~FakenectRecorder();
  FakenectRecorder(const FakenectRecorder&) = delete;
  FakenectRecorder& operator=(const FakenectRecorder&) = delete;

  /// Appends the frame's colour then its depth. @throws std::runtime_error on a frame that is not
  /// 640 x 480 RGB + raw 11-bit depth (naming what it has), or on a write failure.
  void write(const perception::RgbdFrame& frame);
  /// Appends an accelerometer reading at `t_s` (device clock, s): `accel_mps2` in the device's axes
  /// (m/s^2, quantised to counts), the tilt motor's angle in degrees (quantised to half degrees).
  void write_accelerometer(double t_s, const Eigen::Vector3d& accel_mps2, double tilt_deg = 0.0);
  /// Writes INDEX.txt. Called by the destructor if needed.
  void close();
  int frames_written() const;
  const std::filesystem::path& folder() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace twinrig::devices
