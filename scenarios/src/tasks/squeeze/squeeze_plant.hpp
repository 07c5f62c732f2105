#pragma once
// The squeeze rig's simulated plant from a squeeze scenario: the Barrett hand on the world, the object's
// slices with their material (locked together for a rigid object), placed and lit as the seed says.
// The squeeze task scores it; `twinrig characterise --hand twin` drives its hand live.
#include <cstdint>
#include <memory>

#include "twinrig/scenarios/scenario.hpp"
#include "twinrig/sim/elasto_plastic.hpp"
#include "twinrig/sim/simulated_hand.hpp"
#include "twinrig/sim/sliced_object.hpp"

namespace twinrig::scenarios {

class SqueezePlant {
 public:
  /// @throws sim::ModelError when the model lacks the hand's or the object's names.
  SqueezePlant(const SqueezeTask& task, std::uint64_t seed, sim::MujocoWorld& world);
  /// Call after every physics step (the springs' return mapping).
  void after_step();

  sim::SimulatedHand& hand() { return hand_; }
  const sim::SlicedObject& object() const { return object_; }

 private:
  sim::SimulatedHand hand_;
  sim::SlicedObject object_;
  std::unique_ptr<sim::ElastoPlasticJoints> springs_;
};

}  // namespace twinrig::scenarios
