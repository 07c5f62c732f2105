#pragma once
// The gesture booth of models/gesture_booth.xml as the gesture scenarios vary it between renders: the
// backdrop (a colour over the checker texture, plain, or a painted wall), the lights, and skin-coloured
// distractor discs on the backdrop kept clear of the operator's hand in the webcam's image. Only model
// edits: every random choice is the caller's (its seeded stream), in the order documented per call.
#include <Eigen/Dense>

#include <array>
#include <string>
#include <vector>

#include "twinrig/perception/camera_intrinsics.hpp"
#include "twinrig/perception/random.hpp"
#include "twinrig/sim/mujoco_world.hpp"

namespace twinrig::sim {

enum class BackdropTexture { kPlain, kChecker, kWall };

class GestureBooth {
 public:
  /// `camera`: the webcam the scene is shown to, `k` its intrinsics. Reads the model's backdrop material
  /// `gesture_backdrop`, texture `gesture_wall` (optional), distractor geoms `gesture_distractor_<i>`
  /// (each with its own material) and the operator's geoms (bodies `operator_*`), at the world's
  /// current state. @throws ModelError for a missing backdrop or a distractor without its own material.
  GestureBooth(MujocoWorld& world, const std::string& camera, const perception::CameraIntrinsics& k);

  bool has_wall_texture() const { return wall_texture_ >= 0; }
  int distractors() const { return static_cast<int>(distractors_.size()); }

  /// The backdrop's colour (linear RGB 0..1) and texture: the checker at the model's repeat, none, or the
  /// painted wall stretched once across.
  void set_backdrop(const std::array<double, 3>& rgb, BackdropTexture texture);
  /// Every light's diffuse intensity and the headlight's ambient and diffuse times `factor` (of the model's).
  void set_light(double factor);
  /// The first `count` distractors at random places on the backdrop whose discs are at least `margin_px`
  /// clear of the hand in the image, each with a radius uniform in [radius_min_m, radius_max_m] and a tone
  /// of `tones` times 0.9-1.1 per channel; the others parked out of view. Draws from `rng`, per disc:
  /// the radius, then up to 200 places (v, then u) until one is clear, then the tone and its 3 factors.
  /// Call after the hand is posed (its positions are read from the world's data).
  void place_distractors(int count, double radius_min_m, double radius_max_m, const std::vector<std::array<double, 3>>& tones,
                         double margin_px, perception::SplitMix64& rng);

 private:
  struct Segment {
    Eigen::Vector2d a, b;
    double radius;
  };
  std::vector<Segment> hand_footprint() const;  // the hand's geoms as projected capsules (px)
  Eigen::Vector3d to_camera(const Eigen::Vector3d& x) const { return r_wc_.transpose() * (x - p_wc_); }

  MujocoWorld& world_;
  perception::CameraIntrinsics k_;
  Eigen::Matrix3d r_wc_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_wc_ = Eigen::Vector3d::Zero();
  int backdrop_material_ = -1, backdrop_texture_ = -1, wall_texture_ = -1;
  float backdrop_repeat_[2] = {1.0f, 1.0f};
  std::vector<int> distractors_, distractor_materials_, hand_geoms_;
  std::vector<double> distractor_depth_;  // before the camera: the discs move on the backdrop at that depth
  std::vector<float> base_light_;
  float base_head_ambient_[3]{}, base_head_diffuse_[3]{};
};

}  // namespace twinrig::sim
