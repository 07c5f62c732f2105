// `twinrig calibrate camera` on the twin's own recordings: known, non-default parameters recorded and
// calibrated back; bad recordings; the preset file it writes read back by a scenario.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "calibration/camera_calibration.hpp"
#include "core/schema.hpp"
#include "run_test_support.hpp"
#include "sanitizer_budget.hpp"
#include "still_scene.hpp"
#include "twinrig/scenarios/scenario.hpp"
#include "twinrig/sim/photometric_camera.hpp"
#include "twinrig/sim/structured_light.hpp"

using namespace twinrig;
namespace fs = std::filesystem;

namespace {

constexpr int kW = 320, kH = 240;
using test_scenes::record_still;
using Scene = test_scenes::StillScene;
Scene still_scene() { return test_scenes::still_scene(kW, kH); }
std::vector<perception::RgbdFrame> record(const Scene& scene, const sim::PhotometricConfig& photometric, const sim::StructuredLightConfig& sensor,
                                          int frames, std::uint64_t seed) {
  return record_still(scene, photometric, sensor, frames, seed);
}

const scenarios::FittedValue& value(const scenarios::CameraCalibration& cal, const std::string& key) {
  for (const auto& v : cal.values)
    if (v.key == key) return v;
  throw std::runtime_error("no fitted value " + key);
}

struct TruthSet {
  double full_well, read_noise, red_response, blue_response, tone_contrast;
  double axial_sigma, axial_quadratic;
  double flicker_fraction, flicker_quadratic, flicker_dropout;
};

}  // namespace

