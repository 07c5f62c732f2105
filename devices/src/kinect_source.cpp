#include "twinrig/devices/kinect_source.hpp"

#include "twinrig/devices/device_error.hpp"

#if TWINRIG_HAVE_LIBFREENECT
#include <dlfcn.h>
#include <libfreenect.h>
#include <sys/time.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "twinrig/devices/fakenect.hpp"
#endif

namespace twinrig::devices {

#if !TWINRIG_HAVE_LIBFREENECT

bool have_libfreenect() { return false; }

struct KinectSource::Impl {};

KinectSource::KinectSource(KinectConfig) {
  throw DeviceError("Kinect: twinrig was built without libfreenect (install libfreenect-dev and rebuild)");
}
KinectSource::~KinectSource() = default;
std::optional<perception::RgbdFrame> KinectSource::next() { return std::nullopt; }
perception::CameraIntrinsics KinectSource::intrinsics() const { return {}; }
std::optional<KinectTilt> KinectSource::tilt() const { return std::nullopt; }
std::int64_t KinectSource::frames_delivered() const { return 0; }

#else

bool have_libfreenect() { return true; }

namespace fs = std::filesystem;

// Named, not anonymous: KinectSource::Impl holds its types, and a member's type must have its owner's linkage
// (a unity build includes this file into another).
namespace freenect_io {

using Clock = std::chrono::steady_clock;

// The fakenect file's raw tilt state must be what this libfreenect reads (fakenect.hpp documents 12 bytes).
static_assert(sizeof(freenect_raw_tilt_state) == 12, "freenect_raw_tilt_state is not the 12-byte layout fakenect.hpp writes");

// libfreenect's functions, taken from the library at run time: the system's libfreenect for a device, or
// its fakenect replacement for a dump (the two have the same soname, so each is opened by its full path).
struct FreenectApi {
  void* handle = nullptr;
  decltype(&freenect_init) init = nullptr;
  decltype(&freenect_shutdown) shutdown = nullptr;
  decltype(&freenect_set_log_level) set_log_level = nullptr;
  decltype(&freenect_select_subdevices) select_subdevices = nullptr;
  decltype(&freenect_num_devices) num_devices = nullptr;
  decltype(&freenect_open_device) open_device = nullptr;
  decltype(&freenect_close_device) close_device = nullptr;
  decltype(&freenect_set_user) set_user = nullptr;
  decltype(&freenect_get_user) get_user = nullptr;
  decltype(&freenect_set_depth_callback) set_depth_callback = nullptr;
  decltype(&freenect_set_video_callback) set_video_callback = nullptr;
  decltype(&freenect_find_depth_mode) find_depth_mode = nullptr;
  decltype(&freenect_find_video_mode) find_video_mode = nullptr;
  decltype(&freenect_set_depth_mode) set_depth_mode = nullptr;
  decltype(&freenect_set_video_mode) set_video_mode = nullptr;
  decltype(&freenect_start_depth) start_depth = nullptr;
  decltype(&freenect_start_video) start_video = nullptr;
  decltype(&freenect_stop_depth) stop_depth = nullptr;
  decltype(&freenect_stop_video) stop_video = nullptr;
  decltype(&freenect_process_events_timeout) process_events_timeout = nullptr;
  decltype(&freenect_update_tilt_state) update_tilt_state = nullptr;
  decltype(&freenect_get_tilt_state) get_tilt_state = nullptr;
  decltype(&freenect_get_mks_accel) get_mks_accel = nullptr;
  decltype(&freenect_get_tilt_degs) get_tilt_degs = nullptr;

  FreenectApi(const std::string& library, const std::string& who) {
    handle = ::dlopen(library.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* e = ::dlerror();
      throw DeviceError(who + ": cannot load libfreenect (" + library + "): " + (e ? e : "unknown error"));
    }
    try {
      bind(init, "freenect_init", who);
      bind(shutdown, "freenect_shutdown", who);
      bind(set_log_level, "freenect_set_log_level", who);
      bind(select_subdevices, "freenect_select_subdevices", who);
      bind(num_devices, "freenect_num_devices", who);
      bind(open_device, "freenect_open_device", who);
      bind(close_device, "freenect_close_device", who);
      bind(set_user, "freenect_set_user", who);
      bind(get_user, "freenect_get_user", who);
      bind(set_depth_callback, "freenect_set_depth_callback", who);
      bind(set_video_callback, "freenect_set_video_callback", who);
      bind(find_depth_mode, "freenect_find_depth_mode", who);
      bind(find_video_mode, "freenect_find_video_mode", who);
      bind(set_depth_mode, "freenect_set_depth_mode", who);
      bind(set_video_mode, "freenect_set_video_mode", who);
      bind(start_depth, "freenect_start_depth", who);
      bind(start_video, "freenect_start_video", who);
      bind(stop_depth, "freenect_stop_depth", who);
      bind(stop_video, "freenect_stop_video", who);
      bind(process_events_timeout, "freenect_process_events_timeout", who);
      bind(update_tilt_state, "freenect_update_tilt_state", who);
      bind(get_tilt_state, "freenect_get_tilt_state", who);
      bind(get_mks_accel, "freenect_get_mks_accel", who);
      bind(get_tilt_degs, "freenect_get_tilt_degs", who);
    } catch (...) {
      ::dlclose(handle);
      throw;
    }
  }
  ~FreenectApi() { ::dlclose(handle); }
  FreenectApi(const FreenectApi&) = delete;
  FreenectApi& operator=(const FreenectApi&) = delete;

