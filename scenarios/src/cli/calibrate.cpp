// `twinrig calibrate camera`: the twin's colour and depth noise models fitted to a still camera's own
// recording (a fakenect dump, a TUM-layout folder, or a live device), written as a camera preset.
#include <chrono>
#include <iomanip>
#include <iostream>

#include "calibration/camera_calibration.hpp"
#include "cli/command.hpp"
#include "core/schema.hpp"
#include "twinrig/devices/kinect_source.hpp"
#include "twinrig/devices/webcam.hpp"
#include "twinrig/devices/xtion_source.hpp"
#include "twinrig/perception/tum_dataset.hpp"

namespace twinrig::cli {
namespace {

namespace fs = std::filesystem;

// The infrared cameras' focal lengths the shipped scenarios use (docs/camera_model.md, step 5).
constexpr double kKinectIrFocalPx = 591.0, kXtionIrFocalPx = 570.3;

class Calibrate : public Command {
 public:
  CLI::App* add(CLI::App& app) override {
    calibrate_ = app.add_subcommand("calibrate", "Fit the twin's device models to a real device's recording");
    calibrate_->require_subcommand(1);
    camera_ = calibrate_->add_subcommand(
        "camera", "Fit the colour and depth noise models to a still camera's recording: preset.yaml (a scenario's camera.preset), report.json, curves");
    camera_->add_option("recording", recording_, "a fakenect dump (INDEX.txt) or a TUM-layout folder (rgb.txt); or --kinect / --xtion / --webcam")
        ->check(CLI::ExistingDirectory);
    camera_->add_flag("--kinect", kinect_, "frames from a Kinect v1 (libfreenect) for --duration s");
    camera_->add_flag("--xtion", xtion_, "frames from an Xtion (OpenNI2) for --duration s");
    camera_->add_option("--webcam", webcam_, "colour frames from /dev/video<N> for --duration s (no depth)")->check(CLI::NonNegativeNumber);
    camera_->add_option("--duration", duration_s_, "live devices: seconds of frames to take (default 2)")->check(CLI::PositiveNumber);
    camera_->add_option("--base", base_,
                        "the preset whose other parameters the fit keeps: kinect_v1, xtion, webcam or a preset file (default: the device's)");
    camera_->add_option("--max-frames", max_frames_, "frames read from the recording at most (default 60)")->check(CLI::Range(8, 100000));
    camera_->add_option("--out", out_, "output folder (default renders/calibrate/<recording>)");
    camera_->add_option("--seed", seed_, "seed of the twin's noise in the fit (default 1)");
    return calibrate_;
  }

  int run() override {
    const int given = !recording_.empty() + kinect_ + xtion_ + (webcam_ >= 0);
    if (given != 1) throw std::runtime_error("calibrate camera: give exactly one recording: a folder, --kinect, --xtion or --webcam N");
    std::string device = "kinect_v1", name;
    std::vector<perception::RgbdFrame> frames;
    if (!recording_.empty()) {
      name = recording_.filename().empty() ? recording_.parent_path().filename().string() : recording_.filename().string();
      frames = read_recording();
    } else {
      device = xtion_ ? "xtion" : webcam_ >= 0 ? "webcam" : "kinect_v1";
      name = webcam_ >= 0 ? "webcam" + std::to_string(webcam_) : device;
      frames = take_live();
    }
    scenarios::CameraCalibrationParams params;
    params.seed = seed_;
    const std::string base = base_.empty() ? device : base_;
    if (base.ends_with(".yaml")) {
      const scenarios::CameraPreset preset = scenarios::read_camera_preset_file(base);
      params.base_photometric = preset.photometric;
      if (preset.sensor) params.base_sensor = *preset.sensor;
    } else {
      const auto& names = sim::photometric_preset_names();
      if (std::find(names.begin(), names.end(), base) == names.end())
        throw std::runtime_error("calibrate camera --base '" + base + "': expected kinect_v1, xtion, webcam or a preset file (.yaml)");
      params.base_photometric = sim::photometric_preset(base);
      params.base_sensor.ir_focal_px = base == "xtion" ? kXtionIrFocalPx : kKinectIrFocalPx;
    }
    const fs::path out = out_.empty() ? fs::path("renders") / "calibrate" / name : out_;
    const std::string source = recording_.empty() ? name : recording_.string();
    const scenarios::CameraCalibration cal = scenarios::calibrate_camera(frames, params, source);
    scenarios::write_camera_calibration(cal, out, source);
    print(cal, source, out);
    return 0;
  }

