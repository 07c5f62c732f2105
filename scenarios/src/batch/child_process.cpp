#include "batch/child_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace twinrig::scenarios {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

ChildOutcome run_child(const std::vector<std::string>& argv, const fs::path& log, double timeout_s) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const std::string log_path = log.string();
  const pid_t parent = ::getpid();
  ChildOutcome out;
  const auto t0 = Clock::now();
  const pid_t pid = ::fork();
  if (pid < 0) {
    out.error = std::string("cannot start the trial: ") + std::strerror(errno);
    return out;
  }
  if (pid == 0) {
    // Only async-signal-safe calls between fork and exec.
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    const int in = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (in < 0 || fd < 0) ::_exit(126);
    ::dup2(in, STDIN_FILENO);
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  ::setpgid(pid, pid);
  out.started = true;
  // Poll for the end, backing off from 1 ms to 5 ms; kill at the timeout.
  auto pause = std::chrono::milliseconds(1);
  for (;;) {
    const pid_t r = ::waitpid(pid, &out.status, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) {
      out.error = std::string("lost the trial process: ") + std::strerror(errno);
      break;
    }
    if (std::chrono::duration<double>(Clock::now() - t0).count() > timeout_s) {
      ::kill(-pid, SIGKILL);
      ::kill(pid, SIGKILL);
      while (::waitpid(pid, &out.status, 0) < 0 && errno == EINTR) {
      }
      out.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(pause);
    pause = std::min(pause * 2, std::chrono::milliseconds(5));
  }
  out.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

std::string log_message(const fs::path& file) {
  std::ifstream in(file);
  std::string line, first;
  while (std::getline(in, line)) {
    if (line.rfind("twinrig: ", 0) == 0) return line.substr(9);
    if (first.empty()) first = line;
  }
  return first;
}

double unix_now() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

fs::path this_executable() {
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("/proc/self/exe: cannot find the twinrig executable: " + ec.message());
  return exe;
}

const char* to_string(ChildStatus s) {
  switch (s) {
    case ChildStatus::kPassed: return "passed";
    case ChildStatus::kFailed: return "failed";
    case ChildStatus::kError: return "error";
    case ChildStatus::kCrashed: return "crashed";
    case ChildStatus::kTimeout: return "timeout";
  }
  return "crashed";
}

ChildStatus child_status_from_string(const std::string& text) {
  for (ChildStatus s : {ChildStatus::kPassed, ChildStatus::kFailed, ChildStatus::kError, ChildStatus::kCrashed,
                        ChildStatus::kTimeout})
    if (text == to_string(s)) return s;
  throw std::invalid_argument("unknown run status '" + text + "'");
}

ChildRunResult run_scenario_child(const fs::path& exe, const ChildRun& run, double timeout_s) {
  std::vector<std::string> argv{exe.string(), "run", run.scenario.string()};
  for (const auto& o : run.overlays) argv.insert(argv.end(), {"--overlay", o.string()});
  for (const auto& s : run.settings) argv.insert(argv.end(), {"--set", s});
  if (run.seed) argv.insert(argv.end(), {"--seed", std::to_string(*run.seed)});
  argv.insert(argv.end(), {"--out", run.folder.string()});
  if (run.record) argv.push_back("--record");
  if (run.record && !run.labels.empty()) argv.insert(argv.end(), {"--labels", run.labels});

  ChildRunResult r;
  std::error_code ec;
  fs::create_directories(run.folder, ec);
  if (ec) {
    r.reason = run.folder.string() + ": cannot create the run folder: " + ec.message();
    return r;
  }
  // A report left by an earlier, interrupted attempt must not be taken for this one's.
  fs::remove(run.folder / "report.json", ec);
  const ChildOutcome child = run_child(argv, run.folder / "run.log", timeout_s);
  r.wall_s = child.wall_s;

  // How the child ended.
  if (!child.started || !child.error.empty()) {
    r.reason = child.error;
    return r;
  }
  if (child.timed_out) {
    r.status = ChildStatus::kTimeout;
    std::ostringstream m;
    m << "no result after " << timeout_s << " s: killed";
    r.reason = m.str();
    return r;
  }
  if (WIFSIGNALED(child.status)) {
    r.reason = std::string("killed by signal ") + std::to_string(WTERMSIG(child.status)) + " (" +
               ::strsignal(WTERMSIG(child.status)) + ")";
    return r;
  }
  const int code = WIFEXITED(child.status) ? WEXITSTATUS(child.status) : -1;
  if (code != 0 && code != 1) {
    const std::string why = log_message(run.folder / "run.log");
    r.status = ChildStatus::kError;
    r.reason = "exit status " + std::to_string(code) + (why.empty() ? "" : ": " + why);
    return r;
  }

  // Its report: metrics, criteria, an error.
  try {
    std::ifstream in(run.folder / "report.json");
    if (!in) throw std::runtime_error("no report.json");
    const nlohmann::json report = nlohmann::json::parse(in);
    for (const auto& [name, value] : report.at("metrics").items())
      r.metrics[name] = value.is_number() ? value.get<double>() : std::numeric_limits<double>::quiet_NaN();
    r.has_report = true;
    if (report.contains("error") && report["error"].is_string() && !report["error"].get<std::string>().empty()) {
      r.status = ChildStatus::kError;
      r.reason = report["error"].get<std::string>();
      return r;
    }
    std::string failed;
    for (const auto& c : report.value("criteria", nlohmann::json::array()))
      if (!c.value("passed", false)) failed += (failed.empty() ? "" : ", ") + c.value("metric", std::string("?"));
    const bool passed = report.value("passed", code == 0);
    r.status = passed ? ChildStatus::kPassed : ChildStatus::kFailed;
    if (!passed) r.reason = failed.empty() ? "the run did not pass" : "criteria failed: " + failed;
  } catch (const std::exception& e) {
    r.status = ChildStatus::kCrashed;
    r.has_report = false;
    r.reason = std::string(std::string_view(e.what()) == "no report.json" ? "" : "unreadable report.json: ") + e.what();
  }
  return r;
}

}  // namespace twinrig::scenarios
