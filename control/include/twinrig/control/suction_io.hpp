#pragma once
// The manipulator's suction gripper as its controller sees it: a vacuum ejector switched by a
// solenoid valve and a vacuum sensor behind the cup. The simulated cup (sim/) and a hardware driver
// implement the same interface.
namespace twinrig::control {

/// One reading of the gripper.
struct SuctionReading {
  double time = 0.0;        ///< s
  double vacuum_pa = 0.0;   ///< pressure below atmosphere behind the cup, Pa (0 = none)
  bool part_held = false;   ///< the vacuum switch: vacuum above its set point
};

/// The gripper's device interface; neither call allocates or throws.
class SuctionIO {
 public:
  virtual ~SuctionIO() = default;
  virtual SuctionReading read() = 0;
  /// Opens (true) or closes the ejector's valve until the next write.
  virtual void write(bool vacuum_on) = 0;
};

}  // namespace twinrig::control