// Several known parameter sets, each away from the base preset the fit starts from, recorded by the twin
// and calibrated back: the identifiable ones within 10 % (issue 27, item 2).
TEST(CameraCalibration, RecoversKnownParametersFromTheTwinsRecordings) {
  const Scene scene = still_scene();
  const std::vector<TruthSet> sets = {
      {4000, 10, 0.7, 0.45, -0.2, 0.0020, 0.0030, 0.02, 0.004, 0.3},
      {1200, 0, 1.3, 0.30, -0.6, 0.0008, 0.0040, 0.05, 0.0, 0.6},
      {8000, 30, 0.9, 0.60, 0.2, 0.0030, 0.0015, 0.0, 0.01, 0.45},
  };
  for (std::size_t i = 0; i < static_cast<std::size_t>(test::repetitions(static_cast<int>(sets.size()))); ++i) {
    const TruthSet& t = sets[i];
    sim::PhotometricConfig truth = sim::photometric_preset("kinect_v1");
    truth.auto_exposure = false;
    truth.full_well_e = t.full_well, truth.read_noise_e = t.read_noise;
    truth.channel_response = {t.red_response, 1.0, t.blue_response};
    truth.tone_contrast = t.tone_contrast;
    sim::StructuredLightConfig sensor;
    sensor.ir_focal_px = 591;
    sensor.axial_sigma_m = t.axial_sigma, sensor.axial_quadratic_per_m = t.axial_quadratic;
    sensor.flicker_fraction = t.flicker_fraction, sensor.flicker_quadratic_per_m2 = t.flicker_quadratic, sensor.flicker_dropout = t.flicker_dropout;
    const auto frames = record(scene, truth, sensor, 30, 7 + i);

    scenarios::CameraCalibrationParams params;
    params.base_photometric = sim::photometric_preset("kinect_v1");
    params.base_sensor.ir_focal_px = 591;
    const scenarios::CameraCalibration cal = scenarios::calibrate_camera(frames, params, "twin set " + std::to_string(i));
    SCOPED_TRACE("set " + std::to_string(i));
    // Still: all but the bands' edges, where the lateral noise makes the depth jump (and 5 px around them).
    EXPECT_GT(cal.recording.static_fraction, 0.2);
    const auto near = [&](const std::string& key, double want, double rel) {
      const double got = value(cal, key).value;
      std::cout << "set " << i << "  " << key << ": true " << want << ", fitted " << got << " +- " << value(cal, key).sd << "\n";
      EXPECT_NEAR(got, want, rel * std::abs(want)) << key;
    };
    near("photometric.full_well", t.full_well, 0.10);
    near("photometric.channel_response[0]", t.red_response, 0.10);
    near("photometric.channel_response[2]", t.blue_response, 0.10);
    std::cout << "set " << i << "  tone_contrast: true " << t.tone_contrast << ", fitted " << value(cal, "photometric.tone_contrast").value << " +- "
              << value(cal, "photometric.tone_contrast").sd << "; read_noise " << value(cal, "photometric.read_noise").value << " +- "
              << value(cal, "photometric.read_noise").sd << "; still " << cal.recording.static_fraction << "\n";
    for (std::size_t b = 0; b < cal.recording.depth.size(); ++b)
      if (cal.recording.depth[b].pixels > 0)
        std::cout << "   depth " << cal.recording.depth[b].lo_m << " m: " << cal.recording.depth[b].pixels << " px, sd " << cal.recording.depth[b].sd_m
                  << " twin " << cal.twin.depth[b].pixels << " px, " << cal.twin.depth[b].sd_m << "\n";
    EXPECT_NEAR(value(cal, "photometric.tone_contrast").value, t.tone_contrast, 0.1);
    // The depth noise's floor trades against the lateral noise where the surfaces do not separate them: then
    // the fit must say so and give a spread that covers the truth.
    // A flickering share of 0 is a bound, not a value: the fit must come within 2 sd (and 0.005) of it.
    for (const auto& [key, want] : {std::pair<std::string, double>{"sensor.axial_sigma", t.axial_sigma},
                                    {"sensor.axial_quadratic", t.axial_quadratic},
                                    {"sensor.flicker_fraction", t.flicker_fraction},
                                    {"sensor.flicker_quadratic", t.flicker_quadratic},
                                    {"sensor.flicker_dropout", t.flicker_dropout}}) {
      const scenarios::FittedValue& v = value(cal, key);
      std::cout << "set " << i << "  " << key << ": true " << want << ", fitted " << v.value << " +- " << v.sd << (v.identifiable ? "" : " (not identifiable)") << "\n";
      const double floor = key.starts_with("sensor.flicker_fraction") ? 0.005 : key.starts_with("sensor.flicker_quadratic") ? 0.0005 : 0.0;
      if (v.identifiable && want > 0) EXPECT_NEAR(v.value, want, 0.10 * want) << key;
      else EXPECT_LE(std::abs(v.value - want), 2.0 * v.sd + 0.10 * want + floor) << key;
    }
    std::cout << "set " << i << "  lateral_sigma " << value(cal, "sensor.lateral_sigma").value << " +- " << value(cal, "sensor.lateral_sigma").sd << "\n";
    std::cout << "set " << i << "  worst bins: colour " << cal.colour_worst_bin << ", depth " << cal.depth_worst_bin << ", " << cal.seconds << " s\n";
    EXPECT_LT(cal.colour_worst_bin, 0.10);
    EXPECT_LT(cal.depth_worst_bin, 0.10);
  }
}

// A camera that moves leaves no still pixels: a clear error, not a fit to motion.
TEST(CameraCalibration, AMovingCameraIsAnError) {
  Scene scene = still_scene();
  sim::PhotometricConfig c = sim::photometric_preset("kinect_v1");
  c.auto_exposure = false;
  std::vector<perception::RgbdFrame> frames;
  for (int f = 0; f < 12; ++f) {
    Scene shifted = scene;
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u)
        for (int ch = 0; ch < 3; ++ch) shifted.colour.at(u, v, ch) = scene.colour.at((u + 5 * f) % kW, (v + 3 * f) % kH, ch);
    auto one = record(shifted, c, {}, 1, 1);
    one[0].index = f;
    frames.push_back(std::move(one[0]));
  }
  try {
    scenarios::calibrate_camera(frames, {}, "moving.dump");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("moving.dump: only"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("standing still"), std::string::npos) << e.what();
  }
  frames.resize(5);
  try {
    scenarios::calibrate_camera(frames, {}, "short.dump");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("short.dump: 5 frames"), std::string::npos) << e.what();
  }
}

