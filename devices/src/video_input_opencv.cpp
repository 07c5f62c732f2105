// twinrig_video_input.so: VideoInput over OpenCV's VideoCapture.
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "video_input.hpp"

namespace twinrig::devices {
namespace {

class OpenCvVideoInput final : public VideoInput {
 public:
  explicit OpenCvVideoInput(cv::VideoCapture capture) : capture_(std::move(capture)) {}

  std::optional<perception::ColourImage> read() override {
    cv::Mat bgr;
    if (!capture_.read(bgr) || bgr.empty()) return std::nullopt;
    if (bgr.type() != CV_8UC3) {
      cv::Mat converted;
      if (bgr.channels() == 1) cv::cvtColor(bgr, converted, cv::COLOR_GRAY2BGR);
      else if (bgr.channels() == 4) cv::cvtColor(bgr, converted, cv::COLOR_BGRA2BGR);
      else return std::nullopt;
      bgr = converted;
    }
    perception::ColourImage out(bgr.cols, bgr.rows, 3);
    cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, out.data.data());
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    return out;
  }

 private:
  cv::VideoCapture capture_;
};

}  // namespace
}  // namespace twinrig::devices

extern "C" __attribute__((visibility("default"))) twinrig::devices::VideoInput* twinrig_open_video_input(
    const twinrig::devices::WebcamConfig* config, const std::string* name, std::string* error) {
  try {
    cv::VideoCapture capture;
    if (!config->video_file.empty()) {
      capture.open(config->video_file.string(), cv::CAP_ANY);
      if (!capture.isOpened()) {
        *error = *name + ": OpenCV cannot read it as a video";
        return nullptr;
      }
    } else {
      const int timeout_ms = static_cast<int>(std::lround(config->timeout_s * 1000));
      capture.open(config->device_index, cv::CAP_V4L2,
                   {cv::CAP_PROP_OPEN_TIMEOUT_MSEC, timeout_ms, cv::CAP_PROP_READ_TIMEOUT_MSEC, timeout_ms});
      if (!capture.isOpened()) {
        *error = *name + ": cannot open it (in use, or not a capture device)";
        return nullptr;
      }
      capture.set(cv::CAP_PROP_FRAME_WIDTH, config->width);
      capture.set(cv::CAP_PROP_FRAME_HEIGHT, config->height);
    }
    return new twinrig::devices::OpenCvVideoInput(std::move(capture));
  } catch (const std::exception& e) {
    *error = *name + ": " + e.what();
    return nullptr;
  }
}
