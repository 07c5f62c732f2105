#include "twinrig/sim/simulated_card_operator.hpp"

#include <algorithm>

namespace twinrig::sim {
namespace {

// Skin tones of the operator, light to dark (linear RGB 0..1), one drawn per request.
constexpr std::array<std::array<double, 3>, 5> kSkinTones{{{0.93, 0.76, 0.65}, {0.85, 0.64, 0.50}, {0.72, 0.52, 0.38},
                                                           {0.55, 0.37, 0.25}, {0.36, 0.23, 0.15}}};

}  // namespace

SimulatedWebcam::SimulatedWebcam(MujocoWorld& world, const std::string& camera, const perception::CameraIntrinsics& k,
                                 const RenderSettings& settings)
    : renderer_(world, camera, k, settings) {}

std::optional<perception::ColourImage> SimulatedWebcam::capture() {
  renderer_.render(frame_);
  return frame_.colour;
}

SimulatedCardOperator::SimulatedCardOperator(MujocoWorld& world, std::string webcam, std::vector<std::string> wanted,
                                             std::vector<CardPose> layout, std::uint64_t seed)
    : world_(world), webcam_(std::move(webcam)), wanted_(std::move(wanted)), layout_(std::move(layout)), hand_(world), rng_(seed) {
  place_cards(world_, {});
  hand_.hide();
}

void SimulatedCardOperator::lay_out_cards() { place_cards(world_, layout_); }

void SimulatedCardOperator::ask_for_card(const std::vector<std::string>& numbered_labels) {
  Request r;
  if (requests_.size() < wanted_.size()) r.wanted = wanted_[requests_.size()];
  const auto it = std::find(numbered_labels.begin(), numbered_labels.end(), r.wanted);
  if (!r.wanted.empty() && it != numbered_labels.end() && it - numbered_labels.begin() < 5)
    r.fingers_shown = static_cast<int>(it - numbered_labels.begin()) + 1;
  requests_.push_back(r);
  // In this order: distance, right, up, roll (a call's arguments have no order of evaluation).
  const double distance = 0.55 + 0.05 * rng_.uniform(-1.0, 1.0), right = 0.04 * rng_.uniform(-1.0, 1.0);
  const double up = -0.04 + 0.02 * rng_.uniform(-1.0, 1.0), roll = 0.3 * rng_.uniform(-1.0, 1.0);
  const OperatorHandPose pose = hand_facing_camera(world_, webcam_, distance, right, up, roll);
  const auto& skin = kSkinTones[rng_.below(kSkinTones.size())];
  hand_.show(r.fingers_shown, pose, skin);
}

void SimulatedCardOperator::end_request() { hand_.hide(); }

}  // namespace twinrig::sim
