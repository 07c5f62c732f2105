// `twinrig sweep` / `twinrig merge`: deterministic expansion with stable ids, bad sweep files named by
// file, line and key, shards that partition the runs, resume, crashing / failing / hanging runs as
// those runs' results, shards merged equal to a local run, and the report files' contents.
#include <gtest/gtest.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <map>
#include <thread>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "batch/bench_material.hpp"
#include "twinrig/scenarios/dataset.hpp"
#include "twinrig/scenarios/sweep.hpp"

using namespace twinrig;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kSource = TWINRIG_SOURCE_DIR;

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

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("twinrig_sweep_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// A sweep file in `dir` over the manipulator scenario: `body` follows the scenario line.
fs::path write_sweep(const fs::path& dir, const std::string& body, const std::string& scenario = "manipulator_tracking.yaml",
                     const std::string& file = "sweep.yaml") {
  const fs::path p = dir / file;
  std::ofstream(p) << "name: test_sweep\nscenario: " << (kSource / "scenarios" / scenario).string() << "\n" << body;
  return p;
}

// A short, fast version of the manipulator move (~0.4 s per run).
const std::string kShort = "set: {duration: 0.4, task.hold_before: 0.1, task.move_time: 0.25}\n";

std::string value_of(const scenarios::SweepRun& r, const std::string& key) {
  for (const auto& [k, v] : r.parameters)
    if (k == key) return v;
  return "";
}

struct Cli {
  int status = -1;
  std::string out, err;
};

Cli run_cli(const std::string& args, const fs::path& folder) {
  const fs::path out = folder / "cli_stdout", err = folder / "cli_stderr";
  const int status = std::system((std::string(TWINRIG_BINARY) + " " + args + " >" + out.string() + " 2>" + err.string()).c_str());
  Cli r;
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}

// The parts of a summary that must not depend on how the runs were executed.
json comparable_runs(const json& summary) {
  json out = json::array();
  for (const auto& r : summary["runs"])
    out.push_back({{"id", r["id"]}, {"seed", r["seed"]}, {"settings", r["settings"]}, {"status", r["status"]},
                   {"reason", r["reason"]}, {"metrics", r["metrics"]}, {"criteria", r["criteria"]}});
  return out;
}

}  // namespace

