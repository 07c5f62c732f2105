#pragma once
// The task types a scenario may name in `task.type`. Each lives in its own folder tasks/<type>/ with
// its config schema (the `task` keys), its metric names, the model objects it needs and its factory;
// the scenario loader, the runner and the model checks dispatch through this table.
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "twinrig/scenarios/scenario.hpp"

namespace twinrig::sim {
class MujocoWorld;
}

namespace twinrig::scenarios {

class Section;
struct SchemaContext;
class ModelChecker;
class Task;

struct TaskType {
  std::string_view name;
  /// Reads the `task` section (its `type` already read) into the scenario of `ctx`; throws ScenarioError.
  void (*read)(Section& task, SchemaContext& ctx);
  /// Names of the metrics the task reports (criteria must name one of them).
  std::vector<std::string> (*metric_names)(const Scenario& scenario);
  /// Checks the model objects the task looks up (ModelChecker::need); throws ScenarioError.
  void (*check_model)(const Scenario& scenario, const ModelChecker& model);
  /// The task on `world` (in its initial state).
  std::unique_ptr<Task> (*make)(const Scenario& scenario, sim::MujocoWorld& world);
};

/// Every task type, in alphabetical order of name.
const std::vector<const TaskType*>& task_types();

/// The type named `name`. @throws std::invalid_argument for an unknown name.
const TaskType& find_task_type(std::string_view name);

// One per folder of tasks/.
extern const TaskType camera_accuracy_task;
extern const TaskType card_recognition_task;
extern const TaskType gesture_counting_task;
extern const TaskType manipulator_tracking_task;
extern const TaskType pick_and_place_task;
extern const TaskType squeeze_task;

}  // namespace twinrig::scenarios
