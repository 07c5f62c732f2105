// The model edits the scenarios make through sim/: the gesture booth's backdrop, lights and distractors
// (sim::GestureBooth) and the squeeze object's placement, locking and colour (sim::SlicedObject).
#include <gtest/gtest.h>

#include <filesystem>

#include "twinrig/sim/gesture_booth.hpp"
#include "twinrig/sim/operator_hand.hpp"
#include "twinrig/sim/rgbd_renderer.hpp"
#include "test_models.hpp"
#include "twinrig/sim/sliced_object.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace scene_edits_test {

using namespace twinrig;

namespace {

const std::filesystem::path kModels = std::filesystem::path(TWINRIG_SOURCE_DIR) / "models";

perception::CameraIntrinsics webcam() { return test::gesture_webcam(); }

// Mean of each channel over the image's border rows (the backdrop there).
std::array<double, 3> border_mean(const perception::ColourImage& img) {
  std::array<double, 3> sum{};
  int n = 0;
  for (int v : {2, img.height - 3})
    for (int u = 0; u < img.width; ++u, ++n)
      for (int c = 0; c < 3; ++c) sum[static_cast<std::size_t>(c)] += img.at(u, v, c);
  for (double& s : sum) s /= n;
  return sum;
}

}  // namespace

TEST(GestureBooth, BackdropAndLightChangeTheRender) {
  sim::MujocoWorld world(kModels / "gesture_stage.xml");
  sim::GestureBooth booth(world, "webcam", webcam());
  sim::RgbdRenderer renderer(world, "webcam", webcam());
  sim::IdealFrame frame;
  booth.set_backdrop({0.8, 0.1, 0.1}, sim::BackdropTexture::kPlain);
  renderer.render(frame);
  const auto red = border_mean(frame.colour);
  EXPECT_GT(red[0], red[1] + 40) << "a red backdrop renders red";
  booth.set_light(0.5);
  renderer.render(frame);
  const auto dim = border_mean(frame.colour);
  EXPECT_LT(dim[0], red[0] - 10) << "half the light renders darker";
  booth.set_light(1.0);
  renderer.render(frame);
  EXPECT_NEAR(border_mean(frame.colour)[0], red[0], 1.0) << "the factor is of the model's own light, not cumulative";
  EXPECT_TRUE(booth.has_wall_texture());
  EXPECT_GE(booth.distractors(), 6);
}

TEST(GestureBooth, DistractorsStayClearOfTheHandAndTheSeedFixesThem) {
  sim::MujocoWorld world(kModels / "gesture_stage.xml");
  sim::OperatorHand hand(world);
  hand.show(5, sim::hand_facing_camera(world, "webcam", 0.45, 0.0, -0.03, 0.1), {0.8, 0.6, 0.5});
  sim::GestureBooth booth(world, "webcam", webcam());
  sim::RgbdRenderer renderer(world, "webcam", webcam());
  const std::vector<std::array<double, 3>> tones{{0.9, 0.7, 0.6}};
  std::vector<double> first;
  for (int run = 0; run < 2; ++run) {
    perception::SplitMix64 rng(42);
    booth.place_distractors(booth.distractors(), 0.02, 0.04, tones, 8.0, rng);
    std::vector<double> pos(world.model()->geom_pos, world.model()->geom_pos + 3 * world.model()->ngeom);
    if (run == 0) first = pos;
    else EXPECT_EQ(pos, first) << "the same draws place the discs at the same places";
  }
  // Every disc is in view, not hidden by the hand (placed clear of it in the image).
  sim::IdealFrame frame;
  renderer.render(frame, true);
  int seen = 0;
  for (int i = 0; i < booth.distractors(); ++i) {
    const int g = world.id(mjOBJ_GEOM, "gesture_distractor_" + std::to_string(i));
    bool visible = false;
    for (const int id : frame.geom_id.data) visible |= id == g;
    seen += visible;
  }
  EXPECT_EQ(seen, booth.distractors());
}

TEST(SlicedObject, DisplaceMovesAndTurnsWithoutChangingTheLength) {
  sim::MujocoWorld world(kModels / "squeeze_rig.xml");
  sim::SlicedObject object(world);
  ASSERT_GE(object.slices().size(), 2u);
  EXPECT_EQ(object.joints().size(), object.slices().size() - 1);
  world.forward();
  const double length = object.length();
  const Eigen::Vector3d centre = object.top_centre();
  object.displace(0.004, -0.001, 0.02);
  world.forward();
  EXPECT_NEAR(object.length(), length, 1e-9);
  EXPECT_NEAR(object.top_centre().x() - centre.x(), 0.004, 1e-6);
  EXPECT_NEAR(object.top_centre().y() - centre.y(), -0.001, 1e-6);
  object.lock();
  for (const auto& j : object.joints()) EXPECT_TRUE(world.model()->jnt_limited[world.id(mjOBJ_JOINT, j)]);
}

}  // namespace scene_edits_test
