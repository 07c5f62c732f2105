// Local execution of a sweep: child `twinrig run` processes on a pool of job slots, progress lines,
// resume from the output folder, one outcome.json per run.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <iterator>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "batch/child_process.hpp"
#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/scenarios/sweep.hpp"

namespace twinrig::scenarios {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kDefaultTimeout_s = 900.0;
constexpr double kLogInterval_s = 10.0;  // progress lines when stderr is not a terminal

const char* kind_name(SweepParameter::Kind k) {
  switch (k) {
    case SweepParameter::Kind::kGrid: return "grid";
    case SweepParameter::Kind::kUniform: return "uniform";
    case SweepParameter::Kind::kInt: return "int";
    case SweepParameter::Kind::kChoice: return "choice";
  }
  return "grid";
}

std::string host_name() {
  char buf[256] = {0};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "?";
  return buf;
}

// The expansion as merge reads it back.
std::string sweep_json(const Sweep& sw) {
  json params = json::array();
  for (const auto& p : sw.parameters) {
    json e = {{"key", p.key}, {"kind", kind_name(p.kind)}};
    if (p.kind == SweepParameter::Kind::kGrid || p.kind == SweepParameter::Kind::kChoice) e["values"] = p.values;
    if (p.kind == SweepParameter::Kind::kUniform || p.kind == SweepParameter::Kind::kInt) e["range"] = {p.lo, p.hi};
    params.push_back(e);
  }
  json runs = json::array();
  for (const auto& r : sw.runs) {
    json pv = json::array();
    for (const auto& [k, v] : r.parameters) pv.push_back({{"key", k}, {"value", v}});
    json e = {{"index", r.index}, {"id", r.id}, {"scenario", r.scenario.string()}, {"settings", r.settings},
              {"parameters", pv}, {"seed", r.seed}, {"point", r.point}};
    if (r.draw) e["draw"] = *r.draw;
    runs.push_back(e);
  }
  json j = {{"format", "twinrig-sweep-1"}, {"name", sw.name}, {"sweep_file", sw.file.string()}, {"seed", sw.seed},
            {"parameters", params}, {"fixed", sw.fixed}, {"seeds", sw.seeds}, {"draws", sw.draws}, {"runs", runs}};
  return j.dump(1) + "\n";
}

// A run is finished when its outcome was recorded and, if that outcome had a report, the report is
// still there (a deleted report.json is redone).
bool finished(const fs::path& folder) {
  std::ifstream in(folder / "outcome.json");
  if (!in) return false;
  try {
    const json o = json::parse(in);
    child_status_from_string(o.at("status").get<std::string>());
    return !o.value("has_report", false) || fs::exists(folder / "report.json");
  } catch (const std::exception&) {
    return false;
  }
}

// When this process started, from the kernel (exec and loading the shared libraries included), so the
// Slurm overhead of a task covers everything but its runs; now, if /proc cannot tell.
double process_start_unix() {
  std::ifstream stat("/proc/self/stat"), boot("/proc/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const auto paren = text.rfind(')');
  double btime = -1;
  for (std::string line; std::getline(boot, line);)
    if (line.rfind("btime ", 0) == 0) btime = std::stod(line.substr(6));
  if (paren == std::string::npos || btime < 0) return unix_now();
  // Fields after the command name: state is field 3, starttime field 22.
  std::istringstream fields(text.substr(paren + 2));
  std::string f;
  for (int i = 3; i <= 22 && fields >> f; ++i)
    if (i == 22) return btime + std::stod(f) / static_cast<double>(::sysconf(_SC_CLK_TCK));
  return unix_now();
}
const double kProcessStartUnix = process_start_unix();

}  // namespace

void write_sweep_expansion(const Sweep& sw, const fs::path& out) {
  // Shards write identical text, so rewrite only when it changed.
  const std::string expansion = sweep_json(sw);
  if (perception::read_file_or_empty(out / "sweep.json") != expansion) perception::atomic_write_file(out / "sweep.json", expansion);
}

fs::path sweep_out_dir(const Sweep& sweep, const SweepOptions& o) {
  return o.out_dir.empty() ? fs::path("renders") / "sweeps" / sweep.name : o.out_dir;
}

SweepTally run_sweep(const Sweep& sw, const SweepOptions& o) {
  if (o.jobs < 0 || o.jobs > 1024) throw std::invalid_argument("--jobs " + std::to_string(o.jobs) + ": expected 1..1024 (or 0: one per hardware thread)");
  if (o.timeout_s < 0) throw std::invalid_argument("--timeout: expected a positive number of seconds");
  const fs::path out = sweep_out_dir(sw, o);
  const fs::path exe = o.executable.empty() ? this_executable() : fs::absolute(o.executable);
  const double timeout = o.timeout_s > 0 ? o.timeout_s : sw.timeout_s.value_or(kDefaultTimeout_s);
  const int jobs = o.jobs > 0 ? static_cast<int>(o.jobs) : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::error_code ec;
  fs::create_directories(out / "runs", ec);
  if (ec) throw std::runtime_error(out.string() + ": cannot create the sweep folder: " + ec.message());
  write_sweep_expansion(sw, out);

  const std::vector<const SweepRun*> mine = shard_runs(sw, o.shard);
  SweepTally tally;
  tally.runs = mine.size();
  std::vector<const SweepRun*> todo;
  for (const SweepRun* r : mine) {
    if (finished(out / "runs" / r->id)) {
      ++tally.resumed;
      try {
        const json oc = json::parse(perception::read_file(out / "runs" / r->id / "outcome.json"));
        (oc.at("status") == "passed" ? tally.passed : tally.not_passed)++;
      } catch (const std::exception&) {
        ++tally.not_passed;
      }
    } else {
      todo.push_back(r);
    }
  }

  const std::string label = "sweep " + sw.name + (o.shard.count > 1 ? " shard " + std::to_string(o.shard.index) + "/" + std::to_string(o.shard.count) : "");
  const bool tty = ::isatty(STDERR_FILENO) == 1;
  if (!o.quiet)
    std::cerr << label << ": " << mine.size() << " runs (" << tally.resumed << " already done), " << jobs
              << (jobs == 1 ? " job" : " jobs") << ", timeout " << timeout << " s -> " << out.string() << "\n";

  std::mutex mutex;
  std::atomic<std::size_t> next{0};
  double run_wall_sum = 0.0;
  const auto t0 = Clock::now();
  const double started_unix = kProcessStartUnix;
  auto last_line = Clock::now() - std::chrono::hours(1);
  const auto progress = [&](bool final) {  // under the mutex
    if (o.quiet) return;
    const double el = std::chrono::duration<double>(Clock::now() - t0).count();
    if (!tty && !final && std::chrono::duration<double>(Clock::now() - last_line).count() < kLogInterval_s) return;
    last_line = Clock::now();
    const std::size_t done = tally.resumed + tally.executed;
    std::ostringstream line;
    line << label << ": " << done << "/" << mine.size() << " done, " << tally.not_passed << " not passed";
    if (tally.executed > 0 && el > 0) {
      const double rate = tally.executed / el;
      char buf[96];
      std::snprintf(buf, sizeof buf, ", %.1f runs/min, ~%.0f s left", 60.0 * rate, (mine.size() - done) / rate);
      line << buf;
    }
    std::cerr << (tty ? "\r" : "") << line.str() << (tty && !final ? "" : "\n") << std::flush;
  };

  std::exception_ptr error;
  const auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= todo.size()) return;
      const SweepRun& r = *todo[i];
      const fs::path folder = out / "runs" / r.id;
      fs::remove(folder / "outcome.json", ec);
      ChildRun child{r.scenario, {}, r.settings, r.seed, folder, o.record, o.labels};
      const ChildRunResult res = run_scenario_child(exe, child, timeout);
      json oc = {{"id", r.id},
                 {"index", r.index},
                 {"status", to_string(res.status)},
                 {"reason", res.reason},
                 {"has_report", res.has_report},
                 {"wall_s", res.wall_s},
                 {"finished_unix", unix_now()},
                 {"host", host_name()},
                 {"shard", std::to_string(o.shard.index) + "/" + std::to_string(o.shard.count)}};
      try {
        perception::atomic_write_file(folder / "outcome.json", oc.dump(1) + "\n");
      } catch (...) {
        std::lock_guard lock(mutex);
        if (!error) error = std::current_exception();
      }
      std::lock_guard lock(mutex);
      ++tally.executed;
      run_wall_sum += res.wall_s;
      (res.status == ChildStatus::kPassed ? tally.passed : tally.not_passed)++;
      progress(false);
    }
  };
  {
    std::vector<std::jthread> pool;
    for (int k = 0; k < std::min<int>(jobs, static_cast<int>(todo.size())); ++k) pool.emplace_back(worker);
  }
  if (error) std::rethrow_exception(error);
  {
    std::lock_guard lock(mutex);
    progress(true);
  }

  // What this shard did and when (Slurm overhead: start against submission, wall against run time).
  const auto env = [](const char* name) -> json {
    const char* v = std::getenv(name);
    return v ? json(v) : json(nullptr);
  };
  const json shard = {{"shard", o.shard.index},
                      {"count", o.shard.count},
                      {"host", host_name()},
                      {"jobs", jobs},
                      {"runs", tally.runs},
                      {"executed", tally.executed},
                      {"resumed", tally.resumed},
                      {"started_unix", started_unix},
                      {"finished_unix", unix_now()},
                      {"wall_s", unix_now() - started_unix},
                      {"run_wall_s", run_wall_sum},
                      {"slurm_job_id", env("SLURM_JOB_ID")},
                      {"slurm_array_job_id", env("SLURM_ARRAY_JOB_ID")},
                      {"slurm_array_task_id", env("SLURM_ARRAY_TASK_ID")}};
  perception::atomic_write_file(out / "shards" / ("shard_" + std::to_string(o.shard.index) + "_of_" + std::to_string(o.shard.count) + ".json"),
                                shard.dump(1) + "\n");
  if (o.merge && o.shard.count == 1) merge_sweep(out);
  return tally;
}

}  // namespace twinrig::scenarios
