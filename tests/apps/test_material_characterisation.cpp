// The material characterisation program on a hand interface: the squeeze cycles it drives, with and
// without the camera (the trials' classification on rendered frames: Squeeze.* in the scenario tests);
// and on footage: the trials' classes or why not, and what it writes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "twinrig/apps/material_characterisation.hpp"

using namespace twinrig;

namespace {

// A hand closing on a spring: every finger's motor integrates its velocity command at 1 kHz, and beyond
// `contact` counts the finger presses the object with a torque growing by `stiffness` per count.
class SpringHand : public control::HandIO {
 public:
  control::HandReading read() override {
    control::HandReading r;
    r.time = t_;
    for (int f = 0; f < 3; ++f) {
      r.encoder[f] = static_cast<std::int64_t>(position_[f]);
      r.finger_torque_nm[f] = std::max(0.0, position_[f] - kContact) * kStiffness;
    }
    return r;
  }
  void write(const control::HandCommand& c) override {
    for (int f = 0; f < 3; ++f) position_[f] = std::clamp(position_[f] + c.velocity_counts_per_s[f] * kDt, 0.0, 60000.0);
    t_ += kDt;
    max_torque_ = std::max(max_torque_, (position_[0] - kContact) * kStiffness);
  }
  double time() const { return t_; }
  double max_torque() const { return max_torque_; }

 private:
  static constexpr double kDt = 0.001, kContact = 20000.0, kStiffness = 1e-4;  // N m per count
  double t_ = 0, max_torque_ = 0;
  double position_[3] = {0, 0, 0};
};

// Footage of a still scene: a red box top 5 cm above a grey table seen from 1 m, 11 frames 0.1 s apart.
class StillBox : public perception::RgbdSource {
 public:
  std::optional<perception::RgbdFrame> next() override {
    if (n_ > 10) return std::nullopt;
    perception::RgbdFrame f;
    f.index = n_;
    f.timestamp = 0.1 * n_++;
    f.intrinsics = intrinsics();
    f.colour = perception::ColourImage(640, 480, 3);
    f.depth_m = perception::DepthImage(640, 480, 1, 1.0f);
    for (int v = 0; v < 480; ++v)
      for (int u = 0; u < 640; ++u) {
        const bool box = u >= 260 && u < 380 && v >= 200 && v < 280;
        f.colour.at(u, v, 0) = box ? 200 : 128, f.colour.at(u, v, 1) = box ? 40 : 128, f.colour.at(u, v, 2) = box ? 30 : 120;
        if (box) f.depth_m.at(u, v) = 0.95f;
      }
    return f;
  }
  perception::CameraIntrinsics intrinsics() const override { return perception::kinect_v1_intrinsics(); }

 private:
  int n_ = 0;
};

// Steps the program until it is done (or 60 s of hand time).
void run(apps::MaterialCharacterisation& program, SpringHand& hand) {
  while (!program.done() && hand.time() < 60.0) program.control_step();
}

}  // namespace

TEST(MaterialCharacterisation, DrivesEverySqueezeCycleOnTheHand) {
  apps::MaterialCharacterisationParams params;
  control::SqueezeParams squeeze;
  squeeze.cycles = 2;
  SpringHand hand;
  apps::MaterialCharacterisation program(params, squeeze, hand, false, {}, 30.0);
  run(program, hand);
  EXPECT_TRUE(program.done());
  EXPECT_EQ(program.controller().cycle(), 2);
  EXPECT_EQ(program.trials(), nullptr) << "no camera, no trials";
  EXPECT_GE(hand.max_torque(), squeeze.squeeze_torque_nm - 0.05) << "the squeeze reached its torque";
  EXPECT_EQ(program.adapted_after(), 0);
}

TEST(MaterialCharacterisation, WithoutFramesNoTrialIsClassifiedAndTheGraspStays) {
  apps::MaterialCharacterisationParams params;
  params.adapt_torque_nm[perception::Material::kPlastic] = 0.25;
  control::SqueezeParams squeeze;
  SpringHand hand;
  apps::MaterialCharacterisation program(params, squeeze, hand, true, {}, 30.0);
  run(program, hand);
  ASSERT_NE(program.trials(), nullptr);
  EXPECT_EQ(program.trials()->trials(), 3);
  EXPECT_FALSE(program.trials()->voted());
  std::map<std::string, double> metrics, timing;
  std::map<std::string, std::string> labels, outputs;
  program.finish(metrics, labels, timing, std::filesystem::temp_directory_path(), outputs);
  EXPECT_EQ(metrics.at("material.trials_classified"), 0);
  EXPECT_EQ(metrics.at("grasp.adapted_after_trial"), 0);
  EXPECT_EQ(metrics.at("grasp.squeeze_torque_final"), 0.45);
}

