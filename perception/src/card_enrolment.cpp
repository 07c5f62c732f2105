#include "twinrig/perception/card_enrolment.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "twinrig/perception/opencv_image.hpp"

namespace twinrig::perception {

namespace {

// Corners ordered around the outline starting at the top-left of an upright face: the long sides vertical.
std::array<Eigen::Vector2d, 4> face_order(std::vector<cv::Point2f> q) {
  // Clockwise in image coordinates (y down), starting anywhere.
  const cv::Point2f c = (q[0] + q[1] + q[2] + q[3]) * 0.25f;
  std::sort(q.begin(), q.end(), [&](const cv::Point2f& a, const cv::Point2f& b) {
    return std::atan2(a.y - c.y, a.x - c.x) < std::atan2(b.y - c.y, b.x - c.x);
  });
  const auto len = [](const cv::Point2f& a, const cv::Point2f& b) { return std::hypot(a.x - b.x, a.y - b.y); };
  // Start on a short side: q0-q1 short (the top), q1-q2 long (the right side).
  if (len(q[0], q[1]) + len(q[2], q[3]) > len(q[1], q[2]) + len(q[3], q[0])) std::rotate(q.begin(), q.begin() + 1, q.end());
  // Of the two short sides, the upper one is the top.
  if (q[2].y + q[3].y < q[0].y + q[1].y) std::rotate(q.begin(), q.begin() + 2, q.end());
  std::array<Eigen::Vector2d, 4> out;
  for (int i = 0; i < 4; ++i) out[i] = {q[i].x, q[i].y};
  return out;
}

// How much the quadrilateral looks like a court card: its rectified inside printed in saturated inks within a
// pale border of card stock. Book covers, papers and tables score low on one or the other.
double card_likeness(const cv::Mat& rgb, const std::array<Eigen::Vector2d, 4>& c) {
  constexpr int kW = 63, kH = 88;
  std::vector<cv::Point2f> from, to = {{0, 0}, {kW - 1, 0}, {kW - 1, kH - 1}, {0, kH - 1}};
  for (const auto& p : c) from.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  cv::Mat face, hsv;
  cv::warpPerspective(rgb, face, cv::getPerspectiveTransform(from, to), cv::Size(kW, kH), cv::INTER_AREA);
  cv::cvtColor(face, hsv, cv::COLOR_RGB2HSV);
  double inside = 0, border = 0, border_value = 0;
  int n_in = 0, n_border = 0;
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const cv::Vec3b x = hsv.at<cv::Vec3b>(v, u);
      const bool edge = u < 4 || v < 4 || u >= kW - 4 || v >= kH - 4;
      const bool core = u >= 12 && v >= 16 && u < kW - 12 && v < kH - 16;
      if (edge) border += x[1], border_value += x[2], ++n_border;
      if (core) inside += x[1], ++n_in;
    }
  inside /= 255.0 * n_in, border /= 255.0 * n_border, border_value /= 255.0 * n_border;
  // Saturated print, a pale and bright border.
  return std::max(0.0, inside - border) * border_value;
}

}  // namespace

