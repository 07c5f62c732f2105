#include "twinrig/control/manipulator_controller.hpp"

#include <stdexcept>

namespace twinrig::control {

CartesianPath::CartesianPath(const Eigen::Vector3d& start, double t0)
    : end_point_(start), end_time_(t0) {}

double CartesianPath::move_to(const Eigen::Vector3d& goal, double duration) {
  if (!(duration > 0)) throw std::invalid_argument("CartesianPath::move_to: duration must be > 0");
  moves_.push_back({end_time_, end_point_, goal, QuinticTrajectory({0, 0, 0}, {1, 0, 0}, duration)});
  end_point_ = goal;
  end_time_ += duration;
  return end_time_;
}

double CartesianPath::hold(double duration) {
  if (duration < 0) throw std::invalid_argument("CartesianPath::hold: duration must be >= 0");
  end_time_ += duration;
  return end_time_;
}

void CartesianPath::stop_at(double t) {
  // Moves not begun by t are dropped; a rest at the point reached starts at t. The path before t is
  // unchanged, so the controller's central differences see no jump behind it.
  const Eigen::Vector3d here = at(t);
  while (!moves_.empty() && moves_.back().t0 >= t) moves_.pop_back();
  moves_.push_back({t, here, here, QuinticTrajectory({0, 0, 0}, {1, 0, 0}, 1e-6)});
  end_point_ = here;
  end_time_ = t;
}

Eigen::Vector3d CartesianPath::at(double t) const {
  // The last move that has started; before the first, the start point.
  for (auto it = moves_.rbegin(); it != moves_.rend(); ++it)
    if (t >= it->t0) return it->from + it->s.at(t - it->t0).position * (it->to - it->from);
  return moves_.empty() ? end_point_ : moves_.front().from;
}

ManipulatorController::ManipulatorController(ParallelManipulatorGeometry geometry, const PneumaticServoGains& gains,
                                             double piston_area_m2, double sample_time_s, double difference_step_s)
    : geometry_(std::move(geometry)),
      servos_{PneumaticAxisServo(gains, piston_area_m2, sample_time_s), PneumaticAxisServo(gains, piston_area_m2, sample_time_s),
              PneumaticAxisServo(gains, piston_area_m2, sample_time_s)},
      h_(difference_step_s) {}

std::optional<Eigen::Vector3d> ManipulatorController::measured_point(const ManipulatorReading& r) const {
  Eigen::Vector3d q;
  for (int i = 0; i < 3; ++i) q[i] = r.encoder[i] * ManipulatorIO::kEncoderMetresPerCount;
  return forward_kinematics(geometry_, q);
}

ManipulatorControlSample ManipulatorController::update(const ManipulatorReading& r, const CartesianPath& path) {
  ManipulatorControlSample s;
  s.time = r.time;
  s.p_desired = path.at(r.time);
  for (int i = 0; i < 3; ++i) s.q_measured[i] = r.encoder[i] * ManipulatorIO::kEncoderMetresPerCount;
  s.p_measured = forward_kinematics(geometry_, s.q_measured);
  const auto q = inverse_kinematics(geometry_, s.p_desired, false);
  const auto qp = inverse_kinematics(geometry_, path.at(r.time + h_), false);
  const auto qm = inverse_kinematics(geometry_, path.at(r.time - h_), false);
  if (!q || !qp || !qm) {
    s.q_desired = s.q_measured;
    return s;  // valves closed
  }
  s.q_desired = *q;
  for (int i = 0; i < 3; ++i) {
    const TrajectoryState desired{(*q)[i], ((*qp)[i] - (*qm)[i]) / (2 * h_), ((*qp)[i] - 2 * (*q)[i] + (*qm)[i]) / (h_ * h_)};
    s.command.valve_volts[i] = servos_[i].update(desired, s.q_measured[i], r.chamber1_pa[i], r.chamber2_pa[i]);
  }
  return s;
}

}  // namespace twinrig::control
