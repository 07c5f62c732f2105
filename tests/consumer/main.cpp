// Uses one public function of the component it links: perception's pinhole model or control's kinematics.
#include <cstdio>
#ifdef TWINRIG_CONSUMER_CONTROL
#include "twinrig/control/quintic_trajectory.hpp"
#else
#include "twinrig/perception/camera_intrinsics.hpp"
#endif

int main() {
#ifdef TWINRIG_CONSUMER_CONTROL
  const twinrig::control::QuinticTrajectory q({0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, 2.0);
  std::printf("%.3f\n", q.at(1.0).position);
#else
  const auto k = twinrig::perception::xtion_table1_intrinsics();
  const auto p = k.project({0.1, 0.0, 1.0});
  std::printf("%.3f %.3f\n", p.x(), p.y());
#endif
  return 0;
}
