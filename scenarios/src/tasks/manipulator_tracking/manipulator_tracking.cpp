// The parallel-manipulator paper's tracking test (sec. 6, Fig. 19-23): a quintic move of the end
// effector, inverse kinematics to slider set-points, one pneumatic servo per axis at the DAQ rate,
// scored on per-axis and end-effector error (the latter by forward kinematics of the encoders).
#include <Eigen/Geometry>
#include <cmath>

#include "output/plot.hpp"
#include "core/task.hpp"
#include "tasks/manipulator_truth_log.hpp"
#include "twinrig/control/manipulator_controller.hpp"
#include "twinrig/sim/simulated_manipulator.hpp"

namespace twinrig::scenarios {
namespace {

Eigen::Vector3d vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

class ManipulatorTracking : public Task {
 public:
  ManipulatorTracking(const Scenario& sc, sim::MujocoWorld& world)
      : task_(sc.manipulator_tracking), world_(world),
        geometry_(control::load_parallel_manipulator(task_.rig.urdf)),
        device_(world, manipulator_device_config(sc.manipulator_tracking.rig, sc.seed)),
        path_(vec(task_.start), 0.0),
        controller_(geometry_, task_.rig.gains, task_.rig.cylinder.piston_area, 1.0 / task_.rig.control_rate_hz) {
    for (const auto* p : {&task_.start, &task_.goal})
      if (!control::inverse_kinematics(geometry_, vec(*p)))
        throw ScenarioError(sc.file.string() + ": task: point (" + std::to_string((*p)[0]) + ", " + std::to_string((*p)[1]) +
                            ", " + std::to_string((*p)[2]) + ") m is outside the manipulator's workspace");
    control_every_ = std::max(1LL, std::llround(1.0 / (task_.rig.control_rate_hz * world.timestep())));
    path_.hold(task_.hold_before_s);
    path_.move_to(vec(task_.goal), task_.move_time_s);
    device_.place_at(geometry_, vec(task_.start));
    tcp_site_ = world_.id(mjOBJ_SITE, "tcp");
  }

  void set_output(const std::filesystem::path& out_dir, bool record) override {
    if (!record) return;
    log_file_ = std::make_unique<control::RigLogWriter>(out_dir / "manipulator_log.csv", control::manipulator_log_columns(),
                                                        "twinrig manipulator log (docs/rig_logs.md): manipulator_tracking's test move");
    truth_file_ = std::make_unique<ManipulatorTruthLog>(out_dir / "manipulator_truth.csv");
  }

  void before_step(long long step) override {
    if (step % control_every_ == 0) control();
    device_.before_step();
  }

  void finish(std::map<std::string, double>& metrics, const std::filesystem::path& out_dir,
              std::map<std::string, std::string>& outputs) override {
    // Scored from the start of the move to the end of the run (the hold before it only settles).
    const char* names[3] = {"a", "b", "c"};
    std::array<double, 3> sum2{}, worst{};
    double ee2 = 0, ee_worst = 0, true2 = 0, true_worst = 0, saturated = 0;
    long long n = 0;
    for (const Sample& s : log_) {
      if (s.t < task_.hold_before_s) continue;
      ++n;
      for (int i = 0; i < 3; ++i) {
        const double e = s.q_measured[i] - s.q_desired[i];
        sum2[i] += e * e;
        worst[i] = std::max(worst[i], std::abs(e));
        saturated += (s.volts[i] <= 0.0 || s.volts[i] >= 10.0) / 3.0;
      }
      const double e = (s.p_fk - s.p_desired).norm(), et = (s.p_true - s.p_desired).norm();
      ee2 += e * e, ee_worst = std::max(ee_worst, e);
      true2 += et * et, true_worst = std::max(true_worst, et);
    }
    const double nan = std::nan("");
    for (int i = 0; i < 3; ++i) {
      metrics[std::string("axis_") + names[i] + ".rms_error_mm"] = n ? 1e3 * std::sqrt(sum2[i] / n) : nan;
      metrics[std::string("axis_") + names[i] + ".max_error_mm"] = n ? 1e3 * worst[i] : nan;
    }
    metrics["end_effector.rms_error_mm"] = n ? 1e3 * std::sqrt(ee2 / n) : nan;
    metrics["end_effector.max_error_mm"] = n ? 1e3 * ee_worst : nan;
    metrics["end_effector.final_error_mm"] = log_.empty() ? nan : 1e3 * (log_.back().p_fk - log_.back().p_desired).norm();
    metrics["end_effector_true.rms_error_mm"] = n ? 1e3 * std::sqrt(true2 / n) : nan;
    metrics["end_effector_true.max_error_mm"] = n ? 1e3 * true_worst : nan;
    metrics["valve.saturated_fraction"] = n ? saturated / n : nan;
    metrics["controller.steps"] = static_cast<double>(log_.size());
    if (log_file_) {
      log_file_->close();
      truth_file_->close();
      outputs["manipulator_log"] = "manipulator_log.csv";
      outputs["manipulator_truth"] = "manipulator_truth.csv";
    }
    write_plots(out_dir, outputs);
  }

