// The camera_accuracy task's keys, metrics and model objects (docs/scenario_format.md).
#include "core/model_checks.hpp"
#include "core/schema.hpp"
#include "core/task_type.hpp"
#include "tasks/camera_accuracy/camera_accuracy.hpp"

namespace twinrig::scenarios {
namespace {

void read_camera_accuracy(Section& t, SchemaContext& ctx) {
  Scenario& sc = ctx.scenario;
  if (!sc.has_camera) t.fail_key("type", "task camera_accuracy needs a camera section");
  CameraAccuracyTask& task = sc.camera_accuracy;
  task.table_geom = t.text("table_geom", std::nullopt);
  task.markers = t.strings("markers");
  task.edge_margin_px = static_cast<int>(t.integer("edge_margin", 3, 0, 50));
  // The device's own sensor setting is always scored, as "device".
  task.noise_settings.push_back({"device", sc.camera.sensor_model, sc.camera.sensor});
  Section ns = t.section("noise_settings");
  for (const auto& kv : ns.node()) {
    const std::string name = kv.first.as<std::string>();
    if (!is_identifier(name, "_") || name == "device")
      ns.fail(kv.first, "setting name '" + name + "' must be letters, digits or '_' and not 'device'");
    Section one = ns.section(name);
    NoiseSetting setting{name, one.boolean("enabled", true), {}};
    setting.sensor = read_sensor(one, sc.camera.sensor);
    one.finish();
    task.noise_settings.push_back(setting);
  }
  ns.finish();
}

std::vector<std::string> camera_accuracy_metric_names(const Scenario& sc) {
  std::vector<std::string> names;
  for (const auto& s : sc.camera_accuracy.noise_settings)
    for (const char* m : {"mean_error_mm", "std_mm", "model_std_mm", "std_ratio", "max_abs_error_mm", "valid_fraction", "pixels"})
      names.push_back("table_depth." + s.name + "." + m);
  for (const char* m : {"projection.max_error_px", "projection.mean_error_px", "projection.markers_seen", "frames.captured",
                        "frames.dropped", "frames.scored"})
    names.push_back(m);
  return names;
}

void check_camera_accuracy_model(const Scenario& sc, const ModelChecker& c) {
  const int g = c.need("task.table_geom", mjOBJ_GEOM, sc.camera_accuracy.table_geom, "");
  if (c.model().geom_type[g] != mjGEOM_BOX)
    c.fail("task.table_geom", "geom '" + sc.camera_accuracy.table_geom + "' must be a box (its top face is the reference plane)");
  for (const auto& marker : sc.camera_accuracy.markers) c.need("task.markers", mjOBJ_GEOM, marker, "");
}

std::unique_ptr<Task> make_camera_accuracy(const Scenario& sc, sim::MujocoWorld& world) { return std::make_unique<CameraAccuracyScorer>(sc, world); }

}  // namespace

const TaskType camera_accuracy_task{"camera_accuracy", &read_camera_accuracy, &camera_accuracy_metric_names, &check_camera_accuracy_model, &make_camera_accuracy};

}  // namespace twinrig::scenarios
