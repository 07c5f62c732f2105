#include "core/model_checks.hpp"

#include <vector>

#include "twinrig/control/parallel_kinematics.hpp"
#include "twinrig/sim/operator_hand.hpp"

namespace twinrig::scenarios {
namespace {

const char* kind_name(mjtObj type) {
  switch (type) {
    case mjOBJ_BODY: return "body";
    case mjOBJ_JOINT: return "joint";
    case mjOBJ_GEOM: return "geom";
    case mjOBJ_SITE: return "site";
    case mjOBJ_CAMERA: return "camera";
    case mjOBJ_LIGHT: return "light";
    case mjOBJ_MATERIAL: return "material";
    case mjOBJ_ACTUATOR: return "actuator";
    case mjOBJ_EQUALITY: return "equality";
    default: return "object";
  }
}

class Checker {
 public:
  Checker(const Scenario& sc, const mjModel& m, const KeyLocation& where) : sc_(sc), m_(m), where_(where) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw ScenarioError(where_(key) + ": " + what);
  }

  /// The object's id; fails naming `key` when the model lacks it. `why`: what needs it.
  int need(const std::string& key, mjtObj type, const std::string& name, const std::string& why) const {
    const int id = mj_name2id(&m_, type, name.c_str());
    if (id < 0)
      fail(key, "the model " + sc_.model.string() + " has no " + kind_name(type) + " named '" + name + "'" +
                    (why.empty() ? "" : " (" + why + ")"));
    return id;
  }
  bool has(mjtObj type, const std::string& name) const { return mj_name2id(&m_, type, name.c_str()) >= 0; }

  // The parallel manipulator (sim::SimulatedManipulator) and the kinematics from task.urdf.
  void manipulator(const ManipulatorRig& rig, const std::string& why) const {
    for (const char* a : {"a", "b", "c"}) {
      const int j = need("model", mjOBJ_JOINT, std::string("rail_") + a, why);
      if (m_.jnt_type[j] != mjJNT_SLIDE || !m_.jnt_limited[j])
        fail("model", "joint 'rail_" + std::string(a) + "' of " + sc_.model.string() + " must be a limited slide joint (" + why + ")");
      need("model", mjOBJ_ACTUATOR, std::string("cylinder_") + a, why);
      need("model", mjOBJ_BODY, std::string("leg_") + a, why);
      need("model", mjOBJ_JOINT, std::string("leg_") + a + "_ball", why);
    }
    for (const char* x : {"platform_x", "platform_y", "platform_z"}) need("model", mjOBJ_JOINT, x, why);
    need("model", mjOBJ_SITE, "tcp", why);
    control::ParallelManipulatorGeometry g;
    try {
      g = control::load_parallel_manipulator(rig.urdf);
    } catch (const std::exception& e) {
      fail("task.urdf", e.what());
    }
    for (const auto& axis : g.axes)
      need("task.urdf", mjOBJ_JOINT, axis.joint, "a rail joint of " + rig.urdf.string());
  }

  // The operator's hand (sim::OperatorHand, models/operator_hand.xml).
  void operator_hand(const std::string& why) const {
    const int b = need("model", mjOBJ_BODY, "operator_hand", why);
    if (m_.body_mocapid[b] < 0) fail("model", "body 'operator_hand' of " + sc_.model.string() + " must be a mocap body (" + why + ")");
    need("model", mjOBJ_MATERIAL, "operator_skin", why);
    for (const auto& j : sim::OperatorHand::joint_names()) need("model", mjOBJ_JOINT, j, why);
    // The fingers' base bodies, whose spread sim::OperatorHand scales.
    for (const char* f : {"index", "middle", "ring", "little"}) need("model", mjOBJ_BODY, std::string("operator_") + f + "_1", why);
  }

  // A card of the model (sim::place_cards, sim::card_face_truth): body, free joint and box geom.
  void card(const std::string& key, const std::string& label, const std::string& why) const {
    need(key, mjOBJ_BODY, "card_" + label, why);
    need(key, mjOBJ_JOINT, "card_" + label + "_free", why);
    need(key, mjOBJ_GEOM, "card_" + label, why);
  }
  // The table and shelf, and every card of the model (a body card_<label> with a joint card_<label>_free):
  // sim::place_cards parks the cards not laid out on the shelf.
  void card_table(const std::string& why) const {
    need("model", mjOBJ_GEOM, "table_top", why);
    need("model", mjOBJ_GEOM, "card_shelf", why);
    for (const std::string& body : model_cards())
      need("model", mjOBJ_GEOM, body, "the card " + body + " of the model, parked on the shelf by " + why);
  }
  std::vector<std::string> model_cards() const {
    std::vector<std::string> out;
    for (int b = 0; b < m_.nbody; ++b) {
      const char* name = mj_id2name(&m_, mjOBJ_BODY, b);
      const std::string body = name ? name : "";
      if (body.rfind("card_", 0) == 0 && has(mjOBJ_JOINT, body + "_free")) out.push_back(body);
    }
    return out;
  }

