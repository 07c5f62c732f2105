#pragma once
// The operator's hand of the finger-counting gesture (parallel-manipulator paper sec. 4): poses the
// mocap hand of models/operator_hand.xml, extends k of its five fingers and sets its skin colour. Works
// in any world whose model includes operator_hand.xml (<include file="operator_hand.xml"/>).
#include <Eigen/Geometry>

#include <array>
#include <string>
#include <vector>

#include "twinrig/sim/mujoco_world.hpp"

namespace twinrig::sim {

/// Where the hand is: the palm centre in the world frame (m) and the hand frame's orientation in the
/// world. Hand frame: z along the fingers, y the palm normal (out of the palm), x across the palm
/// towards the thumb.
struct OperatorHandPose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

/// A pose with the palm facing the named MJCF camera: the palm centre `distance_m` in front of the
/// camera, shifted `right_m` / `up_m` along the camera's image axes, fingers pointing up in the image;
/// then turned by `roll_rad` about the viewing axis (counter-clockwise in the image), `pitch_rad` about
/// the hand's x axis (fingertips towards the camera for > 0) and `yaw_rad` about its z axis. Uses the
/// camera pose of the world's current kinematics. @throws ModelError if the camera is missing.
OperatorHandPose hand_facing_camera(const MujocoWorld& world, const std::string& camera, double distance_m,
                                    double right_m = 0.0, double up_m = 0.0, double roll_rad = 0.0,
                                    double pitch_rad = 0.0, double yaw_rad = 0.0);

/// Moves the static body "gesture_booth" of models/gesture_booth.xml (webcam, backdrop, distractors,
/// lights) so that its origin is at `position` (world frame, m; the webcam is 1.2 m above it) and its +y
/// axis, the webcam's viewing direction, is turned by `yaw_rad` about the world z axis from world +y.
/// Updates the kinematics. @throws ModelError if the body is missing or is not a static child of the world.
void place_gesture_booth(MujocoWorld& world, const Eigen::Vector3d& position, double yaw_rad = 0.0);

/// Which fingers are extended for a count k (thumb, index, middle, ring, little): the natural ones,
/// 1 = index, 2 = index + middle, 3 = + ring, 4 = + little, 5 = + thumb.
/// @throws std::invalid_argument unless 0 <= k <= 5.
std::array<bool, 5> extended_fingers(int k);

/// How the hand holds its fingers beyond which are extended (a real operator's hand varies; the ranges
/// of gesture_counting are measured on real photos, docs/gesture.md).
struct OperatorHandStyle {
  /// Factor on the four fingers' abduction (their spread about the palm normal) of the model: 1 = as
  /// modelled, 0 = parallel. Sets the base bodies' orientations (the skin follows its bones). [0, 2].
  double spread = 1.0;
  /// Added to the extended thumb's swing away from the fingers (rad, + wider). [-0.5, 0.5].
  double thumb_swing_rad = 0.0;
  /// A folded thumb lies over the curled fingers (a fist's thumb) instead of across the palm.
  bool thumb_over_fingers = false;
};

/// Drives the hand. The hinges are stiff joint springs whose rest angles are the commanded pose, so the
/// pose holds while physics steps (gravity sags it by about 1e-4 rad) without any call per step; the
/// hand touches nothing (contype = conaffinity = 0).
class OperatorHand {
 public:
  /// @throws ModelError when the model lacks the mocap body "operator_hand", a finger joint or the
  /// material "operator_skin" of models/operator_hand.xml. The materials "operator_nail" and
  /// "operator_sleeve" (the nails' and the sleeve's skins) are used when present.
  explicit OperatorHand(MujocoWorld& world);

  /// Shows `fingers_extended` (0..5) fingers at `pose` in skin colour `skin_rgb` (linear 0..1 each).
  /// Sets the mocap pose, the joint angles and their spring rest angles, zero joint velocities and the
  /// material colour, then the world's kinematics (positions only: render or step right after).
  /// The skin's detail texture is multiplied by the material colour; the colour set is `skin_rgb`
  /// divided by the texture's mean per channel, so that the skin's mean albedo is `skin_rgb` (when a
  /// channel would exceed 1, all three are scaled down alike: the hue is kept, the lightest tones come
  /// out up to 10 % darker). The nails get a lighter, pinker colour derived from `skin_rgb`.
  /// Cheap: no allocation, no dynamics. @throws std::invalid_argument for k outside 0..5 or a colour
  /// outside [0, 1].
  /// `style` spreads the fingers and swings the thumb (defaults: the model's own hand).
  void show(int fingers_extended, const OperatorHandPose& pose, const std::array<double, 3>& skin_rgb,
            const OperatorHandStyle& style = {});
  /// Colour of the sleeve over the forearm (linear RGB 0..1, multiplied by its fabric texture); no
  /// effect when the model has no material "operator_sleeve". @throws std::invalid_argument for a colour
  /// outside [0, 1].
  void set_sleeve_colour(const std::array<double, 3>& rgb);
  /// Moves the hand far below the world origin (out of every camera's view), keeping its finger pose.
  void hide();

  int fingers_shown() const { return shown_; }
  const OperatorHandPose& pose() const { return pose_; }
  /// Largest deviation (rad) of any hand joint from its commanded angle (to check that the pose holds).
  double max_joint_error() const;
  /// Names of the hand's joints in the order used internally.
  static const std::vector<std::string>& joint_names();

 private:
  void set_mocap(const Eigen::Vector3d& p, const Eigen::Quaterniond& q);
  MujocoWorld& world_;
  int mocap_ = -1;
  int material_ = -1, nail_material_ = -1, sleeve_material_ = -1;
  std::array<double, 3> texture_mean_{1.0, 1.0, 1.0};  // mean texel of the skin's texture per channel
  std::vector<int> qpos_, dof_;
  std::array<int, 4> finger_base_{-1, -1, -1, -1};       // bodies operator_<finger>_1 (index..little)
  std::array<double, 4> finger_abduction_{0, 0, 0, 0};   // their modelled abduction about the palm normal (rad)
  std::vector<double> target_;
  int shown_ = -1;
  OperatorHandPose pose_;
};

}  // namespace twinrig::sim
