#pragma once
// Poker cards on the manipulator rig's table (models/card_table.xml, docs/cards.md): random
// non-overlapping layouts drawn from a seed, moving the card bodies there through their free joints,
// parking the others on the shelf under the table, and the cards' true geometry for scoring.
// Frame: the model's world frame = the manipulator frame (m, z up).
#include <Eigen/Core>

#include <array>
#include <filesystem>
#include <cstdint>
#include <string>
#include <vector>

#include "twinrig/sim/mujoco_world.hpp"

namespace twinrig::sim {

/// A card lying face up on the table: label (body card_<label>), centre (m) and yaw (rad, about +z; 0:
/// the face's top edge towards +y).
struct CardPose {
  std::string label;
  double x = 0.0, y = 0.0, yaw = 0.0;
};

/// Where and how cards may be laid out.
struct CardLayoutParams {
  double x_min = 0.02, x_max = 0.14, y_min = -0.02, y_max = 0.15;  ///< card centres (m); the rig's card area
  double yaw_min = -3.14159265358979, yaw_max = 3.14159265358979; ///< rad
  double card_width = 0.063, card_length = 0.088;                 ///< m (poker size)
  double min_gap = 0.005;        ///< m between any two cards (rectangles grown by half of it must not meet)
  int max_attempts = 20000;      ///< random draws before giving up
};

/// `labels.size()` cards at random poses in the area, no two overlapping (separating-axis test on the card
/// rectangles grown by min_gap / 2). Deterministic for a seed.
/// @throws std::runtime_error if the area cannot hold them within max_attempts, or on an empty area.
std::vector<CardPose> random_card_layout(const std::vector<std::string>& labels, const CardLayoutParams& params,
                                         std::uint64_t seed);

/// True if the two cards' rectangles, grown by `gap` / 2 each, overlap.
bool cards_overlap(const CardPose& a, const CardPose& b, double card_width, double card_length, double gap);

/// Moves the listed cards onto the table top (face up, resting on it; z from the model's table_top geom)
/// and every other card_<label> body of the model to its slot on the card_shelf geom under the table;
/// velocities zeroed, then mj_forward.
/// @throws ModelError if a listed card, table_top or card_shelf is missing from the model.
void place_cards(MujocoWorld& world, const std::vector<CardPose>& on_table);

/// Prints new faces on the model's cards: for every card texture card_<label> of the model whose
/// <label>.png is in `folder`, the image (RGB or RGBA, any size; transparent pixels, such as the rounded
/// corners of a card design, become white card stock) resampled to the texture's size. Call before any
/// renderer is made (textures are uploaded when its context is). Returns the labels replaced.
/// @throws ModelError naming the folder when it is missing, a file that cannot be read, or a folder
/// holding none of the model's cards.
std::vector<std::string> set_card_faces(MujocoWorld& world, const std::filesystem::path& folder);

/// The labels of every card body (card_<label> with a free joint card_<label>_free) in the model.
std::vector<std::string> model_card_labels(const MujocoWorld& world);

/// The true face of a card now: its four corners on the top face in the face image's order (top left,
/// top right, bottom right, bottom left; the image's top edge is the body's +y edge) and its centre (m).
struct CardFaceTruth {
  std::array<Eigen::Vector3d, 4> corners;
  Eigen::Vector3d centre;
};
/// @throws ModelError if the model has no card_<label> box geom.
CardFaceTruth card_face_truth(const MujocoWorld& world, const std::string& label);

}  // namespace twinrig::sim
