// `twinrig tune`: it improves deliberately poor gains of the manipulator-tracking scenario, its best
// overlay reproduces the best trial exactly, the same inputs give the same trials whatever --jobs,
// a crashing or hanging trial is that trial's failure, and bad input is one line and exit status 2.
// Robust tuning: an ensemble's plants are drawn within their ranges from the seed alone, and the
// comparison of nominal- and robust-tuned values on unseen plants is what their runs say.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "tuning/ensemble.hpp"
#include "tuning/tune.hpp"
#include "twinrig/scenarios/scenario.hpp"

using namespace twinrig;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  for (auto at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  return s;
}

// A private folder for one test.
fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("twinrig_tune_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// The shipped manipulator-tracking scenario with poor velocity feed-forward (kvff 3 instead of 7),
// written into `folder` with its model paths made absolute.
fs::path poor_scenario(const fs::path& folder) {
  const fs::path src = fs::path(TWINRIG_SOURCE_DIR);
  std::string text = read_text(src / "scenarios/manipulator_tracking.yaml");
  text = replace(text, "../models/", (src / "models").string() + "/");
  const std::string gains = "kvff: 7,";
  EXPECT_NE(text.find(gains), std::string::npos) << "the shipped scenario changed: update this test";
  text = replace(text, gains, "kvff: 3,");
  const fs::path p = folder / "manipulator_tracking_poor.yaml";
  std::ofstream(p) << text;
  return p;
}

struct Cli {
  int status = -1;
  std::string out, err;
};

Cli run_cli(const std::string& args, const fs::path& folder) {
  const fs::path out = folder / "cli_stdout", err = folder / "cli_stderr";
  const int status =
      std::system((std::string(TWINRIG_BINARY) + " " + args + " >" + out.string() + " 2>" + err.string()).c_str());
  Cli r;
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}

// The default objective of a run report: sum over its criteria with a max of value / max, in order.
double objective_of(const json& report) {
  double sum = 0.0;
  for (const auto& c : report.at("criteria"))
    if (c.contains("max") && c["max"].get<double>() > 0) sum += c["value"].get<double>() / c["max"].get<double>();
  return sum;
}

}  // namespace

