#pragma once
// Load-time cross-checks between a scenario and its compiled model: every name that the task, the
// camera and the simulated devices look up in the model, so that a scenario that does not fit its
// model is rejected before a run starts. The task's own checks are in its folder (TaskType::check_model).
#include <mujoco/mujoco.h>

#include <functional>
#include <string>
#include <vector>

#include "twinrig/scenarios/scenario.hpp"

namespace twinrig::scenarios {

/// "file:line: key" (or "file: key" where no line is known) for a scenario key such as "camera.name".
using KeyLocation = std::function<std::string(const std::string& key)>;

/// Looks objects up in the model of a scenario and fails naming the scenario key that asked for them.
class ModelChecker {
 public:
  ModelChecker(const Scenario& sc, const mjModel& m, const KeyLocation& where) : sc_(sc), m_(m), where_(where) {}

  /// @throws ScenarioError "<where key>: what".
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  /// The object's id; fails naming `key` when the model lacks it. `why`: what needs it.
  int need(const std::string& key, mjtObj type, const std::string& name, const std::string& why) const;
  bool has(mjtObj type, const std::string& name) const;
  const mjModel& model() const { return m_; }
  /// The model file, for messages.
  std::string model_file() const { return sc_.model.string(); }

  /// The parallel manipulator (sim::SimulatedManipulator) and the kinematics from task.urdf.
  void manipulator(const ManipulatorRig& rig, const std::string& why) const;
  /// The operator's hand (sim::OperatorHand, models/operator_hand.xml).
  void operator_hand(const std::string& why) const;
  /// A card of the model (sim::place_cards, sim::card_face_truth): body, free joint and box geom.
  void card(const std::string& key, const std::string& label, const std::string& why) const;
  /// The table and shelf, and every card of the model: sim::place_cards parks the cards not laid out
  /// on the shelf.
  void card_table(const std::string& why) const;
  /// Bodies card_<label> with a joint card_<label>_free.
  std::vector<std::string> model_cards() const;

 private:
  const Scenario& sc_;
  const mjModel& m_;
  const KeyLocation& where_;
};

/// Checks the names (and the kinds of a few objects) the scenario's camera and task need in `model`.
/// @throws ScenarioError "file:line: key: the model <file> has no <kind> named '<name>' (...)", the key
/// being the scenario key that names the object, or `model` for names the task itself fixes.
void check_model_names(const Scenario& scenario, const mjModel& model, const KeyLocation& where);

}  // namespace twinrig::scenarios
