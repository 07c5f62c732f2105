#include "identification/identify_manipulator.hpp"

#include <Eigen/Dense>
#include <atomic>
#include <cmath>
#include <thread>
#include <cstdio>
#include <limits>

#include "core/task.hpp"
#include "identification/log_space_fit.hpp"
#include "twinrig/control/parallel_kinematics.hpp"
#include "twinrig/sim/mujoco_world.hpp"
#include "twinrig/sim/simulated_manipulator.hpp"

namespace twinrig::scenarios {
// Named so that a unity build's other identification (the material's) keeps its own names.
namespace manipulator_fit {
namespace {

constexpr const char* kAxes[3] = {"a", "b", "c"};

// A fitted parameter: its key, unit, bounds (the schema's, narrowed where a pneumatic rig cannot be) and
// its place in the cylinder's parameters; fitted in log space (all are positive scales).
struct Fitted {
  const char* key;
  const char* unit;
  double low, high;
  double sim::PneumaticCylinderParams::*field;
};
const Fitted kFitted[] = {
    {"supply_pressure", "Pa", 1.5e5, 1.2e6, &sim::PneumaticCylinderParams::supply_pressure},
    {"coulomb_friction", "N", 0.5, 500.0, &sim::PneumaticCylinderParams::coulomb_friction},
    {"static_friction", "N", 0.5, 500.0, &sim::PneumaticCylinderParams::static_friction},
    {"spool_time_constant", "s", 2e-4, 0.1, &sim::PneumaticCylinderParams::spool_time_constant},
    {"dead_volume", "m^3", 1e-7, 1e-3, &sim::PneumaticCylinderParams::dead_volume_1},
};
constexpr int kParameters = 5;
// A parameter counts as identified when its 95 % interval is within this fraction of its value.
constexpr double kIdentifiableHalfWidth = 0.5;

struct LoggedRun {
  std::vector<std::array<double, 3>> volts, travel, p1, p2;
};

LoggedRun logged(const control::RigLogTable& log) {
  LoggedRun r;
  const std::size_t n = log.rows();
  r.volts.resize(n), r.travel.resize(n), r.p1.resize(n), r.p2.resize(n);
  for (int i = 0; i < 3; ++i) {
    const std::string a = kAxes[i];
    const auto& v = log.column("valve_" + a + "_v");
    const auto& e = log.column("encoder_" + a + "_counts");
    const auto& p1 = log.column("p1_" + a + "_pa");
    const auto& p2 = log.column("p2_" + a + "_pa");
    for (std::size_t k = 0; k < n; ++k) {
      r.volts[k][i] = v[k];
      r.travel[k][i] = (e[k] + 0.5) * control::ManipulatorIO::kEncoderMetresPerCount;  // the count's centre
      r.p1[k][i] = p1[k], r.p2[k][i] = p2[k];
    }
  }
  return r;
}

// The logged commands replayed open loop on the twin with `cylinder`: the state at every sample.
struct Replay {
  bool diverged = false;
  std::string why;
  std::vector<std::array<double, 3>> travel, p1, p2;
};

class Replayer {
 public:
  /// `where_first`: "file:line" of the log's first sample, for its errors.
  Replayer(const Scenario& sc, const LoggedRun& run, int steps_per_sample, const std::string& where_first)
      : sc_(sc), run_(run), steps_(steps_per_sample), geometry_(control::load_parallel_manipulator(sc.manipulator_tracking.rig.urdf)) {
    const Eigen::Vector3d q0(run.travel[0][0], run.travel[0][1], run.travel[0][2]);
    const auto p0 = control::forward_kinematics(geometry_, q0);
    if (!p0)
      throw control::RigLogError(where_first + ": column 'encoder_a_counts': the first sample's encoders (" + std::to_string(q0[0]) + ", " +
                                 std::to_string(q0[1]) + ", " + std::to_string(q0[2]) + ") m are no pose of the manipulator");
    start_ = *p0;
    p1_ = run.p1[0], p2_ = run.p2[0];
  }

  /// The chambers' pressures the replay starts from (default: the first sample's readings).
  void set_start_pressures(const std::array<double, 3>& p1, const std::array<double, 3>& p2) { p1_ = p1, p2_ = p2; }
  const std::array<double, 3>& start_p1() const { return p1_; }
  const std::array<double, 3>& start_p2() const { return p2_; }

