// The pick_and_place scenario (parallel-manipulator paper sec. 6): hand-eye calibration, card
// recognition, gestures, localisation from raw depth, suction pick and place; and its validation.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "load_error.hpp"
#include "twinrig/scenarios/runner.hpp"
#include "twinrig/scenarios/scenario.hpp"

using namespace twinrig;
namespace fs = std::filesystem;

namespace {
const fs::path kScenario = fs::path(TWINRIG_SOURCE_DIR) / "scenarios/pick_and_place.yaml";

std::string error_of(const std::vector<std::string>& settings) { return test::load_error(kScenario, settings); }
}  // namespace

TEST(PickAndPlaceScenario, CalibratesRecognisesCountsPicksAndPlaces) {
  const fs::path out = fs::temp_directory_path() / ("twinrig_pick_and_place_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const auto sc = scenarios::load_scenario(kScenario);
  const auto r = scenarios::run_scenario(sc, {out, false, false, std::nullopt});
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(r.passed());
  const auto& m = r.metrics;
  EXPECT_EQ(m.at("hand_eye.poses_used"), 10);
  EXPECT_LT(m.at("hand_eye.rms_residual_mm"), 2.0);
  EXPECT_LT(m.at("hand_eye.mapping_error_mm.max"), 3.0);  // against the simulator's true camera pose
  EXPECT_EQ(m.at("cards.recognised"), 3);
  EXPECT_EQ(m.at("gesture.correct"), 2);
  EXPECT_EQ(m.at("selection.correct"), 2);
  EXPECT_LT(m.at("localisation.error_mm.max"), 3.0);
  EXPECT_EQ(m.at("picks.held"), 2);
  EXPECT_LT(m.at("placement.error_mm.max"), 3.0);
  EXPECT_TRUE(fs::exists(out / "cards_labelled.png"));
  EXPECT_TRUE(fs::exists(out / "gesture_1.png"));
  // Seed 1's second wish (three fingers) reads 5 at its first showing through the webcam model: a count
  // that names no numbered card, so the program asks again and reads 3 (gesture_2_2.png).
  EXPECT_EQ(m.at("gesture.asked_again"), 1);
  EXPECT_TRUE(fs::exists(out / "gesture_2_2.png"));
  fs::remove_all(out);
}

TEST(PickAndPlaceScenario, WithoutAskingAgainTheMisreadWishIsLost) {
  const fs::path out = fs::temp_directory_path() / ("twinrig_pick_and_place_once_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const auto sc = scenarios::load_scenario(kScenario, {{}, {"task.gesture_attempts=1"}});
  const auto r = scenarios::run_scenario(sc, {out, false, false, std::nullopt});
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(r.metrics.at("gesture.asked_again"), 0);
  EXPECT_EQ(r.metrics.at("gesture.correct"), 1);
  EXPECT_EQ(r.metrics.at("picks.held"), 1);
  fs::remove_all(out);
}

TEST(PickAndPlaceScenario, BadTaskKeysNameTheKey) {
  EXPECT_NE(error_of({"task.picks=[{card: QC, place: [0, 0]}]"}).find("not in cards_on_table"), std::string::npos);
  EXPECT_NE(error_of({"task.calibration.poses=[[0, 0, -0.3]]"}).find("calibration.poses"), std::string::npos);
  EXPECT_NE(error_of({"task.card_database=nowhere"}).find("task.card_database"), std::string::npos);
  EXPECT_NE(error_of({"task.cards_on_table=[KH, KH]"}).find("listed twice"), std::string::npos);
  EXPECT_NE(error_of({"task.settle=-1"}).find("task.settle"), std::string::npos);
  EXPECT_NE(error_of({"task.gesture_attempts=0"}).find("task.gesture_attempts"), std::string::npos);
  EXPECT_NE(error_of({"task.webcam=webcam"}).find("task.webcam"), std::string::npos);
}
