// Card layouts on the manipulator table: non-overlapping, inside the area, reproducible; placed cards rest
// on the table and their true face corners are where the layout put them.
#include <gtest/gtest.h>

#include <cmath>

#include "twinrig/sim/card_layout.hpp"

using namespace twinrig;

TEST(CardLayout, RandomLayoutsAreNonOverlappingInsideTheAreaAndReproducible) {
  const sim::CardLayoutParams p;
  const std::vector<std::string> labels = {"KH", "QD", "JS", "KC"};
  for (std::uint64_t seed = 0; seed < 50; ++seed) {
    const auto a = sim::random_card_layout(labels, p, seed), b = sim::random_card_layout(labels, p, seed);
    ASSERT_EQ(a.size(), 4u);
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].x, b[i].x);
      EXPECT_EQ(a[i].label, labels[i]);
      EXPECT_TRUE(a[i].x >= p.x_min && a[i].x <= p.x_max && a[i].y >= p.y_min && a[i].y <= p.y_max);
      for (std::size_t j = 0; j < i; ++j) EXPECT_FALSE(sim::cards_overlap(a[i], a[j], p.card_width, p.card_length, p.min_gap));
    }
  }
  // Overlap test itself: two cards side by side touch at a gap of 0 only when they meet.
  const sim::CardPose c0{"KH", 0, 0, 0}, c1{"QH", 0.064, 0, 0}, c2{"QH", 0.062, 0, 0};
  EXPECT_FALSE(sim::cards_overlap(c0, c1, 0.063, 0.088, 0.0));
  EXPECT_TRUE(sim::cards_overlap(c0, c2, 0.063, 0.088, 0.0));
  EXPECT_TRUE(sim::cards_overlap(c0, c1, 0.063, 0.088, 0.002));
  sim::CardLayoutParams tiny = p;
  tiny.x_max = tiny.x_min + 0.01, tiny.y_max = tiny.y_min + 0.01, tiny.max_attempts = 500;
  EXPECT_THROW(sim::random_card_layout(labels, tiny, 1), std::runtime_error);
}

TEST(CardLayout, PlacedCardsRestOnTheTableAndTheOthersAreParked) {
  sim::MujocoWorld world(std::string(TWINRIG_SOURCE_DIR) + "/models/card_table.xml");
  EXPECT_EQ(sim::model_card_labels(world).size(), 12u);
  const std::vector<sim::CardPose> layout = {{"QD", 0.05, 0.02, 0.4}, {"JC", 0.12, 0.11, -1.2}};
  sim::place_cards(world, layout);
  const auto& d = world.data();
  for (int step = 0; step < 300; ++step) {
    for (std::size_t i = 0; i < 3; ++i) world.mutable_data()->ctrl[i] = 0;  // manipulator untouched; it is far above
    world.step();
  }
  for (const auto& c : layout) {
    const auto t = sim::card_face_truth(world, c.label);
    EXPECT_NEAR(t.centre.x(), c.x, 2e-4) << c.label;
    EXPECT_NEAR(t.centre.y(), c.y, 2e-4) << c.label;
    // Face on top of the 0.6 mm card; MuJoCo's soft contact lets the card sink ~0.2 mm into the table.
    EXPECT_NEAR(t.centre.z(), -0.335 + 0.0006, 3e-4) << c.label;
    // The top edge (TL -> TR) runs along the turned body x axis.
    const Eigen::Vector3d e = t.corners[1] - t.corners[0];
    EXPECT_NEAR(std::atan2(e.y(), e.x()), c.yaw, 1e-3);
    EXPECT_NEAR(e.norm(), 0.063, 1e-9);
  }
  const auto parked = sim::card_face_truth(world, "KH");
  EXPECT_LT(parked.centre.z(), -0.5);
  (void)d;
}