TEST(Sweep, GridRandomAndSeedsExpandDeterministicallyWithStableIds) {
  const fs::path dir = scratch("expand");
  const std::string body = kShort +
                           "seed: 7\n"
                           "grid:\n  task.gains.kp: [200, 250, 300]\n  task.gains.kv: [6, 8]\n"
                           "random:\n  task.pressure_noise: {uniform: [100, 900]}\n  task.control_rate: {int: [500, 1000]}\n"
                           "  task.gains.kaff: {choice: [0.1, 0.2, 0.3]}\n"
                           "draws: 4\nseeds: 2\n";
  const auto a = scenarios::load_sweep(write_sweep(dir, body));
  ASSERT_EQ(a.runs.size(), 3u * 2u * 4u * 2u);
  EXPECT_EQ(a.name, "test_sweep");
  EXPECT_EQ(a.seeds, (std::vector<std::uint64_t>{7, 8}));
  std::set<std::string> ids;
  std::map<std::string, int> per_kp;
  for (const auto& r : a.runs) {
    ids.insert(r.id);
    EXPECT_EQ(r.id.size(), 12u);
    EXPECT_EQ(r.parameters.size(), 5u);
    ++per_kp[value_of(r, "task.gains.kp")];
    const double noise = std::stod(value_of(r, "task.pressure_noise"));
    EXPECT_GE(noise, 100.0);
    EXPECT_LE(noise, 900.0);
    const std::string rate = value_of(r, "task.control_rate");
    EXPECT_EQ(rate.find_first_not_of("0123456789"), std::string::npos) << rate;
    EXPECT_GE(std::stoi(rate), 500);
    EXPECT_LE(std::stoi(rate), 1000);
    EXPECT_TRUE(std::set<std::string>({"0.1", "0.2", "0.3"}).count(value_of(r, "task.gains.kaff")));
    ASSERT_TRUE(r.draw.has_value());
    EXPECT_LT(*r.draw, 4u);
    // Seed-major: the first half of the runs has the first seed.
    EXPECT_EQ(r.seed, r.index < a.runs.size() / 2 ? 7u : 8u);
    // The fixed settings come first, then the swept ones, exactly as --set takes them.
    ASSERT_GE(r.settings.size(), 3u + 5u);
    EXPECT_EQ(r.settings[0], "duration=0.4");
    EXPECT_EQ(r.settings.back(), "task.gains.kaff=" + value_of(r, "task.gains.kaff"));
  }
  EXPECT_EQ(ids.size(), a.runs.size()) << "run ids must be unique";
  EXPECT_EQ(per_kp["250"], 16);
  // Each run is a fully resolved scenario with its values.
  const auto& r5 = a.runs[5];
  const auto sc = scenarios::load_scenario(r5.scenario, r5.overrides());
  EXPECT_EQ(sc.duration_s, 0.4);
  EXPECT_EQ(sc.manipulator_tracking.rig.gains.kp, std::stod(value_of(r5, "task.gains.kp")));
  EXPECT_EQ(sc.manipulator_tracking.rig.pressure_noise_pa, std::stod(value_of(r5, "task.pressure_noise")));

  // The same file expands the same way.
  const auto b = scenarios::load_sweep(write_sweep(dir, body));
  ASSERT_EQ(b.runs.size(), a.runs.size());
  for (std::size_t i = 0; i < a.runs.size(); ++i) {
    EXPECT_EQ(a.runs[i].id, b.runs[i].id);
    EXPECT_EQ(a.runs[i].settings, b.runs[i].settings);
    EXPECT_EQ(a.runs[i].seed, b.runs[i].seed);
  }
  // The random draws vary between draws and do not depend on the order of the keys in the file.
  std::set<std::string> noises;
  for (const auto& r : a.runs) noises.insert(value_of(r, "task.pressure_noise"));
  EXPECT_EQ(noises.size(), 4u) << "one value per draw, shared by the grid points (common random numbers)";
  const std::string reordered = kShort + "seed: 7\n" + "grid:\n  task.gains.kp: [200, 250, 300]\n  task.gains.kv: [6, 8]\n" +
                                "random:\n  task.gains.kaff: {choice: [0.1, 0.2, 0.3]}\n  task.control_rate: {int: [500, 1000]}\n" +
                                "  task.pressure_noise: {uniform: [100, 900]}\ndraws: 4\nseeds: 2\n";
  const auto c = scenarios::load_sweep(write_sweep(dir, reordered, "manipulator_tracking.yaml", "reordered.yaml"));
  for (std::size_t i = 0; i < a.runs.size(); ++i)
    for (const char* key : {"task.pressure_noise", "task.control_rate", "task.gains.kaff"})
      EXPECT_EQ(value_of(a.runs[i], key), value_of(c.runs[i], key)) << key;
  // Another sweep seed draws other values.
  std::string other = body;
  other.replace(other.find("seed: 7"), 7, "seed: 8");
  const auto d = scenarios::load_sweep(write_sweep(dir, other, "manipulator_tracking.yaml", "other.yaml"));
  EXPECT_NE(value_of(a.runs[0], "task.pressure_noise"), value_of(d.runs[0], "task.pressure_noise"));

  // Stable ids: adding a grid value and a seed keeps every existing run's id (resume finds them).
  std::string grown = body;
  grown.replace(grown.find("[200, 250, 300]"), 15, "[200, 250, 300, 350]");
  grown.replace(grown.find("seeds: 2"), 8, "seeds: [7, 8, 9]");
  const auto e = scenarios::load_sweep(write_sweep(dir, grown, "manipulator_tracking.yaml", "grown.yaml"));
  EXPECT_EQ(e.runs.size(), 4u * 2u * 4u * 3u);
  std::set<std::string> grown_ids;
  for (const auto& r : e.runs) grown_ids.insert(r.id);
  for (const auto& id : ids) EXPECT_TRUE(grown_ids.count(id)) << id;

  // Grid only, no seeds: one run per point with the scenario's own seed.
  const auto g = scenarios::load_sweep(write_sweep(dir, "grid:\n  task.gains.kp: [200, 300]\n", "manipulator_tracking.yaml", "g.yaml"));
  ASSERT_EQ(g.runs.size(), 2u);
  EXPECT_EQ(g.runs[0].seed, 1u);
  EXPECT_FALSE(g.runs[0].draw.has_value());
  fs::remove_all(dir);
}

