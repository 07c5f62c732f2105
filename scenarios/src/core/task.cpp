#include "core/task.hpp"

#include "tasks/camera_accuracy/camera_accuracy.hpp"
#include "twinrig/sim/simulated_manipulator.hpp"

namespace twinrig::scenarios {

std::unique_ptr<Task> make_manipulator_tracking(const Scenario& sc, sim::MujocoWorld& world);
std::unique_ptr<Task> make_squeeze(const Scenario& sc, sim::MujocoWorld& world);
std::unique_ptr<Task> make_gesture_counting(const Scenario& sc, sim::MujocoWorld& world);
std::unique_ptr<Task> make_card_recognition(const Scenario& sc, sim::MujocoWorld& world);
std::unique_ptr<Task> make_pick_and_place(const Scenario& sc, sim::MujocoWorld& world);

std::unique_ptr<Task> make_task(const Scenario& sc, sim::MujocoWorld& world) {
  if (sc.task_type == "camera_accuracy") return std::make_unique<CameraAccuracyScorer>(sc, world);
  if (sc.task_type == "manipulator_tracking") return make_manipulator_tracking(sc, world);
  if (sc.task_type == "squeeze") return make_squeeze(sc, world);
  if (sc.task_type == "gesture_counting") return make_gesture_counting(sc, world);
  if (sc.task_type == "card_recognition") return make_card_recognition(sc, world);
  if (sc.task_type == "pick_and_place") return make_pick_and_place(sc, world);
  throw ScenarioError(sc.file.string() + ": task.type: unknown task '" + sc.task_type + "'");
}

sim::SimulatedManipulatorConfig manipulator_device_config(const ManipulatorRig& rig, std::uint64_t seed) {
  sim::SimulatedManipulatorConfig c;
  c.cylinder = rig.cylinder;
  c.pressure_noise_pa = rig.pressure_noise_pa;
  c.seed = seed;
  return c;
}

}  // namespace twinrig::scenarios
