// Sweeps and datasets as Slurm job arrays: task i of N runs `twinrig sweep ... --shard i/N` (or `twinrig
// dataset ... --shard i/N`) into the shared output folder; `twinrig merge` (or --wait) turns a sweep's
// shards into one report, and a dataset's assembly job, after the array, into one dataset.
#include <sys/wait.h>

#include <cctype>
#include <charconv>

#include <algorithm>
#include <chrono>
#include <thread>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "batch/child_process.hpp"
#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/scenarios/dataset.hpp"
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

// A program on PATH (or the path given). Empty when not found.
fs::path find_program(const fs::path& name) {
  if (name.has_parent_path()) return fs::exists(name) ? name : fs::path();
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  for (std::string d; std::getline(dirs, d, ':');)
    if (!d.empty() && fs::exists(fs::path(d) / name)) return fs::path(d) / name;
  return {};
}

void check(const SlurmOptions& s) {
  if (s.array_tasks < 1 || s.array_tasks > 100000) throw std::invalid_argument("--array-tasks " + std::to_string(s.array_tasks) + ": expected 1..100000");
  if (s.jobs_per_task < 1 || s.jobs_per_task > 1024) throw std::invalid_argument("--jobs " + std::to_string(s.jobs_per_task) + ": expected 1..1024 per array task");
}

fs::path executable(const SweepOptions& o) { return o.executable.empty() ? this_executable() : fs::absolute(o.executable); }

// An sbatch script: the header (`array_tasks` > 0: a job array whose logs are task_<i>.log, else one task
// logging to <log_name>.log), then `exec` of the command, run from the current directory.
std::string sbatch_script(const std::string& comment, const std::string& job_name, const fs::path& out, int array_tasks,
                          const std::string& log_name, const SlurmOptions& s, const std::string& command) {
  // sbatch splits a directive at white space unless it is in double quotes, which it does not escape.
  const std::string log = (out / "slurm" / (array_tasks > 0 ? "task_%a.log" : log_name + ".log")).string();
  if (log.find_first_of("\"\n") != std::string::npos)
    throw std::invalid_argument(out.string() + ": a Slurm job's folder cannot have a double quote or a newline in its path");
  std::ostringstream x;
  x << "#!/bin/bash\n"
    << "# " << comment << "\n"
    << "#SBATCH --job-name=" << job_name << "\n";
  if (array_tasks > 0) x << "#SBATCH --array=0-" << array_tasks - 1 << "\n";
  x << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=" << s.jobs_per_task << "\n"
    << "#SBATCH --output=\"" << log << "\"\n";
  if (!s.partition.empty()) x << "#SBATCH --partition=" << s.partition << "\n";
  if (!s.time_limit.empty()) x << "#SBATCH --time=" << s.time_limit << "\n";
  for (const auto& a : s.sbatch_args) x << "#SBATCH " << a << "\n";
  x << "set -euo pipefail\n"
    << "cd " << quote(fs::current_path().string()) << "\n"
    << "exec " << command << "\n";
  return x.str();
}

