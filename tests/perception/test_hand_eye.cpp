#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "twinrig/perception/hand_eye.hpp"
#include "twinrig/perception/raw_depth.hpp"

using namespace twinrig::perception;

namespace {

// A camera pose like the paper's eq. 18: looking down and forward at the workspace.
Eigen::Matrix4d true_camera_to_manipulator() {
  Eigen::Matrix4d h = Eigen::Matrix4d::Identity();
  h.topLeftCorner<3, 3>() =
      (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(2.2, Eigen::Vector3d::UnitX())).toRotationMatrix();
  h.topRightCorner<3, 1>() = Eigen::Vector3d(-0.03, 0.20, 0.56);
  return h;
}

// Ten end-effector positions spread over a 0.3 m box (the paper uses ten poses).
std::vector<Eigen::Vector3d> calibration_points() {
  std::vector<Eigen::Vector3d> p;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  for (int i = 0; i < 10; ++i) p.emplace_back(u(rng), u(rng), -0.25 + u(rng));
  return p;
}

Eigen::Vector3d apply(const Eigen::Matrix4d& h, const Eigen::Vector3d& p) {
  return h.topLeftCorner<3, 3>() * p + h.topRightCorner<3, 1>();
}

}  // namespace

TEST(HandEye, ExactPairsRecoverTheMatrixWithBothMethods) {
  const Eigen::Matrix4d truth = true_camera_to_manipulator();
  const Eigen::Matrix4d inverse = truth.inverse();
  std::vector<Eigen::Vector3d> ee = calibration_points(), cam;
  for (const auto& p : ee) cam.push_back(apply(inverse, p));
  for (HandEyeMethod m : {HandEyeMethod::kLeastSquares, HandEyeMethod::kRigid}) {
    const HandEyeFit fit = fit_hand_eye(cam, ee, m);
    EXPECT_LT((fit.camera_to_manipulator - truth).norm(), 1e-9);
    EXPECT_LT(fit.rms_residual_m, 1e-10);
    EXPECT_EQ(fit.pairs, 10);
  }
}

TEST(HandEye, NoisyCameraPointsGiveResidualsAtTheNoiseLevel) {
  const Eigen::Matrix4d truth = true_camera_to_manipulator();
  const Eigen::Matrix4d inverse = truth.inverse();
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.001);  // 1 mm per axis
  std::vector<Eigen::Vector3d> ee = calibration_points(), cam;
  for (const auto& p : ee) cam.push_back(apply(inverse, p) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  const HandEyeFit lsq = fit_hand_eye(cam, ee, HandEyeMethod::kLeastSquares);
  const HandEyeFit rigid = fit_hand_eye(cam, ee, HandEyeMethod::kRigid);
  // 12 free parameters over 10 pairs fit more of the noise than the 6 of a rigid motion.
  EXPECT_LE(lsq.rms_residual_m, rigid.rms_residual_m);
  EXPECT_LT(rigid.rms_residual_m, 0.0025);
  EXPECT_GT(rigid.rms_residual_m, 0.0005);
  // Mapping error against the truth at a point inside the calibrated volume.
  const Eigen::Vector3d probe(0.05, -0.05, -0.30);
  EXPECT_LT((camera_to_manipulator(rigid, apply(inverse, probe)) - probe).norm(), 0.002);
  EXPECT_LT((camera_to_manipulator(lsq, apply(inverse, probe)) - probe).norm(), 0.004);
}