std::optional<CardOutline> find_card(const ColourImage& photo, const CardFinderParams& p, std::string* why) {
  const auto fail = [&](const std::string& reason) -> std::optional<CardOutline> {
    if (why) *why = reason;
    return std::nullopt;
  };
  if (photo.width < 32 || photo.height < 32 || photo.channels != 3) return fail("not a colour photo of at least 32 x 32 px");
  const double scale = std::min(1.0, static_cast<double>(p.working_width_px) / photo.width);
  cv::Mat rgb;
  cv::resize(mat_view(photo), rgb, cv::Size(), scale, scale, cv::INTER_AREA);
  // Card stock is bright in every channel: the darkest channel, smoothed, split at Otsu's threshold and at
  // fixed levels (a brighter background takes Otsu's split for itself).
  std::vector<cv::Mat> planes;
  cv::split(rgb, planes);
  cv::Mat dark = cv::min(cv::min(planes[0], planes[1]), planes[2]);
  cv::GaussianBlur(dark, dark, cv::Size(5, 5), 0);
  const double image_area = static_cast<double>(rgb.cols) * rgb.rows;
  const int r = std::max(2, rgb.cols / 100);
  const cv::Mat close = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1));
  std::optional<CardOutline> best;
  double best_score = 0;
  std::string reason = "no bright region of at least " + std::to_string(static_cast<int>(100 * p.min_area_fraction)) + " % of the photo";
  for (const double level : {-1.0, 120.0, 150.0, 180.0, 210.0}) {
    cv::Mat stock;
    if (level < 0) cv::threshold(dark, stock, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
    else cv::threshold(dark, stock, level, 255, cv::THRESH_BINARY);
    // The print inside the card is filled: the card is the outer outline of the stock.
    cv::morphologyEx(stock, stock, cv::MORPH_CLOSE, close);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(stock, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    for (const auto& contour : contours) {
      std::vector<cv::Point> hull;
      cv::convexHull(contour, hull);
      const double area = cv::contourArea(hull);
      if (area < p.min_area_fraction * image_area || area > p.max_area_fraction * image_area) continue;
      // The hull simplified until four corners remain (rounded card corners make a few more at first).
      std::vector<cv::Point> quad;
      const double perimeter = cv::arcLength(hull, true);
      for (double eps = 0.01; eps <= 0.1 && quad.size() != 4; eps += 0.005) cv::approxPolyDP(hull, quad, eps * perimeter, true);
      if (quad.size() != 4) {
        if (!best) reason = "no bright region is a quadrilateral";
        continue;
      }
      std::vector<cv::Point2f> q(quad.begin(), quad.end());
      const std::array<Eigen::Vector2d, 4> c = face_order(q);
      const double top = (c[1] - c[0]).norm(), bottom = (c[2] - c[3]).norm(), left = (c[3] - c[0]).norm(), right = (c[2] - c[1]).norm();
      const double aspect = (left + right) / (top + bottom);
      if (std::abs(aspect / p.aspect - 1.0) > p.aspect_tolerance) {
        if (!best) reason = "no bright quadrilateral has a card's sides (height / width " + std::to_string(aspect).substr(0, 4) + ")";
        continue;
      }
      const double score = card_likeness(rgb, c);
      if (score < p.min_likeness) {
        if (!best) reason = "no bright quadrilateral is printed like a card (print saturation against the border " + std::to_string(score).substr(0, 4) + ")";
        continue;
      }
      if (score <= best_score) continue;
      CardOutline o;
      for (int i = 0; i < 4; ++i) o.corners[i] = c[i] / scale;
      o.area_fraction = area / image_area;
      best = o, best_score = score;
    }
  }
  if (!best) return fail(reason);
  return best;
}

ColourImage rectify_card(const ColourImage& photo, const CardOutline& outline, int width, int height) {
  std::vector<cv::Point2f> from, to = {{0, 0}, {static_cast<float>(width - 1), 0}, {static_cast<float>(width - 1), static_cast<float>(height - 1)},
                                       {0, static_cast<float>(height - 1)}};
  for (const auto& c : outline.corners) from.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()));
  const cv::Mat h = cv::getPerspectiveTransform(from, to);
  ColourImage out(width, height, 3);
  cv::Mat dst = mat_view(out);
  cv::warpPerspective(mat_view(photo), dst, h, dst.size(), cv::INTER_AREA, cv::BORDER_REPLICATE);
  return out;
}

}  // namespace twinrig::perception

namespace twinrig::perception {

ColourImage card_thumbnail(const ColourImage& photo, const std::optional<CardOutline>& outline, int width) {
  const double scale = static_cast<double>(width) / photo.width;
  const int height = std::max(1, static_cast<int>(std::lround(photo.height * scale)));
  ColourImage out(width, height, 3);
  cv::Mat dst = mat_view(out);
  cv::resize(mat_view(photo), dst, dst.size(), 0, 0, cv::INTER_AREA);
  if (!outline) {
    cv::line(dst, {0, 0}, {width - 1, height - 1}, cv::Scalar(230, 30, 30), 3);
    cv::line(dst, {width - 1, 0}, {0, height - 1}, cv::Scalar(230, 30, 30), 3);
    return out;
  }
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d a = outline->corners[i] * scale, b = outline->corners[(i + 1) % 4] * scale;
    cv::line(dst, cv::Point(static_cast<int>(std::lround(a.x())), static_cast<int>(std::lround(a.y()))),
             cv::Point(static_cast<int>(std::lround(b.x())), static_cast<int>(std::lround(b.y()))), cv::Scalar(40, 220, 40), i == 0 ? 4 : 2);
  }
  return out;
}

}  // namespace twinrig::perception
