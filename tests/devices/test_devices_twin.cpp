// Issue 14, item 3: a twin squeeze run recorded in libfreenect's fakenect layout, played back through
// libfreenect's own fakenect library into the Kinect backend: the same frames as the run's TUM footage
// (byte-identical colour and raw depth) and, through the unchanged material program, the live run's class.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "twinrig/apps/material_characterisation.hpp"
#include "twinrig/devices/device_error.hpp"
#include "twinrig/devices/kinect_source.hpp"
#include "twinrig/perception/tum_dataset.hpp"
#include "twinrig/scenarios/runner.hpp"
#include "twinrig/scenarios/scenario.hpp"

namespace fs = std::filesystem;
using namespace twinrig;

TEST(FakenectTwin, RecordedSqueezePlaysBackThroughFakenectWithTheLiveClass) {
  if (!devices::have_libfreenect()) GTEST_SKIP() << "built without libfreenect";
  if (!fs::exists(devices::KinectConfig{}.fakenect_library)) GTEST_SKIP() << "no fakenect library (libfreenect0.5)";
  const fs::path scenario = fs::path(TWINRIG_SOURCE_DIR) / "scenarios/squeeze_plastic.yaml";
  scenarios::ScenarioOverrides o;
  o.settings = {"duration=4", "task.controller.cycles=1", "camera.depth_format=raw11"};
  const auto sc = scenarios::load_scenario(scenario, o);
  const fs::path out = fs::temp_directory_path() / ("twinrig_fakenect_twin_" + std::to_string(::getpid()));
  fs::remove_all(out);
  scenarios::RunOptions opt{out, true, false, std::nullopt, scenarios::FootageFormat::kBoth};
  opt.labels = scenarios::RecordLabels::parse("tum");  // the footage is all it replays
  const auto live = scenarios::run_scenario(sc, opt);
  ASSERT_TRUE(live.error.empty()) << live.error;
  ASSERT_EQ(live.metrics.at("material.trials_classified"), 1.0);
  ASSERT_TRUE(fs::exists(out / "fakenect" / "INDEX.txt"));

  // Every frame of the run, once through the TUM replay and once through libfreenect's fakenect.
  std::vector<perception::RgbdFrame> tum, kinect;
  {
    perception::TumReplaySource replay(out);
    while (auto f = replay.next()) tum.push_back(std::move(*f));
    devices::KinectConfig k;
    k.fakenect_dump = out / "fakenect";
    devices::KinectSource source(k);
    while (auto f = source.next()) kinect.push_back(std::move(*f));
  }
  ASSERT_EQ(kinect.size(), tum.size());
  ASSERT_EQ(static_cast<double>(kinect.size()), live.metrics.at("frames.captured") - live.metrics.at("frames.dropped"));
  for (std::size_t i = 0; i < tum.size(); ++i) {
    SCOPED_TRACE("frame " + std::to_string(i));
    ASSERT_EQ(kinect[i].depth_format, perception::DepthFormat::kRaw11);
    EXPECT_TRUE(kinect[i].colour == tum[i].colour);
    EXPECT_TRUE(kinect[i].depth_raw == tum[i].depth_raw);
    EXPECT_NEAR(kinect[i].timestamp, tum[i].timestamp, 1e-6);
    EXPECT_EQ(kinect[i].index, tum[i].index);
  }

  // The material program on the fakenect playback, with the live run's click and capture times.
  const Eigen::Vector2d click(live.metrics.at("perception.fixation_u"), live.metrics.at("perception.fixation_v"));
  const std::vector<std::array<double, 3>> times = {
      {live.metrics.at("trial_1.initial_t"), live.metrics.at("trial_1.deformed_t"), live.metrics.at("trial_1.released_t")}};
  devices::KinectConfig k;
  k.fakenect_dump = out / "fakenect";
  devices::KinectSource source(k);
  const auto played = apps::characterise_footage(source, sc.squeeze.characterise, click, times);
  ASSERT_TRUE(played.voted.has_value());
  EXPECT_EQ(static_cast<double>(*played.voted), live.metrics.at("material.class"))
      << "live " << live.labels.at("material.class") << ", fakenect " << perception::to_string(*played.voted);

  // The same through the command line: twinrig characterise --fakenect.
  char trial[128];
  std::snprintf(trial, sizeof trial, "%.6f,%.6f,%.6f", times[0][0], times[0][1], times[0][2]);
  const fs::path printed = out / "characterise.txt";
  const std::string cmd = std::string(TWINRIG_BINARY) + " characterise --fakenect " + (out / "fakenect").string() + " --click " +
                          std::to_string(click.x()) + "," + std::to_string(click.y()) + " --trial " + trial + " --scenario " +
                          scenario.string() + " >" + printed.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(printed);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find((out / "fakenect").string() + ": " + std::string(perception::to_string(*played.voted))), std::string::npos) << text;
  fs::remove_all(out);
}