TEST(HandEye, DegenerateOrTooFewPairsAreRefused) {
  std::vector<Eigen::Vector3d> planar, same;
  for (int i = 0; i < 6; ++i) planar.emplace_back(0.1 * i, 0.05 * (i % 2), 0.5);
  EXPECT_THROW(fit_hand_eye(planar, planar), std::invalid_argument);
  const std::vector<Eigen::Vector3d> three(3, Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_THROW(fit_hand_eye(three, three), std::invalid_argument);
  const std::vector<Eigen::Vector3d> pts = calibration_points();
  EXPECT_THROW(fit_hand_eye(pts, std::vector<Eigen::Vector3d>(pts.begin(), pts.end() - 1)), std::invalid_argument);
}

TEST(RedMarker, CentroidOfADiscIgnoringSmallRedNoise) {
  ColourImage img(320, 240, 3, 90);
  const Eigen::Vector2d centre(200.3, 150.7);
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const bool disc = (Eigen::Vector2d(u, v) - centre).norm() < 8.0;
      const bool speck = std::abs(u - 40) <= 1 && std::abs(v - 30) <= 1;  // 9 px of red noise
      if (disc || speck) img.at(u, v, 0) = 200, img.at(u, v, 1) = 30, img.at(u, v, 2) = 25;
    }
  const auto m = find_red_marker(img);
  ASSERT_TRUE(m);
  EXPECT_NEAR(m->centre_px.x(), centre.x(), 0.1);
  EXPECT_NEAR(m->centre_px.y(), centre.y(), 0.1);
  EXPECT_NEAR(m->area_px, M_PI * 64, 12);
  // Orange (red not dominant over green) and grey are not the marker.
  ColourImage orange(64, 64, 3, 0);
  for (std::size_t i = 0; i < orange.data.size(); i += 3) orange.data[i] = 220, orange.data[i + 1] = 140, orange.data[i + 2] = 20;
  EXPECT_FALSE(find_red_marker(orange));
  EXPECT_FALSE(find_red_marker(ColourImage(64, 64, 3, 128)));
}

TEST(RedMarker, SphereCentreFromTheMedianDepthOfItsDisc) {
  // A sphere of radius 15 mm at 0.9 m, rendered analytically: each pixel's ray hits the sphere's
  // near surface; depth is z of the hit point (what a depth camera reports).
  RgbdFrame f;
  f.intrinsics = xtion_table1_intrinsics();
  f.depth_m = DepthImage(640, 480);
  f.colour = ColourImage(640, 480, 3, 100);
  const Eigen::Vector3d c(0.08, -0.05, 0.9);
  const double r = 0.015;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const Eigen::Vector3d d = f.intrinsics.back_project(u, v, 1.0).normalized();
      const double b = d.dot(c), disc = b * b - c.squaredNorm() + r * r;
      if (disc <= 0) continue;
      f.depth_m.at(u, v) = static_cast<float>((b - std::sqrt(disc)) * d.z());
      f.colour.at(u, v, 0) = 210, f.colour.at(u, v, 1) = 20, f.colour.at(u, v, 2) = 20;
    }
  const auto m = find_red_marker(f.colour);
  ASSERT_TRUE(m);
  const auto flat = marker_position_camera(f, *m, {});
  const auto sphere = marker_position_camera(f, *m, {r, 0.3});
  ASSERT_TRUE(flat && sphere);
  EXPECT_LT((*sphere - c).norm(), 0.0015);
  EXPECT_GT((*flat - c).norm(), 0.009);  // without the correction: ~r / sqrt(2) short
}

TEST(RawDepthPoint, Eq14ThenEq15AtThePixel) {
  RgbdFrame f;
  f.intrinsics = xtion_table1_intrinsics();
  f.depth_format = DepthFormat::kRaw11;
  f.depth_raw = RawDepthImage(640, 480, 1, kRawNoReading);
  for (int v = 90; v <= 110; ++v)
    for (int u = 290; u <= 310; ++u) f.depth_raw.at(u, v) = static_cast<std::uint16_t>(700 + (u + v) % 2);
  const auto p = point_from_depth(f, {300.0, 100.0}, 3);
  ASSERT_TRUE(p);
  const double z = raw_code_to_metres(700 + (300 + 100) % 2);  // the median of the window
  EXPECT_NEAR(p->z(), z, 0.004);
  EXPECT_NEAR(p->x(), p->z() * (300.0 - f.intrinsics.cx) / f.intrinsics.fx, 1e-12);
  EXPECT_NEAR(p->y(), p->z() * (100.0 - f.intrinsics.cy) / f.intrinsics.fy, 1e-12);
  EXPECT_FALSE(point_from_depth(f, {50.0, 50.0}, 3));  // only no-reading codes there
}
