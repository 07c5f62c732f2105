// The parallel-manipulator paper's tracking test passes in CI, and its figures are written.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "twinrig/control/rig_log.hpp"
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

// With --record the test move writes the rig's log (what the controller read and wrote, each control
// sample) and the twin's truth beside it; the log's encoder counts are the truth's travel at 1 um a count,
// its valve commands those the truth's spools follow, and the same run without --record writes neither.
TEST(ManipulatorTracking, ARecordedRunLogsTheRigAndTheTwinsTruth) {
  const fs::path out = fs::temp_directory_path() / ("twinrig_manip_log_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const auto sc = scenarios::load_scenario(fs::path(TWINRIG_SOURCE_DIR) / "scenarios/manipulator_tracking.yaml");
  const scenarios::Report r = scenarios::run_scenario(sc, {out, true});
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.outputs.at("manipulator_log"), "manipulator_log.csv");
  const auto log = control::read_rig_log(out / "manipulator_log.csv", control::manipulator_log_columns());
  const auto truth = control::read_rig_log(out / "manipulator_truth.csv", {"time_s", "spool_a_v", "travel_a_m", "p1_a_pa"});
  ASSERT_EQ(log.rows(), 3500u);
  ASSERT_EQ(truth.rows(), log.rows());
  double worst_counts = 0, worst_p1 = 0, spool_lag = 0;
  for (std::size_t i = 0; i < log.rows(); ++i) {
    ASSERT_NEAR(log.column("time_s")[i], 1e-3 * static_cast<double>(i), 1e-9);
    for (const char* axis : {"a", "b", "c"}) {
      const std::string a = axis;
      worst_counts = std::max(worst_counts, std::abs(log.column("encoder_" + a + "_counts")[i] - 1e6 * truth.column("travel_" + a + "_m")[i]));
      worst_p1 = std::max(worst_p1, std::abs(log.column("p1_" + a + "_pa")[i] - truth.column("p1_" + a + "_pa")[i]));
      if (i > 0) spool_lag = std::max(spool_lag, std::abs(truth.column("spool_" + a + "_v")[i] - log.column("valve_" + a + "_v")[i - 1]));
    }
  }
  EXPECT_LE(worst_counts, 1.0);   // floor of the travel in counts
  EXPECT_LT(worst_p1, 10e3);      // the pressure sensors' noise
  EXPECT_GT(worst_p1, 0.0);
  EXPECT_LT(spool_lag, 10.0);     // within the command's range: the spool follows the command with its lag
  EXPECT_GT(spool_lag, 1e-3);
  const fs::path plain = out / "plain";
  scenarios::run_scenario(sc, {plain, false});
  EXPECT_FALSE(fs::exists(plain / "manipulator_log.csv"));
  fs::remove_all(out);
}
