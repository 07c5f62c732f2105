#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "test_models.hpp"
#include "twinrig/sim/rgbd_renderer.hpp"

using namespace twinrig;

namespace {

perception::CameraIntrinsics table1() {
  auto k = perception::xtion_table1_intrinsics();
  k.k1 = k.k2 = 0;
  return k;
}

}  // namespace

TEST(RgbdRenderer, PlaneDepthWithinOneMillimetreAcrossTheImage) {
  for (double distance : {0.6, 1.5, 3.5}) {
    sim::MujocoWorld world(test::write_model("plane", test::plane_world(distance)));
    sim::RgbdRenderer renderer(world, "cam", table1());
    sim::IdealFrame f;
    renderer.render(f);
    double worst = 0;
    for (float z : f.depth.data) worst = std::max(worst, std::abs(z - distance));
    EXPECT_LT(worst, 1e-3) << "plane at " << distance << " m";
  }
}

TEST(RgbdRenderer, TiltedPlaneDepthMatchesRayPlaneIntersection) {
  // Camera tilted 30 degrees about its x axis over a plane 1.2 m below.
  const double a = 30.0 * M_PI / 180.0;
  const std::string axes = "1 0 0 0 " + std::to_string(std::cos(a)) + " " + std::to_string(std::sin(a));
  sim::MujocoWorld world(test::write_model("tilted", test::plane_world(1.2, "", axes)));
  const auto k = table1();
  sim::RgbdRenderer renderer(world, "cam", k);
  sim::IdealFrame f;
  renderer.render(f);
  double r[9], p[3];
  renderer.camera_pose(r, p);
  const Eigen::Matrix3d rwc = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r);
  const Eigen::Vector3d n = rwc.transpose() * Eigen::Vector3d::UnitZ();
  const double offset = n.dot(rwc.transpose() * (Eigen::Vector3d(0, 0, -1.2) - Eigen::Vector3d(p[0], p[1], p[2])));
  double worst = 0;
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const double z_true = offset / n.dot(Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1));
      worst = std::max(worst, std::abs(f.depth.at(u, v) - z_true));
    }
  EXPECT_LT(worst, 1e-3);
}

// Known 3-D points project within 0.5 px of K X, with an off-centre principal point and fx != fy.
TEST(RgbdRenderer, MarkersProjectOntoKX) {
  std::string markers;
  std::vector<Eigen::Vector3d> points;
  for (double x : {-0.38, 0.0, 0.38})
    for (double y : {-0.32, 0.05, 0.3}) {
      const Eigen::Vector3d p(x, y, -1.0 - 0.2 * x);
      points.push_back(p);
      markers += "<geom name='m" + std::to_string(points.size() - 1) + "' type='sphere' size='0.008' pos='" +
                 std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "'/>";
    }
  sim::MujocoWorld world(test::write_model("markers", test::plane_world(2.0, markers)));
  for (const auto& k : {table1(), perception::CameraIntrinsics{640, 480, 620.0, 540.0, 290.0, 265.0, 0, 0}}) {
    sim::RgbdRenderer renderer(world, "cam", k);
    sim::IdealFrame f;
    renderer.render(f, true);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const int g = world.id(mjOBJ_GEOM, "m" + std::to_string(i));
      double su = 0, sv = 0;
      int count = 0;
      for (int v = 0; v < k.height; ++v)
        for (int u = 0; u < k.width; ++u)
          if (f.geom_id.at(u, v) == g) su += u, sv += v, ++count;
      ASSERT_GT(count, 10) << "marker " << i << " (geom " << g << ") not visible; geom id at centre " << f.geom_id.at(320, 240);
      // MuJoCo camera frame (y up, z back) -> OpenCV camera frame (y down, z forward).
      const Eigen::Vector3d x_cv(points[i].x(), -points[i].y(), -points[i].z());
      const Eigen::Vector2d predicted = k.project(x_cv);
      EXPECT_LT((Eigen::Vector2d(su / count, sv / count) - predicted).norm(), 0.5)
          << "marker " << i << " fx " << k.fx << " fy " << k.fy;
    }
  }
}

