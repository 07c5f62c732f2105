#include "identification/identify_material.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include "tasks/squeeze/squeeze_plant.hpp"
#include "twinrig/sim/mujoco_world.hpp"

namespace twinrig::scenarios {
// Named so that a unity build's other identification (the manipulator's) keeps its own names.
namespace material_fit {
namespace {

constexpr const char* kFingers[3] = {"f1", "f2", "f3"};
constexpr int kChannels = 9;  // per sample: drive torque, strain and encoder of each finger

// A fitted parameter: its key under task.material, unit, bounds and field; fitted in log space.
struct Fitted {
  const char* key;
  const char* unit;
  double low, high;
  double sim::ElastoPlasticParams::*field;
};
const Fitted kFitted[] = {
    {"stiffness", "N/m", 1.0, 1e6, &sim::ElastoPlasticParams::stiffness},
    {"damping", "N s/m", 1e-2, 1e4, &sim::ElastoPlasticParams::damping},
    {"yield_force", "N", 1e-2, 1e12, &sim::ElastoPlasticParams::yield_force},
    {"hardening", "N/m", 1.0, 1e7, &sim::ElastoPlasticParams::hardening},
    {"recovery_time", "s", 1e-3, 1e4, &sim::ElastoPlasticParams::recovery_time},
};
constexpr int kParameters = 5;
constexpr double kIdentifiableHalfWidth = 0.5;  // a 95 % interval within half the value
constexpr double kMinRelativeGain = 1e-3;  // a local fit stops when a step gains less of the sum of squares
constexpr double kUnreproducibleTorqueNm = 0.05;  // drive torque rms at the best fit above this: the model cannot follow the log

struct LoggedHand {
  std::vector<control::HandCommand> commands;
  std::vector<std::array<double, kChannels>> readings;  // torque f1..f3, strain f1..f3, encoder f1..f3
};

LoggedHand logged(const control::RigLogTable& log) {
  LoggedHand h;
  const std::size_t n = log.rows();
  h.commands.resize(n), h.readings.resize(n);
  for (int i = 0; i < 3; ++i) {
    const std::string f = kFingers[i];
    const auto& torque = log.column("finger_torque_" + f + "_nm");
    const auto& strain = log.column("strain_" + f + "_nm");
    const auto& encoder = log.column("encoder_" + f + "_counts");
    const auto& velocity = log.column("velocity_" + f + "_counts_per_s");
    for (std::size_t k = 0; k < n; ++k) {
      h.readings[k][i] = torque[k], h.readings[k][3 + i] = strain[k], h.readings[k][6 + i] = encoder[k];
      h.commands[k].velocity_counts_per_s[i] = velocity[k];
    }
  }
  const auto& spread = log.column("velocity_spread_counts_per_s");
  for (std::size_t k = 0; k < n; ++k) h.commands[k].velocity_counts_per_s[3] = spread[k];
  return h;
}

sim::ElastoPlasticParams with(const sim::ElastoPlasticParams& base, const std::array<double, kParameters>& theta) {
  sim::ElastoPlasticParams p = base;
  for (int j = 0; j < kParameters; ++j) p.*kFitted[j].field = theta[j];
  return p;
}

// The logged commands replayed open loop on the squeeze rig with `material`: the readings at every sample.
bool replay(const Scenario& sc, const LoggedHand& run, const sim::ElastoPlasticParams& material,
            std::vector<std::array<double, kChannels>>& out, std::string* why = nullptr, std::size_t samples = 0) {
  const std::size_t n = samples ? std::min(samples, run.commands.size()) : run.commands.size();
  out.resize(n);
  try {
    sim::MujocoWorld world(*sim::cached_model(sc.model), sc.model, sc.timestep_s);
    SqueezeTask task = sc.squeeze;
    task.material = material;
    SqueezePlant plant(task, sc.seed, world);
    for (std::size_t k = 0; k < n; ++k) {
      if (k > 0) plant.after_step();
      const control::HandReading r = plant.hand().read();
      for (int i = 0; i < 3; ++i)
        out[k][i] = r.finger_torque_nm[i], out[k][3 + i] = r.strain_nm[i], out[k][6 + i] = static_cast<double>(r.encoder[i]);
      plant.hand().write(run.commands[k]);
      plant.hand().before_step();
      world.step();
    }
  } catch (const std::exception& e) {
    if (why) *why = e.what();
    return false;
  }
  return true;
}

}  // namespace
}  // namespace material_fit

std::vector<std::string> identify_material_columns() {
  using namespace material_fit;
  std::vector<std::string> c = {"time_s"};
  for (const char* what : {"finger_torque", "strain", "encoder", "velocity"})
    for (const char* f : kFingers) {
      const std::string w = what;
      c.push_back(w + "_" + f + (w == "encoder" ? "_counts" : w == "velocity" ? "_counts_per_s" : "_nm"));
    }
  c.push_back("velocity_spread_counts_per_s");
  return c;
}

MaterialIdentification identify_material(const Scenario& sc, const control::RigLogTable& log, const IdentifyMaterialOptions& o) {
  using namespace material_fit;
  if (sc.task_type != "squeeze")
    throw ScenarioError(sc.file.string() + ": task: identify material needs the squeeze rig (a squeeze scenario)");
  if (sc.squeeze.rigid) throw ScenarioError(sc.file.string() + ": task.material: a rigid object has no material parameters to identify");
  for (const auto& c : identify_material_columns()) log.column(c);
  if (log.rows() < 100) throw control::RigLogError(log.file.string() + ": " + std::to_string(log.rows()) + " samples; at least 100 are needed");
  // One sample per physics step from time 0: the replay starts the rig at rest, as the squeeze program does.
  const auto& t = log.column("time_s");
  if (std::abs(t[0]) > 0.5 * sc.timestep_s)
    throw control::RigLogError(log.file.string() + ":" + std::to_string(log.lines[0]) + ": column 'time_s': the log starts at " +
                               std::to_string(t[0]) + " s; the replay starts the rig at rest at 0 s");
  for (std::size_t k = 1; k < t.size(); ++k)
    if (std::abs(t[k] - t[k - 1] - sc.timestep_s) > 1e-3 * sc.timestep_s)
      throw control::RigLogError(log.file.string() + ":" + std::to_string(log.lines[k]) + ": column 'time_s': a step of " +
                                 std::to_string(t[k] - t[k - 1]) + " s; the hand is logged every physics step of " +
                                 std::to_string(sc.timestep_s) + " s");

  const LoggedHand run = logged(log);
  const std::size_t n = run.commands.size();
  const sim::ElastoPlasticParams& base = sc.squeeze.material;
  MaterialIdentification id;
  id.samples = n;

  // Channel scales: the sensors' resolution, or the scenario's replay error where larger.
  double ts = o.torque_noise_nm, es = o.encoder_noise_counts;
  const auto rms = [&](const std::vector<std::array<double, kChannels>>& r, double& torque, double& encoder) {
    double st = 0, se = 0;
    const std::size_t m = r.size();
    for (std::size_t k = 1; k < m; ++k)
      for (int c = 0; c < kChannels; ++c) (c < 6 ? st : se) += std::pow(r[k][c] - run.readings[k][c], 2);
    torque = std::sqrt(st / (6.0 * (m - 1))), encoder = std::sqrt(se / (3.0 * (m - 1)));
  };
  const auto residuals = [&](const std::vector<std::array<double, kChannels>>& r, Eigen::VectorXd& res) {
    const std::size_t m = r.size();
    res.resize(static_cast<Eigen::Index>((m - 1) * kChannels));
    Eigen::Index at = 0;
    for (std::size_t k = 1; k < m; ++k)
      for (int c = 0; c < kChannels; ++c) res[at++] = (r[k][c] - run.readings[k][c]) / (c < 6 ? ts : es);
  };

  // The start: the scenario's values inside the bounds; no recovery (0) is a time constant longer than any log.
  std::array<double, kParameters> nominal;
  for (int j = 0; j < kParameters; ++j) {
    const double v = base.*kFitted[j].field;
    nominal[j] = std::clamp(j == 4 && v <= 0 ? kFitted[j].high : v, kFitted[j].low, kFitted[j].high);
  }
  const auto theta_of = [&](const Eigen::VectorXd& u) {
    std::array<double, kParameters> th;
    for (int j = 0; j < kParameters; ++j) th[j] = std::exp(u[j]);
    return th;
  };
  {
    std::vector<std::array<double, kChannels>> r0;
    std::string why;
    if (!replay(sc, run, with(base, nominal), r0, &why))
      throw control::RigLogError(log.file.string() + ": the model cannot reproduce the log: the replay with the scenario's values failed (" + why + ")");
    rms(r0, id.nominal_rms_torque_nm, id.nominal_rms_encoder_counts);
    ts = std::max(ts, id.nominal_rms_torque_nm), es = std::max(es, id.nominal_rms_encoder_counts);
  }
  Eigen::VectorXd lo(kParameters), hi(kParameters), u(kParameters);
  for (int j = 0; j < kParameters; ++j) lo[j] = std::log(kFitted[j].low), hi[j] = std::log(kFitted[j].high), u[j] = std::log(nominal[j]);
  constexpr double kStep = 1e-2;  // in log units: above the roughness contact events give the residuals
  std::size_t horizon = n;  // samples the fit replays: growing from stage to stage
  LogSpaceFit fit(
      [&](const Eigen::VectorXd& at, Eigen::VectorXd& res) {
        std::vector<std::array<double, kChannels>> r;
        if (!replay(sc, run, with(base, theta_of(at)), r, nullptr, horizon)) return false;
        residuals(r, res);
        return true;
      },
      lo, hi, kStep);
  // u[j] moved to the best of `grid` (log values, clamped into the bounds) by the replay over the current
  // horizon; kept where none is better.
  const auto scan = [&](Eigen::VectorXd& at, int j, const std::vector<double>& grid) {
    std::vector<Eigen::VectorXd> points{at};
    for (const double g : grid) {
      points.push_back(at);
      points.back()[j] = std::clamp(g, lo[j], hi[j]);
    }
    const std::vector<double> ssr = fit.sums_of_squares(points);
    const auto best = std::min_element(ssr.begin(), ssr.end()) - ssr.begin();  // the first of equals: the start itself
    at = points[static_cast<std::size_t>(best)];
  };
  // Stages over a growing part of the log, each ending where the hand closes again after a release: the
  // first squeeze alone first (the virgin material's stiffness, damping, yield and hardening), then with
  // the next (whether the grown yield recovered in between), then all of it.
  std::vector<std::size_t> stages;
  for (std::size_t k = 1; k < n; ++k)
    if (run.commands[k].velocity_counts_per_s[0] > 0 && run.commands[k - 1].velocity_counts_per_s[0] <= 0) {
      bool released = false;  // an opening command since the last closing start
      for (std::size_t j = stages.empty() ? 0 : stages.back(); j < k && !released; ++j) released = run.commands[j].velocity_counts_per_s[0] < 0;
      if (released && stages.size() < 2) stages.push_back(k);
    }
  stages.push_back(n);
  for (std::size_t stage = 0; stage < stages.size(); ++stage) {
    horizon = std::max<std::size_t>(100, stages[stage]);
    // The residuals have local minima (stiffness and damping trade off over a squeeze), so each stage's
    // local fit starts from the best point of scans along the parameters it adds, one at a time: in the
    // first, stiffness, damping, yield force and hardening over a factor of 8 either way of the start (in
    // steps of sqrt 2; hardening only when the scenario has some); in the second, the recovery time from
    // 10 ms to 100 s and none (it acts only between squeezes, so the first squeeze cannot tell it).
    if (stage == 0) {
      for (int j = 0; j < 4; ++j) {
        if (j == 3 && !(base.hardening > 0)) continue;
        std::vector<double> grid;
        for (int g = -6; g <= 6; ++g) grid.push_back(u[j] + 0.5 * g * std::log(2.0));
        scan(u, j, grid);
      }
    }
    if (stage == 1) {
      std::vector<double> grid;
      for (int g = 0; g <= 15; ++g) grid.push_back(std::log(1e-2) + g * (std::log(1e2) - std::log(1e-2)) / 15.0);
      grid.push_back(hi[4]);
      scan(u, 4, grid);
    }
    if (!fit.minimise(u, o.max_evaluations, kMinRelativeGain))
      throw control::RigLogError(log.file.string() + ": the model cannot reproduce the log: the replay failed");
  }
  // A last pass out of the whole log's local minima: each parameter scanned within 25 % of the fit (5 %
  // steps), then the local fit again.
  for (int j = 0; j < kParameters; ++j) {
    std::vector<double> grid;
    for (int g = -5; g <= 5; ++g)
      if (g != 0) grid.push_back(u[j] + std::log(1.0 + 0.05 * g));
    scan(u, j, grid);
  }
  fit.minimise(u, o.max_evaluations + 60, kMinRelativeGain);
  horizon = n;

  const std::array<double, kParameters> theta = theta_of(u);
  std::vector<std::array<double, kChannels>> best;
  std::string why;
  if (!replay(sc, run, with(base, theta), best, &why))
    throw control::RigLogError(log.file.string() + ": the model cannot reproduce the log: the replay failed (" + why + ")");
  rms(best, id.rms_torque_nm, id.rms_encoder_counts);
  double drive = 0;
  std::size_t worst_k = 1;
  int worst_i = 0;
  double worst = -1;
  for (std::size_t k = 1; k < n; ++k)
    for (int i = 0; i < 3; ++i) {
      const double e = std::abs(best[k][i] - run.readings[k][i]);
      drive += e * e;
      if (e > worst) worst = e, worst_k = k, worst_i = i;
    }
  drive = std::sqrt(drive / (3.0 * (n - 1)));
  if (drive > kUnreproducibleTorqueNm) {
    char what[200];
    std::snprintf(what, sizeof what, "the model cannot reproduce the log: the replay's drive torque is %.3f N m off there, %.3f N m rms at the best fit",
                  worst, drive);
    throw control::RigLogError(log.file.string() + ":" + std::to_string(log.lines[worst_k]) + ": column 'finger_torque_" + kFingers[worst_i] +
                               "_nm': " + what);
  }

  // Intervals with the residuals in units of the sensors' resolution, never taken as smaller than it.
  ts = o.torque_noise_nm, es = o.encoder_noise_counts;
  Eigen::VectorXd r0, information;
  residuals(best, r0);
  const Eigen::VectorXd half_log = fit.half_widths_95(u, r0, kChannels, &information, 1.0);
  id.evaluations = fit.evaluations();
  for (int j = 0; j < kParameters; ++j) {
    IdentifiedParameter p;
    p.key = kFitted[j].key;
    p.unit = kFitted[j].unit;
    p.nominal = base.*kFitted[j].field;
    p.value = theta[j];
    p.half_width_95 = half_log[j] * theta[j];
    if (information[j] <= 0 || !(half_log[j] < kIdentifiableHalfWidth)) {
      p.identifiable = false;
      char text[160];
      std::snprintf(text, sizeof text, "the log tells it only to +- %.0f %% (95 %%): the squeezes hardly excite it", 100 * half_log[j]);
      p.why = std::isfinite(half_log[j]) ? text : "the squeezes do not excite it at all";
    } else if (p.value <= kFitted[j].low * 1.001 || p.value >= kFitted[j].high * 0.999) {
      p.identifiable = false;
      p.why = "at the bound of its range";
    }
    if (!p.identifiable) p.half_width_95 = 0, p.value = p.nominal;
    id.parameters.push_back(p);
  }
  return id;
}

std::string identified_material_overlay(const MaterialIdentification& id, const std::string& source) {
  char stats[256];
  std::snprintf(stats, sizeof stats, "%zu samples; residual rms %.3g N m torque, %.3g counts (%.3g N m, %.3g counts with the scenario's values)",
                id.samples, id.rms_torque_nm, id.rms_encoder_counts, id.nominal_rms_torque_nm, id.nominal_rms_encoder_counts);
  return identified_parameters_yaml({"twinrig identify material: " + source, stats}, "task.material", id.parameters);
}

}  // namespace twinrig::scenarios
