#include "twinrig/perception/image_io.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/perception/tum_dataset.hpp"
#include "twinrig/perception/opencv_image.hpp"

namespace twinrig::perception {
namespace {

void write_png(const std::filesystem::path& path, const cv::Mat& image) {
  atomic_write_file(path, png_of(image));
}

}  // namespace

void write_colour_png(const std::filesystem::path& path, const ColourImage& rgb) {
  if (rgb.channels != 3) throw std::invalid_argument(path.string() + ": colour image must have 3 channels");
  write_png(path, to_bgr(rgb));
}

void write_depth_png(const std::filesystem::path& path, const DepthImage& depth) {
  cv::Mat d16(depth.height, depth.width, CV_16UC1);
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) {
      const double scaled = std::round(depth.at(u, v) * kTumDepthScale);
      d16.at<std::uint16_t>(v, u) = scaled > 0 && scaled < 65536 ? static_cast<std::uint16_t>(scaled) : 0;
    }
  write_png(path, d16);
}

void write_u16_png(const std::filesystem::path& path, const Image<std::uint16_t>& values) {
  write_png(path, mat_view(values));
}

void write_grey_png(const std::filesystem::path& path, const Image<std::uint8_t>& values) {
  if (values.channels != 1) throw std::invalid_argument(path.string() + ": grey image must have 1 channel");
  write_png(path, mat_view(values));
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
