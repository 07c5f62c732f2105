#pragma once
// What a scenario runs and scores. The runner owns the clock and calls a task around every physics
// step and for every camera frame; the task drives the devices and computes the metrics.
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "twinrig/perception/rgbd_frame.hpp"
#include "twinrig/scenarios/scenario.hpp"
#include "twinrig/sim/simulated_camera.hpp"

namespace twinrig::sim {
struct SimulatedManipulatorConfig;
}

namespace twinrig::scenarios {

class Task {
 public:
  virtual ~Task() = default;
  /// Before physics step number `step` (0-based): read devices, run controllers, write commands.
  virtual void before_step(long long /*step*/) {}
  /// After a camera frame is delivered, with the truth rendered with it.
  virtual void on_frame(const perception::RgbdFrame& /*frame*/, const sim::SimulatedRgbdCamera& /*camera*/) {}
  /// Metrics into `metrics`; artefacts (plots) into `out_dir`, listed in `outputs`.
  virtual void finish(std::map<std::string, double>& metrics, const std::filesystem::path& out_dir,
                      std::map<std::string, std::string>& outputs) = 0;
  /// After finish(): text results (e.g. a recognised class) and wall-clock figures, which are not
  /// metrics (a metric is a number that the same seed reproduces exactly).
  virtual void annotate(std::map<std::string, std::string>& /*labels*/, std::map<std::string, double>& /*timing*/) {}
  /// The task's ground truth for the frame just delivered (labels.jsonl's "task" object, docs/footage.md),
  /// e.g. the squeezed object's compression. Called only when footage is recorded.
  virtual void frame_labels(nlohmann::ordered_json& /*labels*/) const {}
  /// Before the first step: the run folder, and whether footage is being recorded.
  virtual void set_output(const std::filesystem::path& /*out_dir*/, bool /*record*/) {}
};

/// The scenario's task on `world` (which is in its initial state). @throws on bad model names.
std::unique_ptr<Task> make_task(const Scenario& scenario, sim::MujocoWorld& world);

/// The simulated manipulator of a task's rig (cylinders, pressure-sensor noise) seeded by the run's seed.
sim::SimulatedManipulatorConfig manipulator_device_config(const ManipulatorRig& rig, std::uint64_t seed);

}  // namespace twinrig::scenarios
