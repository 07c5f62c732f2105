#pragma once
// The manipulator's motion layer: Cartesian paths made of the paper's quintic moves (eq. 19 on each
// axis) and the controller that turns a path into valve commands at the DAQ rate (inverse kinematics
// to slider set-points, one pneumatic servo per axis).
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "twinrig/control/manipulator_io.hpp"
#include "twinrig/control/parallel_kinematics.hpp"
#include "twinrig/control/pneumatic_servo.hpp"
#include "twinrig/control/quintic_trajectory.hpp"

namespace twinrig::control {

/// End-effector path (m, manipulator frame, seconds on the DAQ clock): rest-to-rest quintic moves and
/// holds queued one after another, held at the last point after its end.
class CartesianPath {
 public:
  /// A path resting at `start` from time `t0`.
  CartesianPath(const Eigen::Vector3d& start, double t0);

  /// Appends a move from the path's end point to `goal` lasting `duration` (> 0) s; returns its end time.
  double move_to(const Eigen::Vector3d& goal, double duration);
  /// Appends a hold at the end point; returns its end time.
  double hold(double duration);
  /// Drops everything after time t and rests where the path is at t (an emergency or guarded stop).
  void stop_at(double t);

  /// Set-point position at time t.
  Eigen::Vector3d at(double t) const;
  double end_time() const { return end_time_; }
  const Eigen::Vector3d& end_point() const { return end_point_; }

 private:
  struct Move {
    double t0;
    Eigen::Vector3d from, to;
    QuinticTrajectory s;  // path parameter 0..1 on the straight line from -> to
  };
  std::vector<Move> moves_;
  Eigen::Vector3d end_point_;
  double end_time_;
};

/// One controller sample, for logging and scoring.
struct ManipulatorControlSample {
  double time = 0.0;
  Eigen::Vector3d p_desired, q_desired, q_measured;  ///< m
  std::optional<Eigen::Vector3d> p_measured;          ///< forward kinematics of the encoders, m
  ManipulatorCommand command;
};

/// The Cartesian servo: every DAQ sample, slider set-points by inverse kinematics of the path (velocity
/// and acceleration by central differences of it over `difference_step_s`), and one PneumaticAxisServo
/// per axis from its encoder and chamber pressures. Does not allocate in update().
class ManipulatorController {
 public:
  ManipulatorController(ParallelManipulatorGeometry geometry, const PneumaticServoGains& gains, double piston_area_m2,
                        double sample_time_s, double difference_step_s = 1e-3);

  /// One DAQ sample. A set-point outside the workspace holds the valves closed (5 V).
  ManipulatorControlSample update(const ManipulatorReading& reading, const CartesianPath& path);

  const ParallelManipulatorGeometry& geometry() const { return geometry_; }
  /// End-effector point by forward kinematics of a reading's encoders.
  std::optional<Eigen::Vector3d> measured_point(const ManipulatorReading& reading) const;

 private:
  ParallelManipulatorGeometry geometry_;
  std::array<PneumaticAxisServo, 3> servos_;
  double h_;
};

}  // namespace twinrig::control
