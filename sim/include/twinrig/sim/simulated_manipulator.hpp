#pragma once
// The simulated pneumatic parallel manipulator: MuJoCo carries the mechanism, one PneumaticCylinder
// per axis turns valve voltages into slider forces, and the device presents the rig's DAQ channels
// (1 um encoders, chamber pressure sensors) through control::ManipulatorIO.
#include <array>
#include <cstdint>
#include <deque>
#include <string>

#include "twinrig/control/manipulator_io.hpp"
#include "twinrig/control/parallel_kinematics.hpp"
#include "twinrig/sim/mujoco_world.hpp"
#include "twinrig/sim/pneumatic_cylinder.hpp"

namespace twinrig::sim {

struct SimulatedManipulatorConfig {
  std::array<std::string, 3> rail_joints{"rail_a", "rail_b", "rail_c"};
  std::array<std::string, 3> actuators{"cylinder_a", "cylinder_b", "cylinder_c"};
  PneumaticCylinderParams cylinder;  ///< the same cylinder and valve on every axis
  double pressure_noise_pa = 500.0;  ///< standard deviation of each pressure sensor, Pa
  double initial_pressure_pa = 4.0e5;  ///< absolute pressure of both chambers at start
  double command_delay_s = 0.0;  ///< the loop's latency: a written command reaches the valves this much later
  std::uint64_t seed = 0;
};

/// The rig as a device. Each physics step: call before_step() (integrates the chambers over the step
/// with the sliders' current motion and sets the actuator forces), then MujocoWorld::step().
/// Coulomb friction is MuJoCo's implicit frictionloss on the rail joints (set from the static
/// friction), the Stribeck drop to the sliding level and the viscous term act as explicit forces;
/// this keeps stiction exact at a 1 ms step, which an explicit smooth friction law cannot.
class SimulatedManipulator : public control::ManipulatorIO {
 public:
  /// @throws ModelError if a joint or actuator is missing or a joint is not a limited slide joint.
  SimulatedManipulator(MujocoWorld& world, SimulatedManipulatorConfig config);

  control::ManipulatorReading read() override;
  void write(const control::ManipulatorCommand& command) override;

  /// Integrates the pneumatics over the coming physics step and applies the slider forces.
  void before_step();

  /// Slider travel of axis i (m from the guide's upper end), true value (for scoring).
  double travel(int i) const;
  double velocity(int i) const;
  const PneumaticCylinder& cylinder(int i) const { return cylinders_[i]; }
  /// Restarts the chambers at the configured pressure, valves closed.
  void reset_pneumatics();
  /// Puts the mechanism at rest with the end-effector point at p (m): sliders by inverse kinematics,
  /// the platform at p, each leg's ball joint turned to point from its slider to its platform anchor;
  /// then restarts the pneumatics. @throws ModelError if p is out of reach.
  void place_at(const control::ParallelManipulatorGeometry& geometry, const Eigen::Vector3d& p);
  /// Sets each cylinder's chamber pressures (Pa, absolute), spool and command at `volts` (a replay's
  /// start from a logged sample).
  void set_chambers(const std::array<double, 3>& p1_pa, const std::array<double, 3>& p2_pa, const std::array<double, 3>& volts);

 private:
  MujocoWorld& world_;
  SimulatedManipulatorConfig config_;
  std::array<int, 3> qpos_{}, dof_{}, actuator_{};
  std::array<double, 3> travel_offset_{};
  std::array<PneumaticCylinder, 3> cylinders_;
  std::uint64_t sample_ = 0;
  struct PendingCommand {
    double due_s;
    std::array<double, 3> volts;
  };
  std::deque<PendingCommand> pending_;  // written, not yet at the valves (command_delay_s > 0)
  void apply(const std::array<double, 3>& volts);
};

/// The manipulator held still at its home pose (rail travel 0) by a stiff position loop on the cylinders'
/// actuators, with no pneumatics or controller: a scene in which the arm only has to stay out of the way.
class ManipulatorHold {
 public:
  /// @throws ModelError for missing rail joints rail_a/b/c or actuators cylinder_a/b/c.
  explicit ManipulatorHold(MujocoWorld& world);
  /// Writes the actuators' forces for the next physics step.
  void before_step();

 private:
  MujocoWorld& world_;
  std::array<int, 3> qpos_{}, dof_{}, actuator_{};
};

}  // namespace twinrig::sim
