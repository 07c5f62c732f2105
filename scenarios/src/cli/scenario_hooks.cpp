// What the rig subcommands (apps/cli: characterise, validate) take from twin scenarios and twin runs.
#include <unistd.h>

#include <cmath>

#include "cli/command.hpp"
#include "twinrig/scenarios/runner.hpp"

namespace twinrig::cli {
namespace {

namespace fs = std::filesystem;

// The twin's per-class outcome from a gesture_counting or card_recognition run's metrics: the
// confusion of the finger counts, or per rank the cards recognised (the others as not found).
apps::ClassificationReport twin_report(const scenarios::Report& run, const std::string& task, const fs::path& folder) {
  apps::ClassificationReport r;
  r.task = task;
  r.source = (folder / "report.json").string();
  const auto metric = [&](const std::string& key) {
    const auto it = run.metrics.find(key);
    if (it == run.metrics.end()) throw std::runtime_error(r.source + ": the twin run reported no " + key);
    return it->second;
  };
  if (task == "gestures") {
    for (int k = 0; k <= 5; ++k)
      for (int c = 0; c <= 6; ++c) {
        const int n = static_cast<int>(metric("gesture.confusion.k" + std::to_string(k) + "_as_" + std::to_string(c)));
        for (int i = 0; i < n; ++i) r.cases.push_back({"render", std::to_string(k), c == 6 ? "6+" : std::to_string(c), {}});
      }
    return r;
  }
  for (const char* rank : {"K", "Q", "J"}) {
    const int n = static_cast<int>(std::lround(metric(std::string("recognition.cards_") + rank)));
    const int ok = static_cast<int>(std::lround(metric(std::string("recognition.rate_") + rank) * n));
    for (int i = 0; i < n; ++i) r.cases.push_back({"card", apps::rank_name(rank), i < ok ? apps::rank_name(rank) : apps::kNoAnswer, {}});
  }
  return r;
}

// What the rig subcommands take from twin scenarios in this build.
}  // namespace

ScenarioHooks scenario_hooks() {
  const auto load = [](const ScenarioRef& ref) {
    scenarios::ScenarioOverrides o;
    o.overlays = ref.overlays;
    o.settings = ref.settings;
    return scenarios::load_scenario(ref.file, o);
  };
  const auto expect_task = [](const scenarios::Scenario& sc, const std::string& task) {
    const std::string want = task == "gestures" ? "gesture_counting" : "card_recognition";
    if (sc.task_type != want)
      throw std::runtime_error(sc.file.string() + ": task: expected a " + want + " scenario for --task " + task + ", got " + sc.task_type);
  };
  ScenarioHooks h;
  h.characterise_params = [load](const ScenarioRef& ref) -> apps::MaterialCharacterisationParams {
    const scenarios::Scenario sc = load(ref);
    if (sc.task_type != "squeeze" || !sc.squeeze.characterise.enabled)
      throw std::runtime_error(ref.file.string() + ": task: expected a squeeze scenario with a 'characterise' section");
    return sc.squeeze.characterise;
  };
  h.pick_and_place_params = [load](const ScenarioRef& ref) -> apps::CardPickAndPlaceParams {
    const scenarios::Scenario sc = load(ref);
    if (sc.task_type != "pick_and_place") throw std::runtime_error(ref.file.string() + ": task: expected a pick_and_place scenario");
    return sc.pick_and_place.program;
  };
  h.validation_params = [load, expect_task](const ScenarioRef& ref, const std::string& task) {
    const scenarios::Scenario sc = load(ref);
    expect_task(sc, task);
    return ValidationParams{sc.gesture_counting.perception, sc.card_recognition.database, sc.card_recognition.recognition};
  };
  h.twin_run = [load, expect_task](const ScenarioRef& ref, const std::string& task, const fs::path& out) {
    const scenarios::Scenario sc = load(ref);
    expect_task(sc, task);
    scenarios::RunOptions opt;
    opt.out_dir = out;
    opt.progress = ::isatty(STDERR_FILENO);
    const scenarios::Report run = scenarios::run_scenario(sc, opt);
    if (!run.error.empty()) throw std::runtime_error("the twin run failed: " + run.error);
    return twin_report(run, task, out);
  };
  return h;
}


}  // namespace twinrig::cli
