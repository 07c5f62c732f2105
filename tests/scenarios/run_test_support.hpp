#pragma once
// Helpers of the tests that run scenarios: file text, a scratch folder per test and process, a shell
// command's output and status, and the camera_table scenario shortened to 0.2 s (7 frames).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <utility>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "twinrig/scenarios/scenario.hpp"

namespace twinrig::test {

inline const std::filesystem::path kSource = TWINRIG_SOURCE_DIR;

inline std::string read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// An emptied folder path under the system temp folder: twinrig_<suite>_<name>_<pid>.
inline std::filesystem::path temp(const std::string& suite, const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() / ("twinrig_" + suite + "_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  return p;
}

/// Output (stdout and stderr) and exit status of a shell command.
inline std::pair<std::string, int> shell(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  char buf[512];
  while (p && std::fgets(buf, sizeof buf, p)) out += buf;
  const int status = p ? ::pclose(p) : -1;
  return {out, WIFEXITED(status) ? WEXITSTATUS(status) : -1};
}

/// The shipped camera_table scenario, shortened to 0.2 s (7 frames), without its frame-count criterion.
inline scenarios::Scenario short_table_scenario() {
  scenarios::Scenario sc = scenarios::load_scenario(kSource / "scenarios/camera_table.yaml");
  sc.duration_s = 0.2;
  sc.criteria.erase(std::remove_if(sc.criteria.begin(), sc.criteria.end(),
                                   [](const auto& c) { return c.metric == "frames.scored"; }),
                    sc.criteria.end());
  return sc;
}

}  // namespace twinrig::test
