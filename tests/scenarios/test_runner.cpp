#include <gtest/gtest.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "run_test_support.hpp"
#include "twinrig/scenarios/runner.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace runner_test {

using namespace twinrig;
namespace fs = std::filesystem;

namespace {

using test::kSource;
using test::read;
using test::short_table_scenario;
fs::path temp(const std::string& name) { return test::temp("run", name); }

}  // namespace

TEST(Runner, ShortCameraTableRunPassesAndWritesReports) {
  const fs::path out = temp("pass");
  const scenarios::Report r = scenarios::run_scenario(short_table_scenario(), {out, false, false, std::nullopt});
  EXPECT_TRUE(r.error.empty()) << r.error;
  for (const auto& c : r.criteria) EXPECT_TRUE(c.passed) << c.criterion.metric << " = " << c.value;
  EXPECT_TRUE(r.passed());
  const auto j = nlohmann::json::parse(read(out / "report.json"));
  EXPECT_EQ(j["passed"], true);
  EXPECT_EQ(j["seed"], 1);
  EXPECT_TRUE(j["versions"].contains("mujoco"));
  EXPECT_EQ(j["metrics"]["frames.captured"], 7);
  EXPECT_NE(read(out / "junit.xml").find("failures=\"0\""), std::string::npos);
  fs::remove_all(out);
}

TEST(Runner, SameScenarioAndSeedGiveIdenticalReportAndBytes) {
  const fs::path a = temp("a"), b = temp("b");
  scenarios::run_scenario(short_table_scenario(), {a, true, false, std::nullopt});
  scenarios::run_scenario(short_table_scenario(), {b, true, false, std::nullopt});
  auto ja = nlohmann::json::parse(read(a / "report.json")), jb = nlohmann::json::parse(read(b / "report.json"));
  ja.erase("timing");
  jb.erase("timing");
  EXPECT_EQ(ja, jb);
  int compared = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    const fs::path rel = fs::relative(e.path(), a);
    if (!e.is_regular_file() || rel == "report.json" || rel == "junit.xml" || rel == "preview.avi") continue;
    EXPECT_EQ(read(e.path()), read(b / rel)) << rel;
    ++compared;
  }
  EXPECT_GT(compared, 20);
  // Another seed changes the noise.
  const fs::path c = temp("c");
  scenarios::run_scenario(short_table_scenario(), {c, true, false, 99});
  EXPECT_NE(read(a / "depth_raw/0.000000.png"), read(c / "depth_raw/0.000000.png"));
  EXPECT_EQ(read(a / "rgb/0.000000.png"), read(c / "rgb/0.000000.png"));
  for (const auto& p : {a, b, c}) fs::remove_all(p);
}

TEST(Runner, FailureInsideTheRunIsReportedNotThrown) {
  // The table world under a gravity that throws the free bodies out at once: the run diverges.
  scenarios::Scenario sc = short_table_scenario();
  const fs::path model = fs::temp_directory_path() / ("twinrig_run_diverging_" + std::to_string(::getpid()) + ".xml");
  const std::string text = std::regex_replace(read(kSource / "models/camera_table.xml"), std::regex("gravity=\"0 0 -9.81\""),
                                              "gravity=\"0 0 -1e9\"");
  ASSERT_NE(text.find("-1e9"), std::string::npos);
  std::ofstream(model) << text;
  sc.model = model;
  const fs::path out = temp("fail");
  const scenarios::Report r = scenarios::run_scenario(sc, {out, true, false, std::nullopt});
  EXPECT_FALSE(r.passed());
  EXPECT_NE(r.error.find("simulation diverged"), std::string::npos) << r.error;
  const auto j = nlohmann::json::parse(read(out / "report.json"));
  EXPECT_EQ(j["passed"], false);
  EXPECT_NE(read(out / "junit.xml").find("<error"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "rgb.txt")) << "the footage written before the failure stays";
  fs::remove_all(out);
  fs::remove(model);
}

