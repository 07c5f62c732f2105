#include "twinrig/perception/image_io.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/perception/image_codec.hpp"
#include "twinrig/perception/tum_dataset.hpp"
#include "twinrig/perception/opencv_image.hpp"

namespace twinrig::perception {
std::vector<std::uint8_t> colour_png(const ColourImage& rgb) {
  if (rgb.channels != 3) throw std::invalid_argument("colour image must have 3 channels");
  return encode_png(rgb.data.data(), rgb.width, rgb.height, 3, 8, 0, PngFilter::up);
}

std::vector<std::uint8_t> depth_png(const DepthImage& depth) {
  Image<std::uint16_t> d16(depth.width, depth.height);
  for (std::size_t i = 0; i < depth.data.size(); ++i) {
    const double scaled = std::round(depth.data[i] * kTumDepthScale);
    d16.data[i] = scaled > 0 && scaled < 65536 ? static_cast<std::uint16_t>(scaled) : 0;
  }
  return encode_png(d16.data.data(), d16.width, d16.height, 1, 16, 0, PngFilter::none);
}

std::vector<std::uint8_t> u16_png(const Image<std::uint16_t>& values) {
  if (values.channels != 1) throw std::invalid_argument("16-bit image must have 1 channel");
  return encode_png(values.data.data(), values.width, values.height, 1, 16, 0, PngFilter::up);
}

std::vector<std::uint8_t> grey_png(const Image<std::uint8_t>& values) {
  if (values.channels != 1) throw std::invalid_argument("grey image must have 1 channel");
  return encode_png(values.data.data(), values.width, values.height, 1, 8, 0, PngFilter::none);
}

namespace {

// The encoders' errors name the image kind; the file's path goes in front.
template <typename Encode>
void write_encoded(const std::filesystem::path& path, Encode&& encode) {
  std::vector<std::uint8_t> bytes;
  try {
    bytes = encode();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path.string() + ": " + e.what());
  }
  atomic_write_file(path, bytes);
}

}  // namespace

void write_colour_png(const std::filesystem::path& path, const ColourImage& rgb) {
  write_encoded(path, [&] { return colour_png(rgb); });
}

void write_depth_png(const std::filesystem::path& path, const DepthImage& depth) {
  write_encoded(path, [&] { return depth_png(depth); });
}

void write_u16_png(const std::filesystem::path& path, const Image<std::uint16_t>& values) {
  write_encoded(path, [&] { return u16_png(values); });
}

void write_grey_png(const std::filesystem::path& path, const Image<std::uint8_t>& values) {
  write_encoded(path, [&] { return grey_png(values); });
}

void depth_preview_range(const DepthImage& depth, double& near_m, double& far_m) {
  std::vector<float> valid;
  for (float z : depth.data)
    if (z > 0) valid.push_back(z);
  if (valid.empty()) {
    near_m = 0.5, far_m = 4.0;
    return;
  }
  std::sort(valid.begin(), valid.end());
  near_m = valid[valid.size() / 50];
  far_m = valid[valid.size() - 1 - valid.size() / 50];
  if (far_m - near_m < 0.05) far_m = near_m + 0.05;
}

ColourImage depth_preview(const DepthImage& depth, double near_m, double far_m) {
  cv::Mat scaled(depth.height, depth.width, CV_8UC1);
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      scaled.at<std::uint8_t>(v, u) =
          z > 0 ? cv::saturate_cast<std::uint8_t>(1 + 254.0 * (far_m - z) / (far_m - near_m)) : 0;
    }
  cv::Mat bgr;
  cv::applyColorMap(scaled, bgr, cv::COLORMAP_TURBO);
  bgr.setTo(cv::Scalar::all(0), scaled == 0);
  return from_bgr(bgr);
}

std::string opencv_version() { return CV_VERSION; }

}  // namespace twinrig::perception
