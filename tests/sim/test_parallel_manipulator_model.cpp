// The MJCF's closed chain agrees with control/'s kinematics read from the URDF.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <iostream>

#include "twinrig/control/parallel_kinematics.hpp"
#include "twinrig/sim/mujoco_world.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace parallel_manipulator_model_test {

using namespace twinrig;

namespace {
const std::string kSource = TWINRIG_SOURCE_DIR;

struct Rig {
  sim::MujocoWorld world{kSource + "/models/parallel_manipulator.xml"};
  control::ParallelManipulatorGeometry geometry = control::load_parallel_manipulator(kSource + "/models/parallel_manipulator.urdf");
  std::array<double, 3> home{};  // slider travel at the MJCF's reference pose
  std::array<int, 3> rail_qpos{}, rail_dof{};
  int platform_qpos = 0;
  Rig() {
    home_travel();
  }
  void home_travel() {
    const auto q = control::inverse_kinematics(geometry, Eigen::Vector3d::Zero());
    for (int i = 0; i < 3; ++i) {
      home[i] = (*q)[i];
      const int j = world.id(mjOBJ_JOINT, geometry.axes[i].joint);
      rail_qpos[i] = world.model()->jnt_qposadr[j];
      rail_dof[i] = world.model()->jnt_dofadr[j];
    }
    platform_qpos = world.model()->jnt_qposadr[world.id(mjOBJ_JOINT, "platform_x")];
  }
  Eigen::Vector3d travel() const {
    const mjData* d = world.data();
    return {d->qpos[rail_qpos[0]] + home[0], d->qpos[rail_qpos[1]] + home[1], d->qpos[rail_qpos[2]] + home[2]};
  }
  Eigen::Vector3d tcp() const {
    const int s = mj_name2id(world.model(), mjOBJ_SITE, "tcp");
    return Eigen::Vector3d(world.data()->site_xpos + 3 * s);
  }
};
}  // namespace

TEST(ParallelManipulatorModel, ReferencePoseClosesTheLoops) {
  Rig rig;
  rig.world.forward();
  const mjData* d = rig.world.data();
  ASSERT_EQ(d->ne, 9);  // three connect constraints, three rows each
  for (int r = 0; r < d->ne; ++r) EXPECT_LT(std::abs(d->efc_pos[r]), 1e-7) << "row " << r;
  EXPECT_LT(rig.tcp().norm(), 1e-12);
}

// Hold the sliders at the inverse-kinematics travels of target points, let the chain settle under
// gravity, and compare the platform with forward kinematics of the measured travels.
TEST(ParallelManipulatorModel, ClosedChainAgreesWithKinematicsWithinATenthOfAMillimetre) {
  const std::vector<Eigen::Vector3d> targets = {
      {0, 0, 0}, {-0.15, -0.10, -0.15}, {0.19797, 0.03137, -0.29340}, {0.10, 0.20, -0.15}, {-0.05, 0.12, -0.25}};
  double worst = 0;
  for (const auto& p : targets) {
    Rig rig;
    const Eigen::Vector3d q = *control::inverse_kinematics(rig.geometry, p);
    mjData* d = rig.world.mutable_data();
    // Stiff PD on the sliders through the cylinder actuators.
    for (int step = 0; step < 3000; ++step) {
      const Eigen::Vector3d now = rig.travel();
      for (int i = 0; i < 3; ++i)
        d->ctrl[i] = std::clamp(2e4 * (q[i] - now[i]) - 400.0 * d->qvel[rig.rail_dof[i]], -1000.0, 1000.0);
      rig.world.step();
    }
    double speed = 0;
    for (int i = 0; i < rig.world.model()->nv; ++i) speed = std::max(speed, std::abs(d->qvel[i]));
    EXPECT_LT(speed, 1e-3) << "not settled at " << p.transpose();
    const auto fk = control::forward_kinematics(rig.geometry, rig.travel());
    ASSERT_TRUE(fk);
    EXPECT_LT((*fk - rig.tcp()).norm(), 2e-5) << "target " << p.transpose() << ": sim " << rig.tcp().transpose()
                                              << " fk " << fk->transpose();
    EXPECT_LT((rig.tcp() - p).norm(), 2e-3) << "the PD should get close to the target";
    worst = std::max(worst, (*fk - rig.tcp()).norm());
  }
  std::cout << "closed chain vs forward kinematics: worst " << worst * 1e6 << " um\n";
}

}  // namespace parallel_manipulator_model_test
