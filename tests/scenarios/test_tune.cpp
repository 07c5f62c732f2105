// `twinrig tune`: it improves deliberately poor gains of the manipulator-tracking scenario, its best
// overlay reproduces the best trial exactly, the same inputs give the same trials whatever --jobs,
// a crashing or hanging trial is that trial's failure, and bad input is one line and exit status 2.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tuning/tune.hpp"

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
