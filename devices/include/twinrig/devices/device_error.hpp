#pragma once
#include <stdexcept>
#include <string>

namespace twinrig::devices {

/// A device that cannot be used: absent, busy, not streaming within its timeout, or a backend this
/// build does not have. The message names the device ("Kinect 0", "Xtion", "webcam /dev/video0").
class DeviceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Which device backends this build has (each is compiled only when its driver library was found).
bool have_libfreenect();
bool have_openni2();

}  // namespace twinrig::devices