// Writes an sbatch script, executable, under <out>/slurm.
fs::path write_script(const fs::path& out, const std::string& name, const std::string& script) {
  const fs::path file = out / "slurm" / name;
  perception::atomic_write_file(file, script);
  fs::permissions(file, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
  return file;
}

// sbatch --parsable [extra...] script: the job id, or empty after saying why on stderr.
std::string submit(const fs::path& sbatch, const fs::path& script, const std::vector<std::string>& extra, const fs::path& log) {
  std::vector<std::string> argv{sbatch.string(), "--parsable"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  argv.push_back(script.string());
  const ChildOutcome child = run_child(argv, log, kSubmitTimeout_s);
  const std::string text = perception::read_file_or_empty(log);
  const std::string job_id = text.substr(0, text.find_first_of(";\n"));
  const bool ok = child.started && !child.timed_out && WIFEXITED(child.status) && WEXITSTATUS(child.status) == 0 &&
                  !job_id.empty() && std::all_of(job_id.begin(), job_id.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
  if (!ok) {
    std::cerr << "twinrig: sbatch failed" << (child.timed_out ? " (timed out)" : "") << ": " << log_message(log) << " (script "
              << script.string() << ")\n";
    return {};
  }
  return job_id;
}

// The sbatch program, or empty after saying it is missing.
fs::path find_sbatch(const SlurmOptions& s, const fs::path& script) {
  const fs::path sbatch = find_program(s.sbatch);
  if (sbatch.empty()) std::cerr << "twinrig: " << s.sbatch.string() << ": not found (is Slurm installed? the script is " << script.string() << ")\n";
  return sbatch;
}

// Polls squeue until no task of the jobs (comma-separated ids) is left. False (said on stderr) when squeue is
// missing or the wait timed out.
bool wait_for(const std::string& jobs, const fs::path& out, const SlurmOptions& s) {
  // squeue, not sbatch --wait: that polls too slowly for short tasks.
  const fs::path squeue = find_program(s.squeue);
  if (squeue.empty()) {
    std::cerr << "twinrig: " << s.squeue.string() << ": not found; cannot wait for job " << jobs << "\n";
    return false;
  }
  const auto t0 = std::chrono::steady_clock::now();
  for (int failures = 0;;) {
    const ChildOutcome q = run_child({squeue.string(), "-h", "-j", jobs, "-o", "%i %T"}, out / "slurm" / "squeue.log", kSubmitTimeout_s);
    const bool q_ok = q.started && !q.timed_out && WIFEXITED(q.status) && WEXITSTATUS(q.status) == 0;
    const std::string left = perception::read_file_or_empty(out / "slurm" / "squeue.log");
    if (q_ok && left.find_first_not_of(" \n") == std::string::npos) return true;
    // squeue fails for a job that has left the controller's memory: done, if it happened before.
    if (!q_ok && ++failures >= 3) return true;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > s.wait_timeout_s) {
      std::cerr << "twinrig: job " << jobs << " still queued or running after " << s.wait_timeout_s << " s\n";
      return false;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(s.poll_s));
  }
}

// The shortest decimal that reads back as x (the tasks must split the seeds exactly as asked).
std::string exact(double x) {
  char text[32];
  const auto r = std::to_chars(text, text + sizeof text, x);
  return std::string(text, r.ptr);
}

// The dataset command of an array task (`shard`: its shard of the runs) or of the assembly (all runs).
std::string dataset_command(const Sweep& sw, const DatasetOptions& d, const fs::path& out, const SlurmOptions& s, bool shard) {
  std::ostringstream x;
  x << quote(executable(d.sweep).string()) << " dataset " << quote(fs::absolute(sw.file).string()) << " --frames " << d.frames
    << " --val-fraction " << exact(d.val_fraction) << " --out " << quote(out.string()) << " --jobs " << s.jobs_per_task << " --quiet";
  if (shard) x << " --shard \"${SLURM_ARRAY_TASK_ID}/" << s.array_tasks << "\"";
  if (d.sweep.timeout_s > 0) x << " --timeout " << exact(d.sweep.timeout_s);
  return x.str();
}

}  // namespace

std::string slurm_script(const Sweep& sw, const SweepOptions& o, const SlurmOptions& s) {
  check(s);
  const fs::path out = fs::absolute(sweep_out_dir(sw, o));
  const int n = s.array_tasks;
  std::ostringstream command;
  command << quote(executable(o).string()) << " sweep " << quote(fs::absolute(sw.file).string()) << " --shard \"${SLURM_ARRAY_TASK_ID}/" << n
          << "\" --out " << quote(out.string()) << " --jobs " << s.jobs_per_task;
  if (o.timeout_s > 0) command << " --timeout " << o.timeout_s;
  if (o.record) command << " --record";
  if (o.record && !o.labels.empty()) command << " --labels " << o.labels;
  return sbatch_script("twinrig sweep " + sw.name + ": " + std::to_string(sw.runs.size()) + " runs in " + std::to_string(n) +
                           " array tasks; task i runs shard i/" + std::to_string(n) + ".",
                       "twinrig-" + sw.name, out, n, "", s, command.str());
}

int submit_sweep_to_slurm(const Sweep& sw, const SweepOptions& o, const SlurmOptions& s) {
  const fs::path out = fs::absolute(sweep_out_dir(sw, o));
  const fs::path file = write_script(out, "sweep.sbatch", slurm_script(sw, o, s));
  // The expansion is in place before any task starts (each task writes the same).
  write_sweep_expansion(sw, out);
  if (!s.submit) {
    std::cout << "wrote " << file.string() << " (not submitted)\n";
    return 0;
  }
  const fs::path sbatch = find_sbatch(s, file);
  if (sbatch.empty()) return 1;
  const double submitted = unix_now();
  const std::string job_id = submit(sbatch, file, {}, out / "slurm" / "sbatch.log");
  if (job_id.empty()) return 1;
  const nlohmann::json sub = {{"job_id", job_id}, {"submitted_unix", submitted}, {"array_tasks", s.array_tasks}, {"runs", sw.runs.size()}};
  perception::atomic_write_file(out / "slurm" / "submit.json", sub.dump(1) + "\n");
  std::cout << "submitted job array " << job_id << ": " << s.array_tasks << " tasks, " << sw.runs.size() << " runs -> " << out.string() << "\n";
  if (!s.wait) {
    std::cout << "when it has finished: twinrig merge " << out.string() << "\n";
    return 0;
  }
  if (!wait_for(job_id, out, s)) {
    std::cerr << "twinrig: merge later: twinrig merge " << out.string() << "\n";
    return 1;
  }
  const MergeTally m = merge_sweep(out);
  std::cout << "merged " << m.runs << " runs: " << m.passed << " passed, " << m.not_passed << " not passed, " << m.missing
            << " missing -> " << (out / "report.html").string() << "\n";
  return m.missing == 0 ? 0 : 1;
}

DatasetSlurmScripts dataset_slurm_scripts(const Sweep& sw, const DatasetOptions& d, const SlurmOptions& s) {
  check(s);
  if (d.sweep.out_dir.empty()) throw ScenarioError("a dataset needs --out");
  if (!(d.val_fraction >= 0 && d.val_fraction <= 1))
    throw ScenarioError("--val-fraction must be in [0, 1], got " + std::to_string(d.val_fraction));
  const std::size_t runs = dataset_runs(sw, d.frames).runs.size();  // a bad --frames fails here, not on the cluster
  const fs::path out = fs::absolute(d.sweep.out_dir);
  const int n = s.array_tasks;
  DatasetSlurmScripts x;
  x.array = sbatch_script("twinrig dataset " + sw.name + ": " + std::to_string(runs) + " runs for " + std::to_string(d.frames) +
                              " frames in " + std::to_string(n) + " array tasks; task i records shard i/" + std::to_string(n) + ".",
                          "twinrig-" + sw.name, out, n, "", s, dataset_command(sw, d, out, s, true));
  x.assemble = sbatch_script("twinrig dataset " + sw.name + ": the assembly after the array (it also records any run a task left unfinished).",
                             "twinrig-" + sw.name + "-assemble", out, 0, "assemble", s, dataset_command(sw, d, out, s, false));
  return x;
}

int submit_dataset_to_slurm(const Sweep& sw, const DatasetOptions& d, const SlurmOptions& s) {
  const DatasetSlurmScripts scripts = dataset_slurm_scripts(sw, d, s);
  const fs::path out = fs::absolute(d.sweep.out_dir);
  const fs::path array = write_script(out, "dataset.sbatch", scripts.array);
  const fs::path assemble = write_script(out, "assemble.sbatch", scripts.assemble);
  if (!s.submit) {
    std::cout << "wrote " << array.string() << " and " << assemble.string() << " (not submitted)\n";
    return 0;
  }
  const fs::path sbatch = find_sbatch(s, array);
  if (sbatch.empty()) return 1;
  const double submitted = unix_now();
  const std::string array_id = submit(sbatch, array, {}, out / "slurm" / "sbatch.log");
  if (array_id.empty()) return 1;
  // afterany: the assembly runs even when a task failed, and records what that task left undone.
  const std::string assemble_id = submit(sbatch, assemble, {"--dependency=afterany:" + array_id}, out / "slurm" / "sbatch_assemble.log");
  if (assemble_id.empty()) return 1;
  const nlohmann::json sub = {{"job_id", array_id}, {"assemble_job_id", assemble_id}, {"submitted_unix", submitted},
                              {"array_tasks", s.array_tasks}, {"frames", d.frames}};
  perception::atomic_write_file(out / "slurm" / "submit.json", sub.dump(1) + "\n");
  std::cout << "submitted job array " << array_id << " (" << s.array_tasks << " tasks) and its assembly, job " << assemble_id << " -> "
            << out.string() << "\n";
  if (!s.wait) return 0;
  if (!wait_for(array_id + "," + assemble_id, out, s)) return 1;
  if (!fs::exists(out / "manifest.json")) {
    std::cerr << "twinrig: the assembly left no manifest.json: see " << (out / "slurm" / "assemble.log").string() << "\n";
    return 1;
  }
  const nlohmann::json manifest = nlohmann::json::parse(perception::read_file(out / "manifest.json"));
  std::cout << "dataset " << sw.name << ": " << manifest.value("frames", 0) << " frames -> " << (out / "manifest.json").string() << "\n";
  return 0;
}

}  // namespace twinrig::scenarios
