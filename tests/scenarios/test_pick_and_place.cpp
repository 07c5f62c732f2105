// The pick_and_place scenario (parallel-manipulator paper sec. 6): hand-eye calibration, card
// recognition, gestures, localisation from raw depth, suction pick and place; and its validation.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>

#include "load_error.hpp"
#include "run_test_support.hpp"
#include "twinrig/scenarios/runner.hpp"
#include "twinrig/scenarios/scenario.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace pick_and_place_test {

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
  fs::remove_all(out);
}

namespace {
// The paper's two wishes, the second shown first as a fist (a slip the program must ask again about).
const std::string kSecondWishSlips = "task.picks=[{card: KD, place: [-0.12, 0.15]}, {card: JS, place: [-0.15, -0.10], first_showing: 0}]";
}  // namespace

TEST(PickAndPlaceScenario, ACountThatNamesNoCardIsAskedAgain) {
  const fs::path out = fs::temp_directory_path() / ("twinrig_pick_and_place_again_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const auto sc = scenarios::load_scenario(kScenario, {{}, {kSecondWishSlips}});
  const auto r = scenarios::run_scenario(sc, {out, false, false, std::nullopt});
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(r.passed());
  // The fist counts 0, which names no card: the program asks again and reads the number (gesture_2_2.png).
  EXPECT_GE(r.metrics.at("gesture.asked_again"), 1);
  EXPECT_TRUE(fs::exists(out / "gesture_2_2.png"));
  EXPECT_EQ(r.metrics.at("picks.held"), 2);
  fs::remove_all(out);
}

TEST(PickAndPlaceScenario, WithoutAskingAgainTheMisreadWishIsLost) {
  const fs::path out = fs::temp_directory_path() / ("twinrig_pick_and_place_once_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const auto sc = scenarios::load_scenario(kScenario, {{}, {"task.gesture_attempts=1", kSecondWishSlips}});
  const auto r = scenarios::run_scenario(sc, {out, false, false, std::nullopt});
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(r.metrics.at("gesture.asked_again"), 0);
  EXPECT_EQ(r.metrics.at("gesture.correct"), 1);
  EXPECT_EQ(r.metrics.at("picks.held"), 1);
  fs::remove_all(out);
}

using test::shell;

// `twinrig cards` on a recorded twin run's Xtion footage and one of its webcam views: the program's
// survey and finger count without the manipulator, as on a real rig's cameras.
TEST(PickAndPlaceScenario, CardsCommandReadsTheRecordedSurveyAndAGesture) {
  const fs::path out = fs::temp_directory_path() / ("twinrig_cards_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string bin = TWINRIG_BINARY;
  // The cameras' footage is all it reads: no masks, COCO, BOP or previews.
  ASSERT_EQ(shell(bin + " run " + kScenario.string() + " --labels tum --out " + (out / "run").string()).second, 0);
  // The survey frame comes after the calibration: the first frame showing the three cards, numbered as the
  // program numbered them.
  bool surveyed = false;
  for (int frame = 100; frame < 240 && !surveyed; frame += 10) {
    const auto [text, status] = shell(bin + " cards " + (out / "run").string() + " --scenario " + kScenario.string() + " --frame " +
                                      std::to_string(frame) + " --out " + (out / "cards").string());
    ASSERT_EQ(status, 0) << text;
    surveyed = text.find("3 cards: 1:KD 2:KH 3:JS") != std::string::npos;
  }
  EXPECT_TRUE(surveyed);
  EXPECT_TRUE(fs::exists(out / "cards" / "cards_labelled.png"));
  // The scenario's recognition parameters are the program's: an acceptance no card can pass finds none.
  const auto [strict, strict_status] =
      shell(bin + " cards " + (out / "run").string() + " --scenario " + kScenario.string() + " --set task.recognition.min_inliers=10000 --frame 140 --out " +
            (out / "strict").string());
  EXPECT_EQ(strict_status, 0) << strict;
  EXPECT_NE(strict.find("frame 140: 0 cards"), std::string::npos) << strict;
  // A gesture image: the count and the card it names (exit 0), or "no numbered card" (exit 1).
  const auto [text, status] = shell(bin + " cards " + (out / "run").string() + " --scenario " + kScenario.string() +
                                    " --frame 140 --webcam-file " + (out / "run" / "gesture_2.png").string() + " --out " + (out / "cards").string());
  EXPECT_NE(text.find("counted "), std::string::npos) << text;
  EXPECT_TRUE(status == 0 || status == 1) << text;
  EXPECT_TRUE(fs::exists(out / "cards" / "gesture_1.png"));
  // Bad input: one line, exit 2.
  EXPECT_EQ(shell(bin + " cards " + (out / "run").string() + " --frame 100000 --database " + TWINRIG_SOURCE_DIR + "/models/textures/cards").second, 2);
  EXPECT_EQ(shell(bin + " cards " + (out / "run").string()).second, 2);  // no database
  fs::remove_all(out);
}

// The program reads cards with the keys of the card_recognition task (one reader, one set of defaults).
TEST(PickAndPlaceScenario, RecognitionKeysReachTheProgram) {
  scenarios::ScenarioOverrides o;
  o.settings = {"task.recognition.grey=luma", "task.recognition.min_inliers=12", "task.recognition.extra_face_widths=[80]"};
  const scenarios::Scenario sc = scenarios::load_scenario(kScenario, o);
  EXPECT_EQ(sc.pick_and_place.program.database_params.grey, perception::CardGrey::kLuma);
  EXPECT_EQ(sc.pick_and_place.program.recognition.min_inliers, 12);
  EXPECT_EQ(sc.pick_and_place.program.database_params.extra_face_widths_px, std::vector<int>{80});
  const scenarios::Scenario plain = scenarios::load_scenario(kScenario);
  const scenarios::Scenario cards = scenarios::load_scenario(fs::path(TWINRIG_SOURCE_DIR) / "scenarios/card_recognition.yaml");
  EXPECT_EQ(plain.pick_and_place.program.database_params.grey, cards.card_recognition.database.grey);
  EXPECT_EQ(plain.pick_and_place.program.recognition.min_inliers, cards.card_recognition.recognition.min_inliers);
  EXPECT_EQ(plain.pick_and_place.program.recognition.ransac.threshold_px, cards.card_recognition.recognition.ransac.threshold_px);
}

TEST(PickAndPlaceScenario, BadTaskKeysNameTheKey) {
  EXPECT_NE(error_of({"task.recognition.max_ratio=2"}).find("task.recognition.max_ratio"), std::string::npos);
  EXPECT_NE(error_of({"task.picks=[{card: QC, place: [0, 0]}]"}).find("not in cards_on_table"), std::string::npos);
  EXPECT_NE(error_of({"task.picks=[{card: KD, place: [0, 0], first_showing: 7}]"}).find("first_showing"), std::string::npos);
  EXPECT_NE(error_of({"task.calibration.poses=[[0, 0, -0.3]]"}).find("calibration.poses"), std::string::npos);
  EXPECT_NE(error_of({"task.card_database=nowhere"}).find("task.card_database"), std::string::npos);
  EXPECT_NE(error_of({"task.cards_on_table=[KH, KH]"}).find("listed twice"), std::string::npos);
  EXPECT_NE(error_of({"task.settle=-1"}).find("task.settle"), std::string::npos);
  EXPECT_NE(error_of({"task.gesture_attempts=0"}).find("task.gesture_attempts"), std::string::npos);
  EXPECT_NE(error_of({"task.webcam=webcam"}).find("task.webcam"), std::string::npos);
}

}  // namespace pick_and_place_test
