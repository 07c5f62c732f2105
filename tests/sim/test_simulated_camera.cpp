#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "test_models.hpp"
#include "twinrig/perception/tum_dataset.hpp"
#include "twinrig/sim/simulated_camera.hpp"

using namespace twinrig;
namespace fs = std::filesystem;

namespace {

const std::string kTable = std::string(TWINRIG_SOURCE_DIR) + "/models/camera_table.xml";

sim::SimulatedCameraConfig small_camera(std::uint64_t seed) {
  sim::SimulatedCameraConfig c;
  c.camera = "xtion";
  c.intrinsics = {160, 120, 144.4, 144.9, 79.4, 60.8, 0, 0};
  c.seed = seed;
  return c;
}

}  // namespace

TEST(SimulatedCamera, DeliversFramesAtItsRateInsideThePhysicsLoop) {
  sim::MujocoWorld world(kTable, 0.002);
  sim::SimulatedRgbdCamera camera(world, small_camera(1));
  std::vector<double> stamps;
  for (int step = 0; step <= 500; ++step) {
    if (step) world.step();
    camera.capture_if_due();
    while (auto f = camera.next()) stamps.push_back(f->timestamp);
  }
  ASSERT_EQ(stamps.size(), 31u);  // t = 0, 1/30, ..., 1 s
  for (std::size_t i = 0; i < stamps.size(); ++i) EXPECT_NEAR(stamps[i], i / 30.0, 0.002 + 1e-9);
}

TEST(SimulatedCamera, FrameDropsAreSeededAndLeaveGapsInTheIndex) {
  const auto run = [](std::uint64_t seed) {
    sim::MujocoWorld world(kTable);
    auto cfg = small_camera(seed);
    cfg.frame_drop_probability = 0.3;
    sim::SimulatedRgbdCamera camera(world, cfg);
    std::vector<std::int64_t> delivered;
    for (int i = 0; i < 100; ++i) {
      camera.capture();
      if (auto f = camera.next()) delivered.push_back(f->index);
    }
    EXPECT_EQ(camera.frames_dropped() + static_cast<std::int64_t>(delivered.size()), 100);
    return delivered;
  };
  const auto a = run(4), b = run(4), c = run(5);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_GT(a.size(), 55u);
  EXPECT_LT(a.size(), 85u);
}

TEST(SimulatedCamera, SameSeedGivesByteIdenticalFrames) {
  const auto frames = [](std::uint64_t seed, perception::DepthFormat format) {
    sim::MujocoWorld world(kTable);
    auto cfg = small_camera(seed);
    cfg.depth_format = format;
    sim::SimulatedRgbdCamera camera(world, cfg);
    std::vector<perception::RgbdFrame> out;
    for (int i = 0; i < 20; ++i) {
      world.step();
      camera.capture();
      out.push_back(*camera.next());
    }
    return out;
  };
  for (auto format : {perception::DepthFormat::kMetres, perception::DepthFormat::kRaw11}) {
    const auto a = frames(8, format), b = frames(8, format), c = frames(9, format);
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].colour, b[i].colour);
      EXPECT_EQ(a[i].depth_m, b[i].depth_m);
      EXPECT_EQ(a[i].depth_raw, b[i].depth_raw);
    }
    EXPECT_TRUE(a[0].depth_m != c[0].depth_m || a[0].depth_raw != c[0].depth_raw);
  }
}

TEST(SimulatedCamera, RawFramesCarryEq14InverseCodes) {
  sim::MujocoWorld world(kTable);
  auto cfg = small_camera(2);
  cfg.depth_format = perception::DepthFormat::kRaw11;
  cfg.sensor_model = false;
  sim::SimulatedRgbdCamera camera(world, cfg);
  camera.capture();
  const auto f = camera.next();
  ASSERT_TRUE(f);
  ASSERT_EQ(f->depth_format, perception::DepthFormat::kRaw11);
  const perception::DepthImage metric = perception::metric_depth(*f);
  const perception::DepthImage& truth = camera.last_truth().depth;
  for (std::size_t i = 0; i < truth.data.size(); ++i) {
    if (truth.data[i] <= 0) continue;
    ASSERT_NEAR(metric.data[i], truth.data[i], 0.01 * truth.data[i] * truth.data[i]) << i;
  }
}

