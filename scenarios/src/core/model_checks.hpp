#pragma once
// Load-time cross-checks between a scenario and its compiled model: every name that the task, the
// camera and the simulated devices look up in the model, so that a scenario that does not fit its
// model is rejected before a run starts.
#include <mujoco/mujoco.h>

#include <functional>
#include <string>

#include "twinrig/scenarios/scenario.hpp"

namespace twinrig::scenarios {

/// "file:line: key" (or "file: key" where no line is known) for a scenario key such as "camera.name".
using KeyLocation = std::function<std::string(const std::string& key)>;

/// Checks the names (and the kinds of a few objects) the scenario's task needs in `model`.
/// @throws ScenarioError "file:line: key: the model <file> has no <kind> named '<name>' (...)", the key
/// being the scenario key that names the object, or `model` for names the task itself fixes.
void check_model_names(const Scenario& scenario, const mjModel& model, const KeyLocation& where);

}  // namespace twinrig::scenarios