TEST(Tune, ImprovesPoorGainsAndTheOverlayReproducesTheBestTrial) {
  const fs::path dir = scratch("improve");
  const fs::path scenario = poor_scenario(dir);
  const std::string common = "tune " + scenario.string() +
                             " --param task.gains.kvff=2:12 --param task.gains.kv=2:20 --budget 16";
  const Cli tune = run_cli(common + " --jobs 2 --out " + (dir / "tune").string(), dir);
  ASSERT_EQ(tune.status, 0) << tune.err;
  EXPECT_NE(tune.out.find("best objective"), std::string::npos) << tune.out;

  // Every trial is in the report, the baseline is the scenario's own values, the best improves on it.
  const json r = read_json(dir / "tune" / "tune_report.json");
  EXPECT_TRUE(r["complete"].get<bool>());
  EXPECT_EQ(r["algorithm"]["local"], "LN_SBPLX");
  EXPECT_EQ(r["algorithm"]["screening_trials"], 3);
  EXPECT_EQ(r["algorithm"]["search_budgets"], json::array({6, 6})) << "two concurrent searches";
  EXPECT_EQ(r["budget"], 16);
  EXPECT_EQ(r["seed"], 1);
  ASSERT_EQ(r["trials"].size(), 16u);
  for (std::size_t i = 0; i < 16; ++i) {
    const json& t = r["trials"][i];
    EXPECT_EQ(t["index"], i);
    EXPECT_EQ(t["status"], "ok") << t.dump();
    const double kvff = t["values"]["task.gains.kvff"].get<double>(), kv = t["values"]["task.gains.kv"].get<double>();
    if (i > 0) {
      EXPECT_GE(kvff, 2.0);
      EXPECT_LE(kvff, 12.0);
      EXPECT_GE(kv, 2.0);
      EXPECT_LE(kv, 20.0);
    }
    EXPECT_TRUE(fs::exists(dir / "tune" / t["folder"].get<std::string>() / "report.json"));
  }
  EXPECT_EQ(r["trials"][0]["phase"], "baseline");
  EXPECT_EQ(r["trials"][0]["values"]["task.gains.kvff"], 3.0);
  EXPECT_EQ(r["trials"][0]["values"]["task.gains.kv"], 8.0);
  const double baseline = r["baseline"]["objective"].get<double>();
  const double best = r["best"]["objective"].get<double>();
  EXPECT_LT(best, 0.8 * baseline) << "kvff 3 is far from the hand-tuned 7: a short budget must find much better";
  EXPECT_NEAR(r["improvement_percent"].get<double>(), 100.0 * (baseline - best) / baseline, 1e-9);
  // The baseline objective is what the scenario's own report says.
  EXPECT_EQ(baseline, objective_of(read_json(dir / "tune" / "trials" / "0000" / "report.json")));

  // best_overlay.yaml re-runs to exactly the best trial's metrics and objective.
  const fs::path overlay = dir / "tune" / "best_overlay.yaml";
  ASSERT_TRUE(fs::exists(overlay));
  const Cli rerun = run_cli("run " + scenario.string() + " --overlay " + overlay.string() + " --out " + (dir / "rerun").string(), dir);
  ASSERT_LE(rerun.status, 1) << rerun.err;
  const json again = read_json(dir / "rerun" / "report.json");
  EXPECT_EQ(objective_of(again), best);
  const json& best_trial = r["trials"][r["best"]["trial"].get<std::size_t>()];
  EXPECT_EQ(again["metrics"], best_trial["metrics"]);

  // Determinism: the same inputs with another number of job slots (other timing, another order of
  // completion) give the same trials and the same best.
  const Cli other = run_cli(common + " --jobs 3 --out " + (dir / "tune_jobs3").string(), dir);
  ASSERT_EQ(other.status, 0) << other.err;
  const json s = read_json(dir / "tune_jobs3" / "tune_report.json");
  ASSERT_EQ(s["trials"].size(), r["trials"].size());
  for (std::size_t i = 0; i < r["trials"].size(); ++i) {
    EXPECT_EQ(s["trials"][i]["values"], r["trials"][i]["values"]) << "trial " << i;
    EXPECT_EQ(s["trials"][i]["objective"], r["trials"][i]["objective"]) << "trial " << i;
  }
  EXPECT_EQ(s["best"], r["best"]);
  EXPECT_EQ(read_text(dir / "tune_jobs3" / "best_overlay.yaml"), read_text(overlay));
  fs::remove_all(dir);
}

