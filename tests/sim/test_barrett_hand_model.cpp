// The hand's URDF (read with urdfdom, as control/ reads robot descriptions) and its MJCF agree:
// joint origins, axes, limits, and the outer/inner coupling.
#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <fstream>
#include <map>
#include <sstream>

#include "twinrig/sim/mujoco_world.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace barrett_hand_model_test {

using namespace twinrig;

namespace {
const std::string kSource = TWINRIG_SOURCE_DIR;

struct UrdfJointPose {
  Eigen::Vector3d origin, axis;
  double lower, upper;
};

// World pose of every movable joint at the zero configuration.
std::map<std::string, UrdfJointPose> urdf_joints(const urdf::ModelInterfaceSharedPtr& model) {
  std::map<std::string, UrdfJointPose> out;
  std::map<std::string, Eigen::Isometry3d> link_pose{{model->getRoot()->name, Eigen::Isometry3d::Identity()}};
  std::vector<urdf::LinkConstSharedPtr> todo{model->getRoot()};
  while (!todo.empty()) {
    const auto link = todo.back();
    todo.pop_back();
    for (const auto& j : link->child_joints) {
      const auto& t = j->parent_to_joint_origin_transform;
      Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
      local.translate(Eigen::Vector3d(t.position.x, t.position.y, t.position.z));
      local.rotate(Eigen::Quaterniond(t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z));
      const Eigen::Isometry3d pose = link_pose.at(link->name) * local;
      link_pose[j->child_link_name] = pose;
      if (j->type == urdf::Joint::REVOLUTE)
        out[j->name] = {pose.translation(), pose.linear() * Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z),
                        j->limits->lower, j->limits->upper};
      todo.push_back(model->getLink(j->child_link_name));
    }
  }
  return out;
}
}  // namespace

TEST(BarrettHandModel, UrdfAndMjcfAgree) {
  std::ifstream in(kSource + "/models/barrett_hand.urdf");
  std::stringstream text;
  text << in.rdbuf();
  const auto model = urdf::parseURDF(text.str());
  ASSERT_TRUE(model);
  const auto joints = urdf_joints(model);
  ASSERT_EQ(joints.size(), 8u);  // two spreads, three inner, three outer

  sim::MujocoWorld world(kSource + "/models/barrett_hand.xml");
  const mjModel* m = world.model();
  const mjData* d = world.data();
  for (const auto& [name, u] : joints) {
    const int j = world.id(mjOBJ_JOINT, name);
    const Eigen::Vector3d anchor(d->xanchor + 3 * j), axis(d->xaxis + 3 * j);
    EXPECT_LT((anchor - u.origin).norm(), 1e-9) << name;
    EXPECT_LT((axis - u.axis.normalized()).norm(), 1e-9) << name;
    EXPECT_NEAR(m->jnt_range[2 * j], u.lower, 1e-9) << name;
    EXPECT_NEAR(m->jnt_range[2 * j + 1], u.upper, 1e-9) << name;
  }
  // FACTS.md sec. 1: inner range 0..140 deg, outer 0..48 deg, spread 0..180 deg; outer = inner / 3.
  EXPECT_NEAR(joints.at("f3_inner_joint").upper, 140.0 * M_PI / 180.0, 1e-9);
  EXPECT_NEAR(joints.at("f3_outer_joint").upper, 48.0 * M_PI / 180.0, 1e-9);
  EXPECT_NEAR(joints.at("f1_spread").upper, M_PI, 1e-9);
  const auto outer = model->getJoint("f1_outer_joint");
  ASSERT_TRUE(outer->mimic);
  EXPECT_EQ(outer->mimic->joint_name, "f1_inner_joint");
  EXPECT_NEAR(outer->mimic->multiplier, 1.0 / 3.0, 1e-9);
  // FACTS.md sec. 1: F1/F2 knuckles at x = -/+0.025 m, z = 0.0415; F3 inner joint at (0, 0.05, 0.0754).
  EXPECT_LT((joints.at("f1_spread").origin - Eigen::Vector3d(-0.025, 0, 0.0415)).norm(), 1e-9);
  EXPECT_LT((joints.at("f2_spread").origin - Eigen::Vector3d(0.025, 0, 0.0415)).norm(), 1e-9);
  EXPECT_LT((joints.at("f3_inner_joint").origin - Eigen::Vector3d(0, 0.05, 0.0754)).norm(), 1e-9);
  // Masses (jhu-lcsr model): palm 0.506, knuckle 0.141, inner 0.062, outer 0.041 kg. They add up to
  // 1.097 kg; FACTS.md's "hand total 0.98 kg" (robots.ros.org) disagrees with its own parts by 0.117 kg,
  // and the parts are what the dynamics need.
  EXPECT_NEAR(m->body_mass[world.id(mjOBJ_BODY, "palm")], 0.506, 1e-9);
  double total = 0;
  for (int b = 1; b < m->nbody; ++b) total += m->body_mass[b];
  EXPECT_NEAR(total, 0.506 + 2 * 0.141 + 3 * 0.062 + 3 * 0.041, 1e-9);
}

TEST(BarrettHandModel, PositiveJointAnglesCloseTowardsThePalmCentre) {
  sim::MujocoWorld world(kSource + "/models/barrett_hand.xml");
  mjData* d = world.mutable_data();
  const int tip = mj_name2id(world.model(), mjOBJ_SITE, "f3_tip");
  const double open_y = d->site_xpos[3 * tip + 1];
  d->qpos[world.model()->jnt_qposadr[world.id(mjOBJ_JOINT, "f3_inner_joint")]] = 1.0;
  world.forward();
  EXPECT_LT(d->site_xpos[3 * tip + 1], open_y - 0.02) << "F3 sits at +y and closes towards -y";
}

}  // namespace barrett_hand_model_test
