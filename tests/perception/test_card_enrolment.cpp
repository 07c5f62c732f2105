// Finding and rectifying the user's card in a photo (`twinrig cards enrol`).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <opencv2/imgproc.hpp>

#include "twinrig/perception/card_enrolment.hpp"
#include "twinrig/perception/card_recognition.hpp"
#include "twinrig/perception/opencv_image.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace card_enrolment_test {

using namespace twinrig;
namespace fs = std::filesystem;

namespace {

const fs::path kFaces = fs::path(TWINRIG_SOURCE_DIR) / "models/textures/cards";

// A photo of `face` turned and in perspective on a dark wood-like texture; `corners` gets where its
// TL, TR, BR, BL went.
perception::ColourImage photo_of(const perception::ColourImage& face, double turn_deg, std::array<cv::Point2f, 4>& corners) {
  perception::ColourImage photo(640, 480, 3);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const double grain = 0.5 + 0.5 * std::sin(0.09 * u + 0.7 * std::sin(0.031 * v));
      photo.at(u, v, 0) = static_cast<std::uint8_t>(70 + 50 * grain), photo.at(u, v, 1) = static_cast<std::uint8_t>(45 + 30 * grain),
      photo.at(u, v, 2) = static_cast<std::uint8_t>(25 + 15 * grain);
    }
  const double a = turn_deg * M_PI / 180.0, w = 150, h = w * 88.0 / 63.0;
  const cv::Point2f c(330, 235);
  const cv::Point2f local[4] = {{static_cast<float>(-w / 2), static_cast<float>(-h / 2)}, {static_cast<float>(w / 2), static_cast<float>(-h / 2)},
                                {static_cast<float>(w / 2), static_cast<float>(h / 2)}, {static_cast<float>(-w / 2), static_cast<float>(h / 2)}};
  std::vector<cv::Point2f> from = {{0, 0}, {static_cast<float>(face.width - 1), 0},
                                   {static_cast<float>(face.width - 1), static_cast<float>(face.height - 1)}, {0, static_cast<float>(face.height - 1)}};
  std::vector<cv::Point2f> to;
  for (int i = 0; i < 4; ++i) {
    // Turned, and the far (upper) edge 15 % narrower: the camera looks down at the table.
    const float squeeze = local[i].y < 0 ? 0.85f : 1.0f;
    const cv::Point2f p(local[i].x * squeeze, local[i].y);
    corners[i] = c + cv::Point2f(static_cast<float>(p.x * std::cos(a) - p.y * std::sin(a)), static_cast<float>(p.x * std::sin(a) + p.y * std::cos(a)));
    to.push_back(corners[i]);
  }
  cv::Mat dst = perception::mat_view(photo);
  cv::warpPerspective(perception::mat_view(face), dst, cv::getPerspectiveTransform(from, to), dst.size(), cv::INTER_AREA, cv::BORDER_TRANSPARENT);
  return photo;
}

}  // namespace

// At several turns the outline lands on the card's corners (up to which short side is the top), and the
// rectified face is the printed face again.
TEST(CardEnrolment, FindsAndRectifiesACardAtAnyTurn) {
  const perception::ColourImage face = perception::read_colour_image(kFaces / "KH.png");
  for (double turn : {0.0, 25.0, 90.0, 140.0, -60.0}) {
    SCOPED_TRACE("turn " + std::to_string(turn));
    std::array<cv::Point2f, 4> truth;
    const perception::ColourImage photo = photo_of(face, turn, truth);
    std::string why;
    const auto outline = perception::find_card(photo, {}, &why);
    ASSERT_TRUE(outline) << why;
    // Either order of the short sides: the corners or the corners two along.
    double err[2] = {0, 0};
    for (int shift = 0; shift < 2; ++shift)
      for (int i = 0; i < 4; ++i) {
        const cv::Point2f t = truth[(i + 2 * shift) % 4];
        err[shift] = std::max(err[shift], std::hypot(outline->corners[i].x() - t.x, outline->corners[i].y() - t.y));
      }
    EXPECT_LT(std::min(err[0], err[1]), 6.0) << "corner error, px";
    // The rectified face against the printed one (turned half a turn if the top came out at the bottom).
    perception::ColourImage back = perception::rectify_card(photo, *outline, face.width, face.height);
    if (err[1] < err[0]) cv::rotate(perception::mat_view(back), perception::mat_view(back), cv::ROTATE_180);
    cv::Mat a, b, score;
    cv::cvtColor(perception::mat_view(face), a, cv::COLOR_RGB2GRAY);
    cv::cvtColor(perception::mat_view(back), b, cv::COLOR_RGB2GRAY);
    cv::GaussianBlur(a, a, cv::Size(0, 0), 3), cv::GaussianBlur(b, b, cv::Size(0, 0), 3);
    cv::matchTemplate(b, a, score, cv::TM_CCOEFF_NORMED);
    EXPECT_GT(score.at<float>(0, 0), 0.8) << "correlation of the rectified face with the printed one";
  }
}

// A photo without a card says why.
TEST(CardEnrolment, APhotoWithoutACardSaysWhy) {
  perception::ColourImage blank(640, 480, 3);
  for (auto& x : blank.data) x = 90;
  std::string why;
  EXPECT_FALSE(perception::find_card(blank, {}, &why));
  EXPECT_NE(why.find("no bright"), std::string::npos) << why;
  // A white sheet of paper (bright, but no print) on the same table is not a card.
  for (int v = 100; v < 380; ++v)
    for (int u = 200; u < 400; ++u)
      for (int c = 0; c < 3; ++c) blank.at(u, v, c) = 235;
  why.clear();
  EXPECT_FALSE(perception::find_card(blank, {}, &why));
  EXPECT_FALSE(why.empty());
}

}  // namespace card_enrolment_test
