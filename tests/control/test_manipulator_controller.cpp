#include <gtest/gtest.h>

#include "twinrig/control/manipulator_controller.hpp"

using namespace twinrig::control;

TEST(CartesianPath, QueuedMovesAndHoldsRestToRest) {
  CartesianPath path({0, 0, 0}, 1.0);
  EXPECT_DOUBLE_EQ(path.move_to({0.1, -0.2, 0.3}, 2.0), 3.0);
  EXPECT_DOUBLE_EQ(path.hold(0.5), 3.5);
  EXPECT_DOUBLE_EQ(path.move_to({0.0, 0.0, -0.1}, 1.0), 4.5);
  EXPECT_TRUE(path.at(0.5).isZero());                               // before the start: the start
  EXPECT_TRUE(path.at(2.0).isApprox(Eigen::Vector3d(0.05, -0.1, 0.15)));  // half-way: a quintic is symmetric
  EXPECT_TRUE(path.at(3.2).isApprox(Eigen::Vector3d(0.1, -0.2, 0.3)));    // the hold
  EXPECT_TRUE(path.at(9.0).isApprox(Eigen::Vector3d(0, 0, -0.1)));
  EXPECT_TRUE(path.end_point().isApprox(Eigen::Vector3d(0, 0, -0.1)));
  // Rest to rest: no velocity at the ends of a move.
  const double h = 1e-6;
  EXPECT_LT((path.at(3.0 + h) - path.at(3.0 - h)).norm() / (2 * h), 1e-6);
  EXPECT_THROW(path.move_to({0, 0, 0}, 0.0), std::invalid_argument);
}

TEST(CartesianPath, StopRestsWhereThePathIsAndKeepsThePast) {
  CartesianPath path({0, 0, 0}, 0.0);
  path.move_to({0, 0, -0.1}, 1.0);
  path.move_to({0.1, 0, -0.1}, 1.0);
  const Eigen::Vector3d before = path.at(0.3), at_stop = path.at(0.6);
  path.stop_at(0.6);
  EXPECT_TRUE(path.at(0.3).isApprox(before));
  EXPECT_TRUE(path.at(0.6).isApprox(at_stop));
  EXPECT_TRUE(path.at(5.0).isApprox(at_stop));
  EXPECT_DOUBLE_EQ(path.end_time(), 0.6);
  // A new move starts from the stop point.
  path.move_to({0, 0, 0}, 1.0);
  EXPECT_TRUE(path.at(0.6).isApprox(at_stop));
  EXPECT_TRUE(path.at(1.6).isZero());
}