TEST(SimulatedCamera, ReplayReadsWhatRecordingWroteFrameForFrame) {
  const fs::path dir = fs::temp_directory_path() / ("twinrig_replay_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  sim::MujocoWorld world(kTable);
  auto cfg = small_camera(3);
  cfg.depth_format = perception::DepthFormat::kRaw11;
  sim::SimulatedRgbdCamera camera(world, cfg);
  std::vector<perception::RgbdFrame> live;
  {
    perception::TumRecorder recorder(dir, cfg.intrinsics, cfg.depth_format, cfg.rate_hz);
    for (int step = 0; step <= 250; ++step) {
      if (step) world.step();
      camera.capture_if_due();
      while (auto f = camera.next()) {
        recorder.write(*f);
        live.push_back(std::move(*f));
      }
    }
  }
  perception::TumReplaySource replay(dir);
  ASSERT_EQ(replay.size(), live.size());
  EXPECT_EQ(replay.intrinsics(), cfg.intrinsics);
  for (const auto& l : live) {
    const auto r = replay.next();
    ASSERT_TRUE(r);
    EXPECT_NEAR(r->timestamp, l.timestamp, 1e-6);
    EXPECT_EQ(r->colour, l.colour);
    EXPECT_EQ(r->depth_raw, l.depth_raw);
  }
  fs::remove_all(dir);
}

TEST(SimulatedCamera, PhotometricModelChangesOnlyTheDeliveredColour) {
  sim::MujocoWorld world(kTable);
  auto off = small_camera(2);
  auto on = small_camera(2);
  on.photometric = sim::photometric_preset("xtion");
  sim::SimulatedRgbdCamera plain(world, off), modelled(world, on), again(world, on);
  plain.capture();
  modelled.capture();
  again.capture();
  const auto a = plain.next(), b = modelled.next(), c = again.next();
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->colour, plain.last_truth().colour);     // off: the rendered colour as is
  EXPECT_EQ(b->colour.width, a->colour.width);
  EXPECT_NE(b->colour, modelled.last_truth().colour);  // on: the ideal colour stays in the truth only
  EXPECT_EQ(modelled.last_truth().colour, plain.last_truth().colour);
  EXPECT_EQ(b->colour, c->colour);                      // same seed, same bytes
  EXPECT_EQ(b->depth_m, a->depth_m);                    // depth untouched
}

namespace {

// A light grey plate sliding along +x at 3 m/s (no gravity, no contacts) over a grey plane, seen from above
// by a 160 x 120 camera looking down -z.
const std::string kSlidingBox =
    "<mujoco><option gravity='0 0 0' timestep='0.001'/>"
    "<visual><global offwidth='640' offheight='480'/><headlight specular='0 0 0'/></visual>"
    "<asset><material name='matte' specular='0' shininess='0' reflectance='0'/></asset><worldbody><light directional='true' pos='0 0 1' dir='0 0 -1' specular='0 0 0'/>"
    "<geom type='box' size='5 5 0.01' pos='0 0 -1.01' material='matte' rgba='0.1 0.1 0.1 1' contype='0' conaffinity='0'/>"
    "<body name='slider' pos='-0.1 0 -0.95'><joint name='s' type='slide' axis='1 0 0' damping='0'/>"
    "<geom type='box' size='0.05 0.05 0.001' material='matte' rgba='0.35 0.35 0.35 1' contype='0' conaffinity='0' mass='1'/></body>"
    "<camera name='cam' pos='0 0 0' xyaxes='1 0 0 0 1 0'/></worldbody></mujoco>";

// Every photometric effect off but motion blur: the delivered colour is the exposure's mean alone.
sim::SimulatedCameraConfig motion_blur_camera(bool blur) {
  sim::SimulatedCameraConfig c;
  c.camera = "cam";
  c.intrinsics = {160, 120, 144.0, 144.0, 79.5, 59.5, 0, 0};
  c.photometric.enabled = true;
  c.photometric.blur = c.photometric.vignetting = c.photometric.noise = c.photometric.quantise_raw = false;
  c.photometric.white_balance = c.photometric.bayer = c.photometric.tone_curve = false;
  c.photometric.motion_blur = blur;
  c.photometric.exposure_time_s = 1.0 / 30.0;
  c.photometric.motion_blur_samples = 8;
  return c;
}

// Linear light along the middle row.
std::vector<double> middle_row(const perception::ColourImage& image) {
  std::vector<double> row;
  for (int u = 0; u < image.width; ++u) row.push_back(sim::srgb_to_linear(image.at(u, image.height / 2, 1) / 255.0));
  return row;
}

// Frame 3 (t = 0.1 s) of the sliding box; its ideal depth at the box's centre pixel, too.
// `offset` (m) moves the box along its rail (5: out of view); `speed` in m/s.
perception::RgbdFrame slide_and_capture(bool blur, double& box_depth, int& box_centre_u, double offset = 0, double speed = 3.0) {
  const auto model = test::write_model("sliding_box", kSlidingBox);
  sim::MujocoWorld world(model);
  world.mutable_data()->qpos[0] = offset;
  world.mutable_data()->qvel[0] = speed;
  sim::SimulatedRgbdCamera camera(world, motion_blur_camera(blur));
  std::optional<perception::RgbdFrame> frame;
  for (int step = 0; step <= 100; ++step) {
    if (step) world.step();
    camera.capture_if_due();
    while (auto f = camera.next()) frame = std::move(f);
  }
  fs::remove(model);
  const double x = world.data()->xpos[3 * world.id(mjOBJ_BODY, "slider")];  // box centre, m (camera at the origin)
  box_depth = 0.949;                                                         // box top: -0.95 + 0.001
  box_centre_u = static_cast<int>(std::lround(79.5 + 144.0 * x / box_depth));
  if (offset == 0) {
    EXPECT_NEAR(camera.last_truth().depth.at(box_centre_u, 60), box_depth, 1e-3);
  }
  return *frame;
}

}  // namespace

