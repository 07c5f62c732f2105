#include "core/task.hpp"

#include <stdexcept>

#include "core/task_type.hpp"
#include "twinrig/sim/simulated_manipulator.hpp"

namespace twinrig::scenarios {

const std::vector<const TaskType*>& task_types() {
  static const std::vector<const TaskType*> types{&camera_accuracy_task, &card_recognition_task, &gesture_counting_task,
                                                  &manipulator_tracking_task, &pick_and_place_task, &squeeze_task};
  return types;
}

const TaskType& find_task_type(std::string_view name) {
  for (const TaskType* t : task_types())
    if (t->name == name) return *t;
  throw std::invalid_argument("unknown task type '" + std::string(name) + "'");
}

std::vector<std::string> Scenario::metric_names() const {
  for (const TaskType* t : task_types())
    if (t->name == task_type) return t->metric_names(*this);
  return {};
}

std::unique_ptr<Task> make_task(const Scenario& sc, sim::MujocoWorld& world) {
  const TaskType* type = nullptr;
  try {
    type = &find_task_type(sc.task_type);
  } catch (const std::invalid_argument&) {
    throw ScenarioError(sc.file.string() + ": task.type: unknown task '" + sc.task_type + "'");
  }
  return type->make(sc, world);
}

sim::SimulatedManipulatorConfig manipulator_device_config(const ManipulatorRig& rig, std::uint64_t seed) {
  sim::SimulatedManipulatorConfig c;
  c.cylinder = rig.cylinder;
  c.pressure_noise_pa = rig.pressure_noise_pa;
  c.command_delay_s = rig.command_delay_s;
  c.seed = seed;
  return c;
}

}  // namespace twinrig::scenarios
