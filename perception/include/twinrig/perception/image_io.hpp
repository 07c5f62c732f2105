#pragma once
// PNG files of frame images, written atomically. No OpenCV in this header.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "twinrig/perception/image.hpp"

namespace twinrig::perception {

/// The PNG bytes the writers below write, each with the row filter that is fast for its content.
std::vector<std::uint8_t> colour_png(const ColourImage& rgb);
std::vector<std::uint8_t> depth_png(const DepthImage& depth);
std::vector<std::uint8_t> u16_png(const Image<std::uint16_t>& values);
std::vector<std::uint8_t> grey_png(const Image<std::uint8_t>& values);

/// 8-bit RGB image as PNG. @throws std::runtime_error naming the path.
void write_colour_png(const std::filesystem::path& path, const ColourImage& rgb);
/// Metric depth as a TUM 16-bit PNG (value = depth * 5000; 0 = no reading or out of 16 bits).
void write_depth_png(const std::filesystem::path& path, const DepthImage& depth);
/// 16-bit single-channel PNG of raw values (e.g. 11-bit depth codes).
void write_u16_png(const std::filesystem::path& path, const Image<std::uint16_t>& values);
/// One-channel 8-bit values as an 8-bit grey PNG (e.g. a 0 / 255 mask), atomically.
void write_grey_png(const std::filesystem::path& path, const Image<std::uint8_t>& values);

/// A colour-mapped view of depth for people: near red, far blue over [near_m, far_m], no reading black.
ColourImage depth_preview(const DepthImage& depth, double near_m, double far_m);
/// The 2nd and 98th percentiles of the valid depths (a stable preview range); [0.5, 4] without any.
void depth_preview_range(const DepthImage& depth, double& near_m, double& far_m);

/// Version of the OpenCV library perception is built with (for reports).
std::string opencv_version();

}  // namespace twinrig::perception
