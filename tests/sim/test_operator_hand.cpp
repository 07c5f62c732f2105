// The operator's hand (models/operator_hand.xml, sim::OperatorHand): it loads inside the gesture stage
// and inside another scene through <include>, touches nothing, keeps its finger pose while physics steps,
// and the webcam's render of k extended fingers is counted as k by the perception code.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "twinrig/perception/gesture.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/sim/operator_hand.hpp"
#include "twinrig/sim/rgbd_renderer.hpp"

using namespace twinrig;

namespace {

const std::filesystem::path kModels = std::filesystem::path(TWINRIG_SOURCE_DIR) / "models";

perception::CameraIntrinsics webcam() {
  perception::CameraIntrinsics k;
  k.width = 640, k.height = 480;
  k.fx = k.fy = 554.0;
  k.cx = 319.5, k.cy = 239.5;
  return k;
}

}  // namespace

TEST(OperatorHand, ExtendedFingersAreTheNaturalOnes) {
  EXPECT_EQ(sim::extended_fingers(0), (std::array<bool, 5>{false, false, false, false, false}));
  EXPECT_EQ(sim::extended_fingers(1), (std::array<bool, 5>{false, true, false, false, false}));
  EXPECT_EQ(sim::extended_fingers(2), (std::array<bool, 5>{false, true, true, false, false}));
  EXPECT_EQ(sim::extended_fingers(4), (std::array<bool, 5>{false, true, true, true, true}));
  EXPECT_EQ(sim::extended_fingers(5), (std::array<bool, 5>{true, true, true, true, true}));
  EXPECT_THROW(sim::extended_fingers(6), std::invalid_argument);
  EXPECT_THROW(sim::extended_fingers(-1), std::invalid_argument);
}

TEST(OperatorHand, PoseHoldsWhilePhysicsStepsAndRenderCountsK) {
  sim::MujocoWorld world(kModels / "gesture_stage.xml");
  sim::OperatorHand hand(world);
  sim::RgbdRenderer renderer(world, "webcam", webcam());
  const char* dump = std::getenv("TWINRIG_GESTURE_DUMP");
  const std::array<std::array<double, 3>, 3> tones{{{0.86, 0.68, 0.56}, {0.58, 0.38, 0.26}, {0.25, 0.15, 0.11}}};
  for (int k = 0; k <= 5; ++k) {
    const auto pose = sim::hand_facing_camera(world, "webcam", 0.45 + 0.05 * k, 0.02, -0.01, 0.15 * (k - 2), 0.1, -0.1);
    hand.show(k, pose, tones[k % 3]);
    EXPECT_LT(hand.max_joint_error(), 1e-12);
    for (int s = 0; s < 250; ++s) world.step();  // half a second of physics
    EXPECT_LT(hand.max_joint_error(), 1e-3) << "k " << k;
    const Eigen::Vector3d moved = Eigen::Vector3d(world.data()->xpos + 3 * world.id(mjOBJ_BODY, "operator_hand")) - pose.position;
    EXPECT_LT(moved.norm(), 1e-9);
    sim::IdealFrame f;
    renderer.render(f);
    const perception::GestureResult r = perception::count_fingers(f.colour);
    EXPECT_TRUE(r.hand_found);
    EXPECT_EQ(r.fingers, k);
    if (dump) perception::write_colour_png(std::filesystem::path(dump) / ("hand_" + std::to_string(k) + ".png"), f.colour);
  }
  EXPECT_EQ(world.data()->ncon, 0) << "the hand touches nothing";
  hand.hide();
  sim::IdealFrame f;
  renderer.render(f);
  EXPECT_FALSE(perception::count_fingers(f.colour).hand_found);
}

