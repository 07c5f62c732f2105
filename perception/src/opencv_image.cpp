#include "twinrig/perception/opencv_image.hpp"

#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace twinrig::perception {

cv::Mat to_bgr(const ColourImage& rgb) {
  if (rgb.channels != 3) throw std::invalid_argument("to_bgr: the image has " + std::to_string(rgb.channels) + " channels, not 3");
  cv::Mat bgr;
  cv::cvtColor(mat_view(rgb), bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

ColourImage from_bgr(const cv::Mat& bgr) {
  if (bgr.type() != CV_8UC3) throw std::invalid_argument("from_bgr: expected an 8-bit 3-channel BGR image");
  ColourImage out(bgr.cols, bgr.rows, 3);
  cv::Mat dst = mat_view(out);
  cv::cvtColor(bgr, dst, cv::COLOR_BGR2RGB);
  return out;
}

}  // namespace twinrig::perception
