// The four materials of the material paper's experiment behave as specified under the Barrett hand
// (trimmed runs: two squeeze-release cycles, shorter holds, a camera at 2 Hz).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include <array>
#include <filesystem>

#include "load_error.hpp"
#include "twinrig/apps/material_characterisation.hpp"
#include "twinrig/perception/tum_dataset.hpp"
#include "twinrig/scenarios/runner.hpp"

using namespace twinrig;
namespace fs = std::filesystem;

namespace {
scenarios::Report run_trimmed(const std::string& material, std::uint64_t seed = 1) {
  scenarios::ScenarioOverrides o;
  o.settings = {"duration=7", "camera.rate=2", "task.controller.cycles=2", "task.controller.hold=0.3",
                "task.controller.rest=0.4"};
  const auto sc = scenarios::load_scenario(fs::path(TWINRIG_SOURCE_DIR) / ("scenarios/squeeze_" + material + ".yaml"), o);
  const fs::path out = fs::temp_directory_path() / ("twinrig_squeeze_" + material + "_" + std::to_string(::getpid()));
  auto r = scenarios::run_scenario(sc, {out, false, false, seed});
  fs::remove_all(out);
  return r;
}
}  // namespace

TEST(Squeeze, ReadsTheOcclusionKeysAndRejectsBadValues) {
  const fs::path file = fs::path(TWINRIG_SOURCE_DIR) / "scenarios/squeeze_rigid.yaml";
  scenarios::ScenarioOverrides o;
  const auto defaults = scenarios::load_scenario(file, o);
  EXPECT_EQ(defaults.squeeze.characterise.outline.occlusion_inward_search_px, perception::kOcclusionInwardSearchPx);
  EXPECT_EQ(defaults.squeeze.characterise.outline.blocked_ray_radius_px, perception::kBlockedRayRadiusPx);
  EXPECT_EQ(defaults.squeeze.characterise.outline.spacing_px, perception::kOutlineSpacingPx);
  o.settings = {"task.characterise.occlusion_inward_search=6", "task.characterise.blocked_ray_radius=0",
                "task.characterise.contour_spacing=0", "task.characterise.contour_max_step=30"};
  const auto set = scenarios::load_scenario(file, o);
  EXPECT_EQ(set.squeeze.characterise.outline.occlusion_inward_search_px, 6);
  EXPECT_EQ(set.squeeze.characterise.outline.blocked_ray_radius_px, 0.0);
  EXPECT_EQ(set.squeeze.characterise.outline.spacing_px, 0.0);
  EXPECT_EQ(set.squeeze.characterise.outline.max_step_px, 30.0);
  for (const std::string key : {"occlusion_inward_search", "blocked_ray_radius", "contour_spacing", "contour_max_step"}) {
    const std::string e = test::load_error(file, {"task.characterise." + key + "=-1"});
    EXPECT_NE(e.find("squeeze_rigid.yaml"), std::string::npos) << key << ": " << e;
    EXPECT_NE(e.find(key), std::string::npos) << key << ": " << e;
  }
}

TEST(Squeeze, EachMaterialPassesItsCriteria) {
  for (const char* m : {"rigid", "elastic", "plastic", "elasto_plastic"}) {
    const auto r = run_trimmed(m);
    EXPECT_TRUE(r.error.empty()) << m << ": " << r.error;
    EXPECT_EQ(r.metrics.at("squeeze.cycles_completed"), 2) << m;
    // The material paper's perception ran in the loop on the Kinect frames and classified both trials.
    EXPECT_EQ(r.metrics.at("perception.selection_ok"), 1.0) << m;
    EXPECT_EQ(r.metrics.at("material.trials_classified"), 2.0) << m;
    EXPECT_TRUE(r.labels.count("material.class")) << m;
    for (const auto& c : r.criteria) {
      if (c.criterion.metric == "squeeze.cycles_completed") continue;  // three in the full scenario
      if (c.criterion.metric == "material.recognised") continue;       // needs the camera at its 30 Hz
      EXPECT_TRUE(c.passed) << m << ": " << c.criterion.metric << " = " << c.value;
    }
  }
}

