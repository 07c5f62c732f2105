#include "twinrig/devices/fakenect.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "twinrig/perception/atomic_file.hpp"

namespace twinrig::devices {

namespace fs = std::filesystem;

std::uint32_t kinect_ticks(double t_s) {
  // The device counter wraps at 2^32 ticks (71.6 s): the time modulo that, in ticks.
  const double ticks = std::round(t_s * kKinectClockHz);
  const double wrap = 4294967296.0;
  return static_cast<std::uint32_t>(static_cast<std::uint64_t>(std::fmod(std::fmod(ticks, wrap) + wrap, wrap)));
}

struct FakenectRecorder::State {
  fs::path folder;
  std::vector<std::string> index;
  int frames = 0;
  bool closed = false;

  // fakenect-record's names: <type>-<host time, %f>-<device timestamp, %u>.<ext>
  static std::string name(char type, double t, const char* ext) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%c-%f-%u.%s", type, t, static_cast<unsigned>(kinect_ticks(t)), ext);
    return buf;
  }
  void add(const std::string& file, const std::vector<unsigned char>& bytes) {
    perception::atomic_write_file(folder / file, std::span<const unsigned char>(bytes.data(), bytes.size()));
    index.push_back(file);
  }
  void write_index() {
    std::string text;
    for (const auto& f : index) text += f + "\n";
    perception::atomic_write_file(folder / "INDEX.txt", std::string_view(text));
  }
};

FakenectRecorder::FakenectRecorder(fs::path folder) : state_(std::make_unique<State>()) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw std::runtime_error(folder.string() + ": cannot create the fakenect dump folder: " + ec.message());
  state_->folder = std::move(folder);
  state_->write_index();
}

FakenectRecorder::~FakenectRecorder() {
  try {
    close();
  } catch (...) {
    // A destructor cannot report; close() explicitly to see write errors.
  }
}

void FakenectRecorder::write(const perception::RgbdFrame& frame) {
  State& s = *state_;
  const auto& c = frame.colour;
  const auto& d = frame.depth_raw;
  const std::string who = s.folder.string() + ": fakenect frame " + std::to_string(frame.index) + ": ";
  if (frame.depth_format != perception::DepthFormat::kRaw11)
    throw std::runtime_error(who + "the fakenect layout holds a Kinect's raw 11-bit depth; this camera delivers metric depth");
  if (c.width != kFakenectWidth || c.height != kFakenectHeight || c.channels != 3 || d.width != kFakenectWidth ||
      d.height != kFakenectHeight || d.channels != 1)
    throw std::runtime_error(who + "fakenect plays 640 x 480 RGB + depth only; the frame has colour " + std::to_string(c.width) + " x " +
                             std::to_string(c.height) + " x " + std::to_string(c.channels) + ", depth " + std::to_string(d.width) +
                             " x " + std::to_string(d.height));
  const std::string rgb_header = "P6 640 480 255\n", depth_header = "P5 640 480 65535\n";
  // Colour: the RGB bytes as libfreenect's FREENECT_VIDEO_RGB buffer.
  std::vector<unsigned char> bytes(rgb_header.begin(), rgb_header.end());
  bytes.insert(bytes.end(), c.data.begin(), c.data.end());
  s.add(State::name('r', frame.timestamp, "ppm"), bytes);
  // Depth: uint16 codes little-endian, as libfreenect's FREENECT_DEPTH_11BIT buffer on x86 and ARM.
  bytes.assign(depth_header.begin(), depth_header.end());
  bytes.reserve(bytes.size() + d.data.size() * 2);
  for (const std::uint16_t v : d.data) {
    bytes.push_back(static_cast<unsigned char>(v & 0xff));
    bytes.push_back(static_cast<unsigned char>(v >> 8));
  }
  s.add(State::name('d', frame.timestamp, "pgm"), bytes);
  if (++s.frames % 30 == 0) s.write_index();
}

void FakenectRecorder::write_accelerometer(double t_s, const Eigen::Vector3d& accel_mps2, double tilt_deg) {
  // freenect_raw_tilt_state: int16 accelerometer_x, _y, _z (counts); int8 tilt_angle (half degrees);
  // one byte of padding; int32 tilt_status (0 = stopped). Little-endian.
  std::vector<unsigned char> bytes(12, 0);
  const auto put16 = [&](int at, double v) {
    const long q = std::lround(std::clamp(v, -32768.0, 32767.0));
    const auto u = static_cast<std::uint16_t>(static_cast<std::int16_t>(q));
    bytes[at] = static_cast<unsigned char>(u & 0xff);
    bytes[at + 1] = static_cast<unsigned char>(u >> 8);
  };
  for (int i = 0; i < 3; ++i) put16(2 * i, accel_mps2[i] / kStandardGravity * kKinectCountsPerG);
  bytes[6] = static_cast<unsigned char>(static_cast<std::int8_t>(std::lround(std::clamp(2.0 * tilt_deg, -128.0, 127.0))));
  state_->add(State::name('a', t_s, "dump"), bytes);
}

void FakenectRecorder::close() {
  if (state_->closed) return;
  state_->write_index();
  state_->closed = true;
}

int FakenectRecorder::frames_written() const { return state_->frames; }
const fs::path& FakenectRecorder::folder() const { return state_->folder; }

}  // namespace twinrig::devices