  template <typename F>
  void bind(F& f, const char* name, const std::string& who) {
    f = reinterpret_cast<F>(::dlsym(handle, name));
    if (!f) throw DeviceError(who + ": the libfreenect library lacks " + name);
  }
};

// One line of a dump's INDEX.txt: the stream it feeds ('r', 'd' or 'a').
struct IndexLine {
  char type = 0;
  std::string file;
};

// Checks a dump the way fakenect will read it, so that its fatal paths (exit(1) on a missing file, a
// read past a short file) are errors naming the file here instead.
std::vector<IndexLine> check_fakenect_dump(const fs::path& dump) {
  const std::string who = "fakenect dump " + dump.string();
  std::ifstream index(dump / "INDEX.txt");
  if (!index) throw DeviceError(who + ": no INDEX.txt (not a fakenect dump)");
  std::vector<IndexLine> lines;
  std::string line;
  int n = 0;
  const std::size_t colour_bytes = std::size_t{kFakenectWidth} * kFakenectHeight * 3;
  const std::size_t depth_bytes = std::size_t{kFakenectWidth} * kFakenectHeight * 2;
  while (std::getline(index, line)) {
    ++n;
    const std::string where = who + ": INDEX.txt:" + std::to_string(n) + ": ";
    char type = 0;
    double t = 0;
    unsigned ts = 0;
    if (std::sscanf(line.c_str(), "%c-%lf-%u", &type, &t, &ts) != 3 || (type != 'r' && type != 'd' && type != 'a'))
      throw DeviceError(where + "'" + line + "': expected <r|d|a>-<time>-<timestamp>.<ext>");
    std::error_code ec;
    const auto size = fs::file_size(dump / line, ec);
    if (ec) throw DeviceError(where + line + ": " + ec.message());
    if (type != 'a') {
      // A one-line header ("P6 640 480 255" / "P5 640 480 65535") then the frame.
      std::ifstream f(dump / line, std::ios::binary);
      std::string header;
      std::getline(f, header);
      const std::size_t expect = header.size() + 1 + (type == 'r' ? colour_bytes : depth_bytes);
      const char* want = type == 'r' ? "P6 640 480 255" : "P5 640 480 65535";
      if (header != want || size != expect)
        throw DeviceError(where + line + ": expected header '" + want + "' and " + std::to_string(expect) + " bytes, found '" +
                          header.substr(0, 40) + "' and " + std::to_string(size) + " bytes");
    }
    lines.push_back({type, line});
  }
  if (lines.empty()) throw DeviceError(who + ": INDEX.txt names no files");
  return lines;
}

// Only one fakenect playback per process: the fakenect library keeps its state in globals.
std::atomic<bool> fakenect_in_use{false};

std::string real_libfreenect() {
  const fs::path built = TWINRIG_LIBFREENECT_PATH;
  std::error_code ec;
  return fs::exists(built, ec) ? built.string() : std::string("libfreenect.so.0.5");
}

}  // namespace freenect_io

struct KinectSource::Impl {
  KinectConfig config;
  std::string who;
  std::unique_ptr<freenect_io::FreenectApi> api;
  freenect_context* ctx = nullptr;
  freenect_device* dev = nullptr;
  bool streaming = false;
  bool fakenect = false;
  bool holds_fakenect = false;  // this source owns the process's fakenect playback
  std::vector<freenect_io::IndexLine> index;  // fakenect: the dump's lines; one is consumed per process_events call
  std::size_t consumed = 0;
  bool ended = false;
  bool tilt_seen = false;
  KinectTilt last_tilt;
  std::int64_t delivered = 0;

  // Newest image of each stream not yet paired, with its device timestamp (unwrapped ticks).
  std::vector<std::uint8_t> colour;
  std::vector<std::uint16_t> depth;
  std::optional<std::uint64_t> colour_ticks, depth_ticks;
  std::optional<perception::RgbdFrame> ready;
  // Device clock unwrapping: 32-bit ticks to a monotonic 64-bit count.
  std::optional<std::uint32_t> last_raw;
  std::uint64_t unwrapped = 0;