TEST(Sweep, BadSweepFilesAreErrorsNamingFileLineAndKey) {
  const fs::path dir = scratch("bad");
  struct Case {
    std::string body;
    std::string scenario;
    std::vector<std::string> expected;  // every one must appear in the message
  };
  const std::string m = "manipulator_tracking.yaml";
  const std::vector<Case> cases = {
      {"gird:\n  task.gains.kp: [1]\n", m, {":3:", "unknown key 'gird'"}},
      {"grid:\n  task.gains.kpp: [200, 300]\n", m, {":4: grid.task.gains.kpp: value '200'", "unknown key 'task.gains.kpp'"}},
      {"grid:\n  task.gainz.kp: [200]\n", m, {":4: grid.task.gainz.kp", "unknown key 'task.gainz'"}},
      {"grid:\n  task.gains.kf: [0.001, 20]\n", m, {":4: grid.task.gains.kf: value '20'", "out of range"}},
      {"grid:\n  task.gains.kp: []\n", m, {":4:", "grid.task.gains.kp: empty list"}},
      {"grid:\n  task.gains.kp: [200, 200]\n", m, {"grid.task.gains.kp: value '200' is listed twice"}},
      {"grid:\n  task.gains.kp: 200\n", m, {":4:", "grid.task.gains.kp: expected a list of values"}},
      {"grid: {}\n", m, {":3:", "grid: empty grid"}},
      {"grid:\n  seed: [1, 2]\n", m, {"grid.seed", "seeds:"}},
      {"random:\n  task.pressure_noise: {uniform: [900, 100]}\ndraws: 2\n", m, {":4:", "random.task.pressure_noise.uniform: bad range"}},
      {"random:\n  task.pressure_noise: {uniform: [0, x]}\ndraws: 2\n", m, {"random.task.pressure_noise.uniform: upper end 'x' is not a number"}},
      {"random:\n  task.control_rate: {int: [500.5, 1000]}\ndraws: 2\n", m, {"random.task.control_rate.int: the ends must be integers"}},
      {"random:\n  task.pressure_noise: {normal: [0, 1]}\ndraws: 2\n", m, {"random.task.pressure_noise: 'normal' is not one of"}},
      {"random:\n  task.pressure_noise: {uniform: [0, 1e9]}\ndraws: 2\n", m, {":4: random.task.pressure_noise: value '1e+09'", "out of range"}},
      {"random:\n  task.pressure_noise: {uniform: [0, 900]}\n", m, {"draws: missing"}},
      {"draws: 3\n", m, {":3:", "draws: given without random"}},
      {"seeds: 2\nseeds: 3\n", m, {":4: seeds: the key is given twice (first on line 3)"}},
      {"seeds: 0\n", m, {":3:", "seeds: expected a count >= 1"}},
      {"seeds: []\n", m, {":3:", "seeds: empty list"}},
      {"seeds: [1, 2, 1]\n", m, {"seeds: seed 1 is listed twice"}},
      {"set: {task.gains.kpp: 3}\n", m, {":2: scenario with set:", "unknown key 'task.gains.kpp'"}},
      {"timeout: -1\n", m, {":3:", "timeout: expected a positive number"}},
      {"grid:\n  task.gains.kp: [200\n", m, {"YAML syntax error"}},
      // Each value is fine alone; together they break the scenario's rule: the run is named.
      {"grid:\n  sensor.min_range: [0.5, 3.0]\n  sensor.max_range: [2.0, 4.0]\n", "camera_table.yaml",
       {"sweep.yaml: run ", "sensor.min_range=3.0, sensor.max_range=2.0", "max_range: must be greater than min_range"}},
      {"", "no_such_scenario.yaml", {":2: scenario", "no such scenario file"}},
  };
  for (const Case& c : cases) {
    const fs::path f = write_sweep(dir, c.body, c.scenario);
    try {
      scenarios::load_sweep(f);
      ADD_FAILURE() << c.body << ": accepted";
    } catch (const scenarios::ScenarioError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(f.string(), 0), 0u) << "the message starts with the sweep file: " << msg;
      for (const auto& x : c.expected) EXPECT_NE(msg.find(x), std::string::npos) << c.body << "\n  expected: " << x << "\n  got: " << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  }
  // No base scenario at all.
  std::ofstream(dir / "none.yaml") << "name: x\nseeds: 2\n";
  EXPECT_THROW(scenarios::load_sweep(dir / "none.yaml"), scenarios::ScenarioError);
  EXPECT_THROW(scenarios::load_sweep(dir / "missing.yaml"), scenarios::ScenarioError);

  // Through the command line: one line, exit status 2, nothing run.
  const Cli r = run_cli("sweep " + write_sweep(dir, cases[1].body).string() + " --out " + (dir / "never").string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("grid.task.gains.kpp"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "never"));
  const Cli s = run_cli("sweep " + write_sweep(dir, "grid:\n  task.gains.kp: [200]\n").string() + " --shard 2/2 --list", dir);
  EXPECT_EQ(s.status, 2);
  EXPECT_NE(s.err.find("--shard '2/2': i must be in 0..1"), std::string::npos) << s.err;
  fs::remove_all(dir);
}

TEST(Sweep, ShardsPartitionTheRuns) {
  const fs::path dir = scratch("shards");
  const auto sw = scenarios::load_sweep(write_sweep(dir, "grid:\n  task.gains.kp: [200, 250, 300]\nseeds: 5\n"));
  ASSERT_EQ(sw.runs.size(), 15u);
  for (int n = 1; n <= 16; ++n) {
    std::multiset<std::string> all;
    std::size_t smallest = sw.runs.size(), largest = 0;
    for (int i = 0; i < n; ++i) {
      const auto part = scenarios::shard_runs(sw, {i, n});
      smallest = std::min(smallest, part.size());
      largest = std::max(largest, part.size());
      for (const auto* r : part) all.insert(r->id);
    }
    EXPECT_EQ(all.size(), sw.runs.size()) << n << " shards";
    for (const auto& r : sw.runs) EXPECT_EQ(all.count(r.id), 1u) << n << " shards: run " << r.id;
    EXPECT_LE(largest - smallest, 1u) << "balanced";
  }
  EXPECT_EQ(scenarios::parse_shard("3/8").index, 3);
  EXPECT_EQ(scenarios::parse_shard("3/8").count, 8);
  for (const char* bad : {"8/8", "-1/4", "1", "a/b", "1/0", "1/4x", ""}) EXPECT_THROW(scenarios::parse_shard(bad), std::invalid_argument) << bad;
  // --list of a shard prints just its runs.
  const Cli c = run_cli("sweep " + (dir / "sweep.yaml").string() + " --list --shard 1/4", dir);
  EXPECT_EQ(c.status, 0) << c.err;
  EXPECT_NE(c.out.find("15 runs"), std::string::npos) << c.out;
  EXPECT_EQ(std::count(c.out.begin(), c.out.end(), '\n'), 1 + 4) << c.out;
  fs::remove_all(dir);
}