TEST(Squeeze, MaterialsDifferAsThePaperSays) {
  const auto rigid = run_trimmed("rigid"), elastic = run_trimmed("elastic"), plastic = run_trimmed("plastic"),
             ep = run_trimmed("elasto_plastic");
  EXPECT_LT(rigid.metrics.at("squeeze.peak_compression_pct.max"), 1.0);
  EXPECT_GT(elastic.metrics.at("squeeze.peak_compression_pct.min"), 3.0);
  EXPECT_LT(elastic.metrics.at("squeeze.kept_fraction.max"), 0.05);
  EXPECT_GE(plastic.metrics.at("squeeze.kept_fraction.min"), 0.8);
  EXPECT_GE(ep.metrics.at("squeeze.kept_fraction.min"), 0.25);
  EXPECT_LE(ep.metrics.at("squeeze.kept_fraction.max"), 0.75);
  // Permanent deformation is plastic > elasto-plastic > elastic, as a share of the squeeze: in absolute
  // terms the softer elasto-plastic object, squeezed deeper, can keep as much as the plastic one (23.6 %
  // against 24.2 % for one placement from the seed).
  EXPECT_GT(plastic.metrics.at("squeeze.kept_fraction.min"), ep.metrics.at("squeeze.kept_fraction.max"));
  EXPECT_GT(ep.metrics.at("squeeze.residual_pct.final"), elastic.metrics.at("squeeze.residual_pct.final") + 1.0);
}

TEST(Squeeze, SameSeedSameMetrics) {
  EXPECT_EQ(run_trimmed("elasto_plastic").metrics, run_trimmed("elasto_plastic").metrics);
}

// Issue 4, item 7: one squeeze recorded, the footage replayed through the RgbdSource replay
// implementation into the same perception, with the live run's click and capture times: same class.
TEST(Squeeze, ReplayedFootageGivesTheLiveClass) {
  scenarios::ScenarioOverrides o;
  o.settings = {"duration=4", "task.controller.cycles=1"};
  const auto sc = scenarios::load_scenario(fs::path(TWINRIG_SOURCE_DIR) / "scenarios/squeeze_plastic.yaml", o);
  const fs::path out = fs::temp_directory_path() / ("twinrig_squeeze_replay_" + std::to_string(::getpid()));
  scenarios::RunOptions footage(out, true);
  footage.labels = scenarios::RecordLabels::parse("tum");  // what the replay reads: no masks, COCO, BOP or previews
  const auto live = scenarios::run_scenario(sc, footage);
  ASSERT_TRUE(live.error.empty()) << live.error;
  ASSERT_EQ(live.metrics.at("material.trials_classified"), 1.0);
  ASSERT_TRUE(fs::exists(out / "contours.avi")) << "footage with the tracked contour";

  perception::TumReplaySource replay(out);
  const Eigen::Vector2d click(live.metrics.at("perception.fixation_u"), live.metrics.at("perception.fixation_v"));
  const std::vector<std::array<double, 3>> times = {
      {live.metrics.at("trial_1.initial_t"), live.metrics.at("trial_1.deformed_t"), live.metrics.at("trial_1.released_t")}};
  const auto replayed = apps::characterise_footage(replay, sc.squeeze.characterise, click, times);
  ASSERT_TRUE(replayed.voted.has_value());
  EXPECT_EQ(static_cast<double>(*replayed.voted), live.metrics.at("material.class"))
      << "live " << live.labels.at("material.class") << ", replayed " << perception::to_string(*replayed.voted);

  // The same through the command line a user runs on real footage.
  char trial[128];
  std::snprintf(trial, sizeof trial, "%.6f,%.6f,%.6f", times[0][0], times[0][1], times[0][2]);
  const fs::path printed = out / "characterise.txt";
  const std::string cmd = std::string(TWINRIG_BINARY) + " characterise " + out.string() + " --click " + std::to_string(click.x()) +
                          "," + std::to_string(click.y()) + " --trial " + trial + " --out " + (out / "characterise").string() + " --scenario " +
                          (fs::path(TWINRIG_SOURCE_DIR) / "scenarios/squeeze_plastic.yaml").string() + " >" + printed.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(printed);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find(out.string() + ": " + std::string(perception::to_string(*replayed.voted))), std::string::npos) << text;
  for (const char* f : {"report.json", "contours.avi", "trial_1_contours.png", "trial_1_dtw.png"})
    EXPECT_TRUE(fs::exists(out / "characterise" / f)) << f << " shows the replayed trial's work";
  fs::remove_all(out);
}