  std::uint64_t unwrap(std::uint32_t raw) {
    if (!last_raw) {
      unwrapped = raw;
    } else {
      // Colour and depth interleave, each may be slightly behind the other: a signed difference.
      unwrapped += static_cast<std::int64_t>(static_cast<std::int32_t>(raw - *last_raw));
    }
    last_raw = raw;
    return unwrapped;
  }

  // libfreenect's callbacks carry the device; its user pointer is this Impl. The real library keeps the
  // pointer in the device, fakenect (one playback per process) in a global of its own.
  static inline decltype(&freenect_get_user) real_get_user = nullptr;
  static inline Impl* fakenect_impl = nullptr;
  template <bool Fake>
  static Impl* self(freenect_device* d) {
    return Fake ? fakenect_impl : static_cast<Impl*>(real_get_user(d));
  }
  template <bool Fake>
  static void on_depth(freenect_device* d, void* data, std::uint32_t ts) {
    Impl* s = self<Fake>(d);
    const auto* p = static_cast<const std::uint16_t*>(data);
    s->depth.assign(p, p + std::size_t{kFakenectWidth} * kFakenectHeight);
    s->depth_ticks = s->unwrap(ts);
    s->pair();
  }
  template <bool Fake>
  static void on_video(freenect_device* d, void* data, std::uint32_t ts) {
    Impl* s = self<Fake>(d);
    const auto* p = static_cast<const std::uint8_t*>(data);
    s->colour.assign(p, p + std::size_t{kFakenectWidth} * kFakenectHeight * 3);
    s->colour_ticks = s->unwrap(ts);
    s->pair();
  }

  // A frame from the newest colour and depth when their timestamps lie within half a frame; otherwise
  // the older of the two can no longer be paired and is dropped.
  void pair() {
    if (!colour_ticks || !depth_ticks) return;
    const double half_frame = 0.5 * kKinectClockHz / config.rate_hz;
    const double gap = static_cast<double>(*colour_ticks) - static_cast<double>(*depth_ticks);
    if (std::abs(gap) > half_frame) {
      (gap > 0 ? depth_ticks : colour_ticks).reset();
      return;
    }
    perception::RgbdFrame f;
    f.timestamp = static_cast<double>(*depth_ticks) / kKinectClockHz;
    f.index = std::llround(f.timestamp * config.rate_hz);
    f.intrinsics = config.intrinsics;
    f.colour = perception::ColourImage(kFakenectWidth, kFakenectHeight, 3);
    f.colour.data = colour;
    f.depth_format = perception::DepthFormat::kRaw11;
    f.depth_raw = perception::RawDepthImage(kFakenectWidth, kFakenectHeight, 1);
    f.depth_raw.data = depth;
    ready = std::move(f);
    colour_ticks.reset();
    depth_ticks.reset();
  }

  void read_tilt() {
    freenect_raw_tilt_state* st = api->get_tilt_state(dev);
    if (!st) return;
    api->get_mks_accel(st, &last_tilt.accel_mps2.x(), &last_tilt.accel_mps2.y(), &last_tilt.accel_mps2.z());
    last_tilt.tilt_deg = api->get_tilt_degs(st);
    tilt_seen = true;
  }

  // Processes device events until a frame is ready, the dump ends, an error, or `timeout_s` passes.
  bool pump(double timeout_s) {
    const auto deadline = freenect_io::Clock::now() + std::chrono::duration<double>(timeout_s);
    while (!ready && !ended) {
      if (fakenect && consumed >= index.size()) {
        ended = true;
        break;
      }
      const auto left = deadline - freenect_io::Clock::now();
      if (left <= freenect_io::Clock::duration::zero()) break;
      timeval tv{0, 50000};  // at most 50 ms per call, so the deadline holds
      const char type = fakenect ? index[consumed].type : 0;
      if (api->process_events_timeout(ctx, &tv) < 0) {
        ended = true;  // USB error (unplugged) or end of the dump
        break;
      }
      if (fakenect) {
        ++consumed;
        if (type == 'a') read_tilt();
      }
    }
    return ready.has_value();
  }

