// The parallel-manipulator paper's tracking test passes in CI, and its figures are written.
#include <gtest/gtest.h>

#include <filesystem>

#include "twinrig/scenarios/runner.hpp"

using namespace twinrig;
namespace fs = std::filesystem;

TEST(ManipulatorTracking, PaperTestMovePassesAndWritesPlots) {
  const fs::path out = fs::temp_directory_path() / ("twinrig_manip_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const auto sc = scenarios::load_scenario(fs::path(TWINRIG_SOURCE_DIR) / "scenarios/manipulator_tracking.yaml");
  const scenarios::Report r = scenarios::run_scenario(sc, {out, false, false, std::nullopt});
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(r.passed());
  EXPECT_LT(r.metrics.at("end_effector.rms_error_mm"), 1.0);
  EXPECT_LT(r.metrics.at("end_effector.max_error_mm"), 3.0);
  EXPECT_LT(r.metrics.at("end_effector.final_error_mm"), 0.5);
  EXPECT_EQ(r.metrics.at("controller.steps"), 3500);
  // The encoder-based estimate and the simulator's truth agree to the encoder and leg compliance.
  EXPECT_NEAR(r.metrics.at("end_effector_true.rms_error_mm"), r.metrics.at("end_effector.rms_error_mm"), 0.1);
  EXPECT_TRUE(fs::exists(out / "tracking_axes.png"));
  EXPECT_TRUE(fs::exists(out / "tracking_end_effector.png"));
  fs::remove_all(out);
}

TEST(ManipulatorTracking, SameSeedSameMetrics) {
  const auto sc = scenarios::load_scenario(fs::path(TWINRIG_SOURCE_DIR) / "scenarios/manipulator_tracking.yaml");
  const fs::path a = fs::temp_directory_path() / ("twinrig_manip_a_" + std::to_string(::getpid()));
  const fs::path b = fs::temp_directory_path() / ("twinrig_manip_b_" + std::to_string(::getpid()));
  const auto ra = scenarios::run_scenario(sc, {a, false, false, std::nullopt});
  const auto rb = scenarios::run_scenario(sc, {b, false, false, std::nullopt});
  EXPECT_EQ(ra.metrics, rb.metrics);
  const auto rc = scenarios::run_scenario(sc, {b, false, false, 7});
  EXPECT_NE(ra.metrics, rc.metrics) << "another seed, other sensor noise";
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(ManipulatorTracking, UnreachableStartIsBadInputAndStartsNoRun) {
  auto sc = scenarios::load_scenario(fs::path(TWINRIG_SOURCE_DIR) / "scenarios/manipulator_tracking.yaml");
  sc.manipulator_tracking.start = {0.0, 0.0, -1.5};
  const fs::path out = fs::temp_directory_path() / ("twinrig_manip_bad_" + std::to_string(::getpid()));
  try {
    scenarios::run_scenario(sc, {out, false, false, std::nullopt});
    ADD_FAILURE() << "no error";
  } catch (const scenarios::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("outside the manipulator's workspace"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out));
}
