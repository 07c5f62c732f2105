#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>

#include "test_models.hpp"
#include "twinrig/sim/simulated_suction_cup.hpp"

using namespace twinrig;

namespace {

// A card (63 x 88 x 0.6 mm, 1.8 g) on a table and a cup on a mocap body above it.
const char* kCupWorld = R"(
<mujoco><option timestep="0.001"/><worldbody>
  <geom name="table" type="box" size="0.3 0.3 0.01" pos="0 0 -0.01"/>
  <body name="cup" mocap="true" pos="0 0 0.0016"><site name="lip" pos="0 0 0"/>
    <geom type="cylinder" size="0.01 0.02" pos="0 0 0.02" contype="0" conaffinity="0"/></body>
  <body name="card" pos="0.005 0.01 0.0003"><freejoint/>
    <geom name="card" type="box" size="0.0315 0.044 0.0003" mass="0.0018" friction="0.6"/></body>
</worldbody>
<equality><weld name="suction_card" body1="cup" body2="card" active="false"/></equality></mujoco>)";

struct CupWorld {
  sim::MujocoWorld world{test::write_model("suction", kCupWorld)};
  sim::SimulatedSuctionCup cup{world, {"lip", {"card"}}};
  void run(double seconds) {
    for (int i = 0; i < std::lround(seconds / world.timestep()); ++i) cup.before_step(), world.step();
  }
  Eigen::Vector3d card() const {
    const int b = world.id(mjOBJ_BODY, "card");
    return {world.data()->xpos[3 * b], world.data()->xpos[3 * b + 1], world.data()->xpos[3 * b + 2]};
  }
  void move_cup(double x, double y, double z) {
    double* p = world.mutable_data()->mocap_pos;
    p[0] = x, p[1] = y, p[2] = z;
  }
};

}  // namespace

TEST(SuctionCup, SealsLiftsCarriesAndReleasesACard) {
  CupWorld w;
  w.run(0.2);  // the card settles on the table
  EXPECT_FALSE(w.cup.read().part_held);
  w.cup.write(true);
  w.run(0.1);
  const control::SuctionReading held = w.cup.read();
  EXPECT_TRUE(held.part_held);
  EXPECT_GT(held.vacuum_pa, 0.9 * w.cup.config().supply_vacuum_pa);
  EXPECT_EQ(w.cup.held_part(), 0);
  // Lift and carry: the card keeps its offset from the cup.
  const Eigen::Vector3d before = w.card();
  for (int i = 1; i <= 500; ++i) {
    const double s = i / 500.0;
    w.move_cup(0.1 * s, -0.05 * s, 0.0016 + 0.08 * s);
    w.run(0.001);
  }
  w.run(0.2);
  const Eigen::Vector3d carried = w.card() - before;
  EXPECT_NEAR(carried.x(), 0.1, 5e-4);
  EXPECT_NEAR(carried.y(), -0.05, 5e-4);
  EXPECT_NEAR(carried.z(), 0.08, 5e-4);
  // Valve closed: the vacuum decays, the card drops to the table below.
  w.cup.write(false);
  w.run(0.8);
  EXPECT_FALSE(w.cup.read().part_held);
  EXPECT_EQ(w.cup.held_part(), -1);
  EXPECT_NEAR(w.card().z(), 0.0003, 3e-4);  // lying on the table (MuJoCo's soft contact sinks it ~0.2 mm)
  EXPECT_NEAR(w.card().x(), before.x() + 0.1, 0.01);
}

TEST(SuctionCup, NoSealOffTheFaceOrTooHigh) {
  CupWorld w;
  w.run(0.1);
  w.move_cup(0.005 + 0.030, 0.01, 0.0016);  // the lip overhangs the card's edge
  w.cup.write(true);
  w.run(0.2);
  EXPECT_FALSE(w.cup.read().part_held);
  EXPECT_LT(w.cup.read().vacuum_pa, 1.0);
  w.move_cup(0.005, 0.01, 0.006);  // 5.4 mm above the face
  w.run(0.2);
  EXPECT_FALSE(w.cup.read().part_held);
  w.move_cup(0.005, 0.01, 0.0016);
  w.run(0.2);
  EXPECT_TRUE(w.cup.read().part_held);
}

TEST(SuctionCup, MissingWeldIsAModelError) {
  sim::MujocoWorld world(test::write_model("suction_noweld", std::string(kCupWorld).replace(
      std::string(kCupWorld).find("<equality>"), std::string("<equality><weld name=\"suction_card\" body1=\"cup\" body2=\"card\" active=\"false\"/></equality>").size(), "")));
  EXPECT_THROW(sim::SimulatedSuctionCup(world, {"lip", {"card"}}), sim::ModelError);
}