TEST(CharacteriseFootage, ClassifiesOrSaysWhyNotAndShowsItsWork) {
  const std::filesystem::path out = std::filesystem::temp_directory_path() / ("twinrig_characterise_" + std::to_string(::getpid()));
  std::filesystem::remove_all(out);
  apps::MaterialCharacterisationParams params;
  StillBox footage;
  // Times between frames take the next frame; a time past the last frame or before the first is outside.
  const auto r = apps::characterise_footage(footage, params, {320, 240}, {{0.0, 0.32, 0.61}, {0.5, 0.7, 2.0}, {-1.0, 0.2, 0.3}},
                                            {out, "still box"});
  EXPECT_EQ(r.frames, 11);
  ASSERT_EQ(r.trials.size(), 3u);
  ASSERT_TRUE(r.trials[0]);
  EXPECT_EQ(*r.trials[0], perception::Material::kRigid) << "a still box does not deform";
  EXPECT_TRUE(r.reasons[0].empty());
  EXPECT_FALSE(r.trials[1]);
  EXPECT_NE(r.reasons[1].find("bw2 time 2.000 s is outside the footage (its frames span 0.000 - 1.000 s)"), std::string::npos) << r.reasons[1];
  EXPECT_NE(r.reasons[2].find("bw0 time -1.000 s is outside the footage"), std::string::npos) << r.reasons[2];
  ASSERT_TRUE(r.voted);
  EXPECT_EQ(*r.voted, perception::Material::kRigid);
  for (const char* f : {"report.json", "contours.avi", "trial_1_contours.png", "trial_1_dtw.png"})
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  std::ifstream in(out / "report.json");
  const std::string report((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(report.find("\"source\": \"still box\""), std::string::npos) << report;
  EXPECT_NE(report.find("\"class\": \"rigid\""), std::string::npos);
  EXPECT_NE(report.find("\"voted\": \"rigid\""), std::string::npos);
  EXPECT_NE(report.find("outside the footage"), std::string::npos);

  // A click beside the object selects nothing: every trial says so.
  StillBox again;
  const auto none = apps::characterise_footage(again, params, {900, 240}, {{0.0, 0.3, 0.6}});
  EXPECT_FALSE(none.voted);
  EXPECT_NE(none.reasons[0].find("no object selected at the click"), std::string::npos) << none.reasons[0];
  std::filesystem::remove_all(out);
}

// Live: the hand's control at its rate on this thread while a camera thread hands the frames over; the
// camera's end does not stop the squeezes, and the trial is taken at the hand's phases.
TEST(MaterialCharacterisation, RunsLiveBesideACameraThread) {
  apps::MaterialCharacterisationParams params;
  control::SqueezeParams squeeze;
  squeeze.cycles = 1;
  squeeze.touch_s = squeeze.hold_s = squeeze.rest_s = 0.05;
  SpringHand hand;
  apps::MaterialCharacterisation program(params, squeeze, hand, true, {}, 30.0);
  StillBox camera;
  apps::LiveRunParams live;
  live.max_duration_s = 20.0;
  const apps::LiveRunResult r = apps::run_live(program, camera, {320, 240}, live);
  EXPECT_TRUE(r.done);
  EXPECT_EQ(r.frames, 11);
  EXPECT_NE(r.camera_error.find("no further frame"), std::string::npos) << r.camera_error;
  EXPECT_GT(r.duration_s, 0.2) << "the control ran at its rate, not as fast as it could";
  ASSERT_TRUE(program.trials()->trial_class(0));
  EXPECT_EQ(*program.trials()->trial_class(0), perception::Material::kRigid);
  live.control_rate_hz = 0;
  EXPECT_THROW(apps::run_live(program, camera, {320, 240}, live), std::invalid_argument);
}
