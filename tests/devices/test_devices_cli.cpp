// `twinrig characterise` with a device source, in both builds: absent devices and bad source options are
// one clear line and exit status 2.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "twinrig/devices/device_error.hpp"

namespace fs = std::filesystem;

namespace {

struct CliRun {
  int status = -1;
  std::string err;
};

CliRun run_twinrig(const std::string& args) {
  const fs::path err = fs::temp_directory_path() / ("twinrig_devices_cli_" + std::to_string(::getpid()) + ".txt");
  const std::string cmd = std::string(TWINRIG_BINARY) + " " + args + " >/dev/null 2>" + err.string();
  const int raw = std::system(cmd.c_str());
  std::ifstream in(err);
  CliRun r{WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>())};
  fs::remove(err);
  return r;
}

}  // namespace

TEST(CharacteriseCli, AbsentKinectIsExitTwoNamingTheDevice) {
  const CliRun r = run_twinrig("characterise --kinect --duration 2 --device-timeout 1 --click 320,240 --trial 0,1,2");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("Kinect 0"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line: " << r.err;
}

TEST(CharacteriseCli, AbsentXtionIsExitTwoNamingTheDevice) {
  const CliRun r = run_twinrig("characterise --xtion --duration 2 --device-timeout 1 --click 320,240 --trial 0,1,2");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("Xtion"), std::string::npos) << r.err;
  if (!twinrig::devices::have_openni2()) {
    EXPECT_NE(r.err.find("built without OpenNI2"), std::string::npos) << r.err;
  }
}

TEST(CharacteriseCli, OneSourceAndALiveDurationAreRequired) {
  CliRun r = run_twinrig("characterise --click 320,240 --trial 0,1,2");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("exactly one source"), std::string::npos) << r.err;
  r = run_twinrig("characterise some/footage --kinect --click 320,240 --trial 0,1,2");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("exactly one source"), std::string::npos) << r.err;
  r = run_twinrig("characterise --kinect --click 320,240 --trial 0,1,2");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("--duration"), std::string::npos) << r.err;
}

TEST(CharacteriseCli, AFolderThatIsNoFakenectDumpIsExitTwoNamingIt) {
  const fs::path dir = fs::temp_directory_path() / ("twinrig_devices_nodump_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const CliRun r = run_twinrig("characterise --fakenect " + dir.string() + " --click 320,240 --trial 0,1,2");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find(dir.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(twinrig::devices::have_libfreenect() ? "INDEX.txt" : "built without libfreenect"), std::string::npos) << r.err;
  fs::remove_all(dir);
}
