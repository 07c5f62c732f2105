// The card pick-and-place program without the simulator: its calibration on analytically rendered
// marker frames, the card numbering, and its parameter checks, on stand-in devices.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "twinrig/apps/card_pick_and_place.hpp"
#include "twinrig/perception/camera_intrinsics.hpp"

using namespace twinrig;

namespace {

const std::filesystem::path kSource = TWINRIG_SOURCE_DIR;

// The Xtion looking down at the calibration poses from about 0.65 m (camera -> manipulator).
Eigen::Matrix4d camera_to_manipulator() {
  Eigen::Matrix4d h = Eigen::Matrix4d::Identity();
  h.topLeftCorner<3, 3>() =
      (Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(M_PI - 0.1, Eigen::Vector3d::UnitX())).toRotationMatrix();
  h.topRightCorner<3, 1>() = Eigen::Vector3d(0.08, 0.07, 0.35);
  return h;
}

// A frame of the red marker sphere (radius r, centre c in the camera frame) before a grey wall 1.5 m away.
perception::RgbdFrame marker_frame(const Eigen::Vector3d& c, double r, double t) {
  perception::RgbdFrame f;
  f.timestamp = t;
  f.intrinsics = perception::xtion_table1_intrinsics();
  f.depth_m = perception::DepthImage(640, 480);
  f.colour = perception::ColourImage(640, 480, 3, 110);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const Eigen::Vector3d d = f.intrinsics.back_project(u, v, 1.0).normalized();
      f.depth_m.at(u, v) = static_cast<float>(1.5);
      const double b = d.dot(c), disc = b * b - c.squaredNorm() + r * r;
      if (disc <= 0) continue;
      f.depth_m.at(u, v) = static_cast<float>((b - std::sqrt(disc)) * d.z());
      f.colour.at(u, v, 0) = 210, f.colour.at(u, v, 1) = 20, f.colour.at(u, v, 2) = 20;
    }
  return f;
}

apps::HandEyeCalibrationParams calibration_params() {
  apps::HandEyeCalibrationParams p;
  p.poses = {{0.01, -0.01, -0.33}, {0.16, -0.01, -0.305}, {0.06, 0.06, -0.305}, {0.01, 0.15, -0.305}, {0.09, 0.07, -0.28}, {0.12, 0.0, -0.33}};
  return p;
}

// The rig's program with the shipped model's manipulator and card faces, one pick.
apps::CardPickAndPlaceParams program_params() {
  apps::CardPickAndPlaceParams p;
  p.urdf = kSource / "models/parallel_manipulator.urdf";
  p.card_database = kSource / "models/textures/cards";
  p.piston_area_m2 = 2e-4;
  p.table_z_m = -0.35;
  p.calibration = calibration_params();
  p.places = {{-0.12, 0.15}};
  return p;
}

struct StillManipulator : control::ManipulatorIO {
  control::ManipulatorReading read() override { return {}; }
  void write(const control::ManipulatorCommand&) override {}
};
struct NoSuction : control::SuctionIO {
  control::SuctionReading read() override { return {}; }
  void write(bool) override {}
};
struct NoWebcam : perception::ColourCamera {
  std::optional<perception::ColourImage> capture() override { return std::nullopt; }
  perception::CameraIntrinsics intrinsics() const override { return {}; }
};
struct SilentOperator : control::CardOperatorIO {
  void lay_out_cards() override {}
  void ask_for_card(const std::vector<std::string>&) override {}
  void ask_again() override {}
  void end_request() override {}
};

}  // namespace

