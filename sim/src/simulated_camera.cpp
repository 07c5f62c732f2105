#include "twinrig/sim/simulated_camera.hpp"

#include <cmath>

#include "parallel_rows.hpp"
#include "twinrig/perception/raw_depth.hpp"

namespace twinrig::sim {

SimulatedRgbdCamera::SimulatedRgbdCamera(MujocoWorld& world, SimulatedCameraConfig config)
    : world_(world), config_(std::move(config)),
      renderer_(world, config_.camera, config_.intrinsics, config_.render),
      photometric_(config_.photometric, config_.seed) {
  if (!(config_.rate_hz > 0)) throw std::invalid_argument("camera rate must be > 0 Hz");
}

bool SimulatedRgbdCamera::capture_if_due(bool with_truth) {
  // Frame n is due at n / rate; half a physics step of slack absorbs floating-point drift.
  const double due = frame_counter_ / config_.rate_hz;
  if (world_.time() + 0.5 * world_.timestep() < due) return false;
  capture(with_truth);
  return true;
}

void SimulatedRgbdCamera::capture(bool with_truth) {
  const std::int64_t index = frame_counter_++;
  renderer_.render(truth_, with_truth);
  if (config_.frame_drop_probability > 0 &&
      counter_uniform(config_.seed, static_cast<std::uint64_t>(index), 0, 0x64726f70) < config_.frame_drop_probability) {
    ++dropped_;
    return;
  }
  perception::RgbdFrame f;
  f.index = index;
  f.timestamp = world_.time();
  f.intrinsics = config_.intrinsics;
  f.colour = truth_.colour;
  photometric_.apply(f.colour, index, config_.intrinsics.fx);  // the ideal colour stays in truth_
  f.depth_format = config_.depth_format;
  const bool raw = config_.depth_format == perception::DepthFormat::kRaw11;
  perception::DepthImage depth;
  if (config_.sensor_model) {
    apply_structured_light(config_.sensor, config_.intrinsics, truth_.depth, config_.seed, index, depth,
                           raw ? &f.depth_raw : nullptr);
  } else {
    depth = truth_.depth;
    if (raw) {
      f.depth_raw = perception::RawDepthImage(depth.width, depth.height);
      parallel_rows(depth.height, [&](int v) {
        const std::size_t w = depth.width;
        for (std::size_t i = v * w; i < (v + 1) * w; ++i) f.depth_raw.data[i] = metres_to_raw_code(depth.data[i]);
      });
    }
  }
  if (!raw) f.depth_m = std::move(depth);
  queue_.push_back(std::move(f));
}

std::optional<perception::RgbdFrame> SimulatedRgbdCamera::next() {
  if (queue_.empty()) return std::nullopt;
  perception::RgbdFrame f = std::move(queue_.front());
  queue_.pop_front();
  return f;
}

}  // namespace twinrig::sim
