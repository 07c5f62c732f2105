// libFuzzer harness: the MJCF load path (sim::load_model: MuJoCo's parser and compiler and our
// message), then the scenario cross-checks on what compiled. It may only throw ModelError.
#include <mujoco/mujoco.h>

#include "fuzz_workspace.hpp"
#include "core/model_checks.hpp"
#include "twinrig/sim/mujoco_world.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace twinrig;
  // In models/'s folder, so that includes and assets of the shipped models resolve.
  const auto file = fuzz::write(fuzz::workspace() / "models" / ("fuzz_" + std::to_string(::getpid()) + ".xml"),
                                std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    const auto model = sim::load_model(file);
    scenarios::Scenario sc;
    sc.model = file;
    sc.task_type = "camera_accuracy";
    sc.has_camera = true;
    sc.camera.camera = "xtion";
    sc.camera_accuracy.table_geom = "table_top";
    try {
      scenarios::check_model_names(sc, *model, [](const std::string& key) { return "fuzz.yaml: " + key; });
    } catch (const scenarios::ScenarioError&) {
    }
  } catch (const sim::ModelError&) {
  }
  std::filesystem::remove(file);
  return 0;
}
