#pragma once
// The camera the frame benchmarks measure: camera_table's Xtion with the Table 1 intrinsics (no
// distortion), raw 11-bit depth, every sensor effect on, seed 1; with `photometric`, the Xtion's colour
// model as the scenarios run it.
#include "twinrig/perception/camera_intrinsics.hpp"
#include "twinrig/sim/simulated_camera.hpp"

namespace twinrig::bench {

inline sim::SimulatedCameraConfig xtion_table1_camera(bool shadows, bool photometric = false) {
  sim::SimulatedCameraConfig c;
  c.camera = "xtion";
  c.intrinsics = perception::xtion_table1_intrinsics();
  c.intrinsics.k1 = c.intrinsics.k2 = 0;
  c.depth_format = perception::DepthFormat::kRaw11;
  c.seed = 1;
  c.render.shadows = shadows;
  if (photometric) c.photometric = sim::photometric_preset("xtion");
  return c;
}

}  // namespace twinrig::bench
