// The squeeze task's keys, metrics and model objects (docs/scenario_format.md, docs/material.md).
#include "core/model_checks.hpp"
#include "core/schema.hpp"
#include "core/task.hpp"
#include "core/task_type.hpp"

namespace twinrig::scenarios {

std::unique_ptr<Task> make_squeeze(const Scenario& sc, sim::MujocoWorld& world);  // squeeze.cpp

namespace {

constexpr perception::Material kMaterials[] = {perception::Material::kRigid, perception::Material::kElastic,
                                               perception::Material::kPlastic, perception::Material::kElastoPlastic};

void read_material(Section& mat, SqueezeTask& task) {
  task.rigid = mat.boolean("rigid", false);
  if (mat.has("kind")) {
    const std::string kind = mat.choice("kind", std::nullopt, {"rigid", "elastic", "plastic", "elasto-plastic"});
    for (auto k : kMaterials)
      if (perception::to_string(k) == kind) task.kind = k;
  }
  task.material.stiffness = mat.number("stiffness", task.rigid ? 1e4 : std::optional<double>(), 1.0, 1e6);
  task.material.damping = mat.number("damping", 20.0, 0.0, 1e4);
  task.material.yield_force = mat.number("yield_force", 1e9, 0.0, 1e12, true);
  task.material.hardening = mat.number("hardening", 0.0, 0.0, 1e7);
  task.material.recovery_time = mat.number("recovery_time", 0.0, 0.0, 1e4);
  task.colour = mat.point("colour", task.colour, 1.0);
  for (double c : task.colour)
    if (c < 0) mat.fail_key("colour", "components must be in [0, 1]");
  mat.finish();
}

void read_controller(Section& c, control::SqueezeParams& k) {
  k.cycles = static_cast<int>(c.integer("cycles", k.cycles, 1, 100));
  k.close_speed = c.number("close_speed", k.close_speed, 0.0, 1e6, true);
  k.squeeze_speed = c.number("squeeze_speed", k.squeeze_speed, 0.0, 1e6, true);
  k.open_speed = c.number("open_speed", k.open_speed, 0.0, 1e6, true);
  k.contact_torque_nm = c.number("contact_torque", k.contact_torque_nm, 0.0, 10.0, true);
  k.squeeze_torque_nm = c.number("squeeze_torque", k.squeeze_torque_nm, 0.0, 10.0, true);
  if (k.squeeze_torque_nm <= k.contact_torque_nm) c.fail_key("squeeze_torque", "must exceed contact_torque");
  k.contact_time_s = c.number("contact_time", k.contact_time_s, 0.0, 10.0);
  k.touch_s = c.number("touch", k.touch_s, 0.0, 60.0);
  k.hold_s = c.number("hold", k.hold_s, 0.0, 60.0);
  k.rest_s = c.number("rest", k.rest_s, 0.0, 60.0);
  c.finish();
}

// task.characterise: the material program's perception, classifier and grasp adaptation, and the user's click.
void read_characterise(Section& p, const SqueezeTask& task, CharacteriseTask& ch) {
  ch.enabled = true;
  ch.fixation_jitter_px = p.number("fixation_jitter", 0.0, 0.0, 200.0);
  perception::OutlineParams& o = ch.outline;
  o.occlusion_margin_m = p.number("occlusion_margin", o.occlusion_margin_m, 0.0, 1.0);
  o.occlusion_inward_search_px = static_cast<int>(p.integer("occlusion_inward_search", o.occlusion_inward_search_px, 0, 200));
  o.blocked_ray_radius_px = p.number("blocked_ray_radius", o.blocked_ray_radius_px, 0.0, 1000.0);
  o.spacing_px = p.number("contour_spacing", o.spacing_px, 0.0, 100.0);
  o.max_step_px = p.number("contour_max_step", o.max_step_px, 0.0, 10000.0, true);
  if (p.has("adapt_torque")) {
    Section a = p.section("adapt_torque");
    for (auto k : kMaterials) {
      const std::string name(perception::to_string(k));
      if (!a.has(name)) continue;
      const double tq = a.number(name, std::nullopt, 0.0, 10.0, true);
      if (tq <= task.controller.contact_torque_nm) a.fail_key(name, "must exceed controller.contact_torque");
      ch.adapt_torque_nm[k] = tq;
    }
    a.finish();
  }
  perception::ObjectSelectionParams& os = ch.tracker.selection;
  os.k_neighbours = static_cast<int>(p.integer("k_neighbours", os.k_neighbours, 1, 100000));
  os.window_border_px = static_cast<int>(p.integer("window_border", os.window_border_px, 0, 1000));
  os.plane_distance_threshold_m = p.number("plane_threshold", os.plane_distance_threshold_m, 0.0, 1.0, true);
  os.max_planes = static_cast<int>(p.integer("max_planes", os.max_planes, 0, perception::kMaxRemovedPlanes));
  os.pixel_stride = static_cast<int>(p.integer("pixel_stride", os.pixel_stride, 1, 64));
  perception::FastLevelSetParams& ls = ch.tracker.level_set;
  ch.tracker.rings = static_cast<int>(p.integer("rings", ch.tracker.rings, 2, 2000));
  ch.tracker.angles = static_cast<int>(p.integer("angles", ch.tracker.angles, 8, 4000));
  ch.tracker.subpixel_contour = p.boolean("subpixel_contour", ch.tracker.subpixel_contour);
  ch.tracker.outer_contour_only = p.boolean("outer_contour_only", ch.tracker.outer_contour_only);
  ls.data_iterations = static_cast<int>(p.integer("data_iterations", ls.data_iterations, 0, 100000));
  ls.smoothing_iterations = static_cast<int>(p.integer("smoothing_iterations", ls.smoothing_iterations, 0, 1000));
  ls.gaussian_size = static_cast<int>(p.integer("gaussian_size", ls.gaussian_size, 1, 31));
  if (ls.gaussian_size % 2 == 0) p.fail_key("gaussian_size", "must be odd");
  ls.gaussian_sigma = p.number("gaussian_sigma", ls.gaussian_sigma, 0.0, 100.0, true);
  ls.max_outer_cycles = static_cast<int>(p.integer("max_outer_cycles", ls.max_outer_cycles, 1, 10000));
  perception::MaterialClassifierParams& cl = ch.classifier;
  cl.band_divisor = static_cast<int>(p.integer("band_divisor", cl.band_divisor, 1, 1000));
  cl.displacement_threshold_px = p.number("displacement_threshold", cl.displacement_threshold_px, 0.0, 1000.0, true);
  cl.max_undeformed_run = static_cast<int>(p.integer("max_undeformed_run", cl.max_undeformed_run, 0, 100000));
  cl.score_threshold = p.number("score_threshold", cl.score_threshold, 0.0, 1.0);
  cl.occlusion_dilation = static_cast<int>(p.integer("occlusion_dilation", cl.occlusion_dilation, 0, 100));
  p.finish();
}

void read_squeeze(Section& t, SchemaContext& ctx) {
  SqueezeTask& task = ctx.scenario.squeeze;
  Section mat = t.section("material", true);
  read_material(mat, task);
  Section c = t.section("controller");
  read_controller(c, task.controller);
  if (t.has("randomise")) {
    Section r = t.section("randomise");
    task.randomise.along_m = r.number("along", 0.0, 0.0, 0.02);
    task.randomise.across_m = r.number("across", 0.0, 0.0, 0.003);
    task.randomise.yaw_deg = r.number("yaw_deg", 0.0, 0.0, 3.0);
    task.randomise.light = r.number("light", 0.0, 0.0, 0.9);
    r.finish();
  }
  if (t.has("characterise")) {
    Section p = t.section("characterise");
    if (!ctx.scenario.has_camera) t.fail_key("characterise", "characterising the material needs a camera section");
    if (!task.kind) t.fail_key("characterise", "needs material.kind, the true class to score against");
    read_characterise(p, task, task.characterise);
  }
}

std::vector<std::string> squeeze_metric_names(const Scenario& sc) {
  std::vector<std::string> names;
  for (const char* m : {"squeeze.cycles_completed", "squeeze.peak_compression_pct.max", "squeeze.peak_compression_pct.min",
                        "squeeze.kept_fraction.min", "squeeze.kept_fraction.max", "squeeze.residual_pct.final",
                        "contact.max_penetration_mm"})
    names.push_back(m);
  const int cycles = sc.squeeze.controller.cycles;
  for (int i = 1; i <= cycles; ++i)
    for (const char* m : {"peak_compression_pct", "residual_pct", "kept_fraction"}) names.push_back("cycle_" + std::to_string(i) + "." + m);
  if (!sc.squeeze.characterise.enabled) return names;
  for (const char* m : {"material.recognised", "material.class", "material.truth", "material.trials_classified",
                        "material.trials_correct", "perception.selection_ok", "perception.frames_tracked",
                        "perception.contour_points.min", "perception.fixation_u", "perception.fixation_v",
                        "grasp.adapted_after_trial", "grasp.squeeze_torque_final"})
    names.push_back(m);
  for (int i = 1; i <= cycles; ++i)
    for (const char* m : {"class", "initial_t", "deformed_t", "released_t", "initial_vs_deformed.score", "initial_vs_deformed.longest_run",
                          "initial_vs_released.score", "initial_vs_released.longest_run", "deformed_vs_released.score",
                          "deformed_vs_released.longest_run"})
      names.push_back("trial_" + std::to_string(i) + "." + m);
  return names;
}

void check_squeeze_model(const Scenario& sc, const ModelChecker& c) {
  const std::string task = "task " + sc.task_type;
  const std::string object = task + ": the object's slices slice_0, slice_1, ... joined by joints gap_1, ...";
  c.need("model", mjOBJ_BODY, "slice_0", object);
  c.need("model", mjOBJ_GEOM, "slice_0", object);
  c.need("model", mjOBJ_BODY, "slice_1", object);
  for (int i = 1; c.has(mjOBJ_BODY, "slice_" + std::to_string(i)); ++i) {
    const int j = c.need("model", mjOBJ_JOINT, "gap_" + std::to_string(i), object);
    if (c.model().jnt_type[j] != mjJNT_SLIDE) c.fail("model", "joint 'gap_" + std::to_string(i) + "' must be a slide joint (" + object + ")");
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

}  // namespace

const TaskType squeeze_task{"squeeze", &read_squeeze, &squeeze_metric_names, &check_squeeze_model, &make_squeeze};

}  // namespace twinrig::scenarios
