#pragma once
// The error message of loading a scenario with `key=value` settings, or "" if it loads: for tests of
// the parser's messages.
#include <filesystem>
#include <string>
#include <vector>

#include "twinrig/scenarios/scenario.hpp"

namespace twinrig::test {

inline std::string load_error(const std::filesystem::path& scenario, const std::vector<std::string>& settings) {
  scenarios::ScenarioOverrides o;
  o.settings = settings;
  try {
    scenarios::load_scenario(scenario, o);
  } catch (const scenarios::ScenarioError& e) {
    return e.what();
  }
  return "";
}

}  // namespace twinrig::test