TEST(Tune, BadInputIsOneLineAndExitStatusTwoBeforeAnyTrial) {
  const fs::path dir = scratch("bad");
  const fs::path scenario = poor_scenario(dir);
  const fs::path never = dir / "never";
  struct Case {
    std::string args;
    std::string expected;  // must appear in the one-line message
  };
  const std::vector<Case> cases = {
      {"--param task.gains.kpp=100:600", "unknown key 'task.gains.kpp'"},
      {"--param task.gainz.kp=100:600", "unknown key 'task.gainz'"},
      {"--param name=1:2", "name is not a number"},
      {"--param task.gains=1:2", "task.gains is not a number"},
      {"--param task.gains.kp=600:100", "task.gains.kp: lower end 600 must be below upper end 100"},
      {"--param task.gains.kp=5:5", "task.gains.kp: lower end 5 must be below upper end 5"},
      {"--param task.gains.kp", "--param 'task.gains.kp': expected key=lo:hi"},
      {"--param task.gains.kp=100", "--param 'task.gains.kp=100': expected task.gains.kp=lo:hi"},
      {"--param task.gains.kp=low:600", "task.gains.kp: lower end 'low' is not a number"},
      {"--param task.gains.kp=100:nan", "task.gains.kp: upper end 'nan' is not a number"},
      {"--param =1:2", "--param '=1:2': expected key=lo:hi"},
      {"--param task.gains.kf=0:20", "task.gains.kf: value 20 out of range"},
      {"--param seed=0:9", "seed: expected an integer"},
      {"--param task.gains.kp=100:600 --param task.gains.kp=200:300", "task.gains.kp is given twice"},
      {"--param task.gains.kp=100:600 --budget 0", "--budget 0: expected 1.."},
      {"--param task.gains.kp=100:600 --objective end_effector.worst_mm", "--objective 'end_effector.worst_mm': unknown metric"},
  };
  // Through the command line (a process each, so a representative few): one line, exit status 2.
  for (std::size_t i : {0u, 2u, 4u, 6u, 11u, 14u, 15u}) {
    const Case& c = cases[i];
    const Cli r = run_cli("tune " + scenario.string() + " " + c.args + " --out " + never.string(), dir);
    EXPECT_EQ(r.status, 2) << c.args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.args << ": " << r.err;
    EXPECT_EQ(r.err.rfind("twinrig: ", 0), 0u) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args << ": " << r.out;
  }
  EXPECT_FALSE(fs::exists(never)) << "bad input must not start a trial";

  // Every case through the validation the command runs first: a one-line message naming the key.
  for (const Case& c : cases) {
    scenarios::TuneOptions o;
    o.scenario = scenario;
    std::istringstream words(c.args);
    for (std::string flag, value; words >> flag;) {
      if (!(words >> value)) value = "";
      if (flag == "--param") o.params.push_back(value);
      if (flag == "--budget") o.budget = std::stoll(value);
      if (flag == "--objective") o.objective = value;
    }
    try {
      scenarios::check_tune_options(o);
      ADD_FAILURE() << c.args << ": accepted";
    } catch (const std::exception& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(c.expected), std::string::npos) << c.args << ": " << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << c.args << ": " << msg;
    }
  }
  scenarios::TuneOptions good;
  good.scenario = scenario;
  good.params = {"task.gains.kvff=2:12", "task.gains.kf=0:0.01"};
  EXPECT_NO_THROW(scenarios::check_tune_options(good));
  EXPECT_FALSE(fs::exists(never));
  fs::remove_all(dir);
}

// A stand-in for `twinrig run` that crashes, hangs, fails or succeeds depending on kvff: the tuner
// must score the bad ones as failures, kill the hanging ones at the timeout and still finish.
TEST(Tune, CrashingFailingAndHangingTrialsAreTheTrialsFailures) {
  const fs::path dir = scratch("faults");
  const fs::path scenario = poor_scenario(dir);
  const fs::path fake = dir / "fake_twinrig";
  std::ofstream(fake) << R"(#!/bin/bash
out=""; kvff=3
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift ;;
    --set) case "$2" in task.gains.kvff=*) kvff="${2#*=}" ;; esac; shift ;;
  esac
  shift