// The run limit: a million runs expand (seed-major, every id distinct, each parameter point validated
// once), one more is an error naming the limit.
TEST(Sweep, AMillionRunsExpandAndOneMoreIsAnError) {
  const fs::path dir = scratch("million");
  const auto sw = scenarios::load_sweep(write_sweep(dir, "grid:\n  task.gains.kp: [200, 300]\nseeds: 500000\n"));
  ASSERT_EQ(sw.runs.size(), 1000000u);
  EXPECT_EQ(value_of(sw.runs[0], "task.gains.kp"), "200");
  EXPECT_EQ(value_of(sw.runs[1], "task.gains.kp"), "300");
  EXPECT_EQ(sw.runs[1].seed, sw.runs[0].seed);
  EXPECT_EQ(sw.runs[999999].seed, sw.runs[0].seed + 499999);
  EXPECT_EQ(sw.runs[999999].point, 1u);
  std::vector<std::string> ids;
  ids.reserve(sw.runs.size());
  for (const auto& r : sw.runs) ids.push_back(r.id);
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(std::adjacent_find(ids.begin(), ids.end()), ids.end()) << "two runs with one id";
  try {
    scenarios::load_sweep(write_sweep(dir, "grid:\n  task.gains.kp: [200, 300]\nseeds: 500001\n", "manipulator_tracking.yaml", "over.yaml"));
    ADD_FAILURE() << "1,000,002 runs accepted";
  } catch (const scenarios::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("more than 1000000 runs"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// Real runs: a second invocation redoes nothing; a deleted report or outcome is redone; shards merged
// equal one local run of the whole sweep.
TEST(Sweep, ResumesAndShardsMergedEqualALocalRun) {
  const fs::path dir = scratch("resume");
  const auto sw = scenarios::load_sweep(write_sweep(dir, kShort + "grid:\n  task.gains.kp: [200, 300]\nseeds: [1, 2]\n"));
  ASSERT_EQ(sw.runs.size(), 4u);
  scenarios::SweepOptions o;
  o.out_dir = dir / "local";
  o.jobs = 2;
  o.executable = TWINRIG_BINARY;
  o.quiet = true;
  auto t = scenarios::run_sweep(sw, o);
  EXPECT_EQ(t.executed, 4u);
  EXPECT_EQ(t.resumed, 0u);
  EXPECT_NE(read_json(o.out_dir / "runs" / sw.runs[0].id / "report.json")["metrics"], read_json(o.out_dir / "runs" / sw.runs[2].id / "report.json")["metrics"])
      << "the seed changes the pressure noise";
  const json first = read_json(o.out_dir / "summary.json");
  EXPECT_EQ(first["counts"]["missing"], 0);
  for (const auto& r : first["runs"]) {
    EXPECT_TRUE(r["status"] == "passed" || r["status"] == "failed") << r.dump();
    EXPECT_TRUE(r["metrics"].contains("end_effector.rms_error_mm")) << r.dump();
  }
  t = scenarios::run_sweep(sw, o);
  EXPECT_EQ(t.executed, 0u) << "a second invocation redoes nothing";
  EXPECT_EQ(t.resumed, 4u);
  fs::remove(o.out_dir / "runs" / sw.runs[1].id / "report.json");
  fs::remove(o.out_dir / "runs" / sw.runs[2].id / "outcome.json");  // as if interrupted before recording
  EXPECT_EQ(scenarios::merge_sweep(o.out_dir).missing, 2u);
  o.jobs = 2;
  t = scenarios::run_sweep(sw, o);
  EXPECT_EQ(t.executed, 2u);
  EXPECT_EQ(t.resumed, 2u);
  const json again = read_json(o.out_dir / "summary.json");
  EXPECT_EQ(comparable_runs(first), comparable_runs(again)) << "redone runs give the same results";

  // Two shards (as two array tasks would) into one folder, then merge.
  scenarios::SweepOptions s = o;
  s.out_dir = dir / "sharded";
  s.jobs = 2;
  for (int i = 0; i < 2; ++i) {
    s.shard = {i, 2};
    const auto st = scenarios::run_sweep(sw, s);
    EXPECT_EQ(st.executed, 2u);
  }
  EXPECT_FALSE(fs::exists(s.out_dir / "summary.json")) << "a shard does not merge";
  const Cli m = run_cli("merge " + s.out_dir.string(), dir);
  EXPECT_EQ(m.status, 0) << m.err;
  const json merged = read_json(s.out_dir / "summary.json");
  EXPECT_EQ(comparable_runs(merged), comparable_runs(first));
  EXPECT_EQ(merged["timing"]["shards"].size(), 2u);
  // Merge of a folder that is not a sweep's: a clear error.
  const Cli bad = run_cli("merge " + dir.string(), dir);
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("sweep.json: missing or unreadable"), std::string::npos) << bad.err;
  fs::remove_all(dir);
}

// A stand-in for `twinrig run` that crashes, hangs, diverges, fails or passes depending on kvff: every
// bad child is that run's result, the sweep finishes, and the reports say what happened.
TEST(Sweep, CrashingFailingAndHangingRunsAreThoseRunsResults) {
  const fs::path dir = scratch("faults");
  const fs::path fake = dir / "fake_twinrig";
  std::ofstream(fake) << R"(#!/bin/bash
out=""; kvff=0
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift ;;
    --set) case "$2" in task.gains.kvff=*) kvff="${2#*=}" ;; esac; shift ;;
  esac
  shift
done
mkdir -p "$out"
case "$kvff" in
  1) kill -SEGV $$ ;;
  2) exec sleep 30 ;;
  3) echo "twinrig: scenario diverged" >&2; exit 2 ;;
  4) echo '{"passed": false, "metrics": {"m": null}, "criteria": [], "error": "MuJoCo: bad qacc"}' > "$out/report.json"; exit 1 ;;
  5) echo '{"passed": true, "metrics": {"m": 1.5}, "criteria": [{"metric": "m", "value": 1.5, "max": 2, "passed": true}], "outputs": {"footage": ".", "plot": "p.png"}}' > "$out/report.json"; exit 0 ;;
  6) echo '{"passed": false, "metrics": {"m": 3.5}, "criteria": [{"metric": "m", "value": 3.5, "max": 2, "passed": false}]}' > "$out/report.json"; exit 1 ;;
  7) exit 0 ;;
