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
#include "twinrig/sim/photometric_camera.hpp"
#include "twinrig/sim/rgbd_renderer.hpp"

namespace twinrig::sim {

/// A colour webcam: the named MJCF camera rendered with ideal colour at every capture.
class SimulatedWebcam : public perception::ColourCamera {
 public:
  /// `photometric`: the webcam's colour model (off by default), seeded by `seed`; before each capture
  /// its auto exposure watches the scene for a few frames, as while the operator holds the gesture.
  /// @throws ModelError if the camera is missing; std::invalid_argument for a bad photometric config.
  SimulatedWebcam(MujocoWorld& world, const std::string& camera, const perception::CameraIntrinsics& k,
                  const RenderSettings& settings = {}, const PhotometricConfig& photometric = {}, std::uint64_t seed = 0);
  std::optional<perception::ColourImage> capture() override;
  perception::CameraIntrinsics intrinsics() const override { return renderer_.intrinsics(); }

 private:
  RgbdRenderer renderer_;
  IdealFrame frame_;
  PhotometricCamera photometric_;
  std::int64_t captures_ = 0;
};

/// The operator: lays the cards out where the seed put them and, asked for a card, raises the hand of
/// models/operator_hand.xml before `webcam` showing the wanted card's number (a fist when it is not
/// among the numbered cards or beyond five), in a pose and skin tone drawn from the seed.
class SimulatedCardOperator : public control::CardOperatorIO {
 public:
  /// `wanted`: the card wanted at each request, in order; `layout`: where the cards go on the table;
  /// `first_showings`: per request, the fingers shown at its first showing (a slip), -1 or absent = the
  /// wanted card's number. Puts every card on the shelf and hides the hand. @throws ModelError for a
  /// missing hand or camera.
  SimulatedCardOperator(MujocoWorld& world, std::string webcam, std::vector<std::string> wanted, std::vector<CardPose> layout,
                        std::uint64_t seed, std::vector<int> first_showings = {});

  void lay_out_cards() override;
  void ask_for_card(const std::vector<std::string>& numbered_labels) override;
  /// The same count again, from a new pose of the same hand.
  void ask_again() override;
  void end_request() override;

  /// What the operator did at each request (for the scorer).
  struct Request {
    std::string wanted;      ///< "" once the operator has no more wishes
    int fingers_shown = 0;   ///< the wanted card's number (0: a fist, not offered)
    int first_showing = -1;  ///< fingers shown at the first showing instead (a slip), -1 none
    int times_shown = 0;     ///< 1 + the times the program asked again
    std::size_t skin = 0;    ///< index of the skin tone (kept when asked again)
  };
  const std::vector<Request>& requests() const { return requests_; }

 private:
  MujocoWorld& world_;
  std::string webcam_;
  std::vector<std::string> wanted_;
  std::vector<int> first_showings_;
  std::vector<CardPose> layout_;
  OperatorHand hand_;
  perception::SplitMix64 rng_;
  std::vector<Request> requests_;

  void raise_hand(Request& r);
};

}  // namespace twinrig::sim