done
mkdir -p "$out"
within() { awk -v v="$kvff" -v a="$1" -v b="$2" 'BEGIN { exit !(v >= a && v < b) }'; }
if within 10 99; then exec sleep 30; fi
if within 0 3.5; then kill -SEGV $$; fi
if within 8.5 10; then echo "twinrig: scenario diverged" >&2; exit 2; fi
if within 3.5 4.5; then echo '{"metrics": {}, "error": "MuJoCo: bad qacc"}' > "$out/report.json"; exit 1; fi
awk -v v="$kvff" -v out="$out/report.json" 'BEGIN {
  e = (v - 7) * (v - 7) / 10 + 0.5
  printf "{\"metrics\": {\"end_effector.rms_error_mm\": %.17g, \"end_effector.max_error_mm\": %.17g}}\n", e, 2 * e > out }'
)";
  fs::permissions(fake, fs::perms::owner_all);

  scenarios::TuneOptions o;
  o.scenario = scenario;
  o.params = {"task.gains.kvff=2:12"};
  o.budget = 12;
  o.jobs = 2;
  o.out_dir = dir / "tune";
  o.executable = fake;
  // Long enough for a bash + awk stand-in on a loaded 2-core machine (1 s was not), far below the hang's 30 s.
  o.trial_timeout_s = 4.0;
  o.quiet = true;
  EXPECT_EQ(scenarios::tune_command(o), 0);

  const json r = read_json(dir / "tune" / "tune_report.json");
  ASSERT_EQ(r["trials"].size(), 12u);
  std::map<std::string, int> seen;
  for (const json& t : r["trials"]) {
    const std::string status = t["status"];
    ++seen[status];
    const double kvff = t["values"]["task.gains.kvff"].get<double>();
    if (status != "ok") {
      EXPECT_TRUE(t["objective"].is_null()) << t.dump();
    }
    if (kvff >= 10) {
      EXPECT_EQ(status, "timeout") << t.dump();
      // Killed at its timeout, not waited for: the stand-in would sleep 30 s.
      EXPECT_LT(t["wall_s"].get<double>(), 29.0) << t.dump();
    }
    if (kvff < 3.5) {
      EXPECT_NE(t["message"].get<std::string>().find("killed by signal"), std::string::npos) << t.dump();
    }
    if (kvff >= 8.5 && kvff < 10) {
      EXPECT_EQ(t["message"], "exit status 2: scenario diverged") << t.dump();
    }
    if (kvff >= 3.5 && kvff < 4.5) {
      EXPECT_EQ(t["message"], "MuJoCo: bad qacc") << t.dump();
    }
  }
  EXPECT_EQ(r["trials"][0]["status"], "failed") << "the baseline (kvff 3) crashes";
  EXPECT_TRUE(r["improvement_percent"].is_null());
  EXPECT_GE(seen["ok"], 1);
  EXPECT_GE(seen["failed"], 2);
  EXPECT_GE(seen["timeout"], 1);
  EXPECT_EQ(r["counts"]["timeout"], seen["timeout"]);
  // The best is a good point of the stand-in's bowl around kvff = 7.
  const double best_kvff = r["best"]["values"]["task.gains.kvff"].get<double>();
  EXPECT_GT(best_kvff, 4.5);
  EXPECT_LT(best_kvff, 8.5);
  EXPECT_NE(read_text(dir / "tune" / "best_overlay.yaml").find("kvff: "), std::string::npos);
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// Robust tuning: the ensemble's plants and the nominal / robust comparison on unseen plants

namespace {

fs::path write_file(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p;
}

double value_of(const scenarios::EnsemblePlant& p, const std::string& key) {
  for (const auto& [k, v] : p.values)
    if (k == key) return std::stod(v);
  ADD_FAILURE() << key << " not drawn";
  return 0;
}

const char* kRigRanges = R"(
ranges:
  task.pneumatics.supply_pressure: {uniform: [5.0e5, 8.0e5]}
  task.pneumatics.coulomb_friction: {uniform: [12, 40]}
  task.pneumatics.static_friction: {uniform: [1.15, 1.6], times: task.pneumatics.coulomb_friction}
  task.command_delay: {uniform: [0, 0.003]}
)";

}  // namespace