 private:
  std::vector<perception::RgbdFrame> read_recording() const {
    std::unique_ptr<perception::RgbdSource> source;
    std::error_code ec;
    if (fs::exists(recording_ / "INDEX.txt", ec)) {
      devices::KinectConfig k;
      k.fakenect_dump = recording_;
      source = std::make_unique<devices::KinectSource>(k);
    } else if (fs::exists(recording_ / "rgb.txt", ec)) {
      source = std::make_unique<perception::TumReplaySource>(recording_);
    } else {
      throw std::runtime_error(recording_.string() + ": neither a fakenect dump (no INDEX.txt) nor a TUM-layout folder (no rgb.txt)");
    }
    std::vector<perception::RgbdFrame> frames;
    while (static_cast<int>(frames.size()) < max_frames_)
      if (auto f = source->next()) frames.push_back(std::move(*f));
      else break;
    return frames;
  }

  std::vector<perception::RgbdFrame> take_live() const {
    std::vector<perception::RgbdFrame> frames;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(duration_s_));
    if (webcam_ >= 0) {
      devices::WebcamConfig w;
      w.device_index = webcam_;
      devices::Webcam cam(w);
      while (std::chrono::steady_clock::now() < end && static_cast<int>(frames.size()) < max_frames_) {
        auto image = cam.capture();
        if (!image) break;
        perception::RgbdFrame f;
        f.index = static_cast<std::int64_t>(frames.size());
        f.intrinsics = cam.intrinsics();
        f.colour = std::move(*image);
        frames.push_back(std::move(f));
      }
      return frames;
    }
    std::unique_ptr<perception::RgbdSource> source;
    if (kinect_) source = std::make_unique<devices::KinectSource>(devices::KinectConfig{});
    else source = std::make_unique<devices::XtionSource>(devices::XtionConfig{});
    while (std::chrono::steady_clock::now() < end && static_cast<int>(frames.size()) < max_frames_)
      if (auto f = source->next()) frames.push_back(std::move(*f));
      else break;
    return frames;
  }

  static void print(const scenarios::CameraCalibration& cal, const std::string& source, const fs::path& out) {
    const auto& r = cal.recording;
    std::cout << source << ": " << r.frames << " frames " << r.width << "x" << r.height << ", " << std::fixed << std::setprecision(1)
              << 100.0 * r.static_fraction << " % still pixels\n";
    for (const auto& v : cal.values) {
      if (v.key.ends_with("fit_evaluations")) continue;
      std::cout << "  " << std::left << std::setw(36) << v.key << std::right << std::defaultfloat << std::setprecision(4) << v.value;
      if (v.sd > 0) std::cout << " +- " << std::setprecision(2) << v.sd;
      if (!v.identifiable) std::cout << "  (not identifiable from this recording)";
      std::cout << "\n";
    }
    std::cout << std::fixed << std::setprecision(1) << "  colour noise, twin against recording: worst bin " << 100.0 * cal.colour_worst_bin << " %\n";
    // The strongest noise correlation between two channels (bins of 200 pixels or more): the twin's are
    // independent, a camera that mixes them on the chip is not.
    const auto strongest = [](const scenarios::StillRecordingNoise& m) {
      std::pair<double, std::string> best{0.0, "none"};
      for (const auto& b : m.correlation) {
        if (b.pixels < 200) continue;
        for (const auto& [value, pair] : {std::pair<double, const char*>{b.red_green, "red-green"}, {b.red_blue, "red-blue"}, {b.green_blue, "green-blue"}})
          if (std::abs(value) > std::abs(best.first))
            best = {value, std::string(pair) + " at green " + std::to_string(static_cast<int>(b.lo)) + "-" + std::to_string(static_cast<int>(b.hi))};
      }
      return best;
    };
    const auto [rec_corr, rec_where] = strongest(r);
    const auto [twin_corr, twin_where] = strongest(cal.twin);
    std::cout << std::showpos << std::setprecision(2) << "  noise correlation between channels, strongest: recording " << rec_corr << " (" << rec_where
              << "), twin " << twin_corr << " (" << twin_where << ")\n" << std::noshowpos << std::setprecision(1);
    if (r.has_depth) std::cout << "  depth noise, twin against recording: worst bin " << 100.0 * cal.depth_worst_bin << " %\n";
    std::cout << "  " << std::setprecision(2) << cal.seconds << " s -> " << (out / "preset.yaml").string() << ", report.json, still_pixels.png, noise_colour.png"
              << (r.has_depth ? ", noise_depth.png" : "") << "\n";
  }

  CLI::App* calibrate_ = nullptr;
  CLI::App* camera_ = nullptr;
  fs::path recording_, out_;
  bool kinect_ = false, xtion_ = false;
  int webcam_ = -1;
  double duration_s_ = 2.0;
  std::string base_;
  int max_frames_ = 60;
  std::uint64_t seed_ = 1;
};

}  // namespace

std::unique_ptr<Command> calibrate_command() { return std::make_unique<Calibrate>(); }

}  // namespace twinrig::cli
