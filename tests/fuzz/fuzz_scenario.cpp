// libFuzzer harness: the scenario loader with an overlay and --set settings. The input is the scenario
// file, then optionally a line "%%overlay" and an overlay file, then optionally a line "%%set" and one
// key.path=value setting per line. The loader may only throw ScenarioError.
#include <sstream>

#include "fuzz_workspace.hpp"
#include "twinrig/scenarios/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace twinrig;
  const auto& dir = fuzz::workspace();
  std::string scenario(reinterpret_cast<const char*>(data), size), overlay, settings;
  bool has_overlay = false;
  if (const auto at = scenario.find("\n%%set\n"); at != std::string::npos) {
    settings = scenario.substr(at + 7);
    scenario.resize(at + 1);
  }
  if (const auto at = scenario.find("\n%%overlay\n"); at != std::string::npos) {
    overlay = scenario.substr(at + 11);
    scenario.resize(at + 1);
    has_overlay = true;
  }
  scenarios::ScenarioOverrides o;
  if (has_overlay) o.overlays.push_back(fuzz::write(dir / "scenarios" / "fuzz_overlay.yaml", overlay));
  std::istringstream lines(settings);
  for (std::string line; std::getline(lines, line);)
    if (!line.empty()) o.settings.push_back(line);
  try {
    scenarios::load_scenario(fuzz::write(dir / "scenarios" / "fuzz.yaml", scenario), o);
  } catch (const scenarios::ScenarioError&) {
  }
  return 0;
}