esac
)";
  fs::permissions(fake, fs::perms::owner_all);
  const auto sw = scenarios::load_sweep(write_sweep(dir, "grid:\n  task.gains.kvff: [1, 2, 3, 4, 5, 6, 7]\n"));
  ASSERT_EQ(sw.runs.size(), 7u);
  scenarios::SweepOptions o;
  o.out_dir = dir / "out";
  o.jobs = 3;
  o.executable = fake;
  o.timeout_s = 1.0;
  o.quiet = true;
  const auto t = scenarios::run_sweep(sw, o);
  EXPECT_EQ(t.executed, 7u);
  EXPECT_EQ(t.passed, 1u);
  EXPECT_EQ(t.not_passed, 6u);

  const json s = read_json(o.out_dir / "summary.json");
  std::map<std::string, json> by;
  for (const auto& r : s["runs"]) by[r["parameters"]["task.gains.kvff"]] = r;
  EXPECT_EQ(by["1"]["status"], "crashed");
  EXPECT_NE(by["1"]["reason"].get<std::string>().find("killed by signal 11"), std::string::npos) << by["1"];
  EXPECT_EQ(by["2"]["status"], "timeout");
  EXPECT_EQ(by["2"]["reason"], "no result after 1 s: killed");
  // Killed at its timeout, not waited for: the stand-in would sleep 30 s.
  EXPECT_LT(by["2"]["wall_s"].get<double>(), 29.0) << by["2"];
  EXPECT_EQ(by["3"]["status"], "error");
  EXPECT_EQ(by["3"]["reason"], "exit status 2: scenario diverged");
  EXPECT_EQ(by["4"]["status"], "error");
  EXPECT_EQ(by["4"]["reason"], "MuJoCo: bad qacc");
  EXPECT_EQ(by["5"]["status"], "passed");
  EXPECT_EQ(by["5"]["metrics"]["m"], 1.5);
  EXPECT_EQ(by["6"]["status"], "failed");
  EXPECT_EQ(by["6"]["reason"], "criteria failed: m");
  EXPECT_EQ(by["7"]["status"], "crashed");
  EXPECT_EQ(by["7"]["reason"], "no report.json");

  // summary.json: counts, pass rate per value, metric statistics, links relative to the folder.
  EXPECT_EQ(s["runs_total"], 7);
  EXPECT_EQ(s["counts"]["passed"], 1);
  EXPECT_EQ(s["counts"]["failed"], 1);
  EXPECT_EQ(s["counts"]["error"], 2);
  EXPECT_EQ(s["counts"]["crashed"], 2);
  EXPECT_EQ(s["counts"]["timeout"], 1);
  EXPECT_NEAR(s["pass_rate"].get<double>(), 1.0 / 7.0, 1e-12);
  ASSERT_EQ(s["parameters"].size(), 1u);
  ASSERT_EQ(s["parameters"][0]["groups"].size(), 7u);
  EXPECT_EQ(s["parameters"][0]["groups"][4]["value"], "5");
  EXPECT_EQ(s["parameters"][0]["groups"][4]["pass_rate"], 1.0);
  EXPECT_EQ(s["parameters"][0]["groups"][5]["pass_rate"], 0.0);
  EXPECT_EQ(s["metrics"]["m"]["n"], 2);
  EXPECT_EQ(s["metrics"]["m"]["mean"], 2.5);
  EXPECT_EQ(s["metrics"]["m"]["max"], 3.5);
  const std::string id5 = by["5"]["id"];
  EXPECT_EQ(by["5"]["outputs"]["report"], "runs/" + id5 + "/report.json");
  EXPECT_EQ(by["5"]["outputs"]["footage"], "runs/" + id5 + "/");
  EXPECT_EQ(by["5"]["outputs"]["plot"], "runs/" + id5 + "/p.png");

  // junit.xml: one test case per run, failures and errors counted and explained.
  const std::string x = read_text(o.out_dir / "junit.xml");
  std::size_t cases = 0;
  for (auto at = x.find("<testcase "); at != std::string::npos; at = x.find("<testcase ", at + 1)) ++cases;
  EXPECT_EQ(cases, 7u);
  EXPECT_NE(x.find("tests=\"7\" failures=\"1\" errors=\"5\""), std::string::npos) << x;
  EXPECT_NE(x.find("<failure message=\"criteria failed: m\"/>"), std::string::npos) << x;
  EXPECT_NE(x.find("<error type=\"timeout\" message=\"no result after 1 s: killed\"/>"), std::string::npos) << x;

  // report.html: self-contained (no scripts, styles or images from elsewhere), plots, worst runs linked.
  const std::string h = read_text(o.out_dir / "report.html");
  EXPECT_EQ(h.find("<script"), std::string::npos);
  EXPECT_EQ(h.find("<link"), std::string::npos);
  EXPECT_EQ(h.find("<img"), std::string::npos);
  for (const char* remote : {"src=\"http", "src=\"//", "href=\"http", "href=\"//", "url("}) EXPECT_EQ(h.find(remote), std::string::npos) << remote;
  std::size_t plots = 0;
  for (auto at = h.find("<svg "); at != std::string::npos; at = h.find("<svg ", at + 1)) ++plots;
  EXPECT_EQ(plots, 2u) << "a pass-rate plot and a metric plot";
  EXPECT_NE(h.find("task.gains.kvff"), std::string::npos);
  EXPECT_NE(h.find("href=\"runs/" + by["6"]["id"].get<std::string>() + "/report.json\""), std::string::npos);
  EXPECT_NE(h.find("href=\"runs/" + by["1"]["id"].get<std::string>() + "/run.log\""), std::string::npos);
  // The worst runs come first: the crashed, errored and timed-out ones before the failed one, the passed last.
  const std::string worst = h.substr(h.find("<h2>Worst runs</h2>"), h.find("<h2>All runs</h2>") - h.find("<h2>Worst runs</h2>"));
  EXPECT_LT(worst.find(by["2"]["id"].get<std::string>()), worst.find(by["6"]["id"].get<std::string>()));
  EXPECT_LT(worst.find(by["6"]["id"].get<std::string>()), worst.find(by["5"]["id"].get<std::string>()));

  // A second invocation redoes nothing, also for the failed runs (they are results).
  const auto again = scenarios::run_sweep(sw, o);
  EXPECT_EQ(again.executed, 0u);
  EXPECT_EQ(again.not_passed, 6u);
  // --check: exit status 1 when a run did not pass; the sweep itself is not a failure otherwise.
  const Cli c = run_cli("sweep " + (dir / "sweep.yaml").string() + " --out " + o.out_dir.string() + " --check --quiet", dir);
  EXPECT_EQ(c.status, 1) << c.err;
  const Cli n = run_cli("sweep " + (dir / "sweep.yaml").string() + " --out " + o.out_dir.string() + " --quiet", dir);
  EXPECT_EQ(n.status, 0) << n.err;
  fs::remove_all(dir);
}

