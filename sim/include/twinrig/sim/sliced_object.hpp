#pragma once
// The deformable object of the squeeze models (models/squeeze_*.xml): a row of box slices slice_0 ..
// slice_<n-1> along its own y axis (the squeeze axis), joined by slide joints gap_1 .. gap_<n-1>, on the
// free joint object_free, coloured by the material `object`. What the squeeze scenarios change in the
// model and read back as truth; the springs between the slices are sim::ElastoPlasticJoints.
#include <Eigen/Dense>

#include <array>
#include <string>
#include <vector>

#include "twinrig/sim/mujoco_world.hpp"

namespace twinrig::sim {

class SlicedObject {
 public:
  /// @throws ModelError for fewer than two slices or a missing slice_0 geom.
  explicit SlicedObject(MujocoWorld& world);

  const std::vector<int>& slices() const { return slices_; }          ///< body ids, slice_0 first
  const std::vector<std::string>& joints() const { return joints_; }  ///< gap_1 .. gap_<n-1>
  /// Locks the slices together by stiff joint limits, solved implicitly (a rigid object).
  void lock();
  /// The colour (linear RGB 0..1) of the material `object`, when the model has it.
  void set_colour(const std::array<double, 3>& rgb);
  /// Moves the object by (dx, dy) m in the world's x-y plane and turns it by `yaw_rad` about the vertical
  /// through its centre (edits qpos; call MujocoWorld::forward() after).
  void displace(double dx_m, double dy_m, double yaw_rad);
  /// Length along its own y axis, from slice_0's outer face to the last slice's outer face (m).
  double length() const;
  /// The centre of its top face (world, m).
  Eigen::Vector3d top_centre() const;

 private:
  MujocoWorld& world_;
  std::vector<int> slices_;
  std::vector<std::string> joints_;
  int slice_geom_ = -1;
  double slice_half_ = 0;  // half thickness of a slice along y
};

/// Every light's diffuse intensity and the headlight's ambient and diffuse times `factor`.
void scale_lights(MujocoWorld& world, double factor);

}  // namespace twinrig::sim
