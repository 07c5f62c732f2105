#pragma once
// Small MJCF worlds written to temporary files for the sim tests.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "twinrig/perception/camera_intrinsics.hpp"

namespace twinrig::test {

inline std::filesystem::path write_model(const std::string& name, const std::string& xml) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("twinrig_" + name + "_" + std::to_string(::getpid()) + ".xml");
  std::ofstream(path) << xml;
  return path;
}

/// A camera at the origin looking down -z (MuJoCo default camera axes) at a wide box whose top
/// face is at z = -distance, and optional marker spheres given as MJCF geom lines.
inline std::string plane_world(double distance, const std::string& extra = "", const std::string& camera_axes = "1 0 0 0 1 0") {
  return "<mujoco><visual><global offwidth='640' offheight='480'/></visual><worldbody>"
         "<light pos='0 0 1' dir='0 0 -1'/>"
         "<geom name='plane' type='box' size='20 20 0.01' pos='0 0 " + std::to_string(-distance - 0.01) + "' rgba='0.7 0.7 0.7 1'/>" +
         extra + "<camera name='cam' pos='0 0 0' xyaxes='" + camera_axes + "'/></worldbody></mujoco>";
}

/// The gesture webcam of models/gesture_stage.xml: 640 x 480, 60 deg horizontal field of view.
inline perception::CameraIntrinsics gesture_webcam() {
  perception::CameraIntrinsics k;
  k.width = 640, k.height = 480;
  k.fx = k.fy = 554.0;
  k.cx = 319.5, k.cy = 239.5;
  return k;
}

}  // namespace twinrig::test