TEST(Runner, AModelThatDoesNotFitIsThrownBeforeTheFolderIsMade) {
  scenarios::Scenario sc = short_table_scenario();
  sc.camera_accuracy.table_geom = "no_such_table";
  const fs::path out = temp("misfit");
  try {
    scenarios::run_scenario(sc, {out, true, false, std::nullopt});
    ADD_FAILURE() << "no error";
  } catch (const scenarios::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("camera_table.yaml: model: "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no geom named 'no_such_table'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out));
}

TEST(Runner, CommandLineRefusesAnUnknownLabelSetBeforeItRuns) {
  const fs::path out = temp("cli_labels");
  const auto [text, status] = test::shell(std::string(TWINRIG_BINARY) + " run " + (kSource / "scenarios/camera_table.yaml").string() +
                                          " --labels tum,depths --out " + out.string());
  EXPECT_EQ(status, 2);
  EXPECT_NE(text.find("--labels tum,depths: 'depths' is not a label set (all, tum, masks, full_masks, coco, bop, previews)"),
            std::string::npos)
      << text;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Runner, CommandLineRunsAScenarioWithFootage) {
  const fs::path out = temp("cli");
  const std::string cmd = std::string(TWINRIG_BINARY) + " run " + (kSource / "scenarios/camera_table.yaml").string() +
                          " --record --out " + out.string() + " > /dev/null";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  for (const char* f : {"report.json", "junit.xml", "rgb.txt", "depth.txt", "associations.txt", "camera.yaml",
                        "preview.avi", "snapshot_colour.png", "snapshot_depth.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  fs::remove_all(out);
}

// `twinrig bench record` runs each label set and says what it wrote: every set's files, more with all of
// them than with the footage alone; a repeat below 1 and a scenario without a camera are refused.
TEST(Runner, BenchRecordMeasuresEveryLabelSet) {
  const fs::path out = temp("bench_record");
  const std::string table = (kSource / "scenarios/camera_table.yaml").string();
  const auto [text, status] = test::shell(std::string(TWINRIG_BINARY) + " bench record " + table +
                                          " --repeat 1 --set duration=0.1 --out " + out.string());
  ASSERT_EQ(status, 0) << text;
  const auto doc = nlohmann::json::parse(read(out / "bench_record.json"));
  std::map<std::string, nlohmann::json> rows;
  for (const auto& r : doc["rows"]) rows[r["labels"].get<std::string>()] = r;
  for (const char* name : {"unrecorded", "all", "tum", "tum,previews", "masks", "full_masks", "coco", "tum,bop"}) {
    ASSERT_TRUE(rows.count(name)) << name;
    EXPECT_GT(rows[name]["wall_s"].get<double>(), 0) << name;
  }
  EXPECT_DOUBLE_EQ(rows["unrecorded"]["ratio"].get<double>(), 1.0);
  EXPECT_GT(rows["all"]["bytes"].get<double>(), rows["tum,bop"]["bytes"].get<double>());
  EXPECT_GT(rows["tum,bop"]["bytes"].get<double>(), rows["tum"]["bytes"].get<double>());
  EXPECT_GT(rows["tum,previews"]["bytes"].get<double>(), rows["tum"]["bytes"].get<double>());
  EXPECT_GT(rows["tum"]["bytes"].get<double>(), rows["unrecorded"]["bytes"].get<double>());
  EXPECT_GT(rows["full_masks"]["files"].get<long long>(), rows["masks"]["files"].get<long long>());
  EXPECT_NE(text.find("MB / sim s"), std::string::npos) << text;
  fs::remove_all(out);

  EXPECT_EQ(test::shell(std::string(TWINRIG_BINARY) + " bench record " + table + " --repeat 0 --out " + out.string()).second, 2);
  const auto [no_camera, code] = test::shell(std::string(TWINRIG_BINARY) + " bench record " +
                                             (kSource / "scenarios/manipulator_tracking.yaml").string() + " --out " + out.string());
  EXPECT_EQ(code, 2);
  EXPECT_NE(no_camera.find("no camera"), std::string::npos) << no_camera;
}

}  // namespace runner_test
