// `twinrig run`: one scenario headless; report.json, junit.xml and, with --record, footage.
#include <unistd.h>

#include <iomanip>
#include <iostream>

#include "cli/command.hpp"
#include "twinrig/scenarios/runner.hpp"

namespace twinrig::cli {
namespace {

namespace fs = std::filesystem;

class Run : public Command {
 public:
  CLI::App* add(CLI::App& app) override {
    CLI::App* run = app.add_subcommand("run", "Run one scenario headless; writes report.json and junit.xml");
    run->add_option("scenario", file_, "scenario YAML file")->required();
    run->add_option("--seed", seed_, "override the scenario's seed");
    run->add_option("--out", out_, "run folder (default renders/<scenario>/<date-time>-seed<N>)");
    run->add_flag("--record", record_, "write footage: TUM RGB-D layout, camera.yaml, preview.avi, and its labels (--labels)");
    run->add_option("--labels", labels_,
                    std::string("what --record writes (implies it), comma separated: ") + scenarios::RecordLabels::names() +
                        " (default all; docs/footage.md)");
    run->add_option("--record-format", record_format_,
                    "footage layout (implies --record): tum (default), fakenect (libfreenect's dump layout in fakenect/, "
                    "a 640 x 480 raw11 camera) or both")
        ->check(CLI::IsMember({"tum", "fakenect", "both"}));
    run->add_option("--overlay", overrides_.overlays, "YAML file merged over the scenario (repeatable)");
    run->add_option("--set", overrides_.settings, "override one key: key.path=value (repeatable), e.g. task.gains.kp=300");
    return run;
  }

  int run() override {
    scenarios::Scenario sc = scenarios::load_scenario(file_, overrides_);
    scenarios::RunOptions opt;
    opt.seed = seed_;
    // --record-format implies --record; fakenect needs a Kinect-like camera (checked before the run).
    opt.record = record_ || !record_format_.empty() || !labels_.empty();
    if (!labels_.empty()) {
      try {
        opt.labels = scenarios::RecordLabels::parse(labels_);
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error("--labels " + labels_ + ": " + e.what());
      }
    }
    opt.footage = record_format_ == "fakenect" ? scenarios::FootageFormat::kFakenect
                  : record_format_ == "both"   ? scenarios::FootageFormat::kBoth
                                               : scenarios::FootageFormat::kTum;
    if (opt.footage != scenarios::FootageFormat::kTum)
      if (const std::string why = scenarios::fakenect_unsupported(sc); !why.empty())
        throw std::runtime_error(file_.string() + ": --record-format " + record_format_ + ": " + why);
    opt.progress = ::isatty(STDERR_FILENO);
    opt.out_dir = out_.empty() ? scenarios::default_run_folder(sc, seed_.value_or(sc.seed)) : out_;
    const scenarios::Report r = scenarios::run_scenario(sc, opt);
    print(sc, r, opt.out_dir);
    return r.passed() ? 0 : 1;
  }

 private:
  static void print(const scenarios::Scenario& sc, const scenarios::Report& r, const fs::path& out) {
    for (const auto& c : r.criteria) {
      std::cout << (c.passed ? "  pass  " : "  FAIL  ") << std::left << std::setw(44) << c.criterion.metric << std::right << std::setw(12)
                << std::setprecision(5) << c.value;
      if (c.criterion.min) std::cout << "  >= " << *c.criterion.min;
      if (c.criterion.max) std::cout << "  <= " << *c.criterion.max;
      std::cout << "\n";
    }
    for (const auto& [key, text] : r.labels) std::cout << "  " << std::left << std::setw(50) << key << text << "\n";
    if (!r.error.empty()) std::cerr << "twinrig: run failed: " << r.error << "\n";
    std::cout << sc.name << " (seed " << r.seed << "): " << (r.passed() ? "PASSED" : "FAILED") << " -> " << (out / "report.json").string()
              << "\n";
  }

  fs::path file_, out_;
  std::optional<std::uint64_t> seed_;
  bool record_ = false;
  std::string record_format_, labels_;
  scenarios::ScenarioOverrides overrides_;
};

}  // namespace

std::unique_ptr<Command> run_command() { return std::make_unique<Run>(); }

}  // namespace twinrig::cli
