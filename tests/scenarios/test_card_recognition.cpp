// The card_recognition scenario: random layouts of court cards on the manipulator table, recognised
// through the simulated Xtion and scored from the true card poses; and its validation errors.
#include <gtest/gtest.h>

#include <filesystem>

#include "load_error.hpp"
#include "twinrig/scenarios/runner.hpp"
#include "twinrig/scenarios/scenario.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace card_recognition_test {

using namespace twinrig;
namespace fs = std::filesystem;

namespace {
const fs::path kScenario = fs::path(TWINRIG_SOURCE_DIR) / "scenarios/card_recognition.yaml";

std::string error_of(const std::vector<std::string>& settings) { return test::load_error(kScenario, settings); }

// The scenario cut to 8 layouts (its layouts.scored criterion dropped), with more `settings`, run into a
// fresh temporary folder `out` that the caller removes.
scenarios::Report run_eight_layouts(const std::string& tag, const std::vector<std::string>& settings, fs::path& out) {
  out = fs::temp_directory_path() / ("twinrig_cards_" + tag + std::to_string(::getpid()));
  fs::remove_all(out);
  scenarios::ScenarioOverrides o;
  o.settings = {"task.layouts=8", "duration=1.6"};
  o.settings.insert(o.settings.end(), settings.begin(), settings.end());
  auto sc = scenarios::load_scenario(kScenario, o);
  std::erase_if(sc.criteria, [](const scenarios::Criterion& c) { return c.metric == "layouts.scored"; });
  return scenarios::run_scenario(sc, {out, false, false, std::nullopt});
}
}  // namespace

TEST(CardRecognitionScenario, EightLayoutsAreRecognisedAndScored) {
  fs::path out;
  const scenarios::Report r = run_eight_layouts("", {}, out);
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(r.passed());
  EXPECT_EQ(r.metrics.at("layouts.scored"), 8);
  EXPECT_GE(r.metrics.at("recognition.cards"), 24);
  EXPECT_EQ(r.metrics.at("recognition.rate"), 1.0);
  EXPECT_EQ(r.metrics.at("recognition.wrong_labels"), 0);
  EXPECT_LT(r.metrics.at("centre_error_px.mean"), 1.0);
  // The camera was placed so that every card spans at least 78 px (docs/cards.md).
  EXPECT_GT(r.metrics.at("card_short_side_px.min"), 75.0);
  EXPECT_TRUE(fs::exists(out / "cards_detected.png"));
  fs::remove_all(out);
}

// `twinrig run --seed N` (RunOptions::seed, what sweeps use) and `--set seed=N` are the same run: every
// seeded part (layouts, colour noise, RANSAC) follows the run's seed.
TEST(CardRecognitionScenario, SeedOptionAndSeedKeyGiveTheSameRun) {
  const fs::path out = fs::temp_directory_path() / ("twinrig_cards_seed_" + std::to_string(::getpid()));
  scenarios::ScenarioOverrides o;
  o.settings = {"task.layouts=4", "duration=0.8"};
  const auto by_option = scenarios::run_scenario(scenarios::load_scenario(kScenario, o), {out / "a", false, false, 3});
  o.settings.push_back("seed=3");
  const auto by_key = scenarios::run_scenario(scenarios::load_scenario(kScenario, o), {out / "b", false, false, std::nullopt});
  ASSERT_TRUE(by_option.error.empty()) << by_option.error;
  ASSERT_TRUE(by_key.error.empty()) << by_key.error;
  EXPECT_EQ(by_option.seed, 3u);
  for (const auto& [name, value] : by_key.metrics) {
    if (name.rfind("time.", 0) == 0) continue;
    EXPECT_EQ(by_option.metrics.at(name), value) << name;
  }
  fs::remove_all(out);
}

