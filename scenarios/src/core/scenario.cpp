#include "twinrig/scenarios/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <limits>
#include <map>
#include <memory>
#include <sstream>

#include "core/model_checks.hpp"
#include "core/schema.hpp"
#include "core/task_type.hpp"
#include "core/yaml_paths.hpp"
#include "twinrig/sim/mujoco_world.hpp"

namespace twinrig::scenarios {
namespace {

// Deep merge: mappings merge key by key, anything else replaces.
void merge_into(YAML::Node target, const YAML::Node& overlay) {
  for (const auto& kv : overlay) {
    const std::string key = kv.first.as<std::string>();
    if (kv.second.IsMap() && target[key] && target[key].IsMap())
      merge_into(target[key], kv.second);
    else
      target[key] = kv.second;
  }
}

}  // namespace

void reject_duplicate_keys(const YAML::Node& node, const std::string& file) {
  if (node.IsSequence()) {
    for (const auto& item : node) reject_duplicate_keys(item, file);
    return;
  }
  if (!node.IsMap()) return;
  std::map<std::string, int> seen;  // key -> line (1-based)
  for (const auto& kv : node) {
    const int line = kv.first.Mark().line + 1;
    if (!kv.first.IsScalar())
      throw ScenarioError(file + ":" + std::to_string(line) + ": a key must be a name, got " +
                          (kv.first.IsSequence() ? "a list" : kv.first.IsMap() ? "a mapping" : "nothing"));
    const auto [it, fresh] = seen.emplace(kv.first.Scalar(), line);
    if (!fresh)
      throw ScenarioError(file + ":" + std::to_string(line) + ": " + kv.first.Scalar() + ": the key is given twice (first on line " +
                          std::to_string(it->second) + "); which one counts would be a guess");
    reject_duplicate_keys(kv.second, file);
  }
}

namespace {

void apply_overrides(YAML::Node& root, const std::string& f, const ScenarioOverrides& o) {
  for (const auto& path : o.overlays) {
    YAML::Node overlay;
    try {
      overlay = YAML::LoadFile(path.string());
    } catch (const YAML::BadFile&) {
      throw ScenarioError(path.string() + ": cannot read overlay file");
    } catch (const YAML::Exception& e) {
      throw ScenarioError(path.string() + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
    }
    if (!overlay.IsMap()) throw ScenarioError(path.string() + ": an overlay must be a mapping of scenario keys");
    reject_duplicate_keys(overlay, path.string());
    merge_into(root, overlay);
  }
  for (const std::string& setting : o.settings) {
    const auto eq = setting.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ScenarioError(f + ": --set '" + setting + "': expected key.path=value");
    const std::string path = setting.substr(0, eq);
    YAML::Node value;
    try {
      value = YAML::Load(setting.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      throw ScenarioError(f + ": --set '" + setting + "': the value is not valid YAML: " + e.msg);
    }
    reject_duplicate_keys(value, f + ": --set '" + setting + "': the value");
    try {
      set_key(root, path, value);
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(f + ": --set '" + setting + "': " + e.what());
    }
  }
}

}  // namespace

namespace {

// The file as YAML, checked for repeated keys, with the overrides applied.
YAML::Node read_yaml(const std::filesystem::path& file, const std::string& f, const ScenarioOverrides& overrides) {
  if (!path_exists(file)) throw ScenarioError(file.string() + ": no such scenario file");
  if (folder_exists(file)) throw ScenarioError(file.string() + ": is a folder, not a scenario file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::Exception& e) {
    std::ostringstream msg;
    msg << file.string() << ":" << e.mark.line + 1 << ": YAML syntax error: " << e.msg;
    throw ScenarioError(msg.str());
  }
  if (!root || root.IsNull()) throw ScenarioError(f + ": the file is empty");
  reject_duplicate_keys(root, file.string());
  if (!overrides.empty()) {
    if (!root.IsMap()) throw ScenarioError(f + ": the file must be a mapping of keys");
    apply_overrides(root, f, overrides);
  }
  return root;
}

// name, seed, model (compiled now: a model MuJoCo refuses never starts a run), duration, physics, renderer.
std::shared_ptr<const mjModel> read_header(Section& top, const std::filesystem::path& file, Scenario& sc) {
  sc.name = top.text("name", std::nullopt);
  if (!is_identifier(sc.name, "_.-")) top.fail_key("name", "'" + sc.name + "' may contain only letters, digits, '_', '-' and '.'");
  sc.seed = static_cast<std::uint64_t>(top.integer("seed", std::nullopt, 0, std::numeric_limits<std::int64_t>::max()));
  sc.model = resolve_against(file, top.text("model", std::nullopt));
  if (!path_exists(sc.model)) top.fail_key("model", "model file '" + sc.model.string() + "' does not exist");
  std::shared_ptr<const mjModel> compiled;
  try {
    compiled = sim::cached_model(sc.model);
  } catch (const sim::ModelError& e) {
    top.fail_key("model", e.what());
  }
  sc.duration_s = top.number("duration", std::nullopt, 0.0, 3600.0, true);
  Section p = top.section("physics");
  sc.timestep_s = p.number("timestep", 0.002, 0.0, 0.1, true);
  p.finish();
  sc.renderer = top.choice("renderer", "osmesa", {"osmesa", "egl"}) == "egl" ? sim::GlBackend::egl : sim::GlBackend::osmesa;
  return compiled;
}

// The RGB-D camera (`camera`) and its depth sensor model (`sensor`).
void read_camera(Section& top, Scenario& sc) {
  sc.has_camera = top.has("camera");
  if (!sc.has_camera) {
    if (top.has("sensor")) top.fail_key("sensor", "a sensor section needs a camera section");
    return;
  }
  Section c = top.section("camera", true);
  sim::SimulatedCameraConfig& cam = sc.camera;
  cam.camera = c.text("name", std::nullopt);
  cam.intrinsics.width = static_cast<int>(c.integer("width", 640, 16, 4096));
  cam.intrinsics.height = static_cast<int>(c.integer("height", 480, 16, 4096));
  cam.intrinsics.fx = c.number("fx", std::nullopt, 1.0, 1e5);
  cam.intrinsics.fy = c.number("fy", std::nullopt, 1.0, 1e5);
  cam.intrinsics.cx = c.number("cx", (cam.intrinsics.width - 1) / 2.0, -0.5, cam.intrinsics.width - 0.5);
  cam.intrinsics.cy = c.number("cy", (cam.intrinsics.height - 1) / 2.0, -0.5, cam.intrinsics.height - 0.5);
  cam.rate_hz = c.number("rate", 30.0, 0.0, 1000.0, true);
  cam.depth_format = c.choice("depth_format", "metres", {"metres", "raw11"}) == "raw11" ? perception::DepthFormat::kRaw11
                                                                                      : perception::DepthFormat::kMetres;
  cam.render.near_m = c.number("near", 0.05, 0.0, 10.0, true);
  cam.render.far_m = c.number("far", 10.0, 0.0, 1000.0, true);
  if (cam.render.far_m <= cam.render.near_m) c.fail_key("far", "must be greater than near");
  cam.render.multisamples = static_cast<int>(c.integer("multisamples", 0, 0, 16));
  cam.render.shadows = c.boolean("shadows", false);
  cam.render.backend = sc.renderer;
  // `preset`: the device's colour and depth models (a shipped name or a calibrated preset file); the
  // `photometric` and `sensor` sections then change single keys of it.
  std::optional<CameraPreset> preset;
  if (c.has("preset")) {
    preset = read_camera_preset(c, "preset");
    cam.photometric = preset->photometric;
  }
  if (c.has("photometric")) {
    Section p = c.section("photometric");
    cam.photometric = read_photometric(p, false, preset ? &preset->photometric : nullptr);
  }
  c.finish();
  if (cam.rate_hz * sc.timestep_s > 1.0 + 1e-9) c.fail_key("rate", "camera rate exceeds the physics rate (1 / physics.timestep)");

  Section s = top.section("sensor");
  cam.sensor_model = s.boolean("enabled", true);
  cam.frame_drop_probability = s.number("frame_drop_probability", 0.0, 0.0, 1.0);
  cam.sensor = read_sensor(s, preset && preset->sensor ? *preset->sensor : sim::StructuredLightConfig{});
  s.finish();
  cam.seed = sc.seed;
}

// `task`: its type, then the keys of that type (tasks/<type>/).
void read_task(Section& top, const std::filesystem::path& file, Scenario& sc) {
  Section t = top.section("task", true);
  std::vector<std::string> names;
  for (const TaskType* type : task_types()) names.emplace_back(type->name);
  sc.task_type = t.choice("type", std::nullopt, names);
  SchemaContext ctx{file, top, sc};
  find_task_type(sc.task_type).read(t, ctx);
  t.finish();
}

// `criteria`: one or more metric: {min, max}, each metric one the task reports.
void read_criteria(Section& top, Scenario& sc) {
  const std::vector<std::string> known = sc.metric_names();
  Section cr = top.section("criteria", true);
  for (const auto& kv : cr.node()) {
    const std::string metric = kv.first.as<std::string>();
    if (std::find(known.begin(), known.end(), metric) == known.end())
      cr.fail(kv.first, "unknown metric '" + metric + "' for task " + sc.task_type);
    Section one = cr.section(metric);
    Criterion c{metric, std::nullopt, std::nullopt};
    if (one.has("min")) c.min = one.number("min", std::nullopt, -1e300, 1e300);
    if (one.has("max")) c.max = one.number("max", std::nullopt, -1e300, 1e300);
    if (!c.min && !c.max) one.fail(one.node(), "a criterion needs 'min', 'max' or both");
    if (c.min && c.max && *c.min > *c.max) one.fail_key("max", "must not be below min");
    one.finish();
    sc.criteria.push_back(c);
  }
  if (sc.criteria.empty()) cr.fail(cr.node(), "at least one criterion is required");
  cr.finish();
}

// "file:line: key" for a dotted key path of the file (no line with overrides: their lines are not the file's).
std::string key_location(const YAML::Node& root, const std::string& f, bool lines, const std::string& key) {
  int line = -1;
  YAML::Node n = root;
  for (std::size_t start = 0; lines && n && n.IsMap();) {
    const auto dot = key.find('.', start);
    const YAML::Node next = static_cast<const YAML::Node&>(n)[key.substr(start, dot - start)];
    if (!next) break;
    n.reset(next);
    line = n.Mark().line;
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return f + (line >= 0 ? ":" + std::to_string(line + 1) : "") + ": " + key;
}

}  // namespace

Scenario load_scenario(const std::filesystem::path& file, const ScenarioOverrides& overrides) {
  const std::string f = file.string() + (overrides.empty() ? "" : " (with overrides)");
  const YAML::Node root = read_yaml(file, f, overrides);
  Scenario sc;
  sc.file = file;
  const bool lines = overrides.empty();
  Section top(f, root, "", lines);
  const std::shared_ptr<const mjModel> compiled = read_header(top, file, sc);
  read_camera(top, sc);
  read_task(top, file, sc);
  read_criteria(top, sc);
  top.finish();
  check_model_names(sc, *compiled, [&](const std::string& key) { return key_location(root, f, lines, key); });
  return sc;
}

}  // namespace twinrig::scenarios