TEST(TuneEnsemble, PlantsAreDrawnWithinTheRangesFromTheSeedAloneAndEachLoads) {
  const fs::path dir = scratch("ensemble_draws");
  const fs::path scenario = poor_scenario(dir);
  const fs::path file = write_file(dir / "e.yaml", std::string("plants: 6\nvalidation_plants: 9\nseed: 4\n") + kRigRanges);
  const scenarios::Ensemble e = scenarios::load_ensemble(file, scenario, {}, 1);
  ASSERT_EQ(e.tuning.size(), 6u);
  ASSERT_EQ(e.validation.size(), 9u);
  EXPECT_EQ(e.seed, 4u);
  EXPECT_EQ(e.aggregate, scenarios::EnsembleAggregate::kWorst);
  std::set<std::uint64_t> seeds;
  std::set<double> supplies;
  for (const auto* plants : {&e.tuning, &e.validation})
    for (const auto& p : *plants) {
      const double supply = value_of(p, "task.pneumatics.supply_pressure"), coulomb = value_of(p, "task.pneumatics.coulomb_friction");
      const double ratio = value_of(p, "task.pneumatics.static_friction") / coulomb;
      EXPECT_GE(supply, 5e5);
      EXPECT_LE(supply, 8e5);
      EXPECT_GE(coulomb, 12);
      EXPECT_LE(coulomb, 40);
      EXPECT_GE(ratio, 1.15 - 1e-5) << "static friction drawn relative to the plant's own Coulomb friction";
      EXPECT_LE(ratio, 1.6 + 1e-5);
      EXPECT_GE(value_of(p, "task.command_delay"), 0.0);
      EXPECT_LE(value_of(p, "task.command_delay"), 0.003);
      seeds.insert(p.seed);
      supplies.insert(supply);
      // Each plant is a scenario the parser takes.
      EXPECT_NO_THROW(scenarios::load_scenario(scenario, scenarios::ScenarioOverrides{{}, p.settings()}));
    }
  EXPECT_EQ(seeds.size(), 15u) << "each plant has its own noise seed";
  EXPECT_EQ(supplies.size(), 15u);
  // The supply pressures cover the range, not one corner of it.
  EXPECT_LT(*supplies.begin(), 6e5);
  EXPECT_GT(*supplies.rbegin(), 7e5);

  // The same file gives the same plants; another seed others; the keys' order in the file does not matter.
  const scenarios::Ensemble again = scenarios::load_ensemble(file, scenario, {}, 1);
  for (std::size_t i = 0; i < e.tuning.size(); ++i) {
    EXPECT_EQ(again.tuning[i].values, e.tuning[i].values);
    EXPECT_EQ(again.tuning[i].seed, e.tuning[i].seed);
  }
  const std::string reordered = std::string("plants: 6\nvalidation_plants: 9\nseed: 4\nranges:\n") +
                                "  task.command_delay: {uniform: [0, 0.003]}\n"
                                "  task.pneumatics.coulomb_friction: {uniform: [12, 40]}\n"
                                "  task.pneumatics.supply_pressure: {uniform: [5.0e5, 8.0e5]}\n"
                                "  task.pneumatics.static_friction: {uniform: [1.15, 1.6], times: task.pneumatics.coulomb_friction}\n";
  const scenarios::Ensemble other_order = scenarios::load_ensemble(write_file(dir / "r.yaml", reordered), scenario, {}, 1);
  for (std::size_t i = 0; i < e.tuning.size(); ++i)
    for (const char* key : {"task.pneumatics.supply_pressure", "task.pneumatics.static_friction", "task.command_delay"})
      EXPECT_EQ(value_of(other_order.tuning[i], key), value_of(e.tuning[i], key)) << key;
  const scenarios::Ensemble seed5 =
      scenarios::load_ensemble(write_file(dir / "s.yaml", std::string("plants: 6\nseed: 5\n") + kRigRanges), scenario, {}, 1);
  EXPECT_NE(seed5.tuning[0].values, e.tuning[0].values);
  // The validation plants do not depend on how many plants the tuning has.
  const scenarios::Ensemble fewer = scenarios::load_ensemble(
      write_file(dir / "f.yaml", std::string("plants: 2\nvalidation_plants: 9\nseed: 4\n") + kRigRanges), scenario, {}, 1);
  for (std::size_t i = 0; i < e.validation.size(); ++i) {
    EXPECT_EQ(fewer.validation[i].values, e.validation[i].values) << i;
    EXPECT_EQ(fewer.validation[i].seed, e.validation[i].seed) << i;
  }
  // Without a seed in the file, the tuning's.
  EXPECT_EQ(scenarios::load_ensemble(write_file(dir / "n.yaml", std::string("plants: 2\n") + kRigRanges), scenario, {}, 77).seed, 77u);

  // The aggregates.
  EXPECT_EQ(e.objective({1.0, 3.0, 2.0}), 3.0);
  scenarios::Ensemble m = e;
  m.aggregate = scenarios::EnsembleAggregate::kMeanPlusKSd;
  m.k = 2.0;
  EXPECT_NEAR(m.objective({1.0, 3.0, 2.0}), 2.0 + 2.0 * 1.0, 1e-12) << "sample sd of 1, 2, 3 is 1";
  fs::remove_all(dir);
}