TEST(OperatorHand, IncludedInAnotherSceneTouchesNothing) {
  // A scene in degrees with a falling box right through the hand: no contact, pose kept.
  const auto dir = std::filesystem::temp_directory_path() / ("twinrig_operator_hand_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(kModels / "operator_hand.xml", dir / "operator_hand.xml",
                             std::filesystem::copy_options::overwrite_existing);
  std::ofstream(dir / "scene.xml")
      << "<mujoco><compiler angle='degree'/><include file='operator_hand.xml'/><worldbody>"
         "<geom name='floor' type='plane' size='2 2 0.1'/><camera name='cam' pos='0 -1 0.5' xyaxes='1 0 0 0 0 1'/>"
         "<body name='box' pos='0 -0.5 0.9'><freejoint/><geom type='box' size='0.05 0.05 0.05'/></body>"
         "</worldbody></mujoco>";
  sim::MujocoWorld world(dir / "scene.xml", 0.001);
  sim::OperatorHand hand(world);
  const auto pose = sim::hand_facing_camera(world, "cam", 0.5, 0, 0.1, 0.3);
  EXPECT_NEAR(pose.position.y(), -0.5, 1e-9);
  hand.show(3, pose, {0.7, 0.5, 0.4});
  for (int s = 0; s < 1000; ++s) world.step();
  EXPECT_LT(hand.max_joint_error(), 1e-3);
  const mjModel* m = world.model();
  for (int c = 0; c < world.data()->ncon; ++c)
    for (int g : {world.data()->contact[c].geom1, world.data()->contact[c].geom2})
      EXPECT_EQ(std::string(mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[g])).rfind("operator_", 0), std::string::npos);
  EXPECT_LT(world.data()->xpos[3 * world.id(mjOBJ_BODY, "box") + 2], 0.06) << "the box fell through the hand to the floor";
  std::filesystem::remove_all(dir);
}

TEST(OperatorHand, BoothInARigSceneCountsAgainstItsBackdropNotTheTable) {
  // A rig-like scene (a wooden, skin-coloured table top and an orange platform in the middle) with the
  // hand and the booth included; the booth moved aside and turned, the hand before its webcam.
  const auto dir = std::filesystem::temp_directory_path() / ("twinrig_booth_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (const char* f : {"operator_hand.xml", "gesture_booth.xml"})
    std::filesystem::copy_file(kModels / f, dir / f, std::filesystem::copy_options::overwrite_existing);
  std::ofstream(dir / "scene.xml")
      << "<mujoco><compiler angle='degree'/><include file='operator_hand.xml'/><include file='gesture_booth.xml'/>"
         "<visual><global offwidth='640' offheight='480'/></visual><worldbody><light pos='0 0 3'/>"
         "<geom name='floor' type='plane' size='6 6 0.1' rgba='0.3 0.3 0.3 1'/>"
         "<geom name='table' type='box' pos='0 0 0.7' size='0.6 0.4 0.02' rgba='0.55 0.45 0.35 1'/>"
         "<geom name='platform' type='cylinder' pos='0 0 0.8' size='0.1 0.01' rgba='0.85 0.55 0.15 1'/>"
         "</worldbody></mujoco>";
  sim::MujocoWorld world(dir / "scene.xml", 0.001);
  sim::place_gesture_booth(world, Eigen::Vector3d(1.5, -2.5, 0.0), 0.6);
  const double* cam = world.data()->cam_xpos + 3 * world.id(mjOBJ_CAMERA, "webcam");
  EXPECT_NEAR(cam[0], 1.5, 1e-9);
  EXPECT_NEAR(cam[2], 1.2, 1e-9);
  sim::OperatorHand hand(world);
  sim::RgbdRenderer renderer(world, "webcam", webcam());
  for (int k = 0; k <= 5; ++k) {
    hand.show(k, sim::hand_facing_camera(world, "webcam", 0.5, 0.0, -0.04, 0.2), {0.65, 0.45, 0.32});
    for (int s = 0; s < 20; ++s) world.step();
    sim::IdealFrame f;
    renderer.render(f);
    EXPECT_EQ(perception::count_fingers(f.colour).fingers, k);
  }
  // The table's own colour passes the skin test (why the booth has a backdrop of its own).
  perception::ColourImage wood(2, 2, 3);
  for (std::size_t i = 0; i < wood.data.size(); i += 3) wood.data[i] = 140, wood.data[i + 1] = 115, wood.data[i + 2] = 89;
  EXPECT_EQ(perception::skin_mask(wood).at(0, 0), 255);
  std::filesystem::remove_all(dir);
}

TEST(OperatorHand, MissingHandIsAModelError) {
  const auto dir = std::filesystem::temp_directory_path();
  const auto file = dir / ("twinrig_no_hand_" + std::to_string(::getpid()) + ".xml");
  std::ofstream(file) << "<mujoco><worldbody><geom type='sphere' size='0.1'/></worldbody></mujoco>";
  sim::MujocoWorld world(file);
  EXPECT_THROW(sim::OperatorHand{world}, sim::ModelError);
  std::filesystem::remove(file);
}