TEST(HandEyeCalibrationRun, FitsTheCameraPoseFromOneFrameAfterEachRest) {
  const apps::HandEyeCalibrationParams params = calibration_params();
  control::CartesianPath path(Eigen::Vector3d(-0.15, 0.2, -0.05), 0.0);
  apps::HandEyeCalibrationRun run(params, path);
  const Eigen::Matrix4d truth = camera_to_manipulator(), to_camera = truth.inverse();
  // Frames at 10 Hz; the end effector exactly on its path (the encoders' forward kinematics).
  int frames = 0;
  for (double t = 0.0; !run.done() && t < path.end_time() + 1.0; t += 0.1, ++frames) {
    const Eigen::Vector3d ee = path.at(t);
    const Eigen::Vector3d marker = ee + Eigen::Vector3d(params.marker_offset[0], params.marker_offset[1], params.marker_offset[2]);
    run.on_frame(marker_frame(to_camera.topLeftCorner<3, 3>() * marker + to_camera.topRightCorner<3, 1>(), params.marker_radius_m, t), ee);
  }
  ASSERT_TRUE(run.done());
  EXPECT_EQ(run.points(), params.poses.size());
  ASSERT_TRUE(run.fit() && run.rigid_fit());
  // The marker is found to ~1 mm in every frame, so the fit lands within a few mm of the true pose.
  EXPECT_LT((run.fit()->camera_to_manipulator.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm(), 0.01);
  EXPECT_LT(run.rigid_fit()->rms_residual_m, 0.002);
  EXPECT_LT(frames, static_cast<int>(path.end_time() / 0.1) + 2);  // done as soon as the last rest is over
}

TEST(HandEyeCalibrationRun, NoMarkerInViewGivesNoFit) {
  const apps::HandEyeCalibrationParams params = calibration_params();
  control::CartesianPath path(Eigen::Vector3d(-0.15, 0.2, -0.05), 0.0);
  apps::HandEyeCalibrationRun run(params, path);
  for (double t = 0.0; !run.done() && t < path.end_time() + 1.0; t += 0.1)
    run.on_frame(marker_frame(Eigen::Vector3d(0, 0, -1.0), 0.01, t), Eigen::Vector3d::Zero());  // behind the camera
  EXPECT_TRUE(run.done());
  EXPECT_EQ(run.points(), 0u);
  EXPECT_FALSE(run.fit());
}

TEST(HandEyeCalibrationRun, FewerThanFourPosesAreRefused) {
  apps::HandEyeCalibrationParams params = calibration_params();
  params.poses.resize(3);
  control::CartesianPath path(Eigen::Vector3d::Zero(), 0.0);
  EXPECT_THROW(apps::HandEyeCalibrationRun(params, path), std::invalid_argument);
}

TEST(CardPickAndPlace, CardsAreNumberedLeftToRightInTheImage) {
  std::vector<perception::CardDetection> cards(3);
  cards[0].label = "KD", cards[0].centre_px = {400, 100};
  cards[1].label = "JS", cards[1].centre_px = {120, 300};
  cards[2].label = "QH", cards[2].centre_px = {260, 50};
  const auto numbered = apps::number_cards(cards);
  ASSERT_EQ(numbered.size(), 3u);
  EXPECT_EQ(numbered[0].label, "JS");
  EXPECT_EQ(numbered[1].label, "QH");
  EXPECT_EQ(numbered[2].label, "KD");
}

TEST(CardPickAndPlace, PointsOutsideTheWorkspaceNameTheirParameter) {
  const apps::CardPickAndPlaceParams p = program_params();
  StillManipulator m;
  NoSuction s;
  NoWebcam w;
  SilentOperator o;
  auto error = [&](const apps::CardPickAndPlaceParams& q) -> std::string {
    try {
      apps::CardPickAndPlace program(q, m, s, w, o);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error(p), "");
  auto far = p;
  far.places.push_back({2.0, 0.0});
  EXPECT_EQ(error(far).rfind("picks[1].place: point (2.000000", 0), 0u) << error(far);
  far = p;
  far.park = {0.0, 0.0, 1.0};
  EXPECT_EQ(error(far).rfind("park: ", 0), 0u) << error(far);
  far = p;
  far.calibration.poses[2] = {0.0, 0.0, -3.0};
  EXPECT_EQ(error(far).rfind("calibration.poses[2]: ", 0), 0u) << error(far);
}

TEST(CardPickAndPlace, WithoutXtionFramesItStaysInCalibrationAndAsksNobody) {
  const apps::CardPickAndPlaceParams p = program_params();
  StillManipulator m;
  NoSuction s;
  NoWebcam w;
  SilentOperator o;
  apps::CardPickAndPlace program(p, m, s, w, o);
  for (int i = 0; i < 100; ++i) program.control_step();
  EXPECT_EQ(program.phase(), apps::CardPickAndPlace::Phase::kCalibrating);
  EXPECT_TRUE(program.picks().empty());
  EXPECT_FALSE(program.surveyed());
}
