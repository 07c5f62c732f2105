// Bad scenario files: each gives a clear error naming file, line and key, and a non-zero exit.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "twinrig/scenarios/scenario.hpp"

using namespace twinrig;
namespace fs = std::filesystem;

namespace {

const std::string kModel = std::string(TWINRIG_SOURCE_DIR) + "/models/camera_table.xml";

std::string valid_scenario() {
  return "name: tiny\n"
         "seed: 3\n"
         "model: " + kModel + "\n"
         "duration: 0.1\n"
         "camera:\n"
         "  name: xtion\n"
         "  fx: 577.55158\n"
         "  fy: 579.65506\n"
         "  cx: 317.47191\n"
         "  cy: 243.0783\n"
         "task:\n"
         "  type: camera_accuracy\n"
         "  table_geom: table_top\n"
         "criteria:\n"
         "  projection.max_error_px: {max: 0.5}\n";
}

fs::path write(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("twinrig_bad_" + name + "_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(p) << text;
  return p;
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  if (at == std::string::npos) throw std::logic_error("test text not found: " + from);
  return s.replace(at, from.size(), to);
}

struct BadCase {
  std::string name;
  std::string text;
  std::string expected;  // must appear in the message (after "file:")
};

std::vector<fs::path>& written_models() {
  static std::vector<fs::path> paths;
  return paths;
}

fs::path write_model(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("twinrig_bad_model_" + name + "_" + std::to_string(::getpid()) + ".xml");
  std::ofstream(p) << text;
  written_models().push_back(p);
  return p;
}

void remove_written_models() {
  for (const auto& p : written_models()) fs::remove(p);
  written_models().clear();
}

std::vector<BadCase> bad_cases() {
  const std::string v = valid_scenario();
  const std::string model = "model: " + kModel;
  const fs::path not_well_formed = write_model("not_well_formed", "<mujoco>\n<worldbody>\n<geom type=\"box\" size=\"1 1 1\"\n</worldbody></mujoco>\n");
  const fs::path yaml_as_model = write_model("yaml", "name: tiny\nseed: 3\n");
  const fs::path bad_keyword = write_model("bad_keyword", "<mujoco>\n<worldbody>\n<geom type=\"boxx\" size=\"1 1 1\"/>\n</worldbody></mujoco>\n");
  const fs::path unknown_root = write_model("unknown_root", "<scene>\n</scene>\n");
  return {
      {"model_not_well_formed", replace(v, model, "model: " + not_well_formed.string()),
       ":3: model: " + not_well_formed.string() + ":3: MuJoCo: XML parse error 6: Error=XML_ERROR_PARSING_ELEMENT"},
      {"model_not_xml", replace(v, model, "model: " + yaml_as_model.string()),
       ":3: model: " + yaml_as_model.string() + ":1: MuJoCo: XML parse error 8"},
      {"model_bad_keyword", replace(v, model, "model: " + bad_keyword.string()),
       ":3: model: " + bad_keyword.string() + ":3: MuJoCo: XML Error: invalid keyword: 'boxx' Element 'geom', line 3"},
      {"model_not_mjcf", replace(v, model, "model: " + unknown_root.string()),
       ":3: model: " + unknown_root.string() + ": MuJoCo: XML Error: Unrecognized XML model type: 'scene'"},
      {"model_is_a_folder", replace(v, model, "model: " + fs::temp_directory_path().string()), ":3: model: " + fs::temp_directory_path().string() + ": not a file"},
      {"model_path_too_long", replace(v, model, "model: " + std::string(5000, 'a')), ":3: model: model file"},
      {"key_is_a_list", v + "? [a, b]\n: 1\n", ":16: a key must be a name, got a list"},
      {"camera_not_in_model", replace(v, "  name: xtion\n", "  name: kinect\n"),
       ":6: camera.name: the model " + kModel + " has no camera named 'kinect'"},
      {"table_geom_not_in_model", replace(v, "table_geom: table_top", "table_geom: desk"), ":13: task.table_geom: the model " + kModel + " has no geom named 'desk'"},
      {"table_geom_not_a_box", replace(v, "table_geom: table_top", "table_geom: floor"), ":13: task.table_geom: geom 'floor' must be a box"},
      {"marker_not_in_model", replace(v, "  table_geom: table_top\n", "  table_geom: table_top\n  markers: [marker_0, marker_99]\n"),
       ":14: task.markers: the model " + kModel + " has no geom named 'marker_99'"},
      {"empty", "", "the file is empty"},
      {"not_yaml", "name: [unclosed\n", "YAML syntax error: end of sequence flow not found"},
      {"not_a_mapping", "- just\n- a list\n", "the file must be a mapping"},
      {"duplicate_key", v + "seed: 4\n", ":16: seed: the key is given twice (first on line 2)"},
      {"duplicate_nested_key", replace(v, "  fy: 579.65506\n", "  fy: 579.65506\n  fx: 500\n"), ":9: fx: the key is given twice (first on line 7)"},
      {"missing_name", replace(v, "name: tiny\n", ""), "missing required key 'name'"},
      {"bad_name", replace(v, "name: tiny", "name: 'two words'"), ":1: name: 'two words' may contain only"},
      {"unknown_top_key", v + "colour: blue\n", ":16: unknown key 'colour'"},
      {"unknown_nested_key", replace(v, "  fx: 577.55158\n", "  fx: 577.55158\n  fz: 3\n"), ":8: unknown key 'camera.fz'"},
      {"wrong_type_number", replace(v, "fx: 577.55158", "fx: wide"), ":7: camera.fx: expected a number, got 'wide'"},
      {"wrong_type_integer", replace(v, "seed: 3", "seed: 2.5"), ":2: seed: expected an integer"},
      {"negative_seed", replace(v, "seed: 3", "seed: -1"), ":2: seed: value -1 out of range"},
      {"zero_duration", replace(v, "duration: 0.1", "duration: 0"), ":4: duration: value 0 out of range: expected > 0"},
      {"principal_point_outside", replace(v, "cx: 317.47191", "cx: 900"), ":9: camera.cx: value 900 out of range"},
      {"missing_model_file", replace(v, "model: " + kModel, "model: nowhere.xml"), ":3: model: model file"},
      {"bad_depth_format", replace(v, "  name: xtion\n", "  name: xtion\n  depth_format: mm\n"), "camera.depth_format: 'mm' is not one of: metres, raw11"},
      {"camera_faster_than_physics", replace(v, "  name: xtion\n", "  name: xtion\n  rate: 1000\n") + "physics: {timestep: 0.01}\n", "camera rate exceeds the physics rate"},
      {"bool_expected", v + "sensor: {shadows: maybe}\n", "sensor.shadows: expected true or false, got 'maybe'"},
      {"probability_out_of_range", v + "sensor: {frame_drop_probability: 1.5}\n", "sensor.frame_drop_probability: value 1.5 out of range"},
      {"range_inverted", v + "sensor: {min_range: 3, max_range: 2}\n", "sensor.max_range: must be greater than min_range"},
      {"unknown_task", replace(v, "type: camera_accuracy", "type: juggling"), ":12: task.type: 'juggling' is not one of: camera_accuracy"},
      {"unknown_metric", replace(v, "projection.max_error_px", "projection.worst"), ":15: criteria: unknown metric 'projection.worst'"},
      {"criterion_without_bounds", replace(v, "{max: 0.5}", "{}"), "a criterion needs 'min', 'max' or both"},
      {"criterion_min_above_max", replace(v, "{max: 0.5}", "{min: 2, max: 1}"), "max: must not be below min"},
      {"no_criteria", replace(v, "  projection.max_error_px: {max: 0.5}\n", "  {}\n"), "at least one criterion is required"},
      {"markers_not_a_list", replace(v, "  table_geom: table_top\n", "  table_geom: table_top\n  markers: marker_0\n"), "task.markers: expected a list of strings"},
      {"unknown_photometric_preset", replace(v, "  name: xtion\n", "  name: xtion\n  photometric: {preset: kinect_v2}\n"),
       ":7: camera.photometric.preset: unknown camera preset 'kinect_v2': expected one of kinect_v1, xtion, webcam, or a camera preset file (.yaml)"},
      {"missing_camera_preset_file", replace(v, "  name: xtion\n", "  name: xtion\n  preset: my_kinect.yaml\n"),
       "my_kinect.yaml: no such camera preset file"},
      {"photometric_out_of_range", replace(v, "  name: xtion\n", "  name: xtion\n  photometric:\n    preset: xtion\n    jpeg_quality: 0\n"),
       ":9: camera.photometric.jpeg_quality: value 0 out of range: expected 1..100"},
      {"photometric_unknown_key", replace(v, "  name: xtion\n", "  name: xtion\n  photometric: {blurr: 1}\n"),
       "unknown key 'camera.photometric.blurr'"},
      {"photometric_gain_not_positive", replace(v, "  name: xtion\n", "  name: xtion\n  photometric: {white_balance_gains: [1, 0, 1]}\n"),
       "camera.photometric.white_balance_gains: element 1 must be > 0"},
      {"photometric_exposure_limits_inverted", replace(v, "  name: xtion\n", "  name: xtion\n  photometric: {exposure_min: 2, exposure_max: 1}\n"),
       "camera.photometric.exposure_max: must not be below exposure_min"},
      {"motion_blur_samples_out_of_range", replace(v, "  name: xtion\n", "  name: xtion\n  photometric: {preset: xtion, motion_blur: true, motion_blur_samples: 1}\n"),
       ":7: camera.photometric.motion_blur_samples: value 1 out of range: expected 2..32"},
      {"exposure_time_not_positive", replace(v, "  name: xtion\n", "  name: xtion\n  photometric: {preset: xtion, exposure_time: 0}\n"),
       ":7: camera.photometric.exposure_time: value 0 out of range"},
      {"missing_camera_section", replace(replace(replace(replace(replace(replace(v, "camera:\n", ""), "  name: xtion\n", ""), "  fx: 577.55158\n", ""), "  fy: 579.65506\n", ""), "  cx: 317.47191\n", ""), "  cy: 243.0783\n", ""), "task camera_accuracy needs a camera section"},
  };
}

int run_cli(const std::string& args, std::string& err) {
  const fs::path err_file = fs::temp_directory_path() / ("twinrig_cli_err_" + std::to_string(::getpid()));
  const int status = std::system((std::string(TWINRIG_BINARY) + " " + args + " >/dev/null 2>" + err_file.string()).c_str());
  std::ifstream in(err_file);
  std::stringstream ss;
  ss << in.rdbuf();
  err = ss.str();
  fs::remove(err_file);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST(ScenarioFile, ValidFileLoads) {
  const fs::path p = write("valid", valid_scenario());
  const scenarios::Scenario sc = scenarios::load_scenario(p);
  EXPECT_EQ(sc.name, "tiny");
  EXPECT_EQ(sc.seed, 3u);
  EXPECT_DOUBLE_EQ(sc.camera.intrinsics.cx, 317.47191);
  EXPECT_EQ(sc.camera.intrinsics.width, 640);
  ASSERT_EQ(sc.criteria.size(), 1u);
  EXPECT_EQ(*sc.criteria[0].max, 0.5);
  fs::remove(p);
}

TEST(ScenarioFile, ShippedScenariosLoad) {
  for (const auto& e : fs::directory_iterator(fs::path(TWINRIG_SOURCE_DIR) / "scenarios"))
    if (e.path().extension() == ".yaml") {
      EXPECT_NO_THROW(scenarios::load_scenario(e.path())) << e.path();
    }
}

TEST(ScenarioFile, EachKindOfBadFileIsAClearError) {
  const auto cases = bad_cases();
  EXPECT_GE(cases.size(), 12u);
  for (const auto& c : cases) {
    const fs::path p = write(c.name, c.text);
    try {
      scenarios::load_scenario(p);
      ADD_FAILURE() << c.name << ": no error";
    } catch (const scenarios::ScenarioError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(p.string() + ":", 0), 0u) << c.name << ": message must start with the file: " << msg;
      EXPECT_NE(msg.find(c.expected), std::string::npos) << c.name << ": got " << msg;
    }
    fs::remove(p);
  }
  remove_written_models();
}

TEST(ScenarioFile, DuplicateKeysInAnOverlayNameTheOverlayAndBothLines) {
  const fs::path scenario = write("dup_base", valid_scenario());
  const fs::path overlay = write("dup_overlay", "camera:\n  fx: 500\n  fx: 501\n");
  scenarios::ScenarioOverrides o;
  o.overlays = {overlay};
  try {
    scenarios::load_scenario(scenario, o);
    ADD_FAILURE() << "no error";
  } catch (const scenarios::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find(overlay.string() + ":3: fx: the key is given twice (first on line 2)"), std::string::npos) << e.what();
  }
  fs::remove(scenario);
  fs::remove(overlay);
}

// The webcams of the gesture tasks render one still state per capture: motion blur there is an error.
TEST(ScenarioFile, MotionBlurOnAStillWebcamIsAnError) {
  for (const char* file : {"gesture_counting.yaml", "pick_and_place.yaml"}) {
    scenarios::ScenarioOverrides o;
    o.settings = {"task.webcam.photometric.motion_blur=true"};
    try {
      scenarios::load_scenario(fs::path(TWINRIG_SOURCE_DIR) / "scenarios" / file, o);
      ADD_FAILURE() << file << ": no error";
    } catch (const scenarios::ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find("task.webcam.photometric.motion_blur: this camera's renders are still scenes"), std::string::npos)
          << file << ": " << e.what();
    }
  }
}

TEST(ScenarioFile, CommandLineExitsNonZeroWithOneLine) {
  for (const auto& c : bad_cases()) {
    const fs::path p = write(c.name, c.text);
    std::string err;
    EXPECT_EQ(run_cli("run " + p.string() + " --out " + (fs::temp_directory_path() / "twinrig_never").string(), err), 2) << c.name;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << c.name << ": " << err;
    EXPECT_NE(err.find(c.expected), std::string::npos) << c.name << ": " << err;
    fs::remove(p);
  }
  remove_written_models();
  EXPECT_FALSE(fs::exists(fs::temp_directory_path() / "twinrig_never")) << "a bad file must not start a run";
  std::string err;
  EXPECT_EQ(run_cli("run /nonexistent.yaml", err), 2);
  EXPECT_NE(err.find("/nonexistent.yaml: no such scenario file"), std::string::npos) << err;
  EXPECT_EQ(run_cli("frobnicate", err), 2);
}