TEST(RgbdRenderer, ColourShowsTheScene) {
  sim::MujocoWorld world(test::write_model("colour", test::plane_world(1.0, "<geom type='box' size='0.1 0.1 0.1' pos='0 0 -0.8' rgba='1 0 0 1'/>")));
  const auto k = table1();
  sim::RgbdRenderer renderer(world, "cam", k);
  sim::IdealFrame f;
  renderer.render(f);
  const auto* c = &f.colour.at(static_cast<int>(k.cx), static_cast<int>(k.cy));
  EXPECT_GT(c[0], 2 * c[1]) << "the red box should be at the principal point";
  const auto* corner = &f.colour.at(5, 5);
  EXPECT_NEAR(corner[0], corner[1], 10) << "grey plane at the corner";
  EXPECT_NEAR(f.depth.at(static_cast<int>(k.cx), static_cast<int>(k.cy)), 0.7, 1e-3);
}

// EGL (Mesa's surfaceless platform) and OSMesa both rasterise with llvmpipe here: the same scene gives the
// same bytes through both, on textured meshes, the skinned hand, shadows and the segmentation pass.
TEST(RgbdRenderer, EglAndOsMesaGiveTheSameFrames) {
  struct View {
    std::string model, camera;
    bool shadows;
  };
  for (const View& v : {View{"card_table.xml", "xtion", false}, View{"gesture_stage.xml", "webcam", true}}) {
    sim::MujocoWorld world(std::string(TWINRIG_SOURCE_DIR) + "/models/" + v.model);
    world.forward();
    sim::IdealFrame frame[2];
    for (int b = 0; b < 2; ++b) {
      sim::RenderSettings s;
      s.shadows = v.shadows;
      s.backend = b == 0 ? sim::GlBackend::osmesa : sim::GlBackend::egl;
      sim::RgbdRenderer renderer(world, v.camera, table1(), s);
      renderer.render(frame[b], /*with_geom_ids=*/true);
    }
    EXPECT_EQ(frame[0].colour.data, frame[1].colour.data) << v.model;
    EXPECT_EQ(frame[0].depth.data, frame[1].depth.data) << v.model;
    EXPECT_EQ(frame[0].geom_id.data, frame[1].geom_id.data) << v.model;
    long lit = 0;
    for (unsigned char c : frame[1].colour.data) lit += c > 0;
    EXPECT_GT(lit, static_cast<long>(frame[1].colour.data.size() / 2)) << v.model << ": the EGL frame should show the scene";
  }
}

TEST(MujocoWorld, BadModelFileCarriesMuJoCosMessage) {
  const auto path = test::write_model("bad", "<mujoco><worldbody><geom type='sphere' size='-'/></worldbody>");
  try {
    sim::MujocoWorld world(path);
    FAIL() << "expected ModelError";
  } catch (const sim::ModelError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("MuJoCo"), std::string::npos) << msg;
  }
  EXPECT_THROW(sim::MujocoWorld("/nonexistent/model.xml"), sim::ModelError);
}

TEST(MujocoWorld, MissingCameraIsNamed) {
  sim::MujocoWorld world(test::write_model("nocam", test::plane_world(1.0)));
  try {
    sim::RgbdRenderer renderer(world, "kinect", table1());
    FAIL() << "expected ModelError";
  } catch (const sim::ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("camera named 'kinect'"), std::string::npos) << e.what();
  }
}

TEST(MujocoWorld, RunawayVelocityFailsNamingTimeAndBody) {
  sim::MujocoWorld world(test::write_model("runaway",
      "<mujoco><worldbody><body name='rocket'><freejoint/><geom type='sphere' size='0.1'/></body></worldbody></mujoco>"));
  world.mutable_data()->qvel[0] = 1e4;
  try {
    for (int i = 0; i < 10; ++i) world.step();
    FAIL() << "expected DivergenceError";
  } catch (const sim::DivergenceError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'rocket'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("from t = "), std::string::npos) << msg;
  }
}

TEST(MujocoWorld, NonFiniteStateIsDetected) {
  sim::MujocoWorld world(test::write_model("nan",
      "<mujoco><worldbody><body name='ball'><freejoint/><geom type='sphere' size='0.1'/></body></worldbody></mujoco>"));
  world.mutable_data()->qvel[2] = std::nan("");
  EXPECT_THROW(world.step(), sim::DivergenceError);
}

