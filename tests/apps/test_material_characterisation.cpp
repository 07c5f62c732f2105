// The material characterisation program on a hand interface: the squeeze cycles it drives, with and
// without the camera (the trials' classification on rendered frames: Squeeze.* in the scenario tests).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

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
