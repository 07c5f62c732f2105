// The device backends without hardware: the fakenect layout and its round trip through libfreenect's own
// fakenect library into the Kinect backend, the webcam on a video file, and every "device absent" error.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <opencv2/videoio.hpp>
#include <unistd.h>

#include <cmath>

#include "twinrig/devices/device_error.hpp"
#include "twinrig/devices/fakenect.hpp"
#include "twinrig/devices/kinect_source.hpp"
#include "twinrig/devices/webcam.hpp"
#include "twinrig/devices/xtion_source.hpp"
#include "twinrig/perception/raw_depth.hpp"

namespace fs = std::filesystem;
using namespace twinrig;
using devices::DeviceError;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("twinrig_devices_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::vector<char> read_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::vector<std::string> read_lines(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(f, l);) out.push_back(l);
  return out;
}

// A deterministic Kinect-like frame: a colour gradient and 11-bit codes (no-reading holes included).
perception::RgbdFrame kinect_frame(int k, double t) {
  perception::RgbdFrame f;
  f.index = k;
  f.timestamp = t;
  f.intrinsics = perception::kinect_v1_intrinsics();
  f.colour = perception::ColourImage(640, 480, 3);
  f.depth_format = perception::DepthFormat::kRaw11;
  f.depth_raw = perception::RawDepthImage(640, 480, 1);
  std::uint32_t x = 0x9e3779b9u * static_cast<std::uint32_t>(k + 1);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      x ^= x << 13, x ^= x >> 17, x ^= x << 5;
      f.colour.at(u, v, 0) = static_cast<std::uint8_t>(u + k);
      f.colour.at(u, v, 1) = static_cast<std::uint8_t>(v * 3);
      f.colour.at(u, v, 2) = static_cast<std::uint8_t>(x & 0xff);
      f.depth_raw.at(u, v) = (x >> 8) % 97 == 0 ? perception::kRawNoReading : static_cast<std::uint16_t>(400 + (x >> 8) % 700);
    }
  return f;
}

bool fakenect_library_present() { return fs::exists(devices::KinectConfig{}.fakenect_library); }

}  // namespace

TEST(Fakenect, TicksAreTheSixtyMegahertzClockModulo32Bits) {
  EXPECT_EQ(devices::kinect_ticks(0.0), 0u);
  EXPECT_EQ(devices::kinect_ticks(1.0), 60000000u);
  EXPECT_EQ(devices::kinect_ticks(1.0 / 30.0), 2000000u);
  // 2^32 ticks = 71.58 s: the counter wraps.
  EXPECT_EQ(devices::kinect_ticks(4294967296.0 / 60e6 + 1.0), 60000000u);
}

TEST(Fakenect, WritesLibfreenectsDumpLayout) {
  const fs::path dir = fresh_dir("layout");
  {
    devices::FakenectRecorder rec(dir / "dump");
    rec.write(kinect_frame(0, 0.5));
    rec.write_accelerometer(0.5, {0.0, -devices::kStandardGravity, 0.0}, 5.0);
    rec.write(kinect_frame(1, 0.5 + 1.0 / 30.0));
    rec.close();
    EXPECT_EQ(rec.frames_written(), 2);
  }
  const auto index = read_lines(dir / "dump" / "INDEX.txt");
  ASSERT_EQ(index.size(), 5u);
  EXPECT_EQ(index[0], "r-0.500000-30000000.ppm");
  EXPECT_EQ(index[1], "d-0.500000-30000000.pgm");
  EXPECT_EQ(index[2], "a-0.500000-30000000.dump");
  EXPECT_EQ(index[3], "r-0.533333-32000000.ppm");
  for (const auto& name : index) EXPECT_TRUE(fs::exists(dir / "dump" / name)) << name;

  const auto frame = kinect_frame(0, 0.5);
  const auto rgb = read_bytes(dir / "dump" / index[0]);
  const std::string rgb_header = "P6 640 480 255\n";
  ASSERT_EQ(rgb.size(), rgb_header.size() + 640u * 480 * 3);
  EXPECT_EQ(std::string(rgb.begin(), rgb.begin() + rgb_header.size()), rgb_header);
  EXPECT_EQ(static_cast<std::uint8_t>(rgb[rgb_header.size() + 2]), frame.colour.data[2]);

  // Depth: the device's uint16 buffer, little-endian (what fakenect memcpy's into the callback's buffer).
  const auto depth = read_bytes(dir / "dump" / index[1]);
  const std::string depth_header = "P5 640 480 65535\n";
  ASSERT_EQ(depth.size(), depth_header.size() + 640u * 480 * 2);
  EXPECT_EQ(std::string(depth.begin(), depth.begin() + depth_header.size()), depth_header);
  const std::size_t at = depth_header.size() + 2 * 1000;
  EXPECT_EQ(static_cast<std::uint8_t>(depth[at]) | static_cast<std::uint8_t>(depth[at + 1]) << 8, frame.depth_raw.data[1000]);

  // freenect_raw_tilt_state: int16 x, y, z counts (819 per g), int8 tilt in half degrees, pad, int32 status.
  const auto accel = read_bytes(dir / "dump" / index[2]);
  ASSERT_EQ(accel.size(), 12u);
  EXPECT_EQ(static_cast<std::int16_t>(static_cast<std::uint8_t>(accel[2]) | static_cast<std::uint8_t>(accel[3]) << 8), -819);
  EXPECT_EQ(static_cast<std::int8_t>(accel[6]), 10);
  fs::remove_all(dir);
}