TEST(CardRecognitionScenario, BadTaskKeysNameTheKey) {
  EXPECT_NE(error_of({"task.labels=[KH, XZ]"}).find("task.labels: 'XZ' is not a court-card label"), std::string::npos)
      << error_of({"task.labels=[KH, XZ]"});
  EXPECT_NE(error_of({"task.labels=[KH, QH]"}).find("task.cards_max: exceeds the number of labels"), std::string::npos);
  EXPECT_NE(error_of({"task.faces=nowhere"}).find("task.faces: folder"), std::string::npos);
  EXPECT_NE(error_of({"task.area=[0.1, 0.0, 0, 0.1]"}).find("task.area: expected x_min < x_max"), std::string::npos);
  EXPECT_NE(error_of({"task.layouts=100"}).find("task.layouts: needs layouts / camera.rate <= duration"), std::string::npos);
  EXPECT_NE(error_of({"task.recognition.max_ratio=2"}).find("task.recognition.max_ratio: value 2 out of range"), std::string::npos);
  EXPECT_NE(error_of({"task.colour=1"}).find("unknown key 'task.colour'"), std::string::npos);
}

// The real English-pattern design (../shared/real/cards_english_pattern/) printed on the twin's cards and
// used as the database, as on a rig with a real deck; skipped on a fresh clone without ../shared.
TEST(CardRecognitionScenario, TheRealEnglishPatternPrintedOnTheCards) {
  const fs::path faces = fs::path(TWINRIG_SOURCE_DIR) / ".." / "shared" / "real" / "cards_english_pattern";
  if (!fs::is_directory(faces)) GTEST_SKIP() << faces << " is absent: the twin's cards keep the generated faces";
  fs::path out;
  const scenarios::Report r = run_eight_layouts("english_", {"task.faces=" + faces.string(), "task.printed_faces=" + faces.string()}, out);
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(r.passed());
  EXPECT_EQ(r.metrics.at("recognition.wrong_labels"), 0);
  EXPECT_GE(r.metrics.at("recognition.cards"), 24);
  fs::remove_all(out);
}

// Every card gets an answer by rank, as `validate` reads a real photo; a database whose KH and QH faces
// are swapped reads the king as a queen and the queen as a king: wrong ranks, counted.
TEST(CardRecognitionScenario, AnswersByRankCountWrongRanks) {
  const fs::path faces = fs::temp_directory_path() / ("twinrig_swapped_faces_" + std::to_string(::getpid()));
  fs::remove_all(faces);
  fs::copy(fs::path(TWINRIG_SOURCE_DIR) / "models/textures/cards", faces);
  fs::rename(faces / "KH.png", faces / "tmp.png");
  fs::rename(faces / "QH.png", faces / "KH.png");
  fs::rename(faces / "tmp.png", faces / "QH.png");
  fs::path out;
  const scenarios::Report r =
      run_eight_layouts("swapped_", {"task.faces=" + faces.string(), "task.labels=[KH, QH, JS, KD]", "task.cards_min=3"}, out);
  ASSERT_TRUE(r.error.empty()) << r.error;
  double answered = 0;
  for (const char* rank : {"K", "Q", "J"})
    for (const char* a : {"K", "Q", "J", "none"}) answered += r.metrics.at(std::string("recognition.answer.") + rank + "_as_" + a);
  EXPECT_EQ(answered, r.metrics.at("recognition.cards"));
  EXPECT_GE(r.metrics.at("recognition.answer.K_as_Q"), 1);
  EXPECT_GE(r.metrics.at("recognition.answer.Q_as_K"), 1);
  EXPECT_GE(r.metrics.at("recognition.wrong_labels"), 2);
  EXPECT_FALSE(r.passed());
  fs::remove_all(out);
  fs::remove_all(faces);
}

TEST(CardRecognitionScenario, PrintedFacesMustBeAFolderOfTheModelsCards) {
  EXPECT_NE(error_of({"task.printed_faces=no_such_folder"}).find("printed_faces"), std::string::npos);
  const fs::path empty = fs::temp_directory_path() / ("twinrig_no_faces_" + std::to_string(::getpid()));
  fs::create_directories(empty);
  EXPECT_NE(error_of({"task.printed_faces=" + empty.string()}).find("has no KH.png for label KH"), std::string::npos);
  fs::remove_all(empty);
}

}  // namespace card_recognition_test
