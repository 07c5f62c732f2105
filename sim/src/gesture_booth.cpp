#include "twinrig/sim/gesture_booth.hpp"

#include <algorithm>

namespace twinrig::sim {

GestureBooth::GestureBooth(MujocoWorld& world, const std::string& camera, const perception::CameraIntrinsics& k)
    : world_(world), k_(k) {
  const mjModel* m = world.model();
  backdrop_material_ = world.id(mjOBJ_MATERIAL, "gesture_backdrop");
  backdrop_texture_ = m->mat_texid[backdrop_material_];
  backdrop_repeat_[0] = m->mat_texrepeat[2 * backdrop_material_], backdrop_repeat_[1] = m->mat_texrepeat[2 * backdrop_material_ + 1];
  wall_texture_ = mj_name2id(m, mjOBJ_TEXTURE, "gesture_wall");
  for (int i = 0;; ++i) {
    const std::string name = "gesture_distractor_" + std::to_string(i);
    const int g = mj_name2id(m, mjOBJ_GEOM, name.c_str());
    if (g < 0) break;
    if (m->geom_matid[g] < 0) throw ModelError(world.file().string() + ": geom '" + name + "' needs its own material");
    distractors_.push_back(g);
    distractor_materials_.push_back(m->geom_matid[g]);
  }
  for (int g = 0; g < m->ngeom; ++g) {
    const char* body = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[g]);
    if (body && std::string(body).rfind("operator_", 0) == 0) hand_geoms_.push_back(g);
  }
  // The webcam's pose (MuJoCo cameras look along -z with y up; the image's y points down).
  world.forward();
  const int cam = world.id(mjOBJ_CAMERA, camera);
  const mjData* d = world.data();
  for (int i = 0; i < 3; ++i) {
    r_wc_(i, 0) = d->cam_xmat[9 * cam + 3 * i];
    r_wc_(i, 1) = -d->cam_xmat[9 * cam + 3 * i + 1];
    r_wc_(i, 2) = -d->cam_xmat[9 * cam + 3 * i + 2];
    p_wc_[i] = d->cam_xpos[3 * cam + i];
  }
  for (int g : distractors_) distractor_depth_.push_back(to_camera(Eigen::Vector3d(d->geom_xpos + 3 * g)).z());
  base_light_.assign(m->light_diffuse, m->light_diffuse + 3 * m->nlight);
  for (int c = 0; c < 3; ++c) base_head_ambient_[c] = m->vis.headlight.ambient[c], base_head_diffuse_[c] = m->vis.headlight.diffuse[c];
}

void GestureBooth::set_backdrop(const std::array<double, 3>& rgb, BackdropTexture texture) {
  mjModel* m = world_.mutable_model();
  for (int c = 0; c < 3; ++c) m->mat_rgba[4 * backdrop_material_ + c] = static_cast<float>(rgb[static_cast<std::size_t>(c)]);
  const bool wall = texture == BackdropTexture::kWall && wall_texture_ >= 0;
  m->mat_texid[backdrop_material_] = wall ? wall_texture_ : texture == BackdropTexture::kChecker ? backdrop_texture_ : -1;
  m->mat_texrepeat[2 * backdrop_material_] = wall ? 1.0f : backdrop_repeat_[0];
  m->mat_texrepeat[2 * backdrop_material_ + 1] = wall ? 1.0f : backdrop_repeat_[1];
}

void GestureBooth::set_light(double factor) {
  mjModel* m = world_.mutable_model();
  for (std::size_t i = 0; i < base_light_.size(); ++i) m->light_diffuse[i] = static_cast<float>(factor * base_light_[i]);
  for (int c = 0; c < 3; ++c) {
    m->vis.headlight.ambient[c] = static_cast<float>(factor * base_head_ambient_[c]);
    m->vis.headlight.diffuse[c] = static_cast<float>(factor * base_head_diffuse_[c]);
  }
}

std::vector<GestureBooth::Segment> GestureBooth::hand_footprint() const {
  const mjModel* m = world_.model();
  const mjData* d = world_.data();
  std::vector<Segment> out;
  for (int g : hand_geoms_) {
    const Eigen::Vector3d c(d->geom_xpos + 3 * g);
    const Eigen::Vector3d axis(d->geom_xmat[9 * g + 2], d->geom_xmat[9 * g + 5], d->geom_xmat[9 * g + 8]);
    const double* s = m->geom_size + 3 * g;
    Eigen::Vector3d a = c, b = c;
    double radius = s[0];
    if (m->geom_type[g] == mjGEOM_CAPSULE)
      a = c - s[1] * axis, b = c + s[1] * axis;
    else
      radius = Eigen::Vector3d(s[0], s[1], s[2]).norm();
    const Eigen::Vector3d ca = to_camera(a), cb = to_camera(b);
    if (ca.z() <= 0.01 || cb.z() <= 0.01) continue;
    out.push_back({k_.project(ca), k_.project(cb), k_.fx * radius / std::min(ca.z(), cb.z())});
  }
  return out;
}

void GestureBooth::place_distractors(int count, double radius_min_m, double radius_max_m, const std::vector<std::array<double, 3>>& tones,
                                     double margin_px, perception::SplitMix64& rng) {
  mjModel* m = world_.mutable_model();
  const std::vector<Segment> hand = hand_footprint();
  for (std::size_t j = 0; j < distractors_.size(); ++j) {
    const int geom = distractors_[j];
    Eigen::Vector3d world_pos(0, 0, -50.0);  // parked out of view unless placed
    if (static_cast<int>(j) < count) {
      const double z = distractor_depth_[j];
      const double radius = rng.uniform(radius_min_m, radius_max_m);
      const double r_px = k_.fx * radius / z;
      for (int attempt = 0; attempt < 200; ++attempt) {
        const double v = rng.uniform(r_px + 2, k_.height - r_px - 2);
        const double u = rng.uniform(r_px + 2, k_.width - r_px - 2);
        const Eigen::Vector2d p(u, v);
        bool clear = true;
        for (const Segment& s : hand) {
          const Eigen::Vector2d ab = s.b - s.a;
          const double t = ab.squaredNorm() > 0 ? std::clamp((p - s.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
          if ((p - (s.a + t * ab)).norm() < r_px + s.radius + margin_px) clear = false;
        }
        if (!clear) continue;
        world_pos = r_wc_ * k_.back_project(p.x(), p.y(), z) + p_wc_;
        m->geom_size[3 * geom] = radius;
        const auto& tone = tones[rng.below(tones.size())];
        const int mat = distractor_materials_[j];
        for (int c = 0; c < 3; ++c)
          m->mat_rgba[4 * mat + c] = static_cast<float>(std::clamp(tone[static_cast<std::size_t>(c)] * rng.uniform(0.9, 1.1), 0.0, 1.0));
        break;
      }
    }
    // geom_pos is in the frame of the geom's body (the booth).
    const mjData* d = world_.data();
    const int body = m->geom_bodyid[geom];
    const Eigen::Matrix3d r_body = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * body);
    const Eigen::Vector3d local = r_body.transpose() * (world_pos - Eigen::Vector3d(d->xpos + 3 * body));
    for (int c = 0; c < 3; ++c) m->geom_pos[3 * geom + c] = local[c];
  }
  mj_kinematics(m, world_.mutable_data());
}

}  // namespace twinrig::sim
