#include "output/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/perception/opencv_image.hpp"

namespace twinrig::scenarios {
namespace {

constexpr int kWidth = 900, kHeight = 260, kLeft = 80, kRight = 150, kTop = 30, kBottom = 40;

cv::Scalar bgr(unsigned rgb) { return {double(rgb & 0xFF), double((rgb >> 8) & 0xFF), double((rgb >> 16) & 0xFF)}; }

// A "nice" tick step (1, 2 or 5 times a power of ten) for about 5 ticks over the span.
double tick_step(double span) {
  const double raw = span / 5, p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * p) return m * p;
  return 10 * p;
}

std::string label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", std::abs(v) < 1e-12 ? 0.0 : v);
  return buf;
}

void draw_panel(cv::Mat& img, const Panel& p) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& s : p.series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
      if (std::isfinite(s.y[i])) x0 = std::min(x0, s.x[i]), x1 = std::max(x1, s.x[i]), y0 = std::min(y0, s.y[i]), y1 = std::max(y1, s.y[i]);
  if (x0 > x1) x0 = 0, x1 = 1;
  if (y0 > y1) y0 = 0, y1 = 1;
  if (x1 - x0 < 1e-12) x1 = x0 + 1;
  if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad, y1 += pad;
  const int w = kWidth - kLeft - kRight, h = kHeight - kTop - kBottom;
  const auto px = [&](double x, double y) {
    return cv::Point(kLeft + static_cast<int>(std::lround((x - x0) / (x1 - x0) * w)),
                     kTop + static_cast<int>(std::lround((y1 - y) / (y1 - y0) * h)));
  };
  const cv::Scalar grid(225, 225, 225), ink(40, 40, 40);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  for (double t = std::ceil(x0 / tick_step(x1 - x0)) * tick_step(x1 - x0); t <= x1; t += tick_step(x1 - x0)) {
    cv::line(img, px(t, y0), px(t, y1), grid, 1);
    cv::putText(img, label(t), px(t, y0) + cv::Point(-10, 16), font, 0.4, ink, 1, cv::LINE_AA);
  }
  for (double t = std::ceil(y0 / tick_step(y1 - y0)) * tick_step(y1 - y0); t <= y1; t += tick_step(y1 - y0)) {
    cv::line(img, px(x0, t), px(x1, t), grid, 1);
    cv::putText(img, label(t), px(x0, t) + cv::Point(-60, 4), font, 0.4, ink, 1, cv::LINE_AA);
  }
  cv::rectangle(img, px(x0, y1), px(x1, y0), ink, 1);
  cv::putText(img, p.title, {kLeft, 20}, font, 0.5, ink, 1, cv::LINE_AA);
  cv::putText(img, p.x_label, {kLeft + w / 2 - 20, kHeight - 6}, font, 0.4, ink, 1, cv::LINE_AA);
  cv::putText(img, p.y_label, {4, 20}, font, 0.4, ink, 1, cv::LINE_AA);
  int legend_y = kTop + 12;
  for (const auto& s : p.series) {
    std::vector<cv::Point> pts;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
      if (std::isfinite(s.y[i])) pts.push_back(px(s.x[i], s.y[i]));
    if (pts.size() > 1) cv::polylines(img, pts, false, bgr(s.colour), 1, cv::LINE_AA);
    cv::line(img, {kWidth - kRight + 10, legend_y - 4}, {kWidth - kRight + 30, legend_y - 4}, bgr(s.colour), 2);
    cv::putText(img, s.name, {kWidth - kRight + 35, legend_y}, font, 0.4, ink, 1, cv::LINE_AA);
    legend_y += 16;
  }
}

}  // namespace

void write_plot(const std::filesystem::path& path, const std::vector<Panel>& panels) {
  cv::Mat img(kHeight * static_cast<int>(panels.size()), kWidth, CV_8UC3, cv::Scalar(255, 255, 255));
  for (std::size_t i = 0; i < panels.size(); ++i) {
    cv::Mat roi = img(cv::Rect(0, static_cast<int>(i) * kHeight, kWidth, kHeight));
    draw_panel(roi, panels[i]);
  }
  perception::atomic_write_file(path, perception::png_of(img));
}

}  // namespace twinrig::scenarios
