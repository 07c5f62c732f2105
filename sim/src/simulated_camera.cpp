#include "twinrig/sim/simulated_camera.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "parallel_rows.hpp"
#include "twinrig/perception/raw_depth.hpp"

namespace twinrig::sim {

namespace {

// Linear light in 1/65535 steps -> the nearest sRGB code.
const std::vector<std::uint8_t>& srgb_of_linear() {
  static const std::vector<std::uint8_t> t = [] {
    std::vector<std::uint8_t> a(65536);
    for (int i = 0; i < 65536; ++i) a[i] = static_cast<std::uint8_t>(std::lround(255.0 * linear_to_srgb(i / 65535.0)));
    return a;
  }();
  return t;
}

}  // namespace

SimulatedRgbdCamera::SimulatedRgbdCamera(MujocoWorld& world, SimulatedCameraConfig config)
    : world_(world), config_(std::move(config)),
      renderer_(world, config_.camera, config_.intrinsics, config_.render),
      photometric_(config_.photometric, config_.seed) {
  if (!(config_.rate_hz > 0)) throw std::invalid_argument("camera rate must be > 0 Hz");
  if (motion_blur()) {
    past_data_ = mj_makeData(world_.model());
    if (!past_data_) throw std::runtime_error("MuJoCo: cannot allocate data for motion blur");
  }
}

SimulatedRgbdCamera::~SimulatedRgbdCamera() {
  if (past_data_) mj_deleteData(past_data_);
}

double SimulatedRgbdCamera::exposure_time() const {
  return std::min(config_.photometric.exposure_time_s * photometric_.exposure(), 1.0 / config_.rate_hz);
}

void SimulatedRgbdCamera::remember_state() {
  const mjModel* m = world_.model();
  const mjData* d = world_.data();
  const double now = d->time;
  // Keep the states of one frame period (the longest exposure) and the one just before it.
  const double oldest_needed = now - 1.0 / config_.rate_hz;
  PastState s;
  if (!past_.empty() && past_.back().time > now) past_.clear();  // the world was reset
  while (past_.size() > 1 && past_[1].time <= oldest_needed) {
    s = std::move(past_.front());  // recycle its buffers
    past_.pop_front();
  }
  if (!past_.empty() && past_.back().time >= now) {
    s = std::move(past_.back());  // the same instant again (capture() after capture_if_due())
    past_.pop_back();
  }
  s.time = now;
  s.qpos.assign(d->qpos, d->qpos + m->nq);
  s.mocap_pos.assign(d->mocap_pos, d->mocap_pos + 3 * m->nmocap);
  s.mocap_quat.assign(d->mocap_quat, d->mocap_quat + 4 * m->nmocap);
  past_.push_back(std::move(s));
}

void SimulatedRgbdCamera::render_with_motion_blur(bool with_truth, perception::ColourImage& colour) {
  const mjModel* m = world_.model();
  const int n = config_.photometric.motion_blur_samples;
  const double now = world_.time(), exposure = exposure_time();
  const auto& to_linear = linear_of_srgb_code();
  const auto add = [&](const perception::ColourImage& image) {
    for (std::size_t i = 0; i < image.data.size(); ++i) linear_sum_[i] += to_linear[image.data[i]];
  };
  const std::size_t size = static_cast<std::size_t>(config_.intrinsics.width) * config_.intrinsics.height * 3;
  linear_sum_.assign(size, 0.0f);
  int current = 1;  // samples that are the current state (rendered once, below)
  // Samples at now - exposure * i / n, i = n-1 .. 1, oldest first; each the recorded state nearest it.
  for (int i = n - 1; i >= 1; --i) {
    const double t = now - exposure * i / n;
    std::size_t best = 0;
    for (std::size_t j = 1; j < past_.size(); ++j)
      if (std::abs(past_[j].time - t) < std::abs(past_[best].time - t)) best = j;
    if (past_.empty() || past_[best].time >= now) {
      ++current;
      continue;
    }
    const PastState& s = past_[best];
    std::copy(s.qpos.begin(), s.qpos.end(), past_data_->qpos);
    std::copy(s.mocap_pos.begin(), s.mocap_pos.end(), past_data_->mocap_pos);
    std::copy(s.mocap_quat.begin(), s.mocap_quat.end(), past_data_->mocap_quat);
    past_data_->time = s.time;
    mj_kinematics(m, past_data_);
    mj_comPos(m, past_data_);
    mj_camlight(m, past_data_);
    mj_tendon(m, past_data_);
    renderer_.render_colour(*past_data_, sub_frame_);
    add(sub_frame_);
  }
  renderer_.render(truth_, with_truth);
  for (int c = 0; c < current; ++c) add(truth_.colour);
  const auto& to_srgb = srgb_of_linear();
  colour = perception::ColourImage(config_.intrinsics.width, config_.intrinsics.height, 3);
  const float scale = 65535.0f / static_cast<float>(n);
  for (std::size_t i = 0; i < size; ++i)
    colour.data[i] = to_srgb[static_cast<std::size_t>(std::min(65535.0f, linear_sum_[i] * scale + 0.5f))];
}

bool SimulatedRgbdCamera::capture_if_due(bool with_truth) {
  if (motion_blur()) remember_state();
  // Frame n is due at n / rate; half a physics step of slack absorbs floating-point drift.
  const double due = frame_counter_ / config_.rate_hz;
  if (world_.time() + 0.5 * world_.timestep() < due) return false;
  capture(with_truth);
  return true;
}

void SimulatedRgbdCamera::capture(bool with_truth) {
  const std::int64_t index = frame_counter_++;
  perception::ColourImage blurred;
  if (motion_blur()) {
    remember_state();
    render_with_motion_blur(with_truth, blurred);
  } else {
    renderer_.render(truth_, with_truth);
  }
  if (config_.frame_drop_probability > 0 &&
      counter_uniform(config_.seed, static_cast<std::uint64_t>(index), 0, 0x64726f70) < config_.frame_drop_probability) {
    ++dropped_;
    return;
  }
  perception::RgbdFrame f;
  f.index = index;
  f.timestamp = world_.time();
  f.intrinsics = config_.intrinsics;
  f.colour = motion_blur() ? std::move(blurred) : truth_.colour;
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