  /// The first `samples` samples (0: all).
  Replay replay(const sim::PneumaticCylinderParams& cylinder, std::size_t samples = 0) const {
    Replay out;
    const std::size_t n = samples ? std::min(samples, run_.volts.size()) : run_.volts.size();
    out.travel.resize(n), out.p1.resize(n), out.p2.resize(n);
    try {
      sim::MujocoWorld world(*sim::cached_model(sc_.model), sc_.model, sc_.timestep_s);
      ManipulatorRig rig = sc_.manipulator_tracking.rig;
      rig.cylinder = cylinder;
      sim::SimulatedManipulator arm(world, manipulator_device_config(rig, sc_.seed));
      arm.place_at(geometry_, start_);
      arm.set_chambers(p1_, p2_, run_.volts[0]);
      for (std::size_t k = 0; k < n; ++k) {
        for (int i = 0; i < 3; ++i) {
          out.travel[k][i] = arm.travel(i);
          out.p1[k][i] = arm.cylinder(i).p1(), out.p2[k][i] = arm.cylinder(i).p2();
        }
        control::ManipulatorCommand c;
        c.valve_volts = run_.volts[k];
        arm.write(c);
        for (int s = 0; s < steps_; ++s) {
          arm.before_step();
          world.step();
        }
      }
    } catch (const std::exception& e) {
      out.diverged = true;
      out.why = e.what();
    }
    return out;
  }

