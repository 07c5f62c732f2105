// A sweep as a Slurm job array: task i of N runs `twinrig sweep ... --shard i/N` into the shared
// output folder; `twinrig merge` (or --wait) turns the shards into one report.
#include <sys/wait.h>

#include <cctype>

#include <algorithm>
#include <chrono>
#include <thread>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "batch/child_process.hpp"
#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/scenarios/sweep.hpp"

namespace twinrig::scenarios {
namespace fs = std::filesystem;

namespace {

constexpr double kSubmitTimeout_s = 120.0;

// A word for bash, in single quotes.
std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A program on PATH (or the path given). Empty when not found.
fs::path find_program(const fs::path& name) {
  if (name.has_parent_path()) return fs::exists(name) ? name : fs::path();
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  for (std::string d; std::getline(dirs, d, ':');)
    if (!d.empty() && fs::exists(fs::path(d) / name)) return fs::path(d) / name;
  return {};
}

}  // namespace

std::string slurm_script(const Sweep& sw, const SweepOptions& o, const SlurmOptions& s) {
  if (s.array_tasks < 1 || s.array_tasks > 100000) throw std::invalid_argument("--array-tasks " + std::to_string(s.array_tasks) + ": expected 1..100000");
  if (s.jobs_per_task < 1 || s.jobs_per_task > 1024) throw std::invalid_argument("--jobs " + std::to_string(s.jobs_per_task) + ": expected 1..1024 per array task");
  const fs::path out = fs::absolute(sweep_out_dir(sw, o));
  const fs::path exe = o.executable.empty() ? this_executable() : fs::absolute(o.executable);
  const int n = s.array_tasks;
  std::ostringstream x;
  x << "#!/bin/bash\n"
    << "# twinrig sweep " << sw.name << ": " << sw.runs.size() << " runs in " << n << " array tasks; task i runs shard i/" << n << ".\n"
    << "#SBATCH --job-name=twinrig-" << sw.name << "\n"
    << "#SBATCH --array=0-" << n - 1 << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=" << s.jobs_per_task << "\n"
    << "#SBATCH --output=" << (out / "slurm" / "task_%a.log").string() << "\n";
  if (!s.partition.empty()) x << "#SBATCH --partition=" << s.partition << "\n";
  if (!s.time_limit.empty()) x << "#SBATCH --time=" << s.time_limit << "\n";
  for (const auto& a : s.sbatch_args) x << "#SBATCH " << a << "\n";
  x << "set -euo pipefail\n"
    << "cd " << quote(fs::current_path().string()) << "\n"
    << "exec " << quote(exe.string()) << " sweep " << quote(fs::absolute(sw.file).string()) << " --shard \"${SLURM_ARRAY_TASK_ID}/" << n
    << "\" --out " << quote(out.string()) << " --jobs " << s.jobs_per_task;
  if (o.timeout_s > 0) x << " --timeout " << o.timeout_s;
  if (o.record) x << " --record";
  x << "\n";
  return x.str();
}

int submit_sweep_to_slurm(const Sweep& sw, const SweepOptions& o, const SlurmOptions& s) {
  const fs::path out = fs::absolute(sweep_out_dir(sw, o));
  const std::string script = slurm_script(sw, o, s);
  const fs::path file = out / "slurm" / "sweep.sbatch";
  perception::atomic_write_file(file, script);
  fs::permissions(file, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
  // The expansion is in place before any task starts (each task writes the same).
  write_sweep_expansion(sw, out);
  if (!s.submit) {
    std::cout << "wrote " << file.string() << " (not submitted)\n";
    return 0;
  }
  const fs::path sbatch = find_program(s.sbatch);
  if (sbatch.empty()) {
    std::cerr << "twinrig: " << s.sbatch.string() << ": not found (is Slurm installed? the script is " << file.string() << ")\n";
    return 1;
  }
  const double submitted = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  const fs::path log = out / "slurm" / "sbatch.log";
  const ChildOutcome child = run_child({sbatch.string(), "--parsable", file.string()}, log, kSubmitTimeout_s);
  const std::string text = read_text(log);
  const std::string job_id = text.substr(0, text.find_first_of(";\n"));
  const bool ok = child.started && !child.timed_out && WIFEXITED(child.status) && WEXITSTATUS(child.status) == 0 &&
                  !job_id.empty() && std::all_of(job_id.begin(), job_id.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
  if (!ok) {
    std::cerr << "twinrig: sbatch failed" << (child.timed_out ? " (timed out)" : "") << ": " << log_message(log) << " (script "
              << file.string() << ")\n";
    return 1;
  }
  const nlohmann::json sub = {{"job_id", job_id}, {"submitted_unix", submitted}, {"array_tasks", s.array_tasks}, {"runs", sw.runs.size()}};
  perception::atomic_write_file(out / "slurm" / "submit.json", sub.dump(1) + "\n");
  std::cout << "submitted job array " << job_id << ": " << s.array_tasks << " tasks, " << sw.runs.size() << " runs -> " << out.string() << "\n";
  if (!s.wait) {
    std::cout << "when it has finished: twinrig merge " << out.string() << "\n";
    return 0;
  }
  // Wait: poll squeue until no task of the array is left (sbatch --wait polls too slowly for short tasks).
  const fs::path squeue = find_program(s.squeue);
  if (squeue.empty()) {
    std::cerr << "twinrig: " << s.squeue.string() << ": not found; cannot wait for the array\n";
    return 1;
  }
  const auto t0 = std::chrono::steady_clock::now();
  for (int failures = 0;;) {
    const ChildOutcome q = run_child({squeue.string(), "-h", "-j", job_id, "-o", "%i %T"}, out / "slurm" / "squeue.log", kSubmitTimeout_s);
    const bool q_ok = q.started && !q.timed_out && WIFEXITED(q.status) && WEXITSTATUS(q.status) == 0;
    const std::string left = read_text(out / "slurm" / "squeue.log");
    if (q_ok && left.find_first_not_of(" \n") == std::string::npos) break;
    // squeue fails for a job that has left the controller's memory: done, if it happened before.
    if (!q_ok && ++failures >= 3) break;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > s.wait_timeout_s) {
      std::cerr << "twinrig: job array " << job_id << " still queued or running after " << s.wait_timeout_s << " s; merge later\n";
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(s.poll_s));
  }
  const MergeTally m = merge_sweep(out);
  std::cout << "merged " << m.runs << " runs: " << m.passed << " passed, " << m.not_passed << " not passed, " << m.missing
            << " missing -> " << (out / "report.html").string() << "\n";
  return m.missing == 0 ? 0 : 1;
}

}  // namespace twinrig::scenarios
