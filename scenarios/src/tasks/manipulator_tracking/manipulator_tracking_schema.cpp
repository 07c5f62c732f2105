// The manipulator_tracking task's keys, metrics and model objects (docs/scenario_format.md).
#include "core/model_checks.hpp"
#include "core/schema.hpp"
#include "core/task.hpp"
#include "core/task_type.hpp"

namespace twinrig::scenarios {

std::unique_ptr<Task> make_manipulator_tracking(const Scenario& sc, sim::MujocoWorld& world);  // manipulator_tracking.cpp

namespace {

void read_manipulator_tracking(Section& t, SchemaContext& ctx) {
  ManipulatorTrackingTask& task = ctx.scenario.manipulator_tracking;
  read_manipulator_rig(t, ctx.file, ctx.scenario.timestep_s, task.rig);
  task.start = t.point("start", task.start, 2.0);
  task.goal = t.point("goal", task.goal, 2.0);
  task.hold_before_s = t.number("hold_before", task.hold_before_s, 0.0, 60.0);
  task.move_time_s = t.number("move_time", task.move_time_s, 0.0, 60.0, true);
}

std::vector<std::string> manipulator_tracking_metric_names(const Scenario&) {
  std::vector<std::string> names;
  for (const char* axis : {"a", "b", "c"})
    for (const char* m : {"rms_error_mm", "max_error_mm"}) names.push_back(std::string("axis_") + axis + "." + m);
  for (const char* m : {"end_effector.rms_error_mm", "end_effector.max_error_mm", "end_effector.final_error_mm",
                        "end_effector_true.rms_error_mm", "end_effector_true.max_error_mm", "valve.saturated_fraction",
                        "controller.steps"})
    names.push_back(m);
  return names;
}

void check_manipulator_tracking_model(const Scenario& sc, const ModelChecker& c) { c.manipulator(sc.manipulator_tracking.rig, "task " + sc.task_type); }

}  // namespace

const TaskType manipulator_tracking_task{"manipulator_tracking", &read_manipulator_tracking, &manipulator_tracking_metric_names, &check_manipulator_tracking_model, &make_manipulator_tracking};

}  // namespace twinrig::scenarios
