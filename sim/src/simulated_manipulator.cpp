#include "twinrig/sim/simulated_manipulator.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "twinrig/sim/structured_light.hpp"

namespace twinrig::sim {

SimulatedManipulator::SimulatedManipulator(MujocoWorld& world, SimulatedManipulatorConfig config)
    : world_(world), config_(std::move(config)),
      cylinders_{PneumaticCylinder(config_.cylinder), PneumaticCylinder(config_.cylinder), PneumaticCylinder(config_.cylinder)} {
  mjModel* m = world_.mutable_model();
  for (int i = 0; i < 3; ++i) {
    const int j = world_.id(mjOBJ_JOINT, config_.rail_joints[i]);
    if (m->jnt_type[j] != mjJNT_SLIDE || !m->jnt_limited[j])
      throw ModelError(world_.file().string() + ": joint '" + config_.rail_joints[i] + "' must be a limited slide joint");
    qpos_[i] = m->jnt_qposadr[j];
    dof_[i] = m->jnt_dofadr[j];
    actuator_[i] = world_.id(mjOBJ_ACTUATOR, config_.actuators[i]);
    // The joint's range is the guide's stroke: travel 0 at its lower end.
    travel_offset_[i] = -m->jnt_range[2 * j];
    const double range = m->jnt_range[2 * j + 1] - m->jnt_range[2 * j];
    if (std::abs(range - config_.cylinder.stroke) > 1e-6)
      throw ModelError(world_.file().string() + ": joint '" + config_.rail_joints[i] + "' range does not match the cylinder stroke");
    // Friction: static level implicit in MuJoCo, the rest explicit (see the class comment).
    m->dof_frictionloss[dof_[i]] = config_.cylinder.static_friction;
    m->dof_damping[dof_[i]] = config_.cylinder.viscous_friction + config_.cylinder.viscous_damping;
  }
  reset_pneumatics();
}

void SimulatedManipulator::reset_pneumatics() {
  pending_.clear();
  for (int i = 0; i < 3; ++i)
    cylinders_[i].reset(travel(i) - 0.5 * config_.cylinder.stroke, config_.initial_pressure_pa, config_.initial_pressure_pa);
}

void SimulatedManipulator::set_chambers(const std::array<double, 3>& p1, const std::array<double, 3>& p2, const std::array<double, 3>& volts) {
  const PneumaticCylinderParams& c = config_.cylinder;
  pending_.clear();
  for (int i = 0; i < 3; ++i)  // a sensor's reading may lie past the model's supply: clamped into its range
    cylinders_[i].reset(travel(i) - 0.5 * c.stroke, std::clamp(p1[i], c.exhaust_pressure, c.supply_pressure),
                        std::clamp(p2[i], c.exhaust_pressure, c.supply_pressure), volts[i]);
}

void SimulatedManipulator::place_at(const control::ParallelManipulatorGeometry& geometry, const Eigen::Vector3d& p) {
  const mjModel* m = world_.model();
  mjData* d = world_.mutable_data();
  const auto q = control::inverse_kinematics(geometry, p);
  if (!q)
    throw ModelError(world_.file().string() + ": end-effector point (" + std::to_string(p.x()) + ", " + std::to_string(p.y()) +
                     ", " + std::to_string(p.z()) + ") m is out of the manipulator's reach");
  const char* names[3] = {"a", "b", "c"};
  for (int i = 0; i < 3; ++i) {
    const control::ParallelAxis& a = geometry.axes[i];
    const int rail = world_.id(mjOBJ_JOINT, a.joint);
    d->qpos[m->jnt_qposadr[rail]] = (*q)[i] + m->jnt_range[2 * rail];  // joint 0 = travel -range_lower
    const int leg = world_.id(mjOBJ_BODY, std::string("leg_") + names[i]);
    const Eigen::Quaterniond ref(m->body_quat[4 * leg], m->body_quat[4 * leg + 1], m->body_quat[4 * leg + 2], m->body_quat[4 * leg + 3]);
    const Eigen::Vector3d home_dir = ref * Eigen::Vector3d(0, 0, -1);
    const Eigen::Vector3d slider_ball = a.rail_base + (*q)[i] * a.rail_axis + a.ball;
    const Eigen::Vector3d dir = (p + a.anchor - slider_ball).normalized();
    const Eigen::Quaterniond ball = ref.conjugate() * Eigen::Quaterniond::FromTwoVectors(home_dir, dir) * ref;
    const int adr = m->jnt_qposadr[world_.id(mjOBJ_JOINT, std::string("leg_") + names[i] + "_ball")];
    d->qpos[adr] = ball.w(), d->qpos[adr + 1] = ball.x(), d->qpos[adr + 2] = ball.y(), d->qpos[adr + 3] = ball.z();
  }
  for (int k = 0; k < 3; ++k) d->qpos[m->jnt_qposadr[world_.id(mjOBJ_JOINT, std::string("platform_") + "xyz"[k])]] = p[k];
  world_.forward();
  reset_pneumatics();
}

double SimulatedManipulator::travel(int i) const { return world_.data()->qpos[qpos_[i]] + travel_offset_[i]; }
double SimulatedManipulator::velocity(int i) const { return world_.data()->qvel[dof_[i]]; }

control::ManipulatorReading SimulatedManipulator::read() {
  control::ManipulatorReading r;
  r.time = world_.time();
  const std::uint64_t n = sample_++;
  for (int i = 0; i < 3; ++i) {
    // 1 um optical encoder: the count is the travel floored to whole micrometres.
    r.encoder[i] = static_cast<std::int64_t>(std::floor(travel(i) / kEncoderMetresPerCount));
    const auto noise = [&](unsigned stream) {
      return config_.pressure_noise_pa * counter_normal(config_.seed, n, static_cast<std::uint64_t>(i), stream);
    };
    r.chamber1_pa[i] = cylinders_[i].p1() + noise(0);
    r.chamber2_pa[i] = cylinders_[i].p2() + noise(1);
  }
  return r;
}

void SimulatedManipulator::write(const control::ManipulatorCommand& command) {
  std::array<double, 3> volts;
  for (int i = 0; i < 3; ++i) volts[i] = std::isfinite(command.valve_volts[i]) ? command.valve_volts[i] : kValveCentreVolts;
  if (config_.command_delay_s > 0.0)
    pending_.push_back({world_.time() + config_.command_delay_s, volts});
  else
    apply(volts);
}

void SimulatedManipulator::apply(const std::array<double, 3>& volts) {
  for (int i = 0; i < 3; ++i) cylinders_[i].set_command(volts[i]);
}

void SimulatedManipulator::before_step() {
  const double dt = world_.timestep();
  // A delayed command reaches the valves at the first step at or after its due time (half a step of slack
  // for the clock's round-off).
  while (!pending_.empty() && pending_.front().due_s <= world_.time() + 0.5 * dt) {
    apply(pending_.front().volts);
    pending_.pop_front();
  }
  const PneumaticCylinderParams& p = config_.cylinder;
  mjData* d = world_.mutable_data();
  for (int i = 0; i < 3; ++i) {
    const double x = travel(i) - 0.5 * p.stroke, v = velocity(i);
    cylinders_[i].step(dt, x, v);
    // Stribeck: MuJoCo applies the static level; moving, the friction drops towards Coulomb.
    const double drop = (p.static_friction - p.coulomb_friction) * (1.0 - std::exp(-(v / p.stribeck_velocity) * (v / p.stribeck_velocity)));
    d->ctrl[actuator_[i]] = cylinders_[i].pneumatic_force() + std::copysign(drop, v);
  }
}

ManipulatorHold::ManipulatorHold(MujocoWorld& world) : world_(world) {
  const char* axes[] = {"a", "b", "c"};
  for (std::size_t i = 0; i < 3; ++i) {
    const int j = world.id(mjOBJ_JOINT, std::string("rail_") + axes[i]);
    qpos_[i] = world.model()->jnt_qposadr[j];
    dof_[i] = world.model()->jnt_dofadr[j];
    actuator_[i] = world.id(mjOBJ_ACTUATOR, std::string("cylinder_") + axes[i]);
  }
}

void ManipulatorHold::before_step() {
  mjData* d = world_.mutable_data();
  for (std::size_t i = 0; i < 3; ++i)
    d->ctrl[actuator_[i]] = std::clamp(-2e4 * d->qpos[qpos_[i]] - 400.0 * d->qvel[dof_[i]], -1000.0, 1000.0);
}

}  // namespace twinrig::sim
