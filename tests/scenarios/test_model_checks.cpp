// Load-time cross-checks between a scenario and its model: every name that setting up a shipped
// scenario's task, camera and devices looks up in the model is checked when the scenario is loaded,
// and a model that does not fit stops `twinrig run` with exit 2 before the run folder is made.
#include <dlfcn.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "load_error.hpp"
#include "core/model_checks.hpp"
#include "core/task.hpp"
#include "twinrig/scenarios/runner.hpp"
#include "twinrig/sim/mujoco_world.hpp"
#include "twinrig/sim/simulated_camera.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace model_checks_test {

using namespace twinrig;
namespace fs = std::filesystem;

// Every mj_name2id call of this test binary's code passes here (this definition takes precedence
// over libmujoco's for the code linked into the executable): while recording, the names found.
namespace {
bool g_recording = false;
std::set<std::pair<int, std::string>> g_found;
}  // namespace

extern "C" int mj_name2id(const mjModel* m, int type, const char* name) {
  using Fn = int (*)(const mjModel*, int, const char*);
  static const Fn real = reinterpret_cast<Fn>(::dlsym(RTLD_NEXT, "mj_name2id"));
  const int id = real(m, type, name);
  if (g_recording && id >= 0 && name) g_found.emplace(type, name);
  return id;
}

namespace {

const fs::path kSource = TWINRIG_SOURCE_DIR;

std::vector<fs::path> shipped_scenarios() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(kSource / "scenarios"))
    if (e.path().extension() == ".yaml") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// A copy of `m` in which the object's name no longer matches (its first letter replaced).
std::shared_ptr<mjModel> without_name(const mjModel& m, int type, int id) {
  std::shared_ptr<mjModel> copy(mj_copyModel(nullptr, &m), mj_deleteModel);
  const char* name = mj_id2name(copy.get(), type, id);
  char* writable = copy->names + (name - copy->names);
  writable[0] = writable[0] == '~' ? '^' : '~';
  return copy;
}

std::string locate(const std::string& key) { return "scenario.yaml: " + key; }

}  // namespace

// The run's set-up on `model`: world, task, camera.
void set_up(const scenarios::Scenario& sc, const mjModel& model) {
  sim::MujocoWorld world(model, sc.model, sc.timestep_s);
  const auto task = scenarios::make_task(sc, world);
  if (sc.has_camera) sim::SimulatedRgbdCamera camera(world, sc.camera);
}

TEST(ModelChecks, EveryNameTheSetUpLooksUpIsCheckedAtLoad) {
  int rejected = 0, optional = 0;
  for (const fs::path& file : shipped_scenarios()) {
    const scenarios::Scenario sc = scenarios::load_scenario(file);
    const std::shared_ptr<const mjModel> model = sim::cached_model(sc.model);
    g_found.clear();
    g_recording = true;
    set_up(sc, *model);
    g_recording = false;
    const auto found = g_found;
    [[maybe_unused]] int optional_here = 0;
    EXPECT_FALSE(found.empty()) << file;
    // Each name missing from the model: the load rejects the model, or the set-up does not need it
    // (a probe such as "is there a material 'object'").
    for (const auto& [type, name] : found) {
      const int id = mj_name2id(model.get(), type, name.c_str());
      ASSERT_GE(id, 0);
      const auto broken = without_name(*model, type, id);
      try {
        scenarios::check_model_names(sc, *broken, locate);
      } catch (const scenarios::ScenarioError&) {
        ++rejected;
        continue;
      }
      ++optional;
#ifdef TWINRIG_SANITIZED
      if (optional_here++ >= 2) continue;  // each set-up takes seconds under the sanitizers
#endif
      try {
        set_up(sc, *broken);
      } catch (const std::exception& e) {
        ADD_FAILURE() << file.filename() << ": the load accepts the model without '" << name << "' (mjtObj " << type
                      << ") but the run's set-up fails: " << e.what();
      }
    }
    EXPECT_NO_THROW(scenarios::check_model_names(sc, *model, locate)) << file;
  }
  EXPECT_GT(rejected, 100);
  std::cout << rejected << " names checked at load, " << optional << " looked up but optional\n";
}