TEST(TuneEnsemble, IdentifiedParametersAreDrawnWithinTheirIntervalsAndRangesReplaceThem) {
  const fs::path dir = scratch("ensemble_identified");
  const fs::path scenario = poor_scenario(dir);
  write_file(dir / "identify_report.json", R"({"parameters": [
    {"key": "task.pneumatics.supply_pressure", "unit": "Pa", "scenario": 700000, "value": 650000, "half_width_95": 5000,
     "identifiable": true, "why": ""},
    {"key": "task.pneumatics.coulomb_friction", "unit": "N", "scenario": 25, "value": 30, "half_width_95": 0.6,
     "identifiable": true, "why": ""},
    {"key": "task.pneumatics.spool_time_constant", "unit": "s", "scenario": 0.002, "value": 0.002, "half_width_95": 0.003,
     "identifiable": false, "why": "wider than half its value"}]})");
  const scenarios::Ensemble e = scenarios::load_ensemble(
      write_file(dir / "e.yaml", "plants: 8\nvalidation_plants: 0\nidentified: identify_report.json\n"), scenario, {}, 1);
  ASSERT_EQ(e.keys.size(), 2u);
  ASSERT_EQ(e.kept.size(), 1u);
  EXPECT_NE(e.kept[0].find("task.pneumatics.spool_time_constant: not identifiable"), std::string::npos) << e.kept[0];
  EXPECT_TRUE(e.validation.empty());
  for (const auto& p : e.tuning) {
    EXPECT_GE(value_of(p, "task.pneumatics.supply_pressure"), 645000);
    EXPECT_LE(value_of(p, "task.pneumatics.supply_pressure"), 655000);
    EXPECT_GE(value_of(p, "task.pneumatics.coulomb_friction"), 29.4);
    EXPECT_LE(value_of(p, "task.pneumatics.coulomb_friction"), 30.6);
  }
  // A range for the parameter the log could not tell draws it; one for an identified key replaces its interval.
  const scenarios::Ensemble r = scenarios::load_ensemble(
      write_file(dir / "r.yaml", "plants: 8\nidentified: identify_report.json\nranges:\n"
                                 "  task.pneumatics.spool_time_constant: {uniform: [0.001, 0.004]}\n"
                                 "  task.pneumatics.coulomb_friction: {uniform: [20, 21]}\n"),
      scenario, {}, 1);
  EXPECT_TRUE(r.kept.empty());
  ASSERT_EQ(r.keys.size(), 3u);
  for (const auto& p : r.tuning) {
    EXPECT_GE(value_of(p, "task.pneumatics.coulomb_friction"), 20);
    EXPECT_LE(value_of(p, "task.pneumatics.coulomb_friction"), 21);
    EXPECT_GE(value_of(p, "task.pneumatics.spool_time_constant"), 0.001);
  }
  fs::remove_all(dir);
}