// Issue 4, item 4: once a trial is recognised as plastic, the later squeezes use the gentler torque of
// task.characterise.adapt_torque, and the plasticine is left less deformed than at the full torque.
TEST(Squeeze, GraspAdaptsToAPlasticObjectAndLeavesItLessDeformed) {
  const auto run = [](bool adapt) {
    scenarios::ScenarioOverrides o;
    o.settings = {"duration=8", "task.controller.cycles=2"};
    if (adapt) o.settings.push_back("task.characterise.adapt_torque.plastic=0.25");
    const auto sc = scenarios::load_scenario(fs::path(TWINRIG_SOURCE_DIR) / "scenarios/squeeze_plastic.yaml", o);
    const fs::path out = fs::temp_directory_path() / ("twinrig_squeeze_adapt_" + std::to_string(adapt) + "_" + std::to_string(::getpid()));
    auto r = scenarios::run_scenario(sc, {out, false, false, std::nullopt});
    fs::remove_all(out);
    return r;
  };
  const auto fixed = run(false), adapted = run(true);
  ASSERT_TRUE(fixed.error.empty()) << fixed.error;
  ASSERT_TRUE(adapted.error.empty()) << adapted.error;
  EXPECT_EQ(fixed.metrics.at("grasp.adapted_after_trial"), 0.0);
  EXPECT_EQ(fixed.metrics.at("grasp.squeeze_torque_final"), 0.45);
  ASSERT_EQ(adapted.labels.at("trial_1.class"), "plastic");
  EXPECT_EQ(adapted.metrics.at("grasp.adapted_after_trial"), 1.0);
  EXPECT_EQ(adapted.metrics.at("grasp.squeeze_torque_final"), 0.25);
  EXPECT_EQ(adapted.metrics.at("cycle_1.residual_pct"), fixed.metrics.at("cycle_1.residual_pct")) << "same first squeeze";
  EXPECT_LT(adapted.metrics.at("cycle_2.peak_compression_pct"), fixed.metrics.at("cycle_2.peak_compression_pct") - 3.0);
  EXPECT_LT(adapted.metrics.at("squeeze.residual_pct.final"), fixed.metrics.at("squeeze.residual_pct.final") - 3.0);
  EXPECT_EQ(adapted.labels.at("material.class"), "plastic") << "the gentler squeezes still read plastic";
}

// The material program live (`characterise --hand twin`): the twin's hand squeezes in real time while the
// recorded footage of the same run replays at its own pace; the trial is taken at the hand's phases.
TEST(Squeeze, LiveProgramWithTheTwinHandOnReplayedFootage) {
#ifdef TWINRIG_SANITIZED
  GTEST_SKIP() << "sanitizer build: the twin's physics runs slower than real time, so hand and footage drift apart";
#endif
  const fs::path out = fs::temp_directory_path() / ("twinrig_live_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string bin = TWINRIG_BINARY;
  const std::string scenario = (fs::path(TWINRIG_SOURCE_DIR) / "scenarios/squeeze_plastic.yaml").string();
  scenarios::ScenarioOverrides o;
  o.settings = {"task.controller.cycles=1", "duration=4"};
  scenarios::RunOptions footage(out / "run", true);
  footage.labels = scenarios::RecordLabels::parse("tum");
  const scenarios::Report run = scenarios::run_scenario(scenarios::load_scenario(scenario, o), footage);
  ASSERT_TRUE(run.error.empty()) << run.error;
  const std::string click = std::to_string(run.metrics.at("perception.fixation_u")) + "," + std::to_string(run.metrics.at("perception.fixation_v"));
  const std::string live = bin + " characterise " + (out / "run").string() + " --hand twin --scenario " + scenario +
                           " --set task.controller.cycles=1 --click " + click + " --out " + (out / "live").string();
  const int status = std::system((live + " > " + (out / "live.txt").string()).c_str());
  std::ifstream in(out / "live.txt");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(status, 0) << text;
  EXPECT_NE(text.find("trial 1  plastic"), std::string::npos) << text;
  std::ifstream rep(out / "live" / "report.json");
  const std::string report((std::istreambuf_iterator<char>(rep)), std::istreambuf_iterator<char>());
  EXPECT_NE(report.find("\"done\": true"), std::string::npos) << report;
  EXPECT_TRUE(fs::exists(out / "live" / "trial_1_contours.png"));
  // Bad input: the twin hand needs its scenario and takes no --trial times.
  EXPECT_NE(std::system((bin + " characterise " + (out / "run").string() + " --hand twin --click 1,1 2> /dev/null").c_str()), 0);
  EXPECT_NE(std::system((live + " --trial 0,1,2 2> /dev/null > /dev/null").c_str()), 0);
  fs::remove_all(out);
}