TEST(Sweep, SlurmScriptRunsOneShardPerArrayTask) {
  const fs::path dir = scratch("slurm_script");
  const auto sw = scenarios::load_sweep(write_sweep(dir, "grid:\n  task.gains.kp: [200, 300]\nseeds: 3\n"));
  scenarios::SweepOptions o;
  o.out_dir = dir / "out dir";
  o.executable = TWINRIG_BINARY;
  o.timeout_s = 60;
  scenarios::SlurmOptions s;
  s.array_tasks = 4;
  s.jobs_per_task = 2;
  s.partition = "debug";
  s.sbatch_args = {"--account=lab"};
  const std::string x = scenarios::slurm_script(sw, o, s);
  EXPECT_EQ(x.rfind("#!/bin/bash\n", 0), 0u);
  for (const std::string& line : std::vector<std::string>{"#SBATCH --array=0-3\n", "#SBATCH --cpus-per-task=2\n", "#SBATCH --partition=debug\n",
                                 "#SBATCH --account=lab\n", "--shard \"${SLURM_ARRAY_TASK_ID}/4\"", "--jobs 2", "--timeout 60",
                                 "--out '" + (dir / "out dir").string() + "'"})
    EXPECT_NE(x.find(line), std::string::npos) << line << "\n" << x;
  // Without sbatch on the machine (or with --no-submit) the script is still written.
  s.submit = false;
  EXPECT_EQ(scenarios::submit_sweep_to_slurm(sw, o, s), 0);
  EXPECT_EQ(read_text(o.out_dir / "slurm" / "sweep.sbatch"), x);
  EXPECT_TRUE(fs::exists(o.out_dir / "sweep.json"));
  s.submit = true;
  s.sbatch = dir / "no_sbatch_here";
  EXPECT_EQ(scenarios::submit_sweep_to_slurm(sw, o, s), 1);
  s.array_tasks = 0;
  EXPECT_THROW(scenarios::slurm_script(sw, o, s), std::invalid_argument);
  fs::remove_all(dir);
}