  void stop() {
    if (api) {
      if (streaming) {
        api->stop_depth(dev);
        api->stop_video(dev);
        streaming = false;
      }
      if (dev) api->close_device(dev), dev = nullptr;
      if (ctx) api->shutdown(ctx), ctx = nullptr;
      api.reset();
    }
    if (holds_fakenect) {
      fakenect_impl = nullptr;
      freenect_io::fakenect_in_use = false;
      holds_fakenect = false;
    }
  }
};

KinectSource::KinectSource(KinectConfig config) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.config = std::move(config);
  s.fakenect = !s.config.fakenect_dump.empty();
  s.who = s.fakenect ? "Kinect (fakenect dump " + s.config.fakenect_dump.string() + ")"
                     : "Kinect " + std::to_string(s.config.device_index);
  if (s.config.intrinsics.width != kFakenectWidth || s.config.intrinsics.height != kFakenectHeight)
    throw DeviceError(s.who + ": the backend delivers 640 x 480 frames; the intrinsics say " +
                      std::to_string(s.config.intrinsics.width) + " x " + std::to_string(s.config.intrinsics.height));
  if (!(s.config.rate_hz > 0) || !(s.config.timeout_s > 0)) throw DeviceError(s.who + ": rate and timeout must be positive");
  if (s.fakenect) {
    s.index = freenect_io::check_fakenect_dump(s.config.fakenect_dump);
    if (freenect_io::fakenect_in_use.exchange(true)) throw DeviceError(s.who + ": another fakenect playback is open in this process");
    s.holds_fakenect = true;
    // fakenect reads FAKENECT_PATH when it first opens INDEX.txt.
    ::setenv("FAKENECT_PATH", fs::absolute(s.config.fakenect_dump).c_str(), 1);
  }
  try {
    s.api = std::make_unique<freenect_io::FreenectApi>(s.fakenect ? s.config.fakenect_library.string() : freenect_io::real_libfreenect(), s.who);
    if (s.api->init(&s.ctx, nullptr) < 0 || !s.ctx) {
      s.ctx = nullptr;
      throw DeviceError(s.who + ": libfreenect cannot start (no USB access: libusb could not initialise)");
    }
    s.api->set_log_level(s.ctx, FREENECT_LOG_ERROR);
    s.api->select_subdevices(s.ctx, static_cast<freenect_device_flags>(FREENECT_DEVICE_MOTOR | FREENECT_DEVICE_CAMERA));
    const int n = s.api->num_devices(s.ctx);
    if (n <= 0) throw DeviceError(s.who + ": no Kinect v1 found on USB (libfreenect sees no device)");
    if (s.config.device_index < 0 || s.config.device_index >= n)
      throw DeviceError(s.who + ": no such device (libfreenect sees " + std::to_string(n) + ")");
    if (s.api->open_device(s.ctx, &s.dev, s.config.device_index) < 0 || !s.dev) {
      s.dev = nullptr;
      throw DeviceError(s.who + ": cannot open the device (in use by another program, or no permission on /dev/bus/usb)");
    }
    s.api->set_user(s.dev, &s);
    if (s.fakenect) {
      Impl::fakenect_impl = &s;
      s.api->set_depth_callback(s.dev, &Impl::on_depth<true>);
      s.api->set_video_callback(s.dev, &Impl::on_video<true>);
    } else {
      Impl::real_get_user = s.api->get_user;
      s.api->set_depth_callback(s.dev, &Impl::on_depth<false>);
      s.api->set_video_callback(s.dev, &Impl::on_video<false>);
    }
    if (s.api->set_video_mode(s.dev, s.api->find_video_mode(FREENECT_RESOLUTION_MEDIUM, FREENECT_VIDEO_RGB)) < 0 ||
        s.api->set_depth_mode(s.dev, s.api->find_depth_mode(FREENECT_RESOLUTION_MEDIUM, FREENECT_DEPTH_11BIT)) < 0)
      throw DeviceError(s.who + ": the device refuses 640 x 480 RGB + 11-bit depth");
    if (s.api->start_video(s.dev) < 0 || s.api->start_depth(s.dev) < 0) throw DeviceError(s.who + ": cannot start the streams");
    s.streaming = true;
    if (!s.fakenect && s.api->update_tilt_state(s.dev) >= 0) s.read_tilt();
    if (!s.pump(s.config.timeout_s))
      throw DeviceError(s.who + (s.ended ? ": the stream ended before a colour + depth pair" : ": no colour + depth pair within " +
                                                                                                   std::to_string(s.config.timeout_s) + " s"));
  } catch (...) {
    s.stop();
    throw;
  }
}

KinectSource::~KinectSource() {
  if (impl_) impl_->stop();
}

std::optional<perception::RgbdFrame> KinectSource::next() {
  Impl& s = *impl_;
  if (!s.ready) s.pump(s.config.timeout_s);
  if (!s.ready) return std::nullopt;
  std::optional<perception::RgbdFrame> f = std::move(s.ready);
  s.ready.reset();
  ++s.delivered;
  return f;
}

perception::CameraIntrinsics KinectSource::intrinsics() const { return impl_->config.intrinsics; }
std::optional<KinectTilt> KinectSource::tilt() const {
  return impl_->tilt_seen ? std::optional<KinectTilt>(impl_->last_tilt) : std::nullopt;
}
std::int64_t KinectSource::frames_delivered() const { return impl_->delivered; }

#endif

}  // namespace twinrig::devices
