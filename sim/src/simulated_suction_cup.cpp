#include "twinrig/sim/simulated_suction_cup.hpp"

#include <cmath>

namespace twinrig::sim {

SimulatedSuctionCup::SimulatedSuctionCup(MujocoWorld& world, SuctionCupConfig config)
    : world_(world), config_(std::move(config)) {
  const mjModel* m = world_.model();
  lip_site_ = world_.id(mjOBJ_SITE, config_.lip_site);
  cup_body_ = m->site_bodyid[lip_site_];
  for (const std::string& name : config_.parts) {
    const int body = world_.id(mjOBJ_BODY, name);
    int geom = -1;
    for (int g = m->body_geomadr[body]; g >= 0 && g < m->body_geomadr[body] + m->body_geomnum[body]; ++g)
      if (m->geom_type[g] == mjGEOM_BOX) { geom = g; break; }
    if (geom < 0) throw ModelError(world_.file().string() + ": body '" + name + "' has no box geom for the suction cup to seal on");
    const int weld = world_.id(mjOBJ_EQUALITY, "suction_" + name);
    if (m->eq_type[weld] != mjEQ_WELD || m->eq_obj1id[weld] != cup_body_ || m->eq_obj2id[weld] != body)
      throw ModelError(world_.file().string() + ": equality 'suction_" + name + "' must be a weld from body '" +
                       std::string(mj_id2name(m, mjOBJ_BODY, cup_body_)) + "' to body '" + name + "'");
    part_body_.push_back(body), part_geom_.push_back(geom), part_weld_.push_back(weld);
  }
  mjModel* mm = world_.mutable_model();
  for (int w : part_weld_) mm->eq_active[w] = 0;
}

// The part whose top face the lip touches within the seal window, -1 for none.
int SimulatedSuctionCup::sealed_part() const {
  const mjModel* m = world_.model();
  const mjData* d = world_.data();
  const double* lip = d->site_xpos + 3 * lip_site_;
  const double* lip_rot = d->site_xmat + 9 * lip_site_;
  const double cup_axis[3] = {-lip_rot[2], -lip_rot[5], -lip_rot[8]};  // the cup points along the site's -z
  for (std::size_t k = 0; k < part_geom_.size(); ++k) {
    const int g = part_geom_[k];
    const double* size = m->geom_size + 3 * g;
    const double* rot = d->geom_xmat + 9 * g;
    const double* centre = d->geom_xpos + 3 * g;
    // The box's thinnest axis is the face normal; take the face turned towards the cup.
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (size[a] < size[axis]) axis = a;
    double normal[3] = {rot[axis], rot[3 + axis], rot[6 + axis]};
    double facing = -(normal[0] * cup_axis[0] + normal[1] * cup_axis[1] + normal[2] * cup_axis[2]);
    if (facing < 0) {
      for (double& n : normal) n = -n;
      facing = -facing;
    }
    if (facing < std::cos(config_.max_tilt_rad)) continue;
    // The lip in the box frame: height above the face, and inside the face by the cup's radius.
    double rel[3] = {lip[0] - centre[0], lip[1] - centre[1], lip[2] - centre[2]};
    double local[3];
    for (int a = 0; a < 3; ++a) local[a] = rot[a] * rel[0] + rot[3 + a] * rel[1] + rot[6 + a] * rel[2];
    const double height = rel[0] * normal[0] + rel[1] * normal[1] + rel[2] * normal[2] - size[axis];
    if (height > config_.seal_above_m || height < -config_.seal_below_m) continue;
    bool inside = true;
    for (int a = 0; a < 3; ++a)
      if (a != axis && std::abs(local[a]) > size[a] - config_.cup_radius_m) inside = false;
    if (inside) return static_cast<int>(k);
  }
  return -1;
}

// Welds the part to the cup where it is now: body2's pose in body1's frame.
void SimulatedSuctionCup::attach(int k) {
  mjModel* m = world_.mutable_model();
  const mjData* d = world_.data();
  const int b1 = cup_body_, b2 = part_body_[k], w = part_weld_[k];
  double rel[3], relpos[3], q1_inverse[4], relquat[4];
  mju_sub3(rel, d->xpos + 3 * b2, d->xpos + 3 * b1);
  mju_mulMatTVec(relpos, d->xmat + 9 * b1, rel, 3, 3);
  mju_negQuat(q1_inverse, d->xquat + 4 * b1);
  mju_mulQuat(relquat, q1_inverse, d->xquat + 4 * b2);
  mjtNum* data = m->eq_data + mjNEQDATA * w;
  // MuJoCo 2.2.2 weld data: anchor (3), relative pose (position 3, quaternion 4), torque scale.
  data[0] = data[1] = data[2] = 0.0;
  mju_copy3(data + 3, relpos);
  mju_copy4(data + 6, relquat);
  data[10] = 1.0;
  m->eq_active[w] = 1;
  held_ = k;
}

void SimulatedSuctionCup::release() {
  if (held_ >= 0) world_.mutable_model()->eq_active[part_weld_[held_]] = 0;
  held_ = -1;
}

void SimulatedSuctionCup::before_step() {
  const double dt = world_.timestep();
  // Vacuum: towards the supply level while the valve is open and the lip seals (a held part keeps
  // its seal), towards atmosphere otherwise.
  const bool sealed = valve_open_ && (held_ >= 0 || sealed_part() >= 0);
  const double target = sealed ? config_.supply_vacuum_pa : 0.0;
  const double tau = sealed ? config_.rise_time_s : config_.release_time_s;
  vacuum_pa_ += (target - vacuum_pa_) * (1.0 - std::exp(-dt / tau));
  if (held_ < 0 && sealed && vacuum_pa_ >= config_.hold_vacuum_pa) attach(sealed_part());
  if (held_ >= 0 && vacuum_pa_ < config_.hold_vacuum_pa) release();
}

control::SuctionReading SimulatedSuctionCup::read() {
  return {world_.time(), vacuum_pa_, vacuum_pa_ >= config_.hold_vacuum_pa};
}

}  // namespace twinrig::sim
