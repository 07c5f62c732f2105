#include "twinrig/sim/simulated_card_operator.hpp"

#include <algorithm>
#include <stdexcept>

namespace twinrig::sim {
namespace {

// Skin tones of the operator, light to dark (linear RGB 0..1), one drawn per request.
constexpr std::array<std::array<double, 3>, 5> kSkinTones{{{0.93, 0.76, 0.65}, {0.85, 0.64, 0.50}, {0.72, 0.52, 0.38},
                                                           {0.55, 0.37, 0.25}, {0.36, 0.23, 0.15}}};

}  // namespace

SimulatedWebcam::SimulatedWebcam(MujocoWorld& world, const std::string& camera, const perception::CameraIntrinsics& k,
                                 const RenderSettings& settings, const PhotometricConfig& photometric, std::uint64_t seed)
    : renderer_(world, camera, k, settings), photometric_(photometric, seed) {}

std::optional<perception::ColourImage> SimulatedWebcam::capture() {
  // Frames the auto exposure watches before the one taken (gesture_counting's figure).
  constexpr int kSettleFrames = 10;
  renderer_.render(frame_);
  perception::ColourImage image = frame_.colour;
  photometric_.settle_exposure(image, kSettleFrames);
  photometric_.apply(image, captures_++, renderer_.intrinsics().fx);
  return image;
}

SimulatedCardOperator::SimulatedCardOperator(MujocoWorld& world, std::string webcam, std::vector<std::string> wanted,
                                             std::vector<CardPose> layout, std::uint64_t seed, std::vector<int> first_showings)
    : world_(world), webcam_(std::move(webcam)), wanted_(std::move(wanted)), first_showings_(std::move(first_showings)),
      layout_(std::move(layout)), hand_(world), rng_(seed) {
  for (int k : first_showings_)
    if (k < -1 || k > 5) throw std::invalid_argument("SimulatedCardOperator: a first showing must be -1 or 0..5 fingers");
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
  if (requests_.size() < first_showings_.size()) r.first_showing = first_showings_[requests_.size()];
  requests_.push_back(r);
  raise_hand(requests_.back());
}

void SimulatedCardOperator::ask_again() {
  if (requests_.empty()) throw std::logic_error("SimulatedCardOperator::ask_again before any ask_for_card");
  raise_hand(requests_.back());
}

// A new pose drawn from the seed; the skin tone is drawn at the request's first showing and kept.
void SimulatedCardOperator::raise_hand(Request& r) {
  // In this order: distance, right, up, roll (a call's arguments have no order of evaluation).
  const double distance = 0.55 + 0.05 * rng_.uniform(-1.0, 1.0), right = 0.04 * rng_.uniform(-1.0, 1.0);
  const double up = -0.04 + 0.02 * rng_.uniform(-1.0, 1.0), roll = 0.3 * rng_.uniform(-1.0, 1.0);
  const OperatorHandPose pose = hand_facing_camera(world_, webcam_, distance, right, up, roll);
  if (r.times_shown++ == 0) r.skin = rng_.below(kSkinTones.size());
  hand_.show(r.times_shown == 1 && r.first_showing >= 0 ? r.first_showing : r.fingers_shown, pose, kSkinTones[r.skin]);
}

void SimulatedCardOperator::end_request() { hand_.hide(); }

}  // namespace twinrig::sim
