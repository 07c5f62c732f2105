// The gesture_counting scenario, trimmed to a few renders: balanced k counted at the rig's target, the
// same seed gives the same metrics, the mosaic is written, bad task keys are clear errors, and
// `twinrig validate --twin --match` runs the twin matched to a folder.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "load_error.hpp"
#include "run_test_support.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/scenarios/runner.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace gesture_counting_test {

using namespace twinrig;
namespace fs = std::filesystem;

namespace {

const fs::path kScenario = fs::path(TWINRIG_SOURCE_DIR) / "scenarios/gesture_counting.yaml";

// The perception's own checks run through an ideal webcam (the photometric model off, Gaussian noise of
// 2 levels); `realistic` keeps the shipped webcam model.
scenarios::Report run(int renders, std::uint64_t seed, const std::string& tag, bool keep = false, bool realistic = false) {
  scenarios::ScenarioOverrides o;
  o.settings = {"task.renders=" + std::to_string(renders), "duration=" + std::to_string(renders * 5 * 0.002),
                "task.mosaic.tiles=6"};
  if (!realistic) o.settings.insert(o.settings.end(), {"task.webcam.photometric.enabled=false", "task.colour_noise=2"});
  const auto sc = scenarios::load_scenario(kScenario, o);
  const fs::path out = fs::temp_directory_path() / ("twinrig_gesture_" + tag + "_" + std::to_string(::getpid()));
  auto r = scenarios::run_scenario(sc, {out, false, false, seed});
  if (keep) {
    EXPECT_TRUE(fs::exists(out / "gesture_mosaic.png"));
    EXPECT_TRUE(fs::exists(out / "gesture_renders.csv"));
  }
  fs::remove_all(out);
  return r;
}

std::string load_error(const std::vector<std::string>& settings) { return test::load_error(kScenario, settings); }

}  // namespace

TEST(GestureCounting, TwentyFourRendersBalancedAndCounted) {
  // 24 renders through an ideal camera: four of each k, every hand found, the mosaic written, and the
  // count at the rig's target (>= 90 %: a render of the conditions' hardest, fingers held together, may miss).
  const auto r = run(24, 7, "24", true);
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.metrics.at("gesture.renders"), 24);
  EXPECT_GE(r.metrics.at("gesture.accuracy"), 0.9);
  for (int k = 0; k <= 5; ++k) {
    double shown = 0;
    for (int c = 0; c <= 6; ++c) shown += r.metrics.at("gesture.confusion.k" + std::to_string(k) + "_as_" + std::to_string(c));
    EXPECT_EQ(shown, 4) << "balanced k " << k;
    EXPECT_GE(r.metrics.at("gesture.accuracy_k" + std::to_string(k)), 0.75) << k;
  }
  EXPECT_EQ(r.metrics.at("gesture.hand_found_fraction"), 1.0);
  EXPECT_GT(r.metrics.at("gesture.distractors_shown"), 0);
  EXPECT_EQ(r.outputs.at("gesture_mosaic"), "gesture_mosaic.png");
  EXPECT_FALSE(r.passed()) << "24 renders are below the file's gesture.renders >= 200 criterion";
}

TEST(GestureCounting, TheRealisticWebcamMeetsTheRigsTarget) {
  // The shipped webcam model (exposure loop, noise, MJPEG) and an ideal camera on the same 48 renders:
  // both at the rig's target (>= 90 %). Bounds from the target, not from today's count.
  const auto ideal = run(48, 2, "ideal48"), real = run(48, 2, "real48", false, true);
  ASSERT_TRUE(ideal.error.empty()) << ideal.error;
  ASSERT_TRUE(real.error.empty()) << real.error;
  EXPECT_EQ(real.metrics.at("gesture.renders"), 48);
  EXPECT_GE(ideal.metrics.at("gesture.accuracy"), 0.9);
  EXPECT_GE(real.metrics.at("gesture.accuracy"), 0.9);
}