// A dataset on Slurm: an array whose task i records shard i/N, and an assembly job without --shard.
TEST(Dataset, SlurmScriptsRecordOneShardPerTaskThenAssemble) {
  const fs::path dir = scratch("dataset_slurm");
  const auto sw = scenarios::load_sweep(write_sweep(dir, "set:\n  duration: 0.2\nseeds: 6\n", "camera_table.yaml"));
  scenarios::DatasetOptions d;
  d.frames = 20;  // 3 runs of 7 frames
  d.val_fraction = 0.123456789;
  d.sweep.out_dir = dir / "out dir";
  d.sweep.executable = TWINRIG_BINARY;
  d.sweep.timeout_s = 60;
  scenarios::SlurmOptions s;
  s.array_tasks = 2;
  s.jobs_per_task = 2;
  s.time_limit = "00:10:00";
  const scenarios::DatasetSlurmScripts x = scenarios::dataset_slurm_scripts(sw, d, s);
  const std::string common = " --frames 20 --val-fraction 0.123456789 --out '" + (dir / "out dir").string() + "' --jobs 2 --quiet";
  for (const std::string& line : std::vector<std::string>{"#SBATCH --array=0-1\n", "#SBATCH --cpus-per-task=2\n", "#SBATCH --time=00:10:00\n",
                                                          "3 runs for 20 frames", common + " --shard \"${SLURM_ARRAY_TASK_ID}/2\" --timeout 60\n"})
    EXPECT_NE(x.array.find(line), std::string::npos) << line << "\n" << x.array;
  EXPECT_NE(x.assemble.find(common + " --timeout 60\n"), std::string::npos) << x.assemble;
  EXPECT_EQ(x.assemble.find("--array"), std::string::npos);
  EXPECT_EQ(x.assemble.find("--shard"), std::string::npos);
  // A folder with a space: the log path in double quotes (sbatch splits directives at spaces otherwise).
  EXPECT_NE(x.assemble.find("#SBATCH --output=\"" + (dir / "out dir" / "slurm" / "assemble.log").string() + "\"\n"), std::string::npos);
  // --no-submit writes both; no sbatch: an error, exit status 1; bad frames or tasks: thrown before anything is written.
  s.submit = false;
  EXPECT_EQ(scenarios::submit_dataset_to_slurm(sw, d, s), 0);
  EXPECT_EQ(read_text(d.sweep.out_dir / "slurm" / "dataset.sbatch"), x.array);
  EXPECT_EQ(read_text(d.sweep.out_dir / "slurm" / "assemble.sbatch"), x.assemble);
  s.submit = true;
  s.sbatch = dir / "no_sbatch_here";
  EXPECT_EQ(scenarios::submit_dataset_to_slurm(sw, d, s), 1);
  d.frames = 43;  // six runs give 42
  EXPECT_THROW(scenarios::dataset_slurm_scripts(sw, d, s), scenarios::ScenarioError);
  d.frames = 20;
  d.sweep.out_dir = dir / "out\"dir";
  EXPECT_THROW(scenarios::dataset_slurm_scripts(sw, d, s), std::invalid_argument);
  d.sweep.out_dir = dir / "out dir";
  s.array_tasks = 0;
  EXPECT_THROW(scenarios::dataset_slurm_scripts(sw, d, s), std::invalid_argument);
  // The command line: --slurm excludes --shard, its options need it.
  const Cli c = run_cli("dataset " + (dir / "sweep.yaml").string() + " --frames 20 --out " + (dir / "o").string() + " --slurm --shard 0/2", dir);
  EXPECT_NE(c.status, 0);
  const Cli n = run_cli("dataset " + (dir / "sweep.yaml").string() + " --frames 20 --out " + (dir / "o").string() + " --array-tasks 2", dir);
  EXPECT_NE(n.status, 0);
  fs::remove_all(dir);
}

// `twinrig bench material` on the sweep engine, with a stand-in for `twinrig run` that recognises every
// material but calls plastic "elastic" and crashes on one repetition: the table, the confusion
// matrix and bench_report.json come out of the sweep's summary.
TEST(Sweep, BenchMaterialIsASweepWithItsTableOnTop) {
  const fs::path dir = scratch("bench");
  const fs::path fake = dir / "fake_twinrig";
  std::ofstream(fake) << R"(#!/bin/bash
scenario="$2"; out=""; seed=0
while [ $# -gt 0 ]; do
  case "$1" in --out) out="$2"; shift ;; --seed) seed="$2"; shift ;; esac
  shift
done
mkdir -p "$out"
name=$(basename "$scenario" .yaml); name=${name#squeeze_}; name=${name//_/-}
[ "$name" = plastic ] && name=elastic
[ "$name" = rigid ] && [ "$seed" = 6 ] && kill -SEGV $$
printf '{"passed": true, "metrics": {}, "criteria": [], "labels": {"material.class": "%s", "trial_1.class": "%s"}}\n' "$name" "$name" > "$out/report.json"
)";
  fs::permissions(fake, fs::perms::owner_all);
  scenarios::BenchMaterialOptions o;
  o.repetitions = 2;
  o.seed = 5;
  o.jobs = 2;
  o.scenarios_dir = kSource / "scenarios";
  o.out_dir = dir / "out";
  o.executable = fake;
  o.quiet = true;
  EXPECT_EQ(scenarios::bench_material_command(o), 1) << "a crashed run makes the experiment incomplete";
  const json r = read_json(o.out_dir / "bench_report.json");
  EXPECT_EQ(r["repetitions"], 2);
  EXPECT_EQ(r["first_seed"], 5);
  EXPECT_EQ(r["failed_runs"], 1);
  ASSERT_EQ(r["runs"].size(), 8u);
  EXPECT_EQ(r["rates"]["rigid"]["correct"], 1);
  EXPECT_EQ(r["rates"]["elastic"]["correct"], 2);
  EXPECT_EQ(r["rates"]["elasto-plastic"]["correct"], 2);
  EXPECT_EQ(r["rates"]["plastic"]["correct"], 0);
  EXPECT_EQ(r["confusion"]["plastic"]["elastic"], 2);
  EXPECT_EQ(r["confusion"]["rigid"]["none"], 1);
  EXPECT_EQ(r["trial_confusion"]["elasto-plastic"]["elasto-plastic"], 2);
  for (const auto& run : r["runs"]) {
    EXPECT_TRUE(fs::exists(o.out_dir / run["folder"].get<std::string>() / "report.json") || !run["error"].is_null()) << run;
    EXPECT_EQ(run["repetition"], run["seed"].get<int>() - 5 + 1);
  }
  // The sweep underneath: its summary and its file, which repeats (here: resumes) the experiment.
  const json s = read_json(o.out_dir / "summary.json");
  EXPECT_EQ(s["runs_total"], 8);
  EXPECT_EQ(s["counts"]["crashed"], 1);
  scenarios::SweepOptions so;
  so.out_dir = o.out_dir;
  so.executable = fake;
  so.quiet = true;
  const auto t = scenarios::run_sweep(scenarios::load_sweep(o.out_dir / "material.sweep.yaml"), so);
  EXPECT_EQ(t.resumed, 8u);
  EXPECT_EQ(t.executed, 0u);
  fs::remove_all(dir);
}

