#include "twinrig/sim/sliced_object.hpp"

namespace twinrig::sim {

SlicedObject::SlicedObject(MujocoWorld& world) : world_(world) {
  const mjModel* m = world.model();
  for (int i = 0;; ++i) {
    const int b = mj_name2id(m, mjOBJ_BODY, ("slice_" + std::to_string(i)).c_str());
    if (b < 0) break;
    slices_.push_back(b);
    if (i > 0) joints_.push_back("gap_" + std::to_string(i));
  }
  if (slices_.size() < 2) throw ModelError(world.file().string() + ": the object needs bodies slice_0, slice_1, ...");
  slice_geom_ = world.id(mjOBJ_GEOM, "slice_0");
  slice_half_ = m->geom_size[3 * slice_geom_ + 1];
}

void SlicedObject::lock() {
  mjModel* m = world_.mutable_model();
  for (const auto& j : joints_) {
    const int id = world_.id(mjOBJ_JOINT, j);
    m->jnt_limited[id] = 1;
    m->jnt_range[2 * id] = -1e-5, m->jnt_range[2 * id + 1] = 1e-5;
    m->jnt_solref[mjNREF * id] = 2 * m->opt.timestep;  // as stiff as the step allows
    m->jnt_solimp[mjNIMP * id] = 0.99, m->jnt_solimp[mjNIMP * id + 1] = 0.999;
  }
}

void SlicedObject::set_colour(const std::array<double, 3>& rgb) {
  mjModel* m = world_.mutable_model();
  const int mat = mj_name2id(m, mjOBJ_MATERIAL, "object");
  if (mat >= 0)
    for (int c = 0; c < 3; ++c) m->mat_rgba[4 * mat + c] = static_cast<float>(rgb[static_cast<std::size_t>(c)]);
}

void SlicedObject::displace(double dx, double dy, double yaw) {
  const mjModel* m = world_.model();
  double* q = world_.mutable_data()->qpos + m->jnt_qposadr[world_.id(mjOBJ_JOINT, "object_free")];
  // The object turns about its centre (slice_0 is one end of the row along y; the slices' pitch is
  // slice_1's offset from slice_0).
  const double pitch = m->body_pos[3 * slices_[1] + 1];
  const double cx = q[0], cy = q[1] + (static_cast<double>(slices_.size()) - 1) / 2 * pitch;
  const double ex = q[0] - cx, ey = q[1] - cy;
  q[0] = cx + dx + std::cos(yaw) * ex - std::sin(yaw) * ey;
  q[1] = cy + dy + std::sin(yaw) * ex + std::cos(yaw) * ey;
  const double qz[4] = {std::cos(yaw / 2), 0, 0, std::sin(yaw / 2)};
  double out[4];
  mju_mulQuat(out, qz, q + 3);
  for (int k = 0; k < 4; ++k) q[3 + k] = out[k];
}

double SlicedObject::length() const {
  const mjData* d = world_.data();
  const int a = slices_.front(), b = slices_.back();
  const double* r = d->xmat + 9 * a;  // slice_0's frame; its y axis is the squeeze axis
  double proj = 0;
  for (int k = 0; k < 3; ++k) proj += (d->xpos[3 * b + k] - d->xpos[3 * a + k]) * r[3 * k + 1];
  return proj + 2 * slice_half_;
}

Eigen::Vector3d SlicedObject::top_centre() const {
  const mjData* d = world_.data();
  Eigen::Vector3d top = Eigen::Vector3d::Zero();
  for (int b : slices_) top += Eigen::Vector3d(d->xpos + 3 * b);
  top /= static_cast<double>(slices_.size());
  const int g = slice_geom_;
  return top + Eigen::Vector3d(d->geom_xmat[9 * g + 2], d->geom_xmat[9 * g + 5], d->geom_xmat[9 * g + 8]) * world_.model()->geom_size[3 * g + 2];
}

void scale_lights(MujocoWorld& world, double factor) {
  mjModel* m = world.mutable_model();
  for (int i = 0; i < 3 * m->nlight; ++i) m->light_diffuse[i] = static_cast<float>(m->light_diffuse[i] * factor);
  for (int k = 0; k < 3; ++k) {
    m->vis.headlight.ambient[k] = static_cast<float>(m->vis.headlight.ambient[k] * factor);
    m->vis.headlight.diffuse[k] = static_cast<float>(m->vis.headlight.diffuse[k] * factor);
  }
}

}  // namespace twinrig::sim
