#include "twinrig/sim/operator_hand.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace twinrig::sim {
namespace {

// Joint angles (rad) of the two finger states; the hinges curl towards the palm side (+y).
constexpr double kFingerExtended[3] = {0.08, 0.06, 0.04};
constexpr double kFingerCurled[3] = {1.50, 1.65, 1.10};
// Thumb: swing about the palm normal (+ away from the fingers), then two flexions.
constexpr double kThumbExtended[3] = {0.87, 0.10, 0.10};
constexpr double kThumbFolded[3] = {-0.61, 0.50, 1.20};
// The thumb folded over the curled fingers: swung less far across, bent less at its base, more at its tip.
constexpr double kThumbOverFingers[3] = {-0.30, 0.95, 0.70};
// Where hide() parks the hand: far below everything.
constexpr double kParkingDepthM = -50.0;
// Nails: this share of the skin colour, the rest a light pink (linear RGB).
constexpr double kNailSkinShare = 0.55;
constexpr double kNailPink[3] = {0.95, 0.80, 0.78};
constexpr double kNailFullLightSkin = 0.65;  // skin whose brightest channel is at least this has nails of the full pink

void check_colour(const std::array<double, 3>& rgb, const char* what) {
  for (double c : rgb)
    if (!(c >= 0.0 && c <= 1.0)) throw std::invalid_argument(std::string(what) + " colour components must be in [0, 1]");
}

}  // namespace

const std::vector<std::string>& OperatorHand::joint_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const char* f : {"thumb_0", "thumb_1", "thumb_2"}) n.push_back(std::string("operator_") + f);
    for (const char* f : {"index", "middle", "ring", "little"})
      for (int i = 1; i <= 3; ++i) n.push_back(std::string("operator_") + f + "_" + std::to_string(i));
    return n;
  }();
  return names;
}

std::array<bool, 5> extended_fingers(int k) {
  if (k < 0 || k > 5) throw std::invalid_argument("extended_fingers: k = " + std::to_string(k) + " is not in 0..5");
  // Order: thumb, index, middle, ring, little; the thumb is the fifth to extend.
  return {k >= 5, k >= 1, k >= 2, k >= 3, k >= 4};
}

OperatorHandPose hand_facing_camera(const MujocoWorld& world, const std::string& camera, double distance_m, double right_m,
                                    double up_m, double roll_rad, double pitch_rad, double yaw_rad) {
  const int cam = world.id(mjOBJ_CAMERA, camera);
  const mjData* d = world.data();
  // MuJoCo camera axes (columns of cam_xmat): x right, y up, z backwards (the camera looks along -z).
  const Eigen::Matrix3d r_cam = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->cam_xmat + 9 * cam);
  const Eigen::Vector3d p_cam(d->cam_xpos + 3 * cam);
  // Palm normal (hand y) towards the camera, fingers (hand z) up in the image, hand x = y cross z.
  Eigen::Matrix3d r0;
  r0.col(0) = -r_cam.col(0);
  r0.col(1) = r_cam.col(2);
  r0.col(2) = r_cam.col(1);
  const Eigen::Matrix3d r = r0 * Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                            Eigen::AngleAxisd(-pitch_rad, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                            Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  OperatorHandPose pose;
  pose.position = p_cam - distance_m * r_cam.col(2) + right_m * r_cam.col(0) + up_m * r_cam.col(1);
  pose.orientation = Eigen::Quaterniond(r).normalized();
  return pose;
}