 private:
  const Scenario& sc_;
  const mjModel& m_;
  const KeyLocation& where_;
};

}  // namespace

void check_model_names(const Scenario& sc, const mjModel& m, const KeyLocation& where) {
  const Checker c(sc, m, where);
  if (sc.has_camera) c.need("camera.name", mjOBJ_CAMERA, sc.camera.camera, "");
  const std::string task = "task " + sc.task_type;
  if (sc.task_type == "camera_accuracy") {
    const int g = c.need("task.table_geom", mjOBJ_GEOM, sc.camera_accuracy.table_geom, "");
    if (m.geom_type[g] != mjGEOM_BOX)
      c.fail("task.table_geom", "geom '" + sc.camera_accuracy.table_geom + "' must be a box (its top face is the reference plane)");
    for (const auto& marker : sc.camera_accuracy.markers) c.need("task.markers", mjOBJ_GEOM, marker, "");
  } else if (sc.task_type == "manipulator_tracking") {
    c.manipulator(sc.manipulator_tracking.rig, task);
  } else if (sc.task_type == "card_recognition") {
    for (const auto& l : sc.card_recognition.labels) c.card("task.labels", l, "card " + l);
    c.card_table(task);
    for (const char* a : {"a", "b", "c"}) {
      c.need("model", mjOBJ_JOINT, std::string("rail_") + a, task + " holds the manipulator at home");
      c.need("model", mjOBJ_ACTUATOR, std::string("cylinder_") + a, task + " holds the manipulator at home");
    }
  } else if (sc.task_type == "pick_and_place") {
    const PickAndPlaceTask& t = sc.pick_and_place;
    c.manipulator(t.rig, task);
    c.card_table(task);
    for (const auto& l : t.cards_on_table) c.card("task.cards_on_table", l, "card " + l);
    // The suction cup can pick every card of the model: each needs its weld.
    for (const std::string& body : c.model_cards()) c.need("model", mjOBJ_EQUALITY, "suction_" + body, "the suction cup's weld to " + body);
    c.need("task.webcam", mjOBJ_CAMERA, t.webcam, "the operator's hand is shown to it");
    c.operator_hand(task);
  } else if (sc.task_type == "gesture_counting") {
    const GestureCountingTask& t = sc.gesture_counting;
    c.need("task.webcam.name", mjOBJ_CAMERA, t.camera, "");
    c.need("model", mjOBJ_MATERIAL, "gesture_backdrop", task);
    if (t.randomise.wall_probability > 0)
      c.need("task.randomise.wall_probability", mjOBJ_TEXTURE, "gesture_wall", "the painted-wall backdrop");
    c.operator_hand(task);
    int distractors = 0;
    for (;; ++distractors) {
      const std::string name = "gesture_distractor_" + std::to_string(distractors);
      const int g = mj_name2id(&m, mjOBJ_GEOM, name.c_str());
      if (g < 0) break;
      if (m.geom_matid[g] < 0) c.fail("model", "geom '" + name + "' of " + sc.model.string() + " needs its own material (" + task + ")");
    }
    if (distractors < t.randomise.distractors_max)
      c.fail("task.randomise.distractors_max", std::to_string(t.randomise.distractors_max) + " distractors asked for but the model has " +
                                                   std::to_string(distractors) + " (geoms gesture_distractor_<i>)");
  } else if (sc.task_type == "squeeze") {
    const std::string object = task + ": the object's slices slice_0, slice_1, ... joined by joints gap_1, ...";
    c.need("model", mjOBJ_BODY, "slice_0", object);
    c.need("model", mjOBJ_GEOM, "slice_0", object);
    c.need("model", mjOBJ_BODY, "slice_1", object);
    for (int i = 1; c.has(mjOBJ_BODY, "slice_" + std::to_string(i)); ++i) {
      const int j = c.need("model", mjOBJ_JOINT, "gap_" + std::to_string(i), object);
      if (m.jnt_type[j] != mjJNT_SLIDE) c.fail("model", "joint 'gap_" + std::to_string(i) + "' must be a slide joint (" + object + ")");
    }
    c.need("model", mjOBJ_JOINT, "object_free", task);
    const std::string hand = task + ": the Barrett hand of models/barrett_hand.xml";
    for (const char* f : {"f1", "f2", "f3"}) {
      c.need("model", mjOBJ_JOINT, std::string(f) + "_inner_joint", hand);
      c.need("model", mjOBJ_JOINT, std::string(f) + "_outer_joint", hand);
      c.need("model", mjOBJ_ACTUATOR, std::string(f) + "_inner", hand);
      c.need("model", mjOBJ_ACTUATOR, std::string(f) + "_outer", hand);
    }
    c.need("model", mjOBJ_JOINT, "f1_spread", hand);
    c.need("model", mjOBJ_ACTUATOR, "spread", hand);
  }
}

}  // namespace twinrig::scenarios