 private:
  struct Sample {
    double t;
    Eigen::Vector3d q_desired, q_measured, p_desired, p_fk, p_true;
    std::array<double, 3> volts;
  };

  // One DAQ sample: read, the Cartesian servo (inverse kinematics and one pneumatic servo per axis), write.
  void control() {
    const control::ManipulatorReading reading = device_.read();
    const control::ManipulatorControlSample c = controller_.update(reading, path_);
    device_.write(c.command);
    if (log_file_) {
      log_file_->row(control::manipulator_log_row(reading, c.command, {c.q_desired[0], c.q_desired[1], c.q_desired[2]},
                                                  {c.p_desired[0], c.p_desired[1], c.p_desired[2]}));
      truth_file_->row(world_.time(), device_);
    }
    log_.push_back({c.time, c.q_desired, c.q_measured, c.p_desired, c.p_measured ? *c.p_measured : Eigen::Vector3d::Constant(std::nan("")),
                    Eigen::Vector3d(world_.data()->site_xpos + 3 * tcp_site_), c.command.valve_volts});
  }

  void write_plots(const std::filesystem::path& out, std::map<std::string, std::string>& outputs) const {
    if (log_.empty()) return;
    std::vector<Panel> axes;
    const char* names[3] = {"A", "B", "C"};
    for (int i = 0; i < 3; ++i) {
      Series desired{"desired", {}, {}, 0xd62728}, measured{"measured", {}, {}, 0x1f77b4};
      for (const Sample& s : log_) {
        desired.x.push_back(s.t), desired.y.push_back(1e3 * s.q_desired[i]);
        measured.x.push_back(s.t), measured.y.push_back(1e3 * s.q_measured[i]);
      }
      axes.push_back({std::string("axis ") + names[i] + ": slider travel", "t [s]", "mm", {desired, measured}});
    }
    write_plot(out / "tracking_axes.png", axes);
    Series ex{"x", {}, {}, 0xd62728}, ey{"y", {}, {}, 0x2ca02c}, ez{"z", {}, {}, 0x1f77b4}, en{"|e|", {}, {}, 0x000000};
    Series dx{"x", {}, {}, 0xd62728}, dy{"y", {}, {}, 0x2ca02c}, dz{"z", {}, {}, 0x1f77b4};
    for (const Sample& s : log_) {
      const Eigen::Vector3d e = 1e3 * (s.p_fk - s.p_desired);
      for (Series* v : {&ex, &ey, &ez, &en, &dx, &dy, &dz}) v->x.push_back(s.t);
      ex.y.push_back(e.x()), ey.y.push_back(e.y()), ez.y.push_back(e.z()), en.y.push_back(e.norm());
      dx.y.push_back(1e3 * s.p_desired.x()), dy.y.push_back(1e3 * s.p_desired.y()), dz.y.push_back(1e3 * s.p_desired.z());
    }
    write_plot(out / "tracking_end_effector.png",
               {{"end effector: desired trajectory (quintic, eq. 19)", "t [s]", "mm", {dx, dy, dz}},
                {"end-effector error: forward kinematics of the encoders - desired", "t [s]", "mm", {ex, ey, ez, en}}});
    outputs["plot_axes"] = "tracking_axes.png";
    outputs["plot_end_effector"] = "tracking_end_effector.png";
  }

  const ManipulatorTrackingTask& task_;
  sim::MujocoWorld& world_;
  control::ParallelManipulatorGeometry geometry_;
  sim::SimulatedManipulator device_;
  control::CartesianPath path_;
  control::ManipulatorController controller_;
  std::unique_ptr<control::RigLogWriter> log_file_;  // with --record: the rig's log and the twin's truth
  std::unique_ptr<ManipulatorTruthLog> truth_file_;
  long long control_every_ = 1;
  int tcp_site_ = 0;
  std::vector<Sample> log_;
};

}  // namespace

std::unique_ptr<Task> make_manipulator_tracking(const Scenario& sc, sim::MujocoWorld& world) {
  return std::make_unique<ManipulatorTracking>(sc, world);
}

}  // namespace twinrig::scenarios
