// The card_recognition task's keys, metrics and model objects (docs/scenario_format.md, docs/cards.md).
#include <numbers>

#include "core/model_checks.hpp"
#include "core/schema.hpp"
#include "core/task.hpp"
#include "core/task_type.hpp"

namespace twinrig::scenarios {

std::unique_ptr<Task> make_card_recognition(const Scenario& sc, sim::MujocoWorld& world);  // card_recognition.cpp

namespace {

// task.area: [x_min, x_max, y_min, y_max] in metres.
void read_area(Section& t, sim::CardLayoutParams& area) {
  if (!t.has("area")) return;
  const YAML::Node a = t.raw("area");
  if (!a.IsSequence() || a.size() != 4) t.fail_key("area", "expected [x_min, x_max, y_min, y_max] in metres");
  double v[4];
  for (std::size_t i = 0; i < 4; ++i)
    if (!a[i].IsScalar() || !YAML::convert<double>::decode(a[i], v[i]) || std::abs(v[i]) > 1.0)
      t.fail_key("area", "element " + std::to_string(i) + " is not a number within [-1, 1] m");
  if (!(v[1] > v[0]) || !(v[3] > v[2])) t.fail_key("area", "expected x_min < x_max and y_min < y_max");
  area.x_min = v[0], area.x_max = v[1], area.y_min = v[2], area.y_max = v[3];
}

void read_card_recognition(Section& t, SchemaContext& ctx) {
  const Scenario& sc = ctx.scenario;
  if (!sc.has_camera) t.fail_key("type", "task card_recognition needs a camera section");
  CardRecognitionTask& task = ctx.scenario.card_recognition;
  task.faces = resolve_against(ctx.file, t.text("faces", std::nullopt));
  if (!folder_exists(task.faces)) t.fail_key("faces", "folder '" + task.faces.string() + "' does not exist");
  if (const std::string printed = t.text("printed_faces", std::string()); !printed.empty()) {
    task.printed_faces = resolve_against(ctx.file, printed);
    if (!folder_exists(task.printed_faces)) t.fail_key("printed_faces", "folder '" + task.printed_faces.string() + "' does not exist");
  }
  task.labels = t.strings("labels");
  if (task.labels.empty()) t.fail_key("labels", "expected a non-empty list of card labels (e.g. [KH, QD, JS])");
  if (!task.printed_faces.empty())
    for (const auto& l : task.labels)
      if (!path_exists(task.printed_faces / (l + ".png")))
        t.fail_key("printed_faces", "folder '" + task.printed_faces.string() + "' has no " + l + ".png for label " + l);
  for (const auto& l : task.labels) {
    if (l.size() != 2 || std::string("KQJ").find(l[0]) == std::string::npos || std::string("HDSC").find(l[1]) == std::string::npos)
      t.fail_key("labels", "'" + l + "' is not a court-card label (rank K, Q or J then suit H, D, S or C)");
    if (!path_exists(task.faces / (l + ".png"))) t.fail_key("labels", "no face " + (task.faces / (l + ".png")).string());
  }
  task.layouts = static_cast<int>(t.integer("layouts", task.layouts, 1, 10000));
  task.cards_min = static_cast<int>(t.integer("cards_min", task.cards_min, 1, 12));
  task.cards_max = static_cast<int>(t.integer("cards_max", task.cards_max, 1, 12));
  if (task.cards_max < task.cards_min) t.fail_key("cards_max", "must not be below cards_min");
  if (task.cards_max > static_cast<int>(task.labels.size())) t.fail_key("cards_max", "exceeds the number of labels");
  read_area(t, task.area);
  const double yaw = t.number("yaw_range_deg", 180.0, 0.0, 180.0);
  task.area.yaw_min = -yaw * std::numbers::pi / 180.0, task.area.yaw_max = yaw * std::numbers::pi / 180.0;
  task.area.min_gap = t.number("min_gap", task.area.min_gap, 0.0, 0.1);
  task.colour_noise = t.number("colour_noise", task.colour_noise, 0.0, 50.0);
  if (task.layouts / sc.camera.rate_hz > sc.duration_s + 1e-9)
    t.fail_key("layouts", "needs layouts / camera.rate <= duration (one layout per camera frame after the first)");
  Section r = t.section("recognition");
  read_card_recognition(r, task.database, task.recognition);
}

std::vector<std::string> card_recognition_metric_names(const Scenario&) {
  std::vector<std::string> names;
  for (const char* m : {"recognition.rate", "recognition.rate_K", "recognition.rate_Q", "recognition.rate_J", "recognition.cards",
                        "recognition.cards_K", "recognition.cards_Q", "recognition.cards_J", "recognition.missed",
                        "recognition.wrong_labels", "recognition.false_detections", "centre_error_px.mean", "centre_error_px.max",
                        "corner_error_px.max", "card_short_side_px.min", "layouts.scored", "frames.captured", "frames.dropped"})
    names.push_back(m);
  for (const char* rank : {"K", "Q", "J"})
    for (const char* answer : {"K", "Q", "J", "none"}) names.push_back(std::string("recognition.answer.") + rank + "_as_" + answer);
  return names;
}

void check_card_recognition_model(const Scenario& sc, const ModelChecker& c) {
  const std::string task = "task " + sc.task_type;
  for (const auto& l : sc.card_recognition.labels) c.card("task.labels", l, "card " + l);
  c.card_table(task);
  for (const char* a : {"a", "b", "c"}) {
    c.need("model", mjOBJ_JOINT, std::string("rail_") + a, task + " holds the manipulator at home");
    c.need("model", mjOBJ_ACTUATOR, std::string("cylinder_") + a, task + " holds the manipulator at home");
  }
}

}  // namespace

const TaskType card_recognition_task{"card_recognition", &read_card_recognition, &card_recognition_metric_names, &check_card_recognition_model, &make_card_recognition};

}  // namespace twinrig::scenarios