TEST(ModelChecks, NamesGivenByScenarioKeysAreReportedAtThoseKeys) {
  using test::load_error;
  const fs::path gesture = kSource / "scenarios/gesture_counting.yaml";
  const fs::path pick = kSource / "scenarios/pick_and_place.yaml";
  const fs::path cards = kSource / "scenarios/card_recognition.yaml";
  const fs::path squeeze = kSource / "scenarios/squeeze_elastic.yaml";
  EXPECT_NE(load_error(gesture, {"task.webcam.name=nocam"}).find(": task.webcam.name: the model "), std::string::npos);
  EXPECT_NE(load_error(gesture, {"task.webcam.name=nocam"}).find("has no camera named 'nocam'"), std::string::npos);
  EXPECT_NE(load_error(pick, {"task.webcam.name=nocam"}).find(": task.webcam.name: the model "), std::string::npos);
  EXPECT_NE(load_error(cards, {"camera.name=kinect"}).find(": camera.name: the model "), std::string::npos);
  EXPECT_NE(load_error(squeeze, {"camera.name=xtion2"}).find("camera.name: the model "), std::string::npos);
  EXPECT_NE(load_error(squeeze, {"camera.name=xtion2"}).find("has no camera named 'xtion2'"), std::string::npos);
}

TEST(ModelChecks, AUrdfThatIsNotTheManipulatorsIsNamedAtTaskUrdf) {
  // Read at load now (it was read when the run started): a URDF without the rails, or not a URDF.
  std::ifstream in(kSource / "models/parallel_manipulator.urdf");
  std::stringstream text;
  text << in.rdbuf();
  const fs::path urdf = fs::temp_directory_path() / ("twinrig_rails_" + std::to_string(::getpid()) + ".urdf");
  std::ofstream(urdf) << std::regex_replace(text.str(), std::regex("\"rail_a\""), "\"rail_x\"");
  const fs::path scenario = kSource / "scenarios/manipulator_tracking.yaml";
  const std::string e = test::load_error(scenario, {"task.urdf=" + urdf.string()});
  EXPECT_NE(e.find("(with overrides): task.urdf: " + urdf.string() + ": joint 'rail_a' missing"), std::string::npos) << e;
  std::ofstream(urdf) << "<robot name='x'>";
  EXPECT_NE(test::load_error(scenario, {"task.urdf=" + urdf.string()}).find("(with overrides): task.urdf: "), std::string::npos);
  fs::remove(urdf);
}

TEST(ModelChecks, AModelThatDoesNotFitNeverStartsARun) {
  // Changed after loading: the run's own set-up finds it, throws and writes nothing.
  scenarios::Scenario sc = scenarios::load_scenario(kSource / "scenarios/camera_table.yaml");
  sc.camera.camera = "kinect";
  const fs::path out = fs::temp_directory_path() / ("twinrig_never_" + std::to_string(::getpid()));
  try {
    scenarios::run_scenario(sc, {out, false, false, std::nullopt});
    ADD_FAILURE() << "no error";
  } catch (const scenarios::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find(": model: "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("camera named 'kinect'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out));
  // From the command line: exit 2, one line naming the file and the key, no run folder.
  const fs::path err = out.string() + ".err";
  const std::string cmd = std::string(TWINRIG_BINARY) + " run " + (kSource / "scenarios/manipulator_tracking.yaml").string() +
                          " --set camera.name=kinect --set camera.fx=500 --set camera.fy=500 --out " + out.string() + " >/dev/null 2>" +
                          err.string();
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  std::ifstream e(err);
  std::string line;
  std::getline(e, line);
  EXPECT_NE(line.find("manipulator_tracking.yaml (with overrides): camera.name: the model "), std::string::npos) << line;
  EXPECT_FALSE(fs::exists(out));
  fs::remove(err);
}

}  // namespace model_checks_test
