// libFuzzer harness: the sweep loader, expansion and validation of every run (the base scenario is one
// of the shipped ones, linked into the workspace). The loader may only throw ScenarioError.
#include "fuzz_workspace.hpp"
#include "twinrig/scenarios/sweep.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace twinrig;
  const auto file = fuzz::write(fuzz::workspace() / "scenarios" / "sweeps" / "fuzz.yaml",
                                std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    const scenarios::Sweep sweep = scenarios::load_sweep(file);
    (void)scenarios::shard_runs(sweep, {0, 2});
  } catch (const scenarios::ScenarioError&) {
  }
  return 0;
}