TEST(Fakenect, RefusesFramesTheLayoutCannotHold) {
  const fs::path dir = fresh_dir("refuse");
  devices::FakenectRecorder rec(dir);
  auto metric = kinect_frame(0, 0.0);
  metric.depth_format = perception::DepthFormat::kMetres;
  EXPECT_THROW(rec.write(metric), std::runtime_error);
  auto small = kinect_frame(0, 0.0);
  small.colour = perception::ColourImage(320, 240, 3);
  try {
    rec.write(small);
    FAIL() << "a 320 x 240 frame was written";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("320 x 240"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// The Kinect backend end to end without hardware: frames written in the fakenect layout, played back by
// libfreenect's own fakenect library, come out of KinectSource byte-identical.
TEST(Fakenect, RoundTripThroughLibfreenectsFakenectIsByteIdentical) {
  if (!devices::have_libfreenect()) GTEST_SKIP() << "built without libfreenect";
  if (!fakenect_library_present()) GTEST_SKIP() << "no fakenect library (libfreenect0.5)";
  const fs::path dir = fresh_dir("roundtrip");
  std::vector<perception::RgbdFrame> written;
  {
    devices::FakenectRecorder rec(dir);
    for (int k = 0; k < 6; ++k) {
      written.push_back(kinect_frame(k + 3, (k + 3) / 30.0));
      rec.write(written.back());
      if (k == 2) rec.write_accelerometer(written.back().timestamp, {0.5, -9.7, 1.0}, -3.5);
    }
  }
  devices::KinectConfig config;
  config.fakenect_dump = dir;
  devices::KinectSource kinect(config);
  EXPECT_EQ(kinect.intrinsics(), perception::kinect_v1_intrinsics());
  std::vector<perception::RgbdFrame> read;
  while (auto f = kinect.next()) read.push_back(std::move(*f));
  ASSERT_EQ(read.size(), written.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    SCOPED_TRACE("frame " + std::to_string(i));
    EXPECT_EQ(read[i].depth_format, perception::DepthFormat::kRaw11);
    EXPECT_TRUE(read[i].colour == written[i].colour);
    EXPECT_TRUE(read[i].depth_raw == written[i].depth_raw);
    EXPECT_NEAR(read[i].timestamp, written[i].timestamp, 1e-7);
    EXPECT_EQ(read[i].index, written[i].index);
  }
  const auto tilt = kinect.tilt();
  ASSERT_TRUE(tilt.has_value());
  // Counts quantise to 1/819 g.
  EXPECT_NEAR(tilt->accel_mps2.x(), 0.5, 0.01);
  EXPECT_NEAR(tilt->accel_mps2.y(), -9.7, 0.01);
  EXPECT_NEAR(tilt->accel_mps2.z(), 1.0, 0.01);
  EXPECT_DOUBLE_EQ(tilt->tilt_deg, -3.5);
  EXPECT_EQ(kinect.frames_delivered(), 6);
  fs::remove_all(dir);
}

TEST(Fakenect, MalformedDumpsAreErrorsNamingTheFile) {
  if (!devices::have_libfreenect()) GTEST_SKIP() << "built without libfreenect";
  const fs::path dir = fresh_dir("malformed");
  devices::KinectConfig config;
  config.fakenect_dump = dir;
  try {
    devices::KinectSource k(config);
    FAIL() << "an empty folder played";
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find("INDEX.txt"), std::string::npos) << e.what();
  }
  {
    devices::FakenectRecorder rec(dir);
    rec.write(kinect_frame(0, 1.0));
  }
  // A truncated depth file: fakenect itself would read past its end.
  const fs::path depth = dir / read_lines(dir / "INDEX.txt")[1];
  fs::resize_file(depth, 1000);
  try {
    devices::KinectSource k(config);
    FAIL() << "a truncated dump played";
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find(depth.filename().string()), std::string::npos) << e.what();
  }
  fs::remove(depth);
  try {
    devices::KinectSource k(config);
    FAIL() << "a dump with a missing file played";
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find(depth.filename().string()), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// No Kinect on this machine: a clear error naming the device, within the timeout, no crash.
TEST(DeviceAbsent, KinectIsAnErrorNamingTheDevice) {
  devices::KinectConfig config;
  config.timeout_s = 1.0;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    devices::KinectSource k(config);
    GTEST_SKIP() << "a Kinect is plugged in";
  } catch (const DeviceError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("Kinect 0"), std::string::npos) << m;
    if (!devices::have_libfreenect()) {
      EXPECT_NE(m.find("built without libfreenect"), std::string::npos) << m;
    }
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
}

TEST(DeviceAbsent, XtionIsAnErrorNamingTheDevice) {
  devices::XtionConfig config;
  config.timeout_s = 1.0;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    devices::XtionSource x(config);
    GTEST_SKIP() << "an Xtion is plugged in";
  } catch (const DeviceError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("Xtion"), std::string::npos) << m;
    if (!devices::have_openni2()) {
      EXPECT_NE(m.find("built without OpenNI2"), std::string::npos) << m;
    }
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
}

TEST(DeviceAbsent, WebcamIsAnErrorNamingTheDevice) {
  devices::WebcamConfig config;
  config.device_index = 97;
  try {
    devices::Webcam w(config);
    FAIL() << "/dev/video97 opened";
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/video97"), std::string::npos) << e.what();
  }
  config.video_file = "/nonexistent/gestures.avi";
  try {
    devices::Webcam w(config);
    FAIL() << "a missing video opened";
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/gestures.avi"), std::string::npos) << e.what();
  }
}

// The webcam backend on a video written here (MJPG): every frame, in order, RGB (not BGR), then the end.
TEST(Webcam, ReadsAVideoFileAsRgbFrames) {
  const fs::path dir = fresh_dir("webcam");
  const fs::path video = dir / "gestures.avi";
  const int n = 8;
  {
    cv::VideoWriter w(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0, cv::Size(320, 240));
    ASSERT_TRUE(w.isOpened());
    for (int k = 0; k < n; ++k) {
      // Frame k: red rising with k, blue falling (BGR order for OpenCV).
      cv::Mat bgr(240, 320, CV_8UC3, cv::Scalar(255 - 30 * k, 40, 30 * k));
      w.write(bgr);
    }
  }
  devices::WebcamConfig config;
  config.video_file = video;
  devices::Webcam cam(config);
  EXPECT_EQ(cam.name(), "video " + video.string());
  const auto k = cam.intrinsics();
  EXPECT_EQ(k.width, 320);
  EXPECT_EQ(k.height, 240);
  EXPECT_DOUBLE_EQ(k.cx, 159.5);
  EXPECT_NEAR(k.fx, 160.0 / std::tan(M_PI / 6), 1e-9);
  int frames = 0;
  while (auto img = cam.capture()) {
    ASSERT_EQ(img->width, 320);
    ASSERT_EQ(img->height, 240);
    ASSERT_EQ(img->channels, 3);
    const auto& p = *img;
    EXPECT_NEAR(p.at(160, 120, 0), 30 * frames, 6) << "frame " << frames;        // red
    EXPECT_NEAR(p.at(160, 120, 1), 40, 6) << "frame " << frames;                 // green
    EXPECT_NEAR(p.at(160, 120, 2), 255 - 30 * frames, 6) << "frame " << frames;  // blue
    ++frames;
  }
  EXPECT_EQ(frames, n);
  EXPECT_FALSE(cam.capture().has_value());
  fs::remove_all(dir);
}