// Every shipped example sweep expands and validates (every run loads as a scenario).
TEST(Sweep, ShippedSweepsExpandAndValidate) {
  const std::map<std::string, std::size_t> expected = {
      {"manipulator_gains.yaml", 18}, {"camera_noise.yaml", 24}, {"squeeze_lighting.yaml", 60}, {"material.yaml", 80},
      {"card_recognition.yaml", 10}, {"pick_and_place.yaml", 8}, {"card_dataset.yaml", 48}};
  std::size_t seen = 0;
  for (const auto& f : fs::directory_iterator(kSource / "scenarios" / "sweeps")) {
    if (f.path().extension() != ".yaml") continue;
    ++seen;
    const auto sw = scenarios::load_sweep(f.path());
    ASSERT_TRUE(expected.count(f.path().filename().string())) << f.path() << ": add it here";
    EXPECT_EQ(sw.runs.size(), expected.at(f.path().filename().string())) << f.path();
  }
  EXPECT_EQ(seen, expected.size());
}

// A sweep killed in the middle (Ctrl-C, a lost node): its run in flight dies with it, leaves no
// outcome, and the next invocation redoes exactly that run.
namespace {

// Waits for `pid`, a child of this process (adopted as subreaper), to end and reaps it; false if it
// is still running after `limit`.
bool reap_within(pid_t pid, std::chrono::seconds limit, int& status) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < until) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) return true;
    if (r < 0 && errno != EINTR) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

}  // namespace

TEST(Sweep, AnInterruptedRunIsRedoneAndTheFinishedOnesAreNot) {
  const fs::path dir = scratch("interrupt");
  const fs::path fake = dir / "fake_twinrig";
  std::ofstream(fake) << R"(#!/bin/bash
out=""; kp=0
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift ;;
    --set) case "$2" in task.gains.kp=*) kp="${2#*=}" ;; esac; shift ;;
  esac
  shift
done
mkdir -p "$out"
echo $$ > "$out/pid.partial" && mv "$out/pid.partial" "$out/pid"
if [ "$kp" = 300 ] && [ ! -f "$out/../../go" ]; then exec sleep 600; fi
echo '{"passed": true, "metrics": {"kp": '"$kp"'}, "criteria": []}' > "$out/report.json"
)";
  fs::permissions(fake, fs::perms::owner_all);
  const auto sw = scenarios::load_sweep(write_sweep(dir, "grid:\n  task.gains.kp: [200, 300]\n"));
  scenarios::SweepOptions o;
  o.out_dir = dir / "out";
  o.jobs = 2;
  o.executable = fake;
  o.quiet = true;
  const fs::path hung = o.out_dir / "runs" / sw.runs[1].id;
  // This process adopts the sweep's orphans, so the run in flight becomes its child when the sweep
  // dies and its end is seen by reaping it. A liveness probe (kill(pid, 0)) would also count a
  // zombie waiting for init to reap it (seen here: init reaps orphans 1-2 s late, later under load).
  ASSERT_EQ(::prctl(PR_SET_CHILD_SUBREAPER, 1), 0);
  const pid_t sweeper = ::fork();
  ASSERT_GE(sweeper, 0);
  if (sweeper == 0) {
    scenarios::run_sweep(sw, o);
    ::_exit(0);
  }
  // Wait until the first run is recorded and the second is running, then kill the sweep.
  const auto t0 = std::chrono::steady_clock::now();
  while (!(fs::exists(o.out_dir / "runs" / sw.runs[0].id / "outcome.json") && fs::exists(hung / "pid")) &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(45))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ::kill(sweeper, SIGKILL);
  int status = 0;
  ::waitpid(sweeper, &status, 0);
  ASSERT_TRUE(fs::exists(hung / "pid")) << "the second run never started";
  const pid_t child = std::stoi(read_text(hung / "pid"));
  // The run sleeps 600 s unless its death signal (PR_SET_PDEATHSIG) killed it with the sweep.
  int child_status = 0;
  const bool reaped = reap_within(child, std::chrono::seconds(60), child_status);
  ::prctl(PR_SET_CHILD_SUBREAPER, 0);
  ASSERT_TRUE(reaped) << "the run in flight dies with the sweep";
  EXPECT_TRUE(WIFSIGNALED(child_status) && WTERMSIG(child_status) == SIGKILL) << "status " << child_status;
  EXPECT_FALSE(fs::exists(hung / "outcome.json"));
  EXPECT_EQ(scenarios::merge_sweep(o.out_dir).missing, 1u);
  // Resume: only the interrupted run, and this time it finishes.
  std::ofstream(o.out_dir / "go") << "";
  const auto t = scenarios::run_sweep(sw, o);
  EXPECT_EQ(t.resumed, 1u);
  EXPECT_EQ(t.executed, 1u);
  EXPECT_EQ(t.passed, 2u);
  EXPECT_EQ(read_json(o.out_dir / "summary.json")["runs"][1]["metrics"]["kp"], 300);
  fs::remove_all(dir);
}
