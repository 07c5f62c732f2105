#pragma once
// The simulated suction cup on the manipulator's platform. A part is held by a weld equality that
// the model declares inactive (`suction_<part body>`, body1 = the cup's body, body2 = the part) and
// the device switches on when the cup has sealed on the part's top face and the vacuum has built up.
#include <cstdint>
#include <string>
#include <vector>

#include "twinrig/control/suction_io.hpp"
#include "twinrig/sim/mujoco_world.hpp"

namespace twinrig::sim {

/// Cup and ejector numbers. The bellows is not a contact geom: its compliance is the seal window
/// (lip from `seal_above_m` above the part's face to `seal_below_m` pressed into it).
struct SuctionCupConfig {
  std::string lip_site = "tcp";         ///< site at the centre of the cup's lip
  std::vector<std::string> parts;       ///< bodies the cup can pick; each needs weld `suction_<body>`
  double cup_radius_m = 0.010;          ///< the lip must lie this far inside the part's face
  double seal_above_m = 0.002;
  double seal_below_m = 0.005;
  double max_tilt_rad = 0.17;           ///< face normal vs the cup axis (about 10 deg)
  double supply_vacuum_pa = 6.0e4;      ///< ejector's vacuum on a sealed cup
  double rise_time_s = 0.03;            ///< first-order time constant of the vacuum, sealed
  double release_time_s = 0.02;         ///< time constant of the vacuum decaying once the valve closes
  double hold_vacuum_pa = 2.0e4;        ///< vacuum switch set point; the weld holds above it
};

/// The gripper as a device. Each physics step: before_step() (vacuum dynamics, seal, weld), then
/// MujocoWorld::step().
class SimulatedSuctionCup : public control::SuctionIO {
 public:
  /// @throws ModelError naming the missing site, body or weld equality.
  SimulatedSuctionCup(MujocoWorld& world, SuctionCupConfig config);

  control::SuctionReading read() override;
  void write(bool vacuum_on) override { valve_open_ = vacuum_on; }
  void before_step();

  /// Index into config().parts of the part held now, -1 for none (ground truth for scoring).
  int held_part() const { return held_; }
  const SuctionCupConfig& config() const { return config_; }

 private:
  int sealed_part() const;
  void attach(int part);
  void release();

  MujocoWorld& world_;
  SuctionCupConfig config_;
  int lip_site_ = -1, cup_body_ = -1;
  std::vector<int> part_body_, part_geom_, part_weld_;
  bool valve_open_ = false;
  double vacuum_pa_ = 0.0;
  int held_ = -1;
};

}  // namespace twinrig::sim
