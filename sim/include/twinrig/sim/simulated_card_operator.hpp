#pragma once
// The card rig's webcam and operator as simulated devices: what the pick-and-place program
// (apps::CardPickAndPlace) talks to through perception::ColourCamera and control::CardOperatorIO.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "twinrig/control/card_operator_io.hpp"
#include "twinrig/perception/colour_camera.hpp"
#include "twinrig/perception/random.hpp"
#include "twinrig/sim/card_layout.hpp"
#include "twinrig/sim/operator_hand.hpp"
#include "twinrig/sim/rgbd_renderer.hpp"

namespace twinrig::sim {

/// A colour webcam: the named MJCF camera rendered with ideal colour at every capture.
class SimulatedWebcam : public perception::ColourCamera {
 public:
  /// @throws ModelError if the camera is missing.
  SimulatedWebcam(MujocoWorld& world, const std::string& camera, const perception::CameraIntrinsics& k,
                  const RenderSettings& settings = {});
  std::optional<perception::ColourImage> capture() override;
  perception::CameraIntrinsics intrinsics() const override { return renderer_.intrinsics(); }

 private:
  RgbdRenderer renderer_;
  IdealFrame frame_;
};

/// The operator: lays the cards out where the seed put them and, asked for a card, raises the hand of
/// models/operator_hand.xml before `webcam` showing the wanted card's number (a fist when it is not
/// among the numbered cards or beyond five), in a pose and skin tone drawn from the seed.
class SimulatedCardOperator : public control::CardOperatorIO {
 public:
  /// `wanted`: the card wanted at each request, in order; `layout`: where the cards go on the table.
  /// Puts every card on the shelf and hides the hand. @throws ModelError for a missing hand or camera.
  SimulatedCardOperator(MujocoWorld& world, std::string webcam, std::vector<std::string> wanted, std::vector<CardPose> layout,
                        std::uint64_t seed);

  void lay_out_cards() override;
  void ask_for_card(const std::vector<std::string>& numbered_labels) override;
  void end_request() override;

  /// What the operator did at each request (for the scorer).
  struct Request {
    std::string wanted;      ///< "" once the operator has no more wishes
    int fingers_shown = 0;
  };
  const std::vector<Request>& requests() const { return requests_; }

 private:
  MujocoWorld& world_;
  std::string webcam_;
  std::vector<std::string> wanted_;
  std::vector<CardPose> layout_;
  OperatorHand hand_;
  perception::SplitMix64 rng_;
  std::vector<Request> requests_;
};

}  // namespace twinrig::sim
