#pragma once
// A still twin scene recorded by the twin's Kinect (colour model + structured light, raw codes), for the
// camera calibration's tests and benchmark: flat 16 x 16 px blocks of colours spread over every level of
// each channel, and depth in bands 0.25 m apart from 0.6 m, each tilted by 0.15 m from top to bottom (a
// bin's pixels then span depths, as on real surfaces, not one point of the quantisation's beat).
#include <cstdint>
#include <vector>

#include "twinrig/perception/rgbd_frame.hpp"
#include "twinrig/sim/photometric_camera.hpp"
#include "twinrig/sim/structured_light.hpp"

namespace twinrig::test_scenes {

struct StillScene {
  perception::CameraIntrinsics k;
  perception::ColourImage colour;
  perception::DepthImage depth;
};

inline StillScene still_scene(int width, int height) {
  StillScene s;
  s.k.width = width, s.k.height = height;
  s.k.fx = s.k.fy = 525.0 * width / 640.0, s.k.cx = (width - 1) / 2.0, s.k.cy = (height - 1) / 2.0;
  s.colour = perception::ColourImage(width, height, 3);
  s.depth = perception::DepthImage(width, height, 1);
  std::uint32_t state = 12345;
  const auto next = [&state] { return static_cast<std::uint8_t>((state = state * 1664525u + 1013904223u) >> 24); };
  for (int bv = 0; bv < height / 16; ++bv)
    for (int bu = 0; bu < width / 16; ++bu) {
      const std::uint8_t rgb[3] = {next(), next(), next()};
      for (int v = bv * 16; v < bv * 16 + 16; ++v)
        for (int u = bu * 16; u < bu * 16 + 16; ++u)
          for (int c = 0; c < 3; ++c) s.colour.at(u, v, c) = rgb[c];
    }
  const int band = width / 12 + 1;
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) s.depth.at(u, v) = static_cast<float>(0.6 + 0.25 * (u / band) + 0.15 * v / height);
  return s;
}

/// `frames` frames of the scene through the given models, as the twin's Kinect delivers them.
inline std::vector<perception::RgbdFrame> record_still(const StillScene& scene, const sim::PhotometricConfig& photometric,
                                                       const sim::StructuredLightConfig& sensor, int frames, std::uint64_t seed) {
  sim::PhotometricCamera camera(photometric, seed);
  std::vector<perception::RgbdFrame> out;
  for (int f = 0; f < frames; ++f) {
    perception::RgbdFrame frame;
    frame.index = f;
    frame.timestamp = f / 30.0;
    frame.intrinsics = scene.k;
    frame.colour = scene.colour;
    camera.apply(frame.colour, f, scene.k.fx);
    frame.depth_format = perception::DepthFormat::kRaw11;
    frame.depth_raw = perception::RawDepthImage(scene.k.width, scene.k.height, 1);
    perception::DepthImage metres(scene.k.width, scene.k.height, 1);
    sim::apply_structured_light(sensor, scene.k, scene.depth, seed, f, metres, &frame.depth_raw);
    out.push_back(std::move(frame));
  }
  return out;
}

}  // namespace twinrig::test_scenes
