#include "twinrig/devices/xtion_source.hpp"

#include "twinrig/devices/device_error.hpp"

#if TWINRIG_HAVE_OPENNI2
#include <OpenNI.h>

#include <chrono>
#include <cmath>
#endif

namespace twinrig::devices {

#if !TWINRIG_HAVE_OPENNI2

bool have_openni2() { return false; }

struct XtionSource::Impl {};

XtionSource::XtionSource(XtionConfig) {
  throw DeviceError("Xtion: twinrig was built without OpenNI2 (install libopenni2-dev and rebuild)");
}
XtionSource::~XtionSource() = default;
std::optional<perception::RgbdFrame> XtionSource::next() { return std::nullopt; }
perception::CameraIntrinsics XtionSource::intrinsics() const { return {}; }

#else

bool have_openni2() { return true; }

namespace {

// A 640 x 480 mode at 30 Hz of `stream` in `format`, or false.
bool set_vga_mode(openni::VideoStream& stream, openni::PixelFormat format) {
  const openni::SensorInfo& info = stream.getSensorInfo();
  const auto& modes = info.getSupportedVideoModes();
  for (int i = 0; i < modes.getSize(); ++i) {
    const openni::VideoMode& m = modes[i];
    if (m.getResolutionX() == 640 && m.getResolutionY() == 480 && m.getFps() == 30 && m.getPixelFormat() == format)
      return stream.setVideoMode(m) == openni::STATUS_OK;
  }
  return false;
}

// OpenNI2 is started once per process and left running: its shutdown unloads the drivers, which leak
// what they allocated (LeakSanitizer reports it), and a later initialize would load them again.
openni::Status start_openni() {
  static const openni::Status status = openni::OpenNI::initialize();
  return status;
}

}  // namespace

struct XtionSource::Impl {
  XtionConfig config;
  std::string who;
  openni::Device device;
  openni::VideoStream depth, colour;
  bool depth_started = false, colour_started = false;
  std::optional<perception::RgbdFrame> ready;
  perception::ColourImage last_colour;
  bool have_colour = false;

  [[noreturn]] void fail(const std::string& what) {
    const char* e = openni::OpenNI::getExtendedError();
    throw DeviceError(who + ": " + what + (e && *e ? std::string(" (OpenNI2: ") + e + ")" : std::string()));
  }

  // Waits for frames until a depth frame arrives with a colour frame read before or with it.
  bool pump(double timeout_s) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    openni::VideoStream* streams[] = {&depth, &colour};
    while (!ready) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
      if (left <= 0) return false;
      int which = -1;
      if (openni::OpenNI::waitForAnyStream(streams, 2, &which, static_cast<int>(std::min<long long>(left, 100))) != openni::STATUS_OK)
        continue;
      openni::VideoFrameRef f;
      if (which == 1) {
        if (colour.readFrame(&f) != openni::STATUS_OK || f.getWidth() != 640 || f.getHeight() != 480) continue;
        last_colour = perception::ColourImage(640, 480, 3);
        const auto* row0 = static_cast<const std::uint8_t*>(f.getData());
        for (int v = 0; v < 480; ++v) {
          const auto* row = row0 + static_cast<std::ptrdiff_t>(v) * f.getStrideInBytes();
          std::copy(row, row + 640 * 3, last_colour.data.begin() + static_cast<std::ptrdiff_t>(v) * 640 * 3);
        }
        have_colour = true;
      } else if (which == 0) {
        if (depth.readFrame(&f) != openni::STATUS_OK || f.getWidth() != 640 || f.getHeight() != 480 || !have_colour) continue;
        perception::RgbdFrame out;
        out.timestamp = static_cast<double>(f.getTimestamp()) * 1e-6;
        out.index = std::llround(out.timestamp * config.rate_hz);
        out.intrinsics = config.intrinsics;
        out.colour = last_colour;
        out.depth_format = perception::DepthFormat::kMetres;
        out.depth_m = perception::DepthImage(640, 480, 1);
        const auto* row0 = static_cast<const std::uint8_t*>(f.getData());
        for (int v = 0; v < 480; ++v) {
          const auto* row = reinterpret_cast<const std::uint16_t*>(row0 + static_cast<std::ptrdiff_t>(v) * f.getStrideInBytes());
          for (int u = 0; u < 640; ++u) out.depth_m.at(u, v) = static_cast<float>(row[u] * 1e-3);  // 1 mm units
        }
        ready = std::move(out);
      }
    }
    return true;
  }

  void stop() {
    if (depth_started) depth.stop(), depth_started = false;
    if (colour_started) colour.stop(), colour_started = false;
    if (depth.isValid()) depth.destroy();
    if (colour.isValid()) colour.destroy();
    if (device.isValid()) device.close();
  }
};

