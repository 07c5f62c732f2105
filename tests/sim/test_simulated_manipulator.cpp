// The simulated rig as a device: DAQ channels in the rig's units, valves that move the sliders.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <iostream>

#include "twinrig/sim/simulated_manipulator.hpp"

using namespace twinrig;

namespace {
const std::string kModel = std::string(TWINRIG_SOURCE_DIR) + "/models/parallel_manipulator.xml";
}

TEST(SimulatedManipulator, ReadsEncodersInMicrometresAndNoisyPressures) {
  sim::MujocoWorld world(kModel);
  sim::SimulatedManipulatorConfig cfg;
  cfg.pressure_noise_pa = 800;
  cfg.seed = 3;
  sim::SimulatedManipulator rig(world, cfg);
  double sum = 0, sum2 = 0;
  const int n = 2000;
  for (int k = 0; k < n; ++k) {
    const auto r = rig.read();
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(r.encoder[i], static_cast<std::int64_t>(std::floor(rig.travel(i) * 1e6)));
      const double e = r.chamber1_pa[i] - rig.cylinder(i).p1();
      sum += e, sum2 += e * e;
    }
  }
  const double mean = sum / (3 * n), sd = std::sqrt(sum2 / (3 * n) - mean * mean);
  EXPECT_LT(std::abs(mean), 40.0);
  EXPECT_NEAR(sd, 800.0, 40.0);
}

// A step of axis A's valve above 5 V drives slider A towards larger travel after a pneumatic delay;
// below 5 V the other way.
TEST(SimulatedManipulator, ValveStepMovesTheSliderTheRightWayWithADelay) {
  for (double volts : {8.0, 2.0}) {
    sim::MujocoWorld world(kModel);
    sim::SimulatedManipulatorConfig cfg;
    cfg.pressure_noise_pa = 0;
    sim::SimulatedManipulator rig(world, cfg);
    // Hold the rig still on its cylinders first: all valves closed, pressures settle to the load.
    const double start = rig.travel(0);
    control::ManipulatorCommand cmd;
    cmd.valve_volts = {volts, 5.0, 5.0};
    rig.write(cmd);
    double moved_at = -1;
    for (int step = 0; step < 400; ++step) {
      rig.before_step();
      world.step();
      if (moved_at < 0 && std::abs(rig.travel(0) - start) > 1e-3) moved_at = world.time();
    }
    const double delta = rig.travel(0) - start;
    std::cout << volts << " V: first mm after " << moved_at * 1e3 << " ms, " << delta * 1e3 << " mm in 0.4 s\n";
    EXPECT_EQ(delta > 0, volts > 5.0) << volts << " V moved " << delta;
    EXPECT_GT(std::abs(delta), 0.01) << volts << " V";
    ASSERT_GT(moved_at, 0) << volts << " V";
    EXPECT_GT(moved_at, 0.005) << "air must be compressed before the carriage breaks away";
    EXPECT_LT(moved_at, 0.2);
  }
}

// Closed valves trap the air: the load settles onto the air springs and each chamber keeps
// P V^alpha (polytropic, no flow), while the slider comes to rest.
TEST(SimulatedManipulator, ClosedValvesTrapTheAir) {
  sim::MujocoWorld world(kModel);
  sim::SimulatedManipulatorConfig cfg;
  sim::SimulatedManipulator rig(world, cfg);
  const double alpha = cfg.cylinder.alpha;
  std::array<double, 3> invariant1{}, invariant2{};
  for (int i = 0; i < 3; ++i) {
    invariant1[i] = rig.cylinder(i).p1() * std::pow(rig.cylinder(i).volume_1(), alpha);
    invariant2[i] = rig.cylinder(i).p2() * std::pow(rig.cylinder(i).volume_2(), alpha);
  }
  for (int step = 0; step < 1500; ++step) {
    rig.before_step();
    world.step();
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(rig.cylinder(i).p1() * std::pow(rig.cylinder(i).volume_1(), alpha) / invariant1[i], 1.0, 1e-3) << i;
    EXPECT_NEAR(rig.cylinder(i).p2() * std::pow(rig.cylinder(i).volume_2(), alpha) / invariant2[i], 1.0, 1e-3) << i;
    EXPECT_LT(std::abs(rig.velocity(i)), 0.01) << "axis " << i << " should have settled";
  }
}

// The loop's latency: with command_delay 3 ms a command acts exactly as the same command written three
// physics steps later to a rig without delay; until then the valves keep the previous command.
TEST(SimulatedManipulator, ADelayedCommandActsAsTheSameCommandWrittenThatMuchLater) {
  sim::MujocoWorld world_delayed(kModel), world_late(kModel);
  sim::SimulatedManipulatorConfig cfg;
  cfg.pressure_noise_pa = 0;
  sim::SimulatedManipulator late(world_late, cfg);
  cfg.command_delay_s = 0.003;
  sim::SimulatedManipulator delayed(world_delayed, cfg);
  control::ManipulatorCommand cmd;
  cmd.valve_volts = {8.0, 3.0, 5.5};
  bool differed_before = false;
  for (int step = 0; step < 200; ++step) {
    if (step % 10 == 0) {
      cmd.valve_volts[0] = step % 20 == 0 ? 8.0 : 2.0;
      delayed.write(cmd);
    }
    if (step % 10 == 3) late.write(cmd);
    delayed.before_step();
    late.before_step();
    world_delayed.step();
    world_late.step();
    for (int i = 0; i < 3; ++i) {
      ASSERT_EQ(delayed.cylinder(i).p1(), late.cylinder(i).p1()) << "axis " << i << " step " << step;
      ASSERT_EQ(delayed.travel(i), late.travel(i)) << "axis " << i << " step " << step;
    }
    differed_before = differed_before || late.cylinder(0).p1() != late.cylinder(1).p1();
  }
  EXPECT_TRUE(differed_before) << "the commands must have moved the chambers";
}

TEST(SimulatedManipulator, MissingJointIsNamed) {
  sim::MujocoWorld world(kModel);
  sim::SimulatedManipulatorConfig cfg;
  cfg.rail_joints[2] = "rail_z";
  try {
    sim::SimulatedManipulator rig(world, cfg);
    FAIL();
  } catch (const sim::ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("'rail_z'"), std::string::npos) << e.what();
  }
}