TEST(GestureCounting, DistractorsAreSeenAndRejected) {
  // Without webcam noise the only skin components besides the hand are the distractor discs: under the
  // paper's skin test each one shown must appear (a few may overlap one another) and be rejected by the
  // area filter. The skin test refined from the hand's own colours sees fewer (discs of another tone are
  // not this hand's skin) and counts as well.
  const auto distractors = [](bool adapt) {
    scenarios::ScenarioOverrides o;
    o.settings = {"task.renders=12", "duration=0.12", "task.colour_noise=0", "task.mosaic.tiles=0",
                  "task.webcam.photometric.enabled=false"};
    // The paper's test at full resolution (its components are the discs'); the shipped counter as it is.
    if (!adapt) o.settings.insert(o.settings.end(), {"task.perception.adapt_skin=false", "task.perception.working_size=0"});
    const auto sc = scenarios::load_scenario(kScenario, o);
    const fs::path out = fs::temp_directory_path() / ("twinrig_gesture_distractors_" + std::to_string(::getpid()));
    const auto r = scenarios::run_scenario(sc, {out, false, false, 5});
    fs::remove_all(out);
    return r;
  };
  const auto paper = distractors(false), adapted = distractors(true);
  ASSERT_TRUE(paper.error.empty()) << paper.error;
  ASSERT_TRUE(adapted.error.empty()) << adapted.error;
  const double shown = paper.metrics.at("gesture.distractors_shown"), rejected = paper.metrics.at("gesture.components_rejected");
  EXPECT_GT(shown, 12);
  EXPECT_GE(rejected, 0.8 * shown);
  EXPECT_LE(rejected, shown);
  EXPECT_EQ(adapted.metrics.at("gesture.distractors_shown"), shown);
  EXPECT_LE(adapted.metrics.at("gesture.components_rejected"), rejected);
  // The distractors cost no count (the skinned hand's hard poses may: at most one of these 12).
  EXPECT_GE(paper.metrics.at("gesture.accuracy"), 11.0 / 12.0);
  EXPECT_GE(adapted.metrics.at("gesture.accuracy"), 11.0 / 12.0);
}

TEST(GestureCounting, SameSeedSameMetrics) {
  const auto a = run(12, 3, "a"), b = run(12, 3, "b"), c = run(12, 4, "c");
  EXPECT_EQ(a.metrics, b.metrics);
  EXPECT_NE(a.metrics.at("gesture.palm_radius_px.min"), c.metrics.at("gesture.palm_radius_px.min"));
}

TEST(GestureCounting, BadKeysAreClearErrors) {
  EXPECT_NE(load_error({"task.renders=240", "duration=1"}).find("task.renders: 240 renders x 5 settle steps need duration >= 2.4 s"),
            std::string::npos);
  EXPECT_NE(load_error({"task.skin_tones=[[0.5, 0.4]]"}).find("task.skin_tones: element 0: expected [r, g, b]"), std::string::npos);
  EXPECT_NE(load_error({"task.backgrounds=[[0.5, 0.4, 1.5]]"}).find("components must be numbers in [0, 1]"), std::string::npos);
  EXPECT_NE(load_error({"task.randomise.distance_max=0.2"}).find("task.randomise.distance_max: must not be below distance_min"),
            std::string::npos);
  EXPECT_NE(load_error({"task.randomise.spread_max=0.3"}).find("task.randomise.spread_max: must not be below spread_min"),
            std::string::npos);
  EXPECT_NE(load_error({"task.randomise.thumb_swing_max_deg=-10"}).find("task.randomise.thumb_swing_max_deg: must not be below"),
            std::string::npos);
  EXPECT_NE(load_error({"task.randomise.back_probability=1.5"}).find("task.randomise.back_probability"), std::string::npos);
  EXPECT_NE(load_error({"task.wall_colours=[[0.5, 0.4]]"}).find("task.wall_colours: element 0: expected [r, g, b]"), std::string::npos);
  EXPECT_NE(load_error({"task.perception.hue_max=0.3"}).find("task.perception.hue_max: must exceed hue_min"), std::string::npos);
  EXPECT_NE(load_error({"task.webcam.colour=red"}).find("unknown key 'task.webcam.colour'"), std::string::npos);
  EXPECT_NE(load_error({"camera.name=webcam", "camera.fx=554", "camera.fy=554"}).find("renders through its own webcam"),
            std::string::npos);
  // More distractors than the model has: found at load, naming the key.
  EXPECT_NE(load_error({"task.randomise.distractors_max=40"}).find("task.randomise.distractors_max: 40 distractors asked for but the model has 6"),
            std::string::npos);
}