void place_gesture_booth(MujocoWorld& world, const Eigen::Vector3d& position, double yaw_rad) {
  mjModel* m = world.mutable_model();
  const int b = world.id(mjOBJ_BODY, "gesture_booth");
  if (m->body_parentid[b] != 0 || m->body_jntnum[b] != 0 || m->body_mocapid[b] >= 0)
    throw ModelError(world.file().string() + ": body 'gesture_booth' must be a static child of the world body");
  for (int k = 0; k < 3; ++k) m->body_pos[3 * b + k] = position[k];
  const Eigen::Quaterniond q(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
  m->body_quat[4 * b] = q.w(), m->body_quat[4 * b + 1] = q.x(), m->body_quat[4 * b + 2] = q.y(), m->body_quat[4 * b + 3] = q.z();
  mjData* d = world.mutable_data();
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_camlight(m, d);
}

OperatorHand::OperatorHand(MujocoWorld& world) : world_(world) {
  const mjModel* m = world.model();
  const int body = world.id(mjOBJ_BODY, "operator_hand");
  mocap_ = m->body_mocapid[body];
  if (mocap_ < 0) throw ModelError(world.file().string() + ": body 'operator_hand' must be a mocap body");
  material_ = world.id(mjOBJ_MATERIAL, "operator_skin");
  nail_material_ = mj_name2id(m, mjOBJ_MATERIAL, "operator_nail");
  sleeve_material_ = mj_name2id(m, mjOBJ_MATERIAL, "operator_sleeve");
  // The skin texture's mean per channel, by which show() divides the skin colour.
  if (const int tex = m->mat_texid[material_]; tex >= 0) {
    const std::size_t n = static_cast<std::size_t>(m->tex_width[tex]) * m->tex_height[tex];
    const mjtByte* rgb = m->tex_rgb + m->tex_adr[tex];
    std::array<double, 3> sum{0, 0, 0};
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) sum[c] += rgb[3 * i + c];
    for (int c = 0; c < 3; ++c) texture_mean_[c] = n ? std::max(sum[c] / (255.0 * static_cast<double>(n)), 0.05) : 1.0;
  }
  for (const auto& name : joint_names()) {
    const int j = world.id(mjOBJ_JOINT, name);
    if (m->jnt_type[j] != mjJNT_HINGE) throw ModelError(world.file().string() + ": joint '" + name + "' must be a hinge");
    qpos_.push_back(m->jnt_qposadr[j]);
    dof_.push_back(m->jnt_dofadr[j]);
  }
  target_.assign(qpos_.size(), 0.0);
  // The fingers' base bodies and their modelled abduction (a turn about the hand's y, the palm normal).
  const char* fingers[4] = {"index", "middle", "ring", "little"};
  for (int f = 0; f < 4; ++f) {
    const int b = world.id(mjOBJ_BODY, std::string("operator_") + fingers[f] + "_1");
    const mjtNum* q = m->body_quat + 4 * b;
    if (std::abs(q[1]) > 1e-6 || std::abs(q[3]) > 1e-6)
      throw ModelError(world.file().string() + ": body 'operator_" + fingers[f] + "_1' must be turned about y only");
    finger_base_[f] = b;
    finger_abduction_[f] = 2.0 * std::atan2(q[2], q[0]);
  }
  // The model's own pose until show() is called.
  const mjData* d = world.data();
  pose_.position = Eigen::Vector3d(d->mocap_pos + 3 * mocap_);
  pose_.orientation = Eigen::Quaterniond(d->mocap_quat[4 * mocap_], d->mocap_quat[4 * mocap_ + 1],
                                         d->mocap_quat[4 * mocap_ + 2], d->mocap_quat[4 * mocap_ + 3]);
}

void OperatorHand::set_mocap(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  mjData* d = world_.mutable_data();
  for (int k = 0; k < 3; ++k) d->mocap_pos[3 * mocap_ + k] = p[k];
  const Eigen::Quaterniond u = q.normalized();
  d->mocap_quat[4 * mocap_] = u.w(), d->mocap_quat[4 * mocap_ + 1] = u.x();
  d->mocap_quat[4 * mocap_ + 2] = u.y(), d->mocap_quat[4 * mocap_ + 3] = u.z();
}