// The coverage pass gives each group the pixels it covers drawn alone: the same pixels as a model holding
// that object alone, where the one-pass render draws a box over a sphere over a plane and a capsule
// standing clear of them; and where a bar reaches nearer than the near plane (drawn group by group).
TEST(RgbdRenderer, CoverageOfEachGroupIsThatOfTheObjectAlone) {
  const std::string box = "<geom name='box' type='box' size='0.08 0.08 0.02' pos='0.02 0 -0.6' rgba='1 0 0 1'/>";
  const std::string sphere = "<geom name='sphere' type='sphere' size='0.1' pos='0.1 0.05 -0.8' rgba='0 1 0 1'/>";
  const std::string capsule = "<body pos='-0.25 -0.1 -0.9'><geom name='capsule' type='capsule' size='0.03 0.08' euler='30 40 0'/>"
                              "<geom name='cap_end' type='sphere' size='0.04' pos='0 0.09 0'/></body>";
  const std::string bar = "<geom name='bar' type='box' size='0.01 0.01 0.2' pos='0.04 0.02 -0.21' rgba='0 0 1 1'/>";
  struct Scene {
    std::vector<std::string> objects;  // the plane first (always in the model), then one per group
    std::vector<std::vector<std::string>> names;
    std::vector<long long> hidden_min;  // pixels of each the one-pass scene hides: occlusion to see through
    bool near;
  };
  const Scene scenes[] = {
      {{"", sphere, box, capsule}, {{"plane"}, {"sphere"}, {"box"}, {"capsule", "cap_end"}}, {1000, 500, 0, 0}, false},
      {{"", sphere, bar}, {{"plane"}, {"sphere"}, {"bar"}}, {1000, 100, 0}, true},
  };
  const auto k = table1();
  for (const Scene& scene : scenes) {
    SCOPED_TRACE(scene.near ? "a bar nearer than the near plane" : "one pass");
    std::string all;
    for (const auto& o : scene.objects) all += o;
    sim::MujocoWorld world(test::write_model("coverage", test::plane_world(1.0, all)));
    world.forward();
    sim::RgbdRenderer renderer(world, "cam", k);
    sim::IdealFrame f;
    renderer.render(f, /*with_geom_ids=*/true);
    const mjModel& m = *world.model();
    std::vector<std::vector<int>> groups;
    for (const auto& names : scene.names) {
      groups.emplace_back();
      for (const auto& name : names) groups.back().push_back(mj_name2id(&m, mjOBJ_GEOM, name.c_str()));
    }
    EXPECT_EQ(renderer.reaches_near_plane(groups), scene.near);
    perception::Image<std::uint32_t> covered;
    renderer.render_coverage(groups, covered);
    ASSERT_EQ(covered.width, k.width);
    for (std::size_t g = 0; g < groups.size(); ++g) {
      const bool plane = g == 0;
      sim::MujocoWorld solo(test::write_model("coverage_alone" + std::to_string(g), test::plane_world(1.0, scene.objects[g])));
      solo.forward();
      sim::RgbdRenderer solo_renderer(solo, "cam", k);
      sim::IdealFrame s;
      solo_renderer.render(s, /*with_geom_ids=*/true);
      const int plane_id = mj_name2id(solo.model(), mjOBJ_GEOM, "plane");
      long long differ = 0, pixels = 0, hidden = 0, other_bits = 0;
      for (int v = 0; v < k.height; ++v)
        for (int u = 0; u < k.width; ++u) {
          const int gid = s.geom_id.at(u, v);
          const bool in_alone = plane ? gid == plane_id : gid >= 0 && gid != plane_id;
          const bool in_pass = (covered.at(u, v) >> g) & 1u;
          differ += in_alone != in_pass;
          pixels += in_alone;
          const int seen = f.geom_id.at(u, v);
          hidden += in_pass && std::find(groups[g].begin(), groups[g].end(), seen) == groups[g].end();
          other_bits += (covered.at(u, v) >> groups.size()) != 0;
        }
      EXPECT_GT(pixels, 500) << "group " << g;
      EXPECT_EQ(differ, 0) << "group " << g << " of " << pixels << " pixels";
      EXPECT_GE(hidden, scene.hidden_min[g]) << "group " << g;
      EXPECT_EQ(other_bits, 0);
    }
  }
  sim::MujocoWorld world(test::write_model("coverage_many", test::plane_world(1.0)));
  sim::RgbdRenderer renderer(world, "cam", k);
  sim::IdealFrame f;
  renderer.render(f, true);
  perception::Image<std::uint32_t> covered;
  EXPECT_THROW(renderer.render_coverage(std::vector<std::vector<int>>(sim::RgbdRenderer::kCoverageGroups + 1), covered),
               std::invalid_argument);
}