// The noise correlation between channels: none where each channel has its own noise, the shared share where
// red and green carry a common term (variance 4 each, shared 4: 4 / (8 + 1/12 of rounding) = 0.495).
TEST(CameraCalibration, MeasuresTheNoiseCorrelationBetweenChannels) {
  std::uint64_t state = 12345;
  const auto normal = [&state] {  // splitmix64 and Box-Muller: the same draws on every standard library
    const auto next = [&state] {
      std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
      z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL, z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
      return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
    };
    const double u = std::max(next(), 1e-300), v = next();
    return std::sqrt(-2 * std::log(u)) * std::cos(6.283185307179586 * v);
  };
  for (const double shared : {0.0, 2.0}) {
    std::vector<perception::RgbdFrame> frames(20);
    for (auto& f : frames) {
      f.colour = perception::ColourImage(64, 64, 3);
      for (int v = 0; v < 64; ++v)
        for (int u = 0; u < 64; ++u) {
          const double level = 80 + 2 * u, common = shared * normal();
          for (int ch = 0; ch < 3; ++ch) {
            const double own = (ch < 2 ? std::sqrt(8.0 - shared * shared) : 2.0) * normal();
            f.colour.at(u, v, ch) = static_cast<std::uint8_t>(std::lround(level + own + (ch < 2 ? common : 0.0)));
          }
        }
    }
    const scenarios::StillRecordingNoise r = scenarios::measure_still_recording(frames, {}, "correlated");
    std::int64_t pixels = 0;
    for (const auto& b : r.correlation) {
      if (b.pixels < 500) continue;
      pixels += b.pixels;
      SCOPED_TRACE("shared sd " + std::to_string(shared) + ", green " + std::to_string(b.lo));
      EXPECT_NEAR(b.red_green, shared > 0 ? 0.495 : 0.0, 0.04);
      EXPECT_NEAR(b.red_blue, 0.0, 0.04);
      EXPECT_NEAR(b.green_blue, 0.0, 0.04);
    }
    EXPECT_GT(pixels, 3000);
  }
}

