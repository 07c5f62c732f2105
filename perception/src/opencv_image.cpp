#include "twinrig/perception/opencv_image.hpp"

#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "twinrig/perception/image_codec.hpp"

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

namespace {

// OpenCV's reading of the EXIF orientation tag (1 = as stored ... 8), in imread's order of operations.
void apply_orientation(cv::Mat& m, int orientation) {
  if (orientation >= 5) cv::transpose(m, m);
  switch (orientation) {
    case 2: case 6: cv::flip(m, m, 1); break;
    case 3: case 7: cv::flip(m, m, -1); break;
    case 4: case 8: cv::flip(m, m, 0); break;
    default: break;
  }
}

}  // namespace

cv::Mat read_mat(const std::filesystem::path& path, ImreadMode mode) {
  const DecodedImage d = read_image_file(path);
  const int depth = d.bits == 16 ? CV_16U : CV_8U;
  void* samples = d.bits == 16 ? static_cast<void*>(const_cast<std::uint16_t*>(d.samples16.data()))
                               : static_cast<void*>(const_cast<std::uint8_t*>(d.samples8.data()));
  const cv::Mat stored(d.height, d.width, CV_MAKETYPE(depth, d.channels), samples);
  static const int to_bgr_codes[] = {-1, cv::COLOR_GRAY2BGRA, cv::COLOR_RGB2BGR, cv::COLOR_RGBA2BGRA};
  cv::Mat out;
  switch (mode) {
    case ImreadMode::unchanged:
      if (d.channels == 1) out = stored.clone();
      else if (d.channels == 2) {  // grey + alpha -> BGRA
        std::vector<cv::Mat> ga;
        cv::split(stored, ga);
        cv::merge(std::vector<cv::Mat>{ga[0], ga[0], ga[0], ga[1]}, out);
      } else cv::cvtColor(stored, out, to_bgr_codes[d.channels - 1]);
      return out;
    case ImreadMode::colour: {
      cv::Mat eight = stored;
      if (d.bits == 16) {
        eight.create(stored.size(), CV_MAKETYPE(CV_8U, d.channels));
        const std::size_t n = d.samples16.size();
        for (std::size_t i = 0; i < n; ++i) eight.data[i] = static_cast<std::uint8_t>(d.samples16[i] >> 8);
      }
      if (d.channels <= 2) {
        cv::Mat grey;
        if (d.channels == 2) cv::extractChannel(eight, grey, 0); else grey = eight;
        cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
      } else cv::cvtColor(eight, out, d.channels == 3 ? cv::COLOR_RGB2BGR : cv::COLOR_RGBA2BGR);
      break;
    }
    case ImreadMode::any_depth:
      if (d.channels == 1) out = stored.clone();
      else if (d.channels == 2) cv::extractChannel(stored, out, 0);
      else cv::cvtColor(stored, out, d.channels == 3 ? cv::COLOR_RGB2GRAY : cv::COLOR_RGBA2GRAY);
      break;
  }
  apply_orientation(out, d.exif_orientation);
  return out;
}

std::vector<std::uint8_t> png_of(const cv::Mat& image) {
  const int bits = image.depth() == CV_16U ? 16 : image.depth() == CV_8U ? 8 : 0;
  const int channels = image.channels();
  if (bits == 0 || (channels != 1 && channels != 3 && channels != 4))
    throw std::invalid_argument("png_of: an 8- or 16-bit image with 1, 3 or 4 channels is needed");
  cv::Mat samples;  // never a header over `image`: the conversion would write into the caller's pixels
  if (channels == 3) cv::cvtColor(image, samples, cv::COLOR_BGR2RGB);
  else if (channels == 4) cv::cvtColor(image, samples, cv::COLOR_BGRA2RGBA);
  else samples = image;
  return encode_png(samples.data, samples.cols, samples.rows, channels, bits, samples.step1());
}

}  // namespace twinrig::perception