 private:
  const Scenario& sc_;
  const LoggedRun& run_;
  int steps_;
  control::ParallelManipulatorGeometry geometry_;
  Eigen::Vector3d start_;
  std::array<double, 3> p1_{}, p2_{};
};

sim::PneumaticCylinderParams with(const sim::PneumaticCylinderParams& base, const std::array<double, kParameters>& theta) {
  sim::PneumaticCylinderParams c = base;
  for (int j = 0; j < kParameters; ++j) c.*kFitted[j].field = theta[j];
  c.dead_volume_2 = c.dead_volume_1;
  c.static_friction = std::max(c.static_friction, c.coulomb_friction);  // the model's constraint
  return c;
}

}  // namespace
}  // namespace manipulator_fit

std::vector<std::string> identify_manipulator_columns() {
  using namespace manipulator_fit;
  std::vector<std::string> c = {"time_s"};
  for (const char* what : {"valve", "encoder", "p1", "p2"})
    for (const char* a : kAxes) {
      const std::string w = what;
      c.push_back(w + "_" + a + (w == "valve" ? "_v" : w == "encoder" ? "_counts" : "_pa"));
    }
  return c;
}

ManipulatorIdentification identify_manipulator(const Scenario& sc, const control::RigLogTable& log, const IdentifyManipulatorOptions& o) {
  using namespace manipulator_fit;
  if (sc.task_type != "manipulator_tracking")
    throw ScenarioError(sc.file.string() + ": task: identify manipulator needs the manipulator's rig (a manipulator_tracking scenario)");
  const ManipulatorRig& rig = sc.manipulator_tracking.rig;
  for (const auto& c : identify_manipulator_columns()) log.column(c);
  if (log.rows() < 100) throw control::RigLogError(log.file.string() + ": " + std::to_string(log.rows()) + " samples; at least 100 are needed");
  // The log's sample period must be the rig's control period, a whole number of physics steps.
  const double h = 1.0 / rig.control_rate_hz;
  const auto& t = log.column("time_s");
  for (std::size_t k = 1; k < t.size(); ++k)
    if (std::abs(t[k] - t[k - 1] - h) > 1e-3 * h)
      throw control::RigLogError(log.file.string() + ":" + std::to_string(log.lines[k]) + ": column 'time_s': a step of " +
                                 std::to_string(t[k] - t[k - 1]) + " s; the rig's control period is " + std::to_string(h) + " s");
  const int steps = static_cast<int>(std::lround(h / sc.timestep_s));
  if (steps < 1 || std::abs(steps * sc.timestep_s - h) > 1e-9)
    throw ScenarioError(sc.file.string() + ": physics.timestep: the control period " + std::to_string(h) + " s is no whole number of steps");

  const LoggedRun run = logged(log);
  Replayer replayer(sc, run, steps, log.file.string() + ":" + std::to_string(log.lines[0]));
  // Each residual in units of its channel's scale: the sensor's noise, or the scenario's replay error
  // where that is larger (an open-loop replay drifts by more than the encoder's quantisation), so that
  // travel and pressure both weigh in.
  double sx = o.travel_noise_m, sp = o.pressure_noise_pa > 0 ? o.pressure_noise_pa : std::max(rig.pressure_noise_pa, 1.0);
  const std::size_t n = run.volts.size();

  // Residuals of samples 1..n-1 (sample 0 is the replay's start), each in units of its sensor's noise.
  const auto residuals = [&](const Replay& r, Eigen::VectorXd& res) {
    const std::size_t m = r.travel.size();
    res.resize(static_cast<Eigen::Index>((m - 1) * 9));
    Eigen::Index at = 0;
    for (std::size_t k = 1; k < m; ++k)
      for (int i = 0; i < 3; ++i) {
        res[at++] = (r.travel[k][i] - run.travel[k][i]) / sx;
        res[at++] = (r.p1[k][i] - run.p1[k][i]) / sp;
        res[at++] = (r.p2[k][i] - run.p2[k][i]) / sp;
      }
  };
  const auto rms = [&](const Replay& r, double& travel, double& pressure) {
    double st = 0, spr = 0;
    for (std::size_t k = 1; k < n; ++k)
      for (int i = 0; i < 3; ++i) {
        st += std::pow(r.travel[k][i] - run.travel[k][i], 2);
        spr += std::pow(r.p1[k][i] - run.p1[k][i], 2) + std::pow(r.p2[k][i] - run.p2[k][i], 2);
      }
    travel = std::sqrt(st / (3.0 * (n - 1))), pressure = std::sqrt(spr / (6.0 * (n - 1)));
  };

  std::array<double, kParameters> nominal;
  for (int j = 0; j < kParameters; ++j) nominal[j] = std::clamp(rig.cylinder.*kFitted[j].field, kFitted[j].low, kFitted[j].high);
  ManipulatorIdentification id;
  id.samples = n;

  // The start's pressures: one reading carries the sensor's noise, and the open-loop replay is
  // sensitive to it (500 Pa at the start of a twin's log: 0.1 mm of drift over its move); the start is
  // corrected by the mean of the readings less the replay over the first kStartWindow samples.
  constexpr std::size_t kStartWindow = 200;
  const auto refine_start = [&](const std::array<double, kParameters>& th) {
    for (int pass = 0; pass < 2; ++pass) {
      const Replay r = replayer.replay(with(rig.cylinder, th));
      if (r.diverged) return;
      std::array<double, 3> p1 = replayer.start_p1(), p2 = replayer.start_p2();
      const std::size_t m = std::min(kStartWindow, n);
      for (int i = 0; i < 3; ++i) {
        double o1 = 0, o2 = 0;
        for (std::size_t k = 0; k < m; ++k) o1 += run.p1[k][i] - r.p1[k][i], o2 += run.p2[k][i] - r.p2[k][i];
        p1[i] += o1 / static_cast<double>(m), p2[i] += o2 / static_cast<double>(m);
      }
      replayer.set_start_pressures(p1, p2);
    }
  };

  // The fit (LogSpaceFit): the Jacobian's columns replayed in parallel, each replay its own world.
  const auto theta_of = [&](const Eigen::VectorXd& u) {
    std::array<double, kParameters> th;
    for (int j = 0; j < kParameters; ++j) th[j] = std::exp(u[j]);
    return th;
  };
  Eigen::VectorXd lo(kParameters), hi(kParameters), u(kParameters);
  for (int j = 0; j < kParameters; ++j) lo[j] = std::log(kFitted[j].low), hi[j] = std::log(kFitted[j].high), u[j] = std::log(nominal[j]);
  std::size_t horizon = n;  // samples the fit replays: growing from stage to stage
  constexpr double kStep = 3e-3;  // in log units: larger than the stick-slip's roughness, smaller than the curvature
  LogSpaceFit fit(
      [&](const Eigen::VectorXd& at, Eigen::VectorXd& res) {
        const Replay r = replayer.replay(with(rig.cylinder, theta_of(at)), horizon);
        if (r.diverged) return false;
        residuals(r, res);
        return true;
      },
      lo, hi, kStep);

  // Stages over a growing part of the log: a short replay drifts little, so its fit finds the basin
  // the whole log's fit then refines; the start's pressures corrected before the later ones.
  const double kHorizons[] = {0.4, 0.7, 1.0};
  for (int stage = 0; stage < 3; ++stage) {
    horizon = std::max<std::size_t>(kStartWindow + 1, static_cast<std::size_t>(kHorizons[stage] * static_cast<double>(n)));
    if (stage > 0) refine_start(theta_of(u));  // by a model near the log's: the scenario's may be far off
    if (stage == 0) {
      const Replay r0 = replayer.replay(with(rig.cylinder, nominal));
      if (!r0.diverged) {
        rms(r0, id.nominal_rms_travel_m, id.nominal_rms_pressure_pa);
        sx = std::max(sx, id.nominal_rms_travel_m), sp = std::max(sp, id.nominal_rms_pressure_pa);
      }
    }
    if (!fit.minimise(u, o.max_evaluations))
      throw control::RigLogError(log.file.string() + ": the model cannot reproduce the log: the replay with the scenario's values failed");
  }
  const std::array<double, kParameters> theta = theta_of(u);
  refine_start(theta);
  horizon = n;
  const Replay best = replayer.replay(with(rig.cylinder, theta));
  if (best.diverged) throw control::RigLogError(log.file.string() + ": the model cannot reproduce the log: the replay failed (" + best.why + ")");
  rms(best, id.rms_travel_m, id.rms_pressure_pa);
  if (id.rms_travel_m > 1e-3) {
    std::size_t worst_k = 1;
    int worst_i = 0;
    double worst = -1;
    for (std::size_t k = 1; k < n; ++k)
      for (int i = 0; i < 3; ++i)
        if (const double e = std::abs(best.travel[k][i] - run.travel[k][i]); e > worst) worst = e, worst_k = k, worst_i = i;
    throw control::RigLogError(log.file.string() + ":" + std::to_string(log.lines[worst_k]) + ": column 'encoder_" + kAxes[worst_i] +
                               "_counts': the model cannot reproduce the log: the replay is " + std::to_string(1e3 * worst) +
                               " mm off there, " + std::to_string(1e3 * id.rms_travel_m) + " mm rms at the best fit");
  }

  // Intervals: the residuals' Jacobian in the parameters' logarithms at the fit.
  Eigen::VectorXd r0, information;
  residuals(best, r0);
  const Eigen::VectorXd half_log = fit.half_widths_95(u, r0, 9, &information);
  id.evaluations = fit.evaluations();
  for (int j = 0; j < kParameters; ++j) {
    IdentifiedParameter p;
    p.key = kFitted[j].key;
    p.unit = kFitted[j].unit;
    p.nominal = rig.cylinder.*kFitted[j].field;
    p.value = theta[j];
    p.half_width_95 = half_log[j] * theta[j];
    if (j == 2 && theta[2] <= theta[1] * (1 + 1e-6)) {
      p.identifiable = false, p.value = theta[1];
      p.why = "at or below the Coulomb friction: the model uses the Coulomb level, the log cannot tell it";
    } else if (information[j] <= 0 || !(half_log[j] < kIdentifiableHalfWidth)) {
      p.identifiable = false;
      char why[160];
      std::snprintf(why, sizeof why, "the log tells it only to +- %.0f %% (95 %%): its motion hardly excites it", 100 * half_log[j]);
      p.why = why;
    } else if (p.value <= kFitted[j].low * 1.001 || p.value >= kFitted[j].high * 0.999) {
      p.identifiable = false;
      p.why = "at the bound of its range";
    }
    if (!p.identifiable) p.half_width_95 = 0, p.value = p.nominal;
    id.parameters.push_back(p);
  }
  // Kept or not, static friction stays at or above Coulomb's (the scenario's rule).
  id.parameters[2].value = std::max(id.parameters[2].value, id.parameters[1].value);
  return id;
}

std::string identified_overlay(const ManipulatorIdentification& id, const std::string& source) {
  char stats[256];
  std::snprintf(stats, sizeof stats, "%zu samples; residual rms %.3g um travel, %.4g Pa pressure (%.3g um, %.4g Pa with the scenario's values)",
                id.samples, 1e6 * id.rms_travel_m, id.rms_pressure_pa, 1e6 * id.nominal_rms_travel_m, id.nominal_rms_pressure_pa);
  return identified_parameters_yaml({"twinrig identify manipulator: " + source, stats}, "task.pneumatics", id.parameters);
}

}  // namespace twinrig::scenarios
