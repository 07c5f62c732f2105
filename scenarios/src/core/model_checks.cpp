#include "core/model_checks.hpp"

#include <vector>

#include "core/task_type.hpp"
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

}  // namespace

void ModelChecker::fail(const std::string& key, const std::string& what) const {
  throw ScenarioError(where_(key) + ": " + what);
}

int ModelChecker::need(const std::string& key, mjtObj type, const std::string& name, const std::string& why) const {
  const int id = mj_name2id(&m_, type, name.c_str());
  if (id < 0)
    fail(key, "the model " + sc_.model.string() + " has no " + kind_name(type) + " named '" + name + "'" +
                  (why.empty() ? "" : " (" + why + ")"));
  return id;
}

bool ModelChecker::has(mjtObj type, const std::string& name) const { return mj_name2id(&m_, type, name.c_str()) >= 0; }

void ModelChecker::manipulator(const ManipulatorRig& rig, const std::string& why) const {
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

void ModelChecker::operator_hand(const std::string& why) const {
  const int b = need("model", mjOBJ_BODY, "operator_hand", why);
  if (m_.body_mocapid[b] < 0) fail("model", "body 'operator_hand' of " + sc_.model.string() + " must be a mocap body (" + why + ")");
  need("model", mjOBJ_MATERIAL, "operator_skin", why);
  for (const auto& j : sim::OperatorHand::joint_names()) need("model", mjOBJ_JOINT, j, why);
  // The fingers' base bodies, whose spread sim::OperatorHand scales.
  for (const char* f : {"index", "middle", "ring", "little"}) need("model", mjOBJ_BODY, std::string("operator_") + f + "_1", why);
}

void ModelChecker::card(const std::string& key, const std::string& label, const std::string& why) const {
  need(key, mjOBJ_BODY, "card_" + label, why);
  need(key, mjOBJ_JOINT, "card_" + label + "_free", why);
  need(key, mjOBJ_GEOM, "card_" + label, why);
}

void ModelChecker::card_table(const std::string& why) const {
  need("model", mjOBJ_GEOM, "table_top", why);
  need("model", mjOBJ_GEOM, "card_shelf", why);
  for (const std::string& body : model_cards())
    need("model", mjOBJ_GEOM, body, "the card " + body + " of the model, parked on the shelf by " + why);
}

std::vector<std::string> ModelChecker::model_cards() const {
  std::vector<std::string> out;
  for (int b = 0; b < m_.nbody; ++b) {
    const char* name = mj_id2name(&m_, mjOBJ_BODY, b);
    const std::string body = name ? name : "";
    if (body.rfind("card_", 0) == 0 && has(mjOBJ_JOINT, body + "_free")) out.push_back(body);
  }
  return out;
}

void check_model_names(const Scenario& sc, const mjModel& m, const KeyLocation& where) {
  const ModelChecker c(sc, m, where);
  if (sc.has_camera) c.need("camera.name", mjOBJ_CAMERA, sc.camera.camera, "");
  find_task_type(sc.task_type).check_model(sc, c);
}

}  // namespace twinrig::scenarios