// Motion blur: the box's light is spread behind it over the distance it travelled during the exposure
// (sampled at 8 instants 1/8 of the exposure apart), and the light is conserved.
TEST(SimulatedCamera, MotionBlurSpreadsAMovingBoxOverItsTravelDuringTheExposure) {
  double z = 0;
  int u0 = 0;
  const perception::RgbdFrame sharp = slide_and_capture(false, z, u0);
  const perception::RgbdFrame blurred = slide_and_capture(true, z, u0);
  ASSERT_EQ(sharp.index, 3);
  ASSERT_EQ(blurred.index, 3);
  double z_none = 0;
  int u_none = 0;
  const std::vector<double> plane = middle_row(slide_and_capture(false, z_none, u_none, 5.0).colour);
  std::vector<double> a = middle_row(sharp.colour), b = middle_row(blurred.colour);
  for (std::size_t u = 0; u < plane.size(); ++u) a[u] -= plane[u], b[u] -= plane[u];  // the box's light alone
  const double peak = *std::max_element(a.begin(), a.end());
  ASSERT_GT(peak, 0.05);
  ASSERT_LT(*std::max_element(sharp.colour.data.begin(), sharp.colour.data.end()), 255) << "no clipping";
  int partial_sharp = 0, partial_blurred = 0;
  double light_a = 0, light_b = 0, moment_a = 0, moment_b = 0;
  for (std::size_t u = 0; u < a.size(); ++u) {
    partial_sharp += a[u] > 0.05 * peak && a[u] < 0.95 * peak;
    partial_blurred += b[u] > 0.05 * peak && b[u] < 0.95 * peak;
    light_a += a[u], light_b += b[u];
    moment_a += u * a[u], moment_b += u * b[u];
  }
  const double travel_px = 144.0 * 3.0 / z * (1.0 / 30.0) * 7.0 / 8.0;  // first to last sample
  EXPECT_LE(partial_sharp, 2) << "without motion blur the edges are sharp";
  EXPECT_NEAR(partial_blurred, 2 * travel_px, 4.0) << "both edges ramp over the travel";
  EXPECT_NEAR(light_b / light_a, 1.0, 0.03) << "the light is conserved";
  // The centroid sits half the travel behind the box at the capture instant.
  EXPECT_NEAR(moment_a / light_a - moment_b / light_b, travel_px / 2, 1.0);
  EXPECT_NEAR(moment_a / light_a, u0, 1.0);
  // Depth and the ground truth are the capture instant's, with or without motion blur.
  EXPECT_EQ(sharp.depth_m, blurred.depth_m);
}

// A still scene is the same with and without motion blur (the mean of equal renders), and a blurred
// frame's bytes are the same from run to run.
TEST(SimulatedCamera, MotionBlurLeavesAStillSceneUnchangedAndIsDeterministic) {
  double z = 0;
  int u = 0;
  EXPECT_EQ(slide_and_capture(true, z, u, 0.0, 0.0).colour, slide_and_capture(false, z, u, 0.0, 0.0).colour);
  EXPECT_EQ(slide_and_capture(true, z, u).colour, slide_and_capture(true, z, u).colour);
  EXPECT_NE(slide_and_capture(true, z, u).colour, slide_and_capture(false, z, u).colour);
}
