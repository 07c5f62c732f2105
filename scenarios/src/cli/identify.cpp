// `twinrig identify manipulator <log>`: the twin's pneumatic model fitted to the rig's log
// (docs/tuning.md, "From the rig's log to the twin"); identified.yaml is an overlay `run --overlay` takes.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/command.hpp"
#include "identification/identify_manipulator.hpp"
#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/scenarios/runner.hpp"

namespace twinrig::cli {
namespace {

namespace fs = std::filesystem;

class Identify : public Command {
 public:
  CLI::App* add(CLI::App& app) override {
    identify_ = app.add_subcommand("identify", "Fit the twin's plant models to a rig's log: identified.yaml, an overlay run --overlay takes");
    identify_->require_subcommand(1);
    manipulator_ = identify_->add_subcommand(
        "manipulator", "task.pneumatics (supply pressure, friction, spool time constant, dead volume) from a manipulator_log.csv");
    manipulator_->add_option("log", log_, "the rig's manipulator_log.csv (docs/rig_logs.md)")->required();
    manipulator_->add_option("--scenario", scenario_, "the rig's scenario: model, rig and the values the fit starts from "
                                                      "(default scenarios/manipulator_tracking.yaml)");
    manipulator_->add_option("--overlay", overrides_.overlays, "YAML file merged over the scenario (repeatable)");
    manipulator_->add_option("--set", overrides_.settings, "override one key of the scenario: key.path=value (repeatable)");
    manipulator_->add_option("--max-evaluations", options_.max_evaluations, "replays of the log the fit may take (default 400)")
        ->check(CLI::Range(10, 100000));
    manipulator_->add_option("--out", out_, "output folder (default renders/identify/<log's folder name>)");
    return identify_;
  }

  int run() override {
    const scenarios::Scenario sc = scenarios::load_scenario(scenario_, overrides_);
    const control::RigLogTable log = control::read_rig_log(log_, scenarios::identify_manipulator_columns());
    const fs::path out = out_.empty() ? fs::path("renders") / "identify" / fs::absolute(log_).parent_path().filename() : out_;
    std::cerr << "identify manipulator: " << log.rows() << " samples of " << log_.string() << ", replayed on " << sc.name << "\n";
    const auto t0 = std::chrono::steady_clock::now();
    const scenarios::ManipulatorIdentification id = scenarios::identify_manipulator(sc, log, options_);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    std::printf("%-22s %14s %14s %14s  %s\n", "task.pneumatics", "scenario", "identified", "95 % +-", "unit");
    nlohmann::ordered_json report;
    report["log"] = log_.string();
    report["scenario"] = scenario_.string();
    report["samples"] = id.samples;
    report["parameters"] = nlohmann::ordered_json::array();
    for (const auto& p : id.parameters) {
      if (p.identifiable)
        std::printf("%-22s %14.6g %14.6g %14.3g  %s\n", p.key.c_str(), p.nominal, p.value, p.half_width_95, p.unit.c_str());
      else
        std::printf("%-22s %14.6g %14s %14s  %s  (kept: %s)\n", p.key.c_str(), p.nominal, "-", "-", p.unit.c_str(), p.why.c_str());
      report["parameters"].push_back({{"key", "task.pneumatics." + p.key}, {"unit", p.unit}, {"scenario", p.nominal}, {"value", p.value},
                                      {"half_width_95", p.half_width_95}, {"identifiable", p.identifiable}, {"why", p.why}});
    }
    std::printf("residual rms: travel %.3g um, pressure %.4g Pa (the scenario's values: %.3g um, %.4g Pa); %d replays, %.1f s\n",
                1e6 * id.rms_travel_m, id.rms_pressure_pa, 1e6 * id.nominal_rms_travel_m, id.nominal_rms_pressure_pa, id.evaluations, wall);
    report["residual_rms"] = {{"travel_m", id.rms_travel_m}, {"pressure_pa", id.rms_pressure_pa}};
    report["scenario_residual_rms"] = {{"travel_m", id.nominal_rms_travel_m}, {"pressure_pa", id.nominal_rms_pressure_pa}};
    report["replays"] = id.evaluations;
    report["wall_s"] = wall;
    fs::create_directories(out);
    perception::atomic_write_file(out / "identified.yaml", scenarios::identified_overlay(id, log_.string()));
    perception::atomic_write_file(out / "identify_report.json", report.dump(2) + "\n");
    std::printf("-> %s (twinrig run %s --overlay %s)\n", (out / "identified.yaml").string().c_str(), scenario_.string().c_str(),
                (out / "identified.yaml").string().c_str());
    return 0;
  }

 private:
  CLI::App* identify_ = nullptr;
  CLI::App* manipulator_ = nullptr;
  fs::path log_, out_, scenario_ = "scenarios/manipulator_tracking.yaml";
  scenarios::ScenarioOverrides overrides_;
  scenarios::IdentifyManipulatorOptions options_;
};

}  // namespace

std::unique_ptr<Command> identify_command() { return std::make_unique<Identify>(); }

}  // namespace twinrig::cli
