// The gesture_counting task's keys, metrics and model objects (docs/scenario_format.md, docs/gesture.md).
#include "core/model_checks.hpp"
#include "core/schema.hpp"
#include "core/task.hpp"
#include "core/task_type.hpp"

namespace twinrig::scenarios {

std::unique_ptr<Task> make_gesture_counting(const Scenario& sc, sim::MujocoWorld& world);  // gesture_counting.cpp

namespace {

// task.webcam: the MJCF camera, its intrinsics, shadows and photometric model.
void read_webcam(Section& cam, GestureCountingTask& task) {
  task.camera = cam.text("name", task.camera);
  perception::CameraIntrinsics& k = task.intrinsics;
  k.width = static_cast<int>(cam.integer("width", 640, 16, 4096));
  k.height = static_cast<int>(cam.integer("height", 480, 16, 4096));
  k.fx = cam.number("fx", 554.0, 1.0, 1e5);  // 60 deg horizontal field of view at 640 px
  k.fy = cam.number("fy", k.fx, 1.0, 1e5);
  k.cx = cam.number("cx", (k.width - 1) / 2.0, -0.5, k.width - 0.5);
  k.cy = cam.number("cy", (k.height - 1) / 2.0, -0.5, k.height - 0.5);
  k.k1 = k.k2 = 0.0;
  task.shadows = cam.boolean("shadows", task.shadows);
  if (cam.has("photometric")) {
    Section p = cam.section("photometric");
    task.photometric = read_photometric(p, true);
  }
  cam.finish();
}

void read_randomise(Section& r, GestureRandomisation& g) {
  g.distance_min_m = r.number("distance_min", g.distance_min_m, 0.1, 3.0);
  g.distance_max_m = r.number("distance_max", g.distance_max_m, 0.1, 3.0);
  if (g.distance_max_m < g.distance_min_m) r.fail_key("distance_max", "must not be below distance_min");
  g.offset_m = r.number("offset", g.offset_m, 0.0, 0.3);
  g.palm_height = r.number("palm_height", g.palm_height, -1.0, 1.0);
  g.roll_deg = r.number("roll_deg", g.roll_deg, 0.0, 90.0);
  g.pitch_deg = r.number("pitch_deg", g.pitch_deg, 0.0, 45.0);
  g.yaw_deg = r.number("yaw_deg", g.yaw_deg, 0.0, 45.0);
  g.light = r.number("light", g.light, 0.0, 0.9);
  g.texture_probability = r.number("texture_probability", g.texture_probability, 0.0, 1.0);
  g.background_jitter = r.number("background_jitter", g.background_jitter, 0.0, 0.2);
  g.distractors_max = static_cast<int>(r.integer("distractors_max", g.distractors_max, 0, 64));
  g.distractor_radius_min_m = r.number("distractor_radius_min", g.distractor_radius_min_m, 0.001, 0.5);
  g.distractor_radius_max_m = r.number("distractor_radius_max", g.distractor_radius_max_m, 0.001, 0.5);
  if (g.distractor_radius_max_m < g.distractor_radius_min_m) r.fail_key("distractor_radius_max", "must not be below distractor_radius_min");
  g.spread_min = r.number("spread_min", g.spread_min, 0.0, 2.0);
  g.spread_max = r.number("spread_max", g.spread_max, 0.0, 2.0);
  if (g.spread_max < g.spread_min) r.fail_key("spread_max", "must not be below spread_min");
  g.thumb_swing_min_deg = r.number("thumb_swing_min_deg", g.thumb_swing_min_deg, -28.0, 28.0);
  g.thumb_swing_max_deg = r.number("thumb_swing_max_deg", g.thumb_swing_max_deg, -28.0, 28.0);
  if (g.thumb_swing_max_deg < g.thumb_swing_min_deg) r.fail_key("thumb_swing_max_deg", "must not be below thumb_swing_min_deg");
  g.back_probability = r.number("back_probability", g.back_probability, 0.0, 1.0);
  g.wall_probability = r.number("wall_probability", g.wall_probability, 0.0, 1.0);
  g.bare_arm_probability = r.number("bare_arm_probability", g.bare_arm_probability, 0.0, 1.0);
  g.cut_probability = r.number("cut_probability", g.cut_probability, 0.0, 1.0);
  g.thumb_over_fingers_probability = r.number("thumb_over_fingers_probability", g.thumb_over_fingers_probability, 0.0, 1.0);
  r.finish();
}

// task.perception: the finger counting's parameters (perception::GestureParams).
void read_perception(Section& p, perception::GestureParams& g) {
  g.hue_min = p.number("hue_min", g.hue_min, 0.0, 1.0);
  g.hue_max = p.number("hue_max", g.hue_max, 0.0, 1.0);
  if (g.hue_max <= g.hue_min) p.fail_key("hue_max", "must exceed hue_min");
  g.hue_offset_deg = p.number("hue_offset_deg", g.hue_offset_deg, -360.0, 360.0);
  g.saturation_min = p.number("saturation_min", g.saturation_min, 0.0, 1.0);
  g.saturation_max = p.number("saturation_max", g.saturation_max, 0.0, 1.0);
  if (g.saturation_max <= g.saturation_min) p.fail_key("saturation_max", "must exceed saturation_min");
  g.intensity_min = p.number("intensity_min", g.intensity_min, 0.0, 0.99);
  g.dark_intensity = p.number("dark_intensity", g.dark_intensity, 0.0, 0.99);
  g.smoothing_sigma = p.number("smoothing_sigma", g.smoothing_sigma, 0.0, 0.05);
  g.working_size = static_cast<int>(p.integer("working_size", g.working_size, 0, 100000));
  g.adapt_skin = p.boolean("adapt_skin", g.adapt_skin);
  g.skin_gate = p.number("skin_gate", g.skin_gate, 0.0, 1000.0, true);
  g.adapt_iterations = static_cast<int>(p.integer("adapt_iterations", g.adapt_iterations, 1, 10));
  g.border_ring = p.number("border_ring", g.border_ring, 0.0, 0.25, true);
  g.min_hand_area = p.number("min_hand_area", g.min_hand_area, 0.0, 0.5, true);
  g.fill_holes = p.boolean("fill_holes", g.fill_holes);
  g.structuring_factor = p.number("structuring_factor", g.structuring_factor, 0.0, 8.0, true);
  g.dilation_factor = p.number("dilation_factor", g.dilation_factor, 0.5, 3.0);
  g.finger_min_area = p.number("finger_min_area", g.finger_min_area, 0.0, 100.0);
  g.finger_min_reach = p.number("finger_min_reach", g.finger_min_reach, 0.0, 20.0);
  g.finger_min_protrusion = p.number("finger_min_protrusion", g.finger_min_protrusion, 0.0, 20.0);
  g.split_min_tip = p.number("split_min_tip", g.split_min_tip, 0.0, 10.0);
  g.ignore_border_components = p.boolean("ignore_border_components", g.ignore_border_components);
  g.wrist_side_deg = p.number("wrist_side_deg", g.wrist_side_deg, 0.0, 180.0);
  p.finish();
}

void read_gesture_counting(Section& t, SchemaContext& ctx) {
  const Scenario& sc = ctx.scenario;
  if (sc.has_camera) ctx.top.fail_key("camera", "task gesture_counting renders through its own webcam (task.webcam); remove the camera section");
  GestureCountingTask& task = ctx.scenario.gesture_counting;
  Section cam = t.section("webcam");
  read_webcam(cam, task);
  task.renders = static_cast<int>(t.integer("renders", task.renders, 1, 100000));
  task.settle_steps = static_cast<int>(t.integer("settle_steps", task.settle_steps, 1, 10000));
  task.colour_noise = t.number("colour_noise", task.colour_noise, 0.0, 50.0);
  task.skin_tones = t.colours("skin_tones", {{0.95, 0.80, 0.70}, {0.88, 0.68, 0.56}, {0.78, 0.57, 0.44}, {0.65, 0.45, 0.32},
                                             {0.55, 0.37, 0.25}, {0.42, 0.27, 0.18}, {0.30, 0.19, 0.13}, {0.22, 0.14, 0.10}});
  task.backgrounds = t.colours("backgrounds", {{0.25, 0.35, 0.60}, {0.25, 0.50, 0.30}, {0.50, 0.50, 0.50}, {0.20, 0.45, 0.45},
                                               {0.40, 0.30, 0.55}, {0.18, 0.20, 0.25}, {0.75, 0.75, 0.78}, {0.35, 0.45, 0.20}});
  // Painted walls: the real plain wall of hands_plain_wall/ (sRGB 101, 107, 98: grey-green), off-white, pale blue-grey.
  task.wall_colours = t.colours("wall_colours", {{0.47, 0.50, 0.45}, {0.72, 0.72, 0.68}, {0.52, 0.56, 0.60}});
  task.sleeve_colours = t.colours("sleeve_colours", {{0.12, 0.16, 0.28}, {0.05, 0.05, 0.06}, {0.45, 0.47, 0.50}, {0.80, 0.80, 0.78},
                                                     {0.15, 0.28, 0.18}, {0.35, 0.10, 0.12}, {0.30, 0.42, 0.60}});
  const long long needed = static_cast<long long>(task.renders) * task.settle_steps;
  if (std::llround(sc.duration_s / sc.timestep_s) < needed) {
    std::ostringstream msg;
    msg << task.renders << " renders x " << task.settle_steps << " settle steps need duration >= " << needed * sc.timestep_s
        << " s (duration is " << sc.duration_s << " s)";
    t.fail_key("renders", msg.str());
  }
  Section r = t.section("randomise");
  read_randomise(r, task.randomise);
  Section p = t.section("perception");
  read_perception(p, task.perception);
  Section mo = t.section("mosaic");
  task.mosaic_tiles = static_cast<int>(mo.integer("tiles", task.mosaic_tiles, 0, 400));
  task.mosaic_columns = static_cast<int>(mo.integer("columns", task.mosaic_columns, 1, 40));
  mo.finish();
}

std::vector<std::string> gesture_counting_metric_names(const Scenario& sc) {
  std::vector<std::string> names;
  for (const char* m : {"gesture.accuracy", "gesture.renders", "gesture.correct", "gesture.hand_found_fraction", "gesture.palm_radius_px.min",
                        "gesture.palm_radius_px.max", "gesture.distractors_shown", "gesture.components_rejected",
                        "gesture.pose_error_rad.max"})
    names.push_back(m);
  for (int k = 0; k <= 5; ++k) {
    names.push_back("gesture.accuracy_k" + std::to_string(k));
    for (int c = 0; c <= 6; ++c) names.push_back("gesture.confusion.k" + std::to_string(k) + "_as_" + std::to_string(c));
  }
  for (std::size_t t = 0; t < sc.gesture_counting.skin_tones.size(); ++t) names.push_back("gesture.accuracy_tone" + std::to_string(t));
  return names;
}

void check_gesture_counting_model(const Scenario& sc, const ModelChecker& c) {
  const GestureCountingTask& t = sc.gesture_counting;
  const std::string task = "task " + sc.task_type;
  c.need("task.webcam.name", mjOBJ_CAMERA, t.camera, "");
  c.need("model", mjOBJ_MATERIAL, "gesture_backdrop", task);
  if (t.randomise.wall_probability > 0) c.need("task.randomise.wall_probability", mjOBJ_TEXTURE, "gesture_wall", "the painted-wall backdrop");
  c.operator_hand(task);
  int distractors = 0;
  for (;; ++distractors) {
    const std::string name = "gesture_distractor_" + std::to_string(distractors);
    const int g = mj_name2id(&c.model(), mjOBJ_GEOM, name.c_str());
    if (g < 0) break;
    if (c.model().geom_matid[g] < 0) c.fail("model", "geom '" + name + "' of " + c.model_file() + " needs its own material (" + task + ")");
  }
  if (distractors < t.randomise.distractors_max)
    c.fail("task.randomise.distractors_max", std::to_string(t.randomise.distractors_max) + " distractors asked for but the model has " +
                                                 std::to_string(distractors) + " (geoms gesture_distractor_<i>)");
}

}  // namespace

const TaskType gesture_counting_task{"gesture_counting", &read_gesture_counting, &gesture_counting_metric_names, &check_gesture_counting_model, &make_gesture_counting};

}  // namespace twinrig::scenarios
