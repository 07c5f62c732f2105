// The pick_and_place task's keys, metrics and model objects (docs/scenario_format.md, docs/pick_and_place.md).
#include <algorithm>

#include "core/model_checks.hpp"
#include "core/schema.hpp"
#include "core/task.hpp"
#include "core/task_type.hpp"

namespace twinrig::scenarios {

std::unique_ptr<Task> make_pick_and_place(const Scenario& sc, sim::MujocoWorld& world);  // pick_and_place.cpp

namespace {

// task.calibration: the hand-eye calibration's poses and marker.
void read_calibration(Section& c, apps::HandEyeCalibrationParams& cal) {
  cal.poses = c.points("poses", 2.0);
  if (cal.poses.size() < 4) c.fail_key("poses", "the hand-eye fit needs at least 4 poses (the paper uses 10)");
  cal.move_time_s = c.number("move_time", cal.move_time_s, 0.0, 60.0, true);
  cal.settle_s = c.number("settle", cal.settle_s, 0.0, 60.0);
  cal.marker_offset = c.point("marker_offset", cal.marker_offset, 1.0);
  cal.marker_radius_m = c.number("marker_radius", cal.marker_radius_m, 0.0, 0.1);
  cal.method = c.choice("method", "least_squares", {"least_squares", "rigid"}) == "rigid" ? perception::HandEyeMethod::kRigid
                                                                                        : perception::HandEyeMethod::kLeastSquares;
  c.finish();
}

// task.picks: a list of {card: <label>, place: [x, y]}.
void read_picks(Section& t, const std::filesystem::path& file, PickAndPlaceTask& task) {
  const YAML::Node picks = t.raw("picks");
  if (!picks || !picks.IsSequence() || picks.size() == 0) t.fail_key("picks", "expected a list of {card: <label>, place: [x, y]}");
  for (const auto& e : picks) {
    Section one(file.string(), e, t.full("picks"), true);
    const std::string card = one.text("card", std::nullopt);
    if (std::find(task.cards_on_table.begin(), task.cards_on_table.end(), card) == task.cards_on_table.end())
      one.fail_key("card", "card '" + card + "' is not in cards_on_table");
    task.wanted.push_back(card);
    task.first_showings.push_back(one.has("first_showing") ? static_cast<int>(one.integer("first_showing", std::nullopt, 0, 5)) : -1);
    task.program.places.push_back(one.point2("place", 2.0));
    one.finish();
  }
}

void read_pick_and_place(Section& t, SchemaContext& ctx) {
  PickAndPlaceTask& task = ctx.scenario.pick_and_place;
  if (!ctx.scenario.has_camera) t.fail_at(t.node().Mark().line, "task type pick_and_place needs a 'camera' section (the Xtion)");
  read_manipulator_rig(t, ctx.file, ctx.scenario.timestep_s, task.rig);
  apps::CardPickAndPlaceParams& p = task.program;
  Section c = t.section("calibration", true);
  read_calibration(c, p.calibration);
  p.park = t.point("park", p.park, 2.0);
  p.move_time_s = t.number("move_time", p.move_time_s, 0.0, 60.0, true);
  p.approach_height_m = t.number("approach_height", p.approach_height_m, 0.0, 0.5, true);
  p.descend_time_s = t.number("descend_time", p.descend_time_s, 0.0, 60.0, true);
  p.settle_s = t.number("settle", p.settle_s, 0.0, 60.0);
  p.search_depth_m = t.number("search_depth", p.search_depth_m, 0.0, 0.1);
  p.search_speed_m_s = t.number("search_speed", p.search_speed_m_s, 0.0, 1.0, true);
  p.vacuum_wait_s = t.number("vacuum_wait", p.vacuum_wait_s, 0.0, 10.0, true);
  p.release_wait_s = t.number("release_wait", p.release_wait_s, 0.0, 10.0, true);
  p.gesture_attempts = static_cast<int>(t.integer("gesture_attempts", p.gesture_attempts, 1, 10));
  task.cards_on_table = t.strings("cards_on_table");
  if (task.cards_on_table.empty() || task.cards_on_table.size() > 5)
    t.fail_key("cards_on_table", "expected 1 to 5 card labels (the operator counts at most five fingers)");
  for (const auto& card : task.cards_on_table)
    if (std::count(task.cards_on_table.begin(), task.cards_on_table.end(), card) > 1)
      t.fail_key("cards_on_table", "card '" + card + "' is listed twice");
  p.card_database = resolve_against(ctx.file, t.text("card_database", std::nullopt));
  if (!folder_exists(p.card_database)) t.fail_key("card_database", "folder '" + p.card_database.string() + "' does not exist");
  Section r = t.section("recognition");
  read_card_recognition(r, p.database_params, p.recognition);
  Section cam = t.section("webcam");
  task.webcam = cam.text("name", task.webcam);
  if (cam.has("photometric")) {
    Section ph = cam.section("photometric");
    task.webcam_photometric = read_photometric(ph, true);
  }
  cam.finish();
  read_picks(t, ctx.file, task);
}

std::vector<std::string> pick_and_place_metric_names(const Scenario& sc) {
  std::vector<std::string> names;
  for (const char* m : {"hand_eye.poses_used", "hand_eye.rms_residual_mm", "hand_eye.max_residual_mm", "hand_eye.rotation_error_deg",
                        "hand_eye.translation_error_mm", "hand_eye.mapping_error_mm.max", "hand_eye.rms_residual_rigid_mm",
                        "cards.on_table", "cards.recognised", "cards.wrong_label", "cards.missed", "cards.centre_error_px.max",
                        "gesture.correct", "gesture.shown", "gesture.asked_again", "selection.correct", "localisation.error_mm.max", "localisation.error_mm.mean",
                        "picks.attempted", "picks.held", "placement.error_mm.max", "placement.error_mm.mean", "placement.placed"})
    names.push_back(m);
  for (std::size_t i = 1; i <= sc.pick_and_place.wanted.size(); ++i)
    for (const char* m : {"localisation_error_mm", "placement_error_mm", "fingers_counted"})
      names.push_back("pick_" + std::to_string(i) + "." + m);
  return names;
}

void check_pick_and_place_model(const Scenario& sc, const ModelChecker& c) {
  const PickAndPlaceTask& t = sc.pick_and_place;
  const std::string task = "task " + sc.task_type;
  c.manipulator(t.rig, task);
  c.card_table(task);
  for (const auto& l : t.cards_on_table) c.card("task.cards_on_table", l, "card " + l);
  // The suction cup can pick every card of the model: each needs its weld.
  for (const std::string& body : c.model_cards()) c.need("model", mjOBJ_EQUALITY, "suction_" + body, "the suction cup's weld to " + body);
  c.need("task.webcam.name", mjOBJ_CAMERA, t.webcam, "the operator's hand is shown to it");
  c.operator_hand(task);
}

}  // namespace

const TaskType pick_and_place_task{"pick_and_place", &read_pick_and_place, &pick_and_place_metric_names, &check_pick_and_place_model, &make_pick_and_place};

}  // namespace twinrig::scenarios