XtionSource::XtionSource(XtionConfig config) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.config = std::move(config);
  s.who = "Xtion" + (s.config.uri.empty() ? std::string() : " " + s.config.uri);
  if (s.config.intrinsics.width != 640 || s.config.intrinsics.height != 480)
    throw DeviceError(s.who + ": the backend delivers 640 x 480 frames; the intrinsics say otherwise");
  try {
    if (start_openni() != openni::STATUS_OK) s.fail("OpenNI2 cannot start");
    openni::Array<openni::DeviceInfo> devices;
    openni::OpenNI::enumerateDevices(&devices);
    if (s.config.uri.empty()) {
      // OpenNI2's own dummy driver does not count as an Xtion.
      const char* uri = nullptr;
      for (int i = 0; i < devices.getSize() && !uri; ++i)
        if (std::string(devices[i].getVendor()) != "Dummy" && std::string(devices[i].getName()) != "Dummy") uri = devices[i].getUri();
      if (!uri) throw DeviceError(s.who + ": no OpenNI2 depth camera found (Xtion not plugged in, or no permission on /dev/bus/usb)");
      s.who = std::string("Xtion ") + uri;
      if (s.device.open(uri) != openni::STATUS_OK) s.fail("cannot open the device");
    } else if (s.device.open(s.config.uri.c_str()) != openni::STATUS_OK) {
      s.fail("cannot open the device");
    }
    if (s.depth.create(s.device, openni::SENSOR_DEPTH) != openni::STATUS_OK) s.fail("no depth sensor");
    if (s.colour.create(s.device, openni::SENSOR_COLOR) != openni::STATUS_OK) s.fail("no colour sensor");
    if (!set_vga_mode(s.depth, openni::PIXEL_FORMAT_DEPTH_1_MM) || !set_vga_mode(s.colour, openni::PIXEL_FORMAT_RGB888))
      s.fail("no 640 x 480 at 30 Hz mode (1 mm depth, RGB888)");
    if (s.device.isImageRegistrationModeSupported(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR))
      s.device.setImageRegistrationMode(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR);
    s.device.setDepthColorSyncEnabled(true);
    if (s.depth.start() != openni::STATUS_OK) s.fail("cannot start the depth stream");
    s.depth_started = true;
    if (s.colour.start() != openni::STATUS_OK) s.fail("cannot start the colour stream");
    s.colour_started = true;
    if (!s.pump(s.config.timeout_s)) throw DeviceError(s.who + ": no colour + depth frame within " + std::to_string(s.config.timeout_s) + " s");
  } catch (...) {
    s.stop();
    throw;
  }
}

XtionSource::~XtionSource() {
  if (impl_) impl_->stop();
}

std::optional<perception::RgbdFrame> XtionSource::next() {
  Impl& s = *impl_;
  if (!s.ready) s.pump(s.config.timeout_s);
  if (!s.ready) return std::nullopt;
  std::optional<perception::RgbdFrame> f = std::move(s.ready);
  s.ready.reset();
  return f;
}

perception::CameraIntrinsics XtionSource::intrinsics() const { return impl_->config.intrinsics; }

#endif

}  // namespace twinrig::devices
