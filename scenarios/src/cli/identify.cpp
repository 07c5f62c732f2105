// `twinrig identify manipulator|material <log>`: the twin's plant models fitted to the rig's log
// (docs/tuning.md, "From the rig's log to the twin"); identified.yaml is an overlay `run --overlay` takes.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/command.hpp"
#include "identification/identify_manipulator.hpp"
#include "identification/identify_material.hpp"
#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/scenarios/runner.hpp"

namespace twinrig::cli {
namespace {

namespace fs = std::filesystem;

// The printed table, the report's parameters and the overlay's path, the same for every plant model.
void report_parameters(const char* section, const std::vector<scenarios::IdentifiedParameter>& parameters, nlohmann::ordered_json& report) {
  std::printf("%-22s %14s %14s %14s  %s\n", section, "scenario", "identified", "95 % +-", "unit");
  report["parameters"] = nlohmann::ordered_json::array();
  for (const auto& p : parameters) {
    if (p.identifiable)
      std::printf("%-22s %14.6g %14.6g %14.3g  %s\n", p.key.c_str(), p.nominal, p.value, p.half_width_95, p.unit.c_str());
    else
      std::printf("%-22s %14.6g %14s %14s  %s  (kept: %s)\n", p.key.c_str(), p.nominal, "-", "-", p.unit.c_str(), p.why.c_str());
    report["parameters"].push_back({{"key", std::string(section) + "." + p.key}, {"unit", p.unit}, {"scenario", p.nominal}, {"value", p.value},
                                    {"half_width_95", p.half_width_95}, {"identifiable", p.identifiable}, {"why", p.why}});
  }
}

void write_outputs(const fs::path& out, const std::string& overlay, const nlohmann::ordered_json& report, const fs::path& scenario) {
  fs::create_directories(out);
  perception::atomic_write_file(out / "identified.yaml", overlay);
  perception::atomic_write_file(out / "identify_report.json", report.dump(2) + "\n");
  std::printf("-> %s (twinrig run %s --overlay %s)\n", (out / "identified.yaml").string().c_str(), scenario.string().c_str(),
              (out / "identified.yaml").string().c_str());
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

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

    material_ = identify_->add_subcommand(
        "material", "task.material (stiffness, damping, yield force, hardening, recovery time) from a squeeze's hand_log.csv");
    material_->add_option("log", log_, "the hand_log.csv of a squeeze (docs/rig_logs.md), or the recording folder holding it")->required();
    material_->add_option("--scenario", material_scenario_, "the rig's squeeze scenario: model, hand, object and the values the fit starts "
                                                            "from (default scenarios/squeeze_elasto_plastic.yaml)");
    material_->add_option("--overlay", overrides_.overlays, "YAML file merged over the scenario (repeatable)");
    material_->add_option("--set", overrides_.settings, "override one key of the scenario: key.path=value (repeatable)");
    material_->add_option("--seed", seed_, "the object's placement in the hand (default: the recording's report.json seed, else the scenario's)");
    material_->add_option("--max-evaluations", material_options_.max_evaluations,
                          "replays the staged local fits may take (default 400; the last pass may add 60 and its scans 50)")
        ->check(CLI::Range(10, 100000));
    material_->add_option("--out", out_, "output folder (default renders/identify/<log's folder name>)");
    return identify_;
  }

  int run() override { return material_->parsed() ? run_material() : run_manipulator(); }

 private:
  fs::path default_out(const fs::path& log) const {
    return out_.empty() ? fs::path("renders") / "identify" / fs::absolute(log).parent_path().filename() : out_;
  }