TEST(TuneEnsemble, BadEnsembleFilesAreOneLineNamingTheFileTheLineAndTheKey) {
  const fs::path dir = scratch("ensemble_bad");
  const fs::path scenario = poor_scenario(dir);
  write_file(dir / "not_a_report.json", "{\"parameters\": 3}");
  struct Case {
    std::string text, expected;
  };
  const std::vector<Case> cases = {
      {"plants: 4\nplantz: 3\n", "e.yaml:2: plantz: unknown key"},
      {"plants: 0\nranges: {task.command_delay: {uniform: [0, 0.003]}}\n", "e.yaml:1: plants: expected an integer 1..1000"},
      {"plants: 4\n", "nothing to draw"},
      {"ranges:\n  task.command_delay: {uniform: [0.003, 0]}\n", "e.yaml:2: ranges.task.command_delay.uniform: lower end 0.003 must be below"},
      {"ranges:\n  task.command_delay: [0, 0.003]\n", "e.yaml:2: ranges.task.command_delay: expected {uniform: [lo, hi]}"},
      {"ranges:\n  task.command_delay: {uniform: [0, 0.003], normal: 1}\n", "ranges.task.command_delay.normal: unknown"},
      {"ranges:\n  task.command_delay: {uniform: [0, 0.3]}\n", "task.command_delay: upper end 0.3"},
      {"ranges:\n  task.gains.kpp: {uniform: [1, 2]}\n", "unknown key 'task.gains.kpp'"},
      {"ranges:\n  task.pneumatics.static_friction: {uniform: [1, 2], times: task.pneumatics.static_friction}\n",
       "relative to itself"},
      {"ranges:\n  seed: {uniform: [1, 2]}\n", "e.yaml:2: ranges.seed: each plant has its own seed"},
      {"objective: best\nranges: {task.command_delay: {uniform: [0, 0.003]}}\n", "e.yaml:1: objective: expected worst or mean_plus_k_sd"},
      {"k: 2\nranges: {task.command_delay: {uniform: [0, 0.003]}}\n", "e.yaml:1: k: only for objective: mean_plus_k_sd"},
      {"identified: missing.json\n", "e.yaml:1: identified: cannot read the identify report"},
      {"identified: not_a_report.json\n", "no 'parameters' list"},
      {"plants: 3\nranges:\n  task.pneumatics.coulomb_friction: {uniform: [100, 200]}\n",
       "task.pneumatics.static_friction: must not be below coulomb_friction"},
  };
  for (const Case& c : cases) {
    const fs::path file = write_file(dir / "e.yaml", c.text);
    try {
      scenarios::load_ensemble(file, scenario, {}, 1);
      ADD_FAILURE() << c.text << ": accepted";
    } catch (const scenarios::ScenarioError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(c.expected), std::string::npos) << c.text << ": " << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  }
  // Through the command line: a key both tuned and drawn, exit status 2 before anything runs.
  write_file(dir / "e.yaml", "ranges:\n  task.gains.kv: {uniform: [5, 9]}\n");
  const fs::path never = dir / "never";
  const Cli r = run_cli("tune " + scenario.string() + " --param task.gains.kv=2:20 --ensemble " + (dir / "e.yaml").string() +
                            " --out " + never.string(), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("task.gains.kv is both tuned (--param) and drawn"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(never));
  fs::remove_all(dir);
}

// A short robust tuning end to end: the nominal and the robust tuning, then the scenario's, nominal-tuned and
// robust-tuned values on plants neither tuning saw; every number in the report is what its runs' reports say,
// and the result does not depend on --jobs.
TEST(TuneEnsemble, RobustTuningComparesNominalAndRobustGainsOnUnseenPlants) {
  const fs::path dir = scratch("ensemble_run");
  const fs::path scenario = poor_scenario(dir);
  const fs::path ensemble = write_file(dir / "e.yaml", std::string("plants: 2\nvalidation_plants: 3\nseed: 2\n") + kRigRanges);
  // Half a second of the move is enough to tell gains apart, and keeps the test's 50 runs short.
  const fs::path shorter = write_file(dir / "shorter.yaml", "duration: 1.5\n");
  const std::string common = "tune " + scenario.string() + " --overlay " + shorter.string() +
                             " --param task.gains.kvff=2:12 --budget 5 --ensemble " + ensemble.string();
  const Cli tune = run_cli(common + " --jobs 2 --out " + (dir / "t").string(), dir);
  ASSERT_EQ(tune.status, 0) << tune.err;
  EXPECT_NE(tune.out.find("validation on 3 plants not used in the tuning"), std::string::npos) << tune.out;
  const json r = read_json(dir / "t" / "tune_report.json");
  ASSERT_EQ(r["ensemble"]["tuning_plants"].size(), 2u);
  ASSERT_EQ(r["ensemble"]["validation_plants"].size(), 3u);
  EXPECT_EQ(r["ensemble"]["objective"], "worst case");

  // The robust tuning's trials: each the worst of its plants' objectives, each plant a run of its own.
  const json robust = read_json(dir / "t" / "robust" / "tune_report.json");
  ASSERT_EQ(robust["trials"].size(), 5u);
  for (const json& t : robust["trials"]) {
    ASSERT_EQ(t["status"], "ok") << t.dump();
    ASSERT_EQ(t["plants"].size(), 2u);
    double worst = 0;
    for (std::size_t p = 0; p < 2; ++p) {
      const json plant_report = read_json(dir / "t" / "robust" / t["folder"].get<std::string>() / ("plant_0" + std::to_string(p)) / "report.json");
      EXPECT_EQ(t["plants"][p]["objective"].get<double>(), objective_of(plant_report));
      EXPECT_EQ(plant_report["seed"], r["ensemble"]["tuning_plants"][p]["seed"]);
      worst = std::max(worst, objective_of(plant_report));
    }
    EXPECT_EQ(t["objective"].get<double>(), worst);
  }
  // The nominal tuning is an ordinary tuning on the scenario's plant.
  const json nominal = read_json(dir / "t" / "nominal" / "tune_report.json");
  EXPECT_FALSE(nominal.contains("ensemble"));
  EXPECT_EQ(r["nominal"]["objective"], nominal["best"]["objective"]);
  EXPECT_EQ(r["robust"]["objective"], robust["best"]["objective"]);

  // Validation: three value sets on the same three unseen plants, the worst case as the runs say.
  const json& sets = r["validation"]["sets"];
  ASSERT_EQ(sets.size(), 3u);
  EXPECT_EQ(sets[0]["name"], "scenario");
  EXPECT_EQ(sets[1]["values"], r["nominal"]["values"]);
  EXPECT_EQ(sets[2]["values"], r["robust"]["values"]);
  for (const json& set : sets) {
    ASSERT_EQ(set["plants"].size(), 3u) << set.dump();
    double worst = 0;
    for (std::size_t p = 0; p < 3; ++p) {
      const json run = read_json(dir / "t" / "validation" / set["name"].get<std::string>() / ("plant_0" + std::to_string(p)) / "report.json");
      EXPECT_EQ(run["seed"], r["ensemble"]["validation_plants"][p]["seed"]);
      worst = std::max(worst, run["metrics"]["end_effector.rms_error_mm"].get<double>());
    }
    EXPECT_EQ(set["metrics"]["end_effector.rms_error_mm"]["worst"].get<double>(), worst);
  }
  const double n = sets[1]["metrics"]["end_effector.rms_error_mm"]["worst"], rb = sets[2]["metrics"]["end_effector.rms_error_mm"]["worst"];
  EXPECT_NEAR(r["validation"]["robust_worst_case_lower_than_nominal_percent"]["end_effector.rms_error_mm"].get<double>(),
              100.0 * (n - rb) / n, 1e-9);
  // The overlay is the robust-tuned values.
  EXPECT_NE(read_text(dir / "t" / "best_overlay.yaml").find("kvff: " + sets[2]["values"]["task.gains.kvff"].dump()), std::string::npos)
      << read_text(dir / "t" / "best_overlay.yaml");

  // Another number of jobs: the same trials, the same comparison.
  const Cli again = run_cli(common + " --jobs 3 --out " + (dir / "t3").string(), dir);
  ASSERT_EQ(again.status, 0) << again.err;
  const json r3 = read_json(dir / "t3" / "tune_report.json");
  EXPECT_EQ(r3["validation"]["robust_worst_case_lower_than_nominal_percent"], r["validation"]["robust_worst_case_lower_than_nominal_percent"]);
  EXPECT_EQ(r3["robust"], r["robust"]);
  EXPECT_EQ(r3["nominal"], r["nominal"]);
  fs::remove_all(dir);
}