namespace {
// A labelled folder of `n` synthetic hand photos (a palm disc, k finger bars, a forearm to the bottom).
std::filesystem::path hand_folder(const std::string& name, int n) {
  const fs::path d = test::temp("gesture", name);
  fs::create_directories(d);
  std::ofstream csv(d / "labels.csv");
  csv << "file,count\n";
  for (int i = 0; i < n; ++i) {
    const int k = i % 6;
    perception::ColourImage img(320, 240, 3);
    for (int v = 0; v < 240; ++v)
      for (int u = 0; u < 320; ++u) {
        bool skin = std::hypot(u - 160, v - 150) <= 30 || (u >= 140 && u < 180 && v >= 160);  // palm, forearm
        for (int f = 0; f < k; ++f) {
          const double a = (-150 + 30 * f) * 3.14159265358979 / 180, t = (u - 160) * std::cos(a) + (v - 150) * std::sin(a);
          skin = skin || (t >= 0 && t <= 75 && std::abs(-(u - 160) * std::sin(a) + (v - 150) * std::cos(a)) <= 6.5);
        }
        const std::array<int, 3> c = skin ? std::array<int, 3>{200, 150, 120} : std::array<int, 3>{210, 205, 200};
        for (int ch = 0; ch < 3; ++ch) img.at(u, v, ch) = static_cast<std::uint8_t>(c[ch]);
      }
    perception::write_colour_png(d / ("h" + std::to_string(i) + ".png"), img);
    csv << "h" << i << ".png," << k << "\n";
  }
  return d;
}
}  // namespace

// `twinrig validate --twin --match`: the folder's conditions measured, the twin run under them (a short
// run here), both printed; bad input is one line and exit 2.
TEST(GestureCounting, ValidateRunsTheTwinMatchedToAFolder) {
  const std::string bin = std::string(TWINRIG_BINARY) + " validate ";
  const std::string scenario = " --task gestures --scenario " + kScenario.string();
  const fs::path d = hand_folder("match", 12), out = test::temp("gesture", "match_out");
  const auto [text, status] = test::shell(bin + d.string() + scenario + " --twin --match --out " + out.string() +
                                          " --set task.renders=12 --set duration=0.12");
  EXPECT_EQ(status, 0) << text;
  EXPECT_NE(text.find("conditions of " + d.string()), std::string::npos) << text;
  EXPECT_NE(text.find("image 320x240"), std::string::npos) << text;
  EXPECT_NE(text.find("--set task.webcam.width=320"), std::string::npos) << text;
  EXPECT_NE(text.find("both"), std::string::npos) << text;
  EXPECT_TRUE(fs::exists(out / "twin" / "report.json"));
  // Bad input: --match without --twin, a folder too small to measure, a folder without labels.csv.
  const auto [no_twin, s1] = test::shell(bin + d.string() + scenario + " --match --out " + out.string());
  EXPECT_EQ(s1, 2) << no_twin;
  EXPECT_NE(no_twin.find("--twin"), std::string::npos) << no_twin;
  const fs::path small = hand_folder("match_small", 3);
  const auto [too_small, s2] = test::shell(bin + small.string() + scenario + " --twin --match --out " + out.string());
  EXPECT_EQ(s2, 2) << too_small;
  EXPECT_NE(too_small.find(small.string() + ": too small to measure"), std::string::npos) << too_small;
  fs::remove(small / "labels.csv");
  const auto [no_labels, s3] = test::shell(bin + small.string() + scenario + " --out " + out.string());
  EXPECT_EQ(s3, 2) << no_labels;
  EXPECT_NE(no_labels.find((small / "labels.csv").string()), std::string::npos) << no_labels;
  for (const auto& f : {d, small, out}) fs::remove_all(f);
}

}  // namespace gesture_counting_test