  int run_manipulator() {
    const scenarios::Scenario sc = scenarios::load_scenario(scenario_, overrides_);
    const control::RigLogTable log = control::read_rig_log(log_, scenarios::identify_manipulator_columns());
    std::cerr << "identify manipulator: " << log.rows() << " samples of " << log_.string() << ", replayed on " << sc.name << "\n";
    const auto t0 = std::chrono::steady_clock::now();
    const scenarios::ManipulatorIdentification id = scenarios::identify_manipulator(sc, log, options_);
    const double wall = seconds_since(t0);
    nlohmann::ordered_json report;
    report["log"] = log_.string();
    report["scenario"] = scenario_.string();
    report["samples"] = id.samples;
    report_parameters("task.pneumatics", id.parameters, report);
    std::printf("residual rms: travel %.3g um, pressure %.4g Pa (the scenario's values: %.3g um, %.4g Pa); %d replays, %.1f s\n",
                1e6 * id.rms_travel_m, id.rms_pressure_pa, 1e6 * id.nominal_rms_travel_m, id.nominal_rms_pressure_pa, id.evaluations, wall);
    report["residual_rms"] = {{"travel_m", id.rms_travel_m}, {"pressure_pa", id.rms_pressure_pa}};
    report["scenario_residual_rms"] = {{"travel_m", id.nominal_rms_travel_m}, {"pressure_pa", id.nominal_rms_pressure_pa}};
    report["replays"] = id.evaluations;
    report["wall_s"] = wall;
    write_outputs(default_out(log_), scenarios::identified_overlay(id, log_.string()), report, scenario_);
    return 0;
  }

  int run_material() {
    const fs::path log_file = fs::is_directory(log_) ? log_ / "hand_log.csv" : log_;
    scenarios::ScenarioOverrides o = overrides_;
    std::string seed_from;
    if (seed_) {
      o.settings.push_back("seed=" + std::to_string(*seed_));
      seed_from = "--seed";
    } else if (const fs::path rep = log_file.parent_path() / "report.json"; fs::exists(rep)) {
      // The twin's recording says where it placed the object.
      std::ifstream in(rep);
      const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
      if (j.is_object() && j.contains("seed") && j["seed"].is_number_unsigned()) {
        o.settings.push_back("seed=" + std::to_string(j["seed"].get<std::uint64_t>()));
        seed_from = rep.string();
      }
    }
    const scenarios::Scenario sc = scenarios::load_scenario(material_scenario_, o);
    const control::RigLogTable log = control::read_rig_log(log_file, scenarios::identify_material_columns());
    std::cerr << "identify material: " << log.rows() << " samples of " << log_file.string() << ", replayed on " << sc.name << " (seed "
              << sc.seed << (seed_from.empty() ? ", the scenario's" : ", from " + seed_from) << ")\n";
    const auto t0 = std::chrono::steady_clock::now();
    const scenarios::MaterialIdentification id = scenarios::identify_material(sc, log, material_options_);
    const double wall = seconds_since(t0);
    nlohmann::ordered_json report;
    report["log"] = log_file.string();
    report["scenario"] = material_scenario_.string();
    report["seed"] = sc.seed;
    report["samples"] = id.samples;
    report_parameters("task.material", id.parameters, report);
    std::printf("residual rms: torque %.3g N m, encoders %.3g counts (the scenario's values: %.3g N m, %.3g counts); %d replays, %.1f s\n",
                id.rms_torque_nm, id.rms_encoder_counts, id.nominal_rms_torque_nm, id.nominal_rms_encoder_counts, id.evaluations, wall);
    report["residual_rms"] = {{"torque_nm", id.rms_torque_nm}, {"encoder_counts", id.rms_encoder_counts}};
    report["scenario_residual_rms"] = {{"torque_nm", id.nominal_rms_torque_nm}, {"encoder_counts", id.nominal_rms_encoder_counts}};
    report["replays"] = id.evaluations;
    report["wall_s"] = wall;
    write_outputs(default_out(log_file), scenarios::identified_material_overlay(id, log_file.string()), report, material_scenario_);
    return 0;
  }

  CLI::App* identify_ = nullptr;
  CLI::App* manipulator_ = nullptr;
  CLI::App* material_ = nullptr;
  fs::path log_, out_, scenario_ = "scenarios/manipulator_tracking.yaml", material_scenario_ = "scenarios/squeeze_elasto_plastic.yaml";
  scenarios::ScenarioOverrides overrides_;
  std::optional<std::uint64_t> seed_;
  scenarios::IdentifyManipulatorOptions options_;
  scenarios::IdentifyMaterialOptions material_options_;
};

}  // namespace

std::unique_ptr<Command> identify_command() { return std::make_unique<Identify>(); }

}  // namespace twinrig::cli