// The preset file holds every key of both models and a scenario's camera.preset reads it back.
TEST(CameraCalibration, ThePresetFileRoundTripsThroughAScenario) {
  sim::PhotometricConfig p = sim::photometric_preset("kinect_v1");
  p.full_well_e = 1234.5, p.read_noise_e = 6.5, p.channel_response = {1.25, 1.0, 0.375}, p.tone_contrast = -0.55;
  p.output_min = 2, p.output_max = 250;
  sim::StructuredLightConfig s;
  s.axial_sigma_m = 0.0021, s.axial_quadratic_per_m = 0.0033, s.lateral_sigma_px = 0.2, s.ir_focal_px = 580;
  s.flicker_fraction = 0.015, s.flicker_quadratic_per_m2 = 0.011, s.flicker_dropout = 0.51;
  const fs::path dir = fs::temp_directory_path() / "twinrig_preset_roundtrip";
  fs::create_directories(dir);
  { std::ofstream(dir / "my_kinect.yaml") << scenarios::camera_preset_yaml(p, s, "test preset"); }
  const scenarios::CameraPreset back = scenarios::read_camera_preset_file(dir / "my_kinect.yaml");
  EXPECT_DOUBLE_EQ(back.photometric.full_well_e, 1234.5);
  EXPECT_DOUBLE_EQ(back.photometric.read_noise_e, 6.5);
  EXPECT_DOUBLE_EQ(back.photometric.channel_response[2], 0.375);
  EXPECT_DOUBLE_EQ(back.photometric.tone_contrast, -0.55);
  EXPECT_EQ(back.photometric.output_min, 2);
  EXPECT_EQ(back.photometric.output_max, 250);
  EXPECT_EQ(back.photometric.pattern, p.pattern);
  EXPECT_TRUE(back.photometric.auto_exposure);
  ASSERT_TRUE(back.sensor);
  EXPECT_DOUBLE_EQ(back.sensor->axial_sigma_m, 0.0021);
  EXPECT_DOUBLE_EQ(back.sensor->lateral_sigma_px, 0.2);
  EXPECT_DOUBLE_EQ(back.sensor->ir_focal_px, 580);
  EXPECT_DOUBLE_EQ(back.sensor->flicker_fraction, 0.015);
  EXPECT_DOUBLE_EQ(back.sensor->flicker_quadratic_per_m2, 0.011);
  EXPECT_DOUBLE_EQ(back.sensor->flicker_dropout, 0.51);

  // A scenario names it; its own sensor keys change single values of it.
  std::ifstream in(fs::path(TWINRIG_SOURCE_DIR) / "scenarios" / "squeeze_plastic.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string model_dir = (fs::path(TWINRIG_SOURCE_DIR) / "scenarios").string() + "/";
  for (std::size_t at = text.find("model: "); at != std::string::npos; at = std::string::npos) text.insert(at + 7, model_dir);
  const std::size_t photometric = text.find("photometric: {preset: kinect_v1}");
  ASSERT_NE(photometric, std::string::npos);
  text.replace(photometric, std::string("photometric: {preset: kinect_v1}").size(), "preset: my_kinect.yaml");
  { std::ofstream(dir / "scenario.yaml") << text; }
  const scenarios::Scenario sc = scenarios::load_scenario(dir / "scenario.yaml");
  EXPECT_DOUBLE_EQ(sc.camera.photometric.full_well_e, 1234.5);
  EXPECT_DOUBLE_EQ(sc.camera.sensor.axial_quadratic_per_m, 0.0033);
  EXPECT_DOUBLE_EQ(sc.camera.sensor.ir_focal_px, 591);  // the scenario's own sensor key
  EXPECT_DOUBLE_EQ(sc.camera.sensor.min_range_m, 0.4);

  // A preset file with an unknown key names the file and the key.
  { std::ofstream(dir / "bad.yaml") << "photometric:\n  full_wel: 3\n"; }
  try {
    scenarios::read_camera_preset_file(dir / "bad.yaml");
    FAIL() << "no error";
  } catch (const scenarios::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml:2: unknown key 'photometric.full_wel'"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// The command on a MuJoCo-rendered still scene: camera_table recorded by the twin's camera as a fakenect dump
// with a preset file of known, non-default colour and depth parameters, then `twinrig calibrate camera` on
// the dump: exit 0, every file written, the colour parameters back within 10 %, a bad folder refused.
TEST(CameraCalibration, TheCommandCalibratesATwinRecordedFakenectDump) {
  const fs::path dir = test::temp("calibrate", "dump");
  fs::create_directories(dir);
  {
    std::ofstream(dir / "truth.yaml") << "photometric:\n  auto_exposure: false\n  full_well: 3000\n  read_noise: 12\n"
                                         "  channel_response: [0.8, 1, 0.5]\n  pattern: grbg\n  tone_contrast: -0.3\n"
                                         "sensor:\n  axial_sigma: 0.0018\n  axial_quadratic: 0.0025\n";
  }
  const std::string bin = TWINRIG_BINARY;
  const auto [run_out, run_status] = test::shell(bin + " run " + (test::kSource / "scenarios/camera_table.yaml").string() + " --set camera.preset=" +
                                                 (dir / "truth.yaml").string() + " --record-format fakenect --out " + (dir / "run").string());
  ASSERT_EQ(run_status, 0) << run_out;
  const auto [out, status] = test::shell(bin + " calibrate camera " + (dir / "run" / "fakenect").string() + " --out " + (dir / "cal").string());
  ASSERT_EQ(status, 0) << out;
  for (const char* f : {"preset.yaml", "report.json", "still_pixels.png", "noise_colour.png", "noise_depth.png"})
    EXPECT_TRUE(fs::exists(dir / "cal" / f)) << f;
  const scenarios::CameraPreset fitted = scenarios::read_camera_preset_file(dir / "cal" / "preset.yaml");
  std::cout << out;
  EXPECT_NEAR(fitted.photometric.full_well_e, 3000, 300);
  EXPECT_NEAR(fitted.photometric.channel_response[0], 0.8, 0.08);
  EXPECT_NEAR(fitted.photometric.channel_response[2], 0.5, 0.05);
  EXPECT_NEAR(fitted.photometric.tone_contrast, -0.3, 0.1);
  ASSERT_TRUE(fitted.sensor);
  // One table plane: the depth model's values are reported, within their spread of the truth.
  EXPECT_NEAR(fitted.sensor->axial_quadratic_per_m, 0.0025, 0.0008);

  const auto [bad, bad_status] = test::shell(bin + " calibrate camera " + dir.string() + " --out " + (dir / "cal2").string());
  EXPECT_EQ(bad_status, 2);
  EXPECT_NE(bad.find("neither a fakenect dump (no INDEX.txt) nor a TUM-layout folder (no rgb.txt)"), std::string::npos) << bad;
  fs::remove_all(dir);
}

// The real Kinect's still dump (../shared/real/kinect_fakenect_static, OpenISS, Apache-2.0) through the command:
// its depth noise within the 15 % target in every bin, its colour no worse than measured (28.8 % on 2026-12-24:
// the chip's channel mixing, which the model lacks; docs/camera_model.md), and what the report shows of the
// device: its 1-254 output range and its channels' correlated noise, which the twin's frames do not have.
TEST(CameraCalibrationReal, TheRealKinectDumpKeepsItsFigures) {
  const fs::path dump = test::kSource / ".." / "shared" / "real" / "kinect_fakenect_static";
  if (!fs::is_directory(dump)) GTEST_SKIP() << dump << " not found: the real Kinect check needs ../shared/real beside the project";
  const fs::path dir = test::temp("calibrate", "real");
  const auto [out, status] = test::shell(std::string(TWINRIG_BINARY) + " calibrate camera " + dump.string() + " --out " + dir.string());
  ASSERT_EQ(status, 0) << out;
  std::cout << out;
  std::ifstream in(dir / "report.json");
  const nlohmann::json report = nlohmann::json::parse(in);
  EXPECT_LE(report.at("depth_worst_bin").get<double>(), 0.15);
  EXPECT_LE(report.at("colour_worst_bin").get<double>(), 0.30);
  for (const auto& range : report.at("recording").at("output_range")) EXPECT_EQ(range, nlohmann::json::array({1, 254}));
  double recording_bright = 0, twin_strongest = 0;
  for (const auto& b : report.at("recording").at("channel_correlation"))
    if (b.at("pixels").get<int>() >= 200 && b.at("green_levels")[0].get<double>() >= 192)
      recording_bright = std::max(recording_bright, b.at("red_green").get<double>());
  for (const auto& b : report.at("twin").at("channel_correlation"))
    if (b.at("pixels").get<int>() >= 200)
      for (const char* pair : {"red_green", "red_blue", "green_blue"}) twin_strongest = std::max(twin_strongest, std::abs(b.at(pair).get<double>()));
  EXPECT_GT(recording_bright, 0.3);
  EXPECT_LT(twin_strongest, 0.05);
  fs::remove_all(dir);
}