void OperatorHand::show(int fingers_extended, const OperatorHandPose& pose, const std::array<double, 3>& skin_rgb,
                        const OperatorHandStyle& style) {
  const std::array<bool, 5> ext = extended_fingers(fingers_extended);
  check_colour(skin_rgb, "OperatorHand::show: skin");
  if (!(style.spread >= 0.0 && style.spread <= 2.0)) throw std::invalid_argument("OperatorHand::show: spread must be in [0, 2]");
  if (!(std::abs(style.thumb_swing_rad) <= 0.5))
    throw std::invalid_argument("OperatorHand::show: thumb_swing_rad must be in [-0.5, 0.5]");
  mjModel* m = world_.mutable_model();
  mjData* d = world_.mutable_data();
  set_mocap(pose.position, pose.orientation);
  pose_ = pose;
  shown_ = fingers_extended;
  // Joint targets: thumb first, then index, middle, ring, little (joint_names() order).
  for (int i = 0; i < 3; ++i) target_[i] = ext[0] ? kThumbExtended[i] : style.thumb_over_fingers ? kThumbOverFingers[i] : kThumbFolded[i];
  if (ext[0]) target_[0] += style.thumb_swing_rad;
  for (int f = 0; f < 4; ++f) {
    const double half = 0.5 * style.spread * finger_abduction_[f];
    mjtNum* q = m->body_quat + 4 * finger_base_[f];
    q[0] = std::cos(half), q[1] = 0.0, q[2] = std::sin(half), q[3] = 0.0;
  }
  for (int f = 1; f < 5; ++f)
    for (int i = 0; i < 3; ++i) target_[3 * f + i] = ext[f] ? kFingerExtended[i] : kFingerCurled[i];
  for (std::size_t j = 0; j < qpos_.size(); ++j) {
    d->qpos[qpos_[j]] = target_[j];
    m->qpos_spring[qpos_[j]] = target_[j];
    d->qvel[dof_[j]] = 0.0;
  }
  // Material colour = skin / texture mean; when a channel would exceed 1, all are scaled down alike,
  // which keeps the skin's hue (a clamped red channel alone would turn light skin yellow).
  double rgba[3], peak = 1.0;
  for (int k = 0; k < 3; ++k) rgba[k] = skin_rgb[k] / texture_mean_[k], peak = std::max(peak, rgba[k]);
  for (int k = 0; k < 3; ++k) m->mat_rgba[4 * material_ + k] = static_cast<float>(rgba[k] / peak);
  m->mat_rgba[4 * material_ + 3] = 1.0f;
  // The nails' pink scales down with skin darker than a medium tone (a dark albedo also stands for a dim
  // room, where the nails are as dim as the skin around them).
  const double nail_light = std::min(1.0, std::max({skin_rgb[0], skin_rgb[1], skin_rgb[2]}) / kNailFullLightSkin);
  if (nail_material_ >= 0)
    for (int k = 0; k < 3; ++k)
      m->mat_rgba[4 * nail_material_ + k] =
          static_cast<float>(kNailSkinShare * skin_rgb[k] + (1.0 - kNailSkinShare) * kNailPink[k] * nail_light);
  // Positions of bodies, geoms, cameras and lights for a render right away.
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_camlight(m, d);
}

void OperatorHand::set_sleeve_colour(const std::array<double, 3>& rgb) {
  check_colour(rgb, "OperatorHand::set_sleeve_colour:");
  if (sleeve_material_ < 0) return;
  mjModel* m = world_.mutable_model();
  for (int k = 0; k < 3; ++k) m->mat_rgba[4 * sleeve_material_ + k] = static_cast<float>(rgb[k]);
}

void OperatorHand::hide() {
  set_mocap(Eigen::Vector3d(0, 0, kParkingDepthM), pose_.orientation);
  mj_kinematics(world_.model(), world_.mutable_data());
  mj_comPos(world_.model(), world_.mutable_data());
}

double OperatorHand::max_joint_error() const {
  double e = 0.0;
  for (std::size_t j = 0; j < qpos_.size(); ++j) e = std::max(e, std::abs(world_.data()->qpos[qpos_[j]] - target_[j]));
  return e;
}

}  // namespace twinrig::sim
