#pragma once
// The simulated RGB-D device: renders at its own rate inside the physics loop, applies the sensor
// model and delivers frames through the same RgbdSource interface as a real camera.
#include <deque>
#include <memory>
#include <string>

#include "twinrig/perception/rgbd_source.hpp"
#include "twinrig/sim/photometric_camera.hpp"
#include "twinrig/sim/rgbd_renderer.hpp"
#include "twinrig/sim/structured_light.hpp"

namespace twinrig::sim {

/// Configuration of the simulated device.
struct SimulatedCameraConfig {
  std::string camera = "rgbd";  ///< MJCF camera name
  perception::CameraIntrinsics intrinsics = perception::kinect_v1_intrinsics();
  double rate_hz = 30.0;
  perception::DepthFormat depth_format = perception::DepthFormat::kMetres;
  RenderSettings render;
  bool sensor_model = true;     ///< false: deliver the ideal depth
  StructuredLightConfig sensor;
  PhotometricConfig photometric;  ///< colour-stream model; off (enabled = false) unless the scenario asks
  double frame_drop_probability = 0.0;
  std::uint64_t seed = 0;        ///< drives the depth noise, frame drops and colour noise
};

/// Simulated camera. The runner calls capture_if_due() after every physics step; perception reads
/// frames with next(). Ground truth of the last capture (ideal depth, geom ids) is available to
/// the scorer through last_truth(), never through the RgbdSource interface. With the photometric
/// model's motion blur, the camera keeps the physics states of the last frame period (positions and
/// mocap poses, recorded at each capture_if_due()) to render the exposure's earlier instants.
class SimulatedRgbdCamera : public perception::RgbdSource {
 public:
  SimulatedRgbdCamera(MujocoWorld& world, SimulatedCameraConfig config);
  ~SimulatedRgbdCamera() override;
  SimulatedRgbdCamera(const SimulatedRgbdCamera&) = delete;
  SimulatedRgbdCamera& operator=(const SimulatedRgbdCamera&) = delete;

  /// Renders a frame when the world's time has reached the next frame time. Returns true when a
  /// frame was captured (dropped or not). `with_truth` also renders the geom-id image.
  bool capture_if_due(bool with_truth = false);
  /// Renders a frame now, regardless of the rate.
  void capture(bool with_truth = false);

  std::optional<perception::RgbdFrame> next() override;
  perception::CameraIntrinsics intrinsics() const override { return config_.intrinsics; }

  const IdealFrame& last_truth() const { return truth_; }
  std::int64_t frames_captured() const { return frame_counter_; }
  std::int64_t frames_dropped() const { return dropped_; }
  const SimulatedCameraConfig& config() const { return config_; }
  RgbdRenderer& renderer() { return renderer_; }
  const RgbdRenderer& renderer() const { return renderer_; }

  /// Exposure time of the next frame (s): the photometric model's exposure_time_s x its exposure
  /// factor, at most the frame period. What motion blur integrates over.
  double exposure_time() const;

 private:
  struct PastState {
    double time = 0;
    std::vector<mjtNum> qpos, mocap_pos, mocap_quat;
  };
  bool motion_blur() const { return config_.photometric.enabled && config_.photometric.motion_blur; }
  void remember_state();
  // The colour integrated over the exposure ending now, into `colour`; the current state is rendered
  // last (into truth_) so that the renderer's scene is the capture's.
  void render_with_motion_blur(bool with_truth, perception::ColourImage& colour);

  MujocoWorld& world_;
  SimulatedCameraConfig config_;
  RgbdRenderer renderer_;
  PhotometricCamera photometric_;  // colour model with its auto-exposure state
  IdealFrame truth_;
  std::deque<perception::RgbdFrame> queue_;
  std::int64_t frame_counter_ = 0;
  std::int64_t dropped_ = 0;
  std::deque<PastState> past_;       // oldest first, the last frame period (motion blur only)
  mjData* past_data_ = nullptr;      // scratch data for rendering a past state
  perception::ColourImage sub_frame_;
  std::vector<float> linear_sum_;
};

}  // namespace twinrig::sim
