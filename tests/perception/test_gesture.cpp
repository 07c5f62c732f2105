// Finger counting of the parallel-manipulator paper, sec. 4: HSI spot values (eq. 8), the skin test on
// several skin tones and non-skin colours (eq. 9, as interpreted in docs/gesture.md), the area filter
// (eq. 10), and the synthetic-mask oracle: a palm disc plus k finger rectangles and a forearm leaving the
// image count exactly k under rotation and scale, with the distance-transform maximum at the disc's
// centre and equal to its radius within 1 px.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "twinrig/perception/gesture.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace gesture_test {

using namespace twinrig::perception;

namespace {

constexpr int kW = 640, kH = 480;

// Filled rectangle from `a` along unit direction `dir` for `length`, `width` across, into `m`.
void bar(cv::Mat& m, cv::Point2d a, cv::Point2d dir, double length, double width) {
  const cv::Point2d n(-dir.y, dir.x);
  const cv::Point2d b = a + dir * length;
  std::vector<cv::Point> poly;
  for (const cv::Point2d& p : {a + n * (width / 2), b + n * (width / 2), b - n * (width / 2), a - n * (width / 2)})
    poly.emplace_back(static_cast<int>(std::lround(p.x * 16)), static_cast<int>(std::lround(p.y * 16)));
  cv::fillConvexPoly(m, poly, 255, cv::LINE_8, 4);
}

struct SyntheticHand {
  cv::Point2d centre{320, 240};
  double radius = 40;               // palm disc, px
  double rotation_deg = 0;          // of the whole hand about the palm centre
  std::vector<int> fingers;         // extended finger slots 0 (thumb side) .. 4
  bool forearm = true;              // a forearm from the palm out of the image
  bool knuckles = false;            // bumps of curled fingers on the palm edge (a fist)
};

// The mask of a synthetic hand: palm disc, fingers 0.45 r wide reaching 3 r from the centre (the
// thumb 2.6 r; the rendered hand's reach 2.7 r and more), spread 36 deg apart over the upper side, and a forearm 1.3 r wide to the image border.
Image<std::uint8_t> draw(const SyntheticHand& s) {
  cv::Mat m = cv::Mat::zeros(kH, kW, CV_8UC1);
  const double r = s.radius;
  const auto direction = [&](double deg_from_up) {
    const double a = (deg_from_up + s.rotation_deg) * std::numbers::pi / 180.0;
    return cv::Point2d(std::sin(a), -std::cos(a));
  };
  cv::circle(m, cv::Point(static_cast<int>(std::lround(s.centre.x * 16)), static_cast<int>(std::lround(s.centre.y * 16))),
             static_cast<int>(std::lround(r * 16)), 255, cv::FILLED, cv::LINE_8, 4);
  for (int f : s.fingers) {
    const double angle = -72.0 + 36.0 * f;
    bar(m, s.centre, direction(angle), (f == 0 ? 2.6 : 3.0) * r, 0.45 * r);
  }
  if (s.knuckles)
    for (int f = 1; f <= 4; ++f) {
      const cv::Point2d c = s.centre + direction(-54.0 + 36.0 * (f - 1)) * r;
      cv::circle(m, cv::Point(static_cast<int>(c.x), static_cast<int>(c.y)), static_cast<int>(0.22 * r), 255, cv::FILLED);
    }
  if (s.forearm) bar(m, s.centre, direction(180.0), 2000.0, 1.3 * r);
  Image<std::uint8_t> out(kW, kH, 1, 0);
  std::copy(m.data, m.data + kW * kH, out.data.begin());
  return out;
}

// The natural fingers for a count k: index first, thumb last (slots: 0 thumb, 1 index .. 4 little).
std::vector<int> natural(int k) {
  const int order[5] = {1, 2, 3, 4, 0};
  return std::vector<int>(order, order + k);
}

}  // namespace

TEST(Hsi, SpotValuesOfEq8) {
  const auto expect = [](double r, double g, double b, double h, double s, double i) {
    const Hsi x = rgb_to_hsi(r, g, b);
    EXPECT_NEAR(x.h_deg, h, 1e-9) << r << " " << g << " " << b;
    EXPECT_NEAR(x.s, s, 1e-9);
    EXPECT_NEAR(x.i, i, 1e-9);
  };
  expect(1, 0, 0, 0, 1, 1.0 / 3);
  expect(1, 1, 0, 60, 1, 2.0 / 3);
  expect(0, 1, 0, 120, 1, 1.0 / 3);
  expect(0, 1, 1, 180, 1, 2.0 / 3);
  expect(0, 0, 1, 240, 1, 1.0 / 3);
  expect(1, 0, 1, 300, 1, 2.0 / 3);
  expect(0.8, 0.6, 0.4, 30, 1.0 - 3 * 0.4 / 1.8, 0.6);
  expect(0.5, 0.5, 0.5, 0, 0, 0.5);  // achromatic
  expect(0, 0, 0, 0, 0, 0);
  // B > G mirrors the hue: (0.8, 0.4, 0.6) is 30 deg the other side of red.
  expect(0.8, 0.4, 0.6, 330, 1.0 - 3 * 0.4 / 1.8, 0.6);
}

TEST(Hsi, SkinHueScaleCentresRedOnOneHalf) {
  EXPECT_NEAR(skin_hue_fraction(0), 0.5, 1e-12);
  EXPECT_NEAR(skin_hue_fraction(36), 0.6, 1e-12);
  EXPECT_NEAR(skin_hue_fraction(324), 0.4, 1e-12);
  EXPECT_NEAR(skin_hue_fraction(180), 0.0, 1e-12);
  EXPECT_NEAR(skin_hue_fraction(90), 0.75, 1e-12);
}

namespace {

ColourImage flat(std::array<int, 3> c) {
  ColourImage img(4, 4, 3);
  for (int v = 0; v < 4; ++v)
    for (int u = 0; u < 4; ++u)
      for (int k = 0; k < 3; ++k) img.at(u, v, k) = static_cast<std::uint8_t>(c[k]);
  return img;
}

// Skin tones from light to very dark (sRGB), each also at 45 % and 115 % brightness (shading; the lightest tones clip).
const std::vector<std::array<int, 3>> kSkinTones = {
    {241, 194, 167}, {224, 172, 138}, {198, 134, 96}, {161, 102, 70}, {120, 74, 50}, {84, 52, 38}, {60, 38, 30}};

}  // namespace

TEST(SkinMask, AcceptsSkinTonesLightToDarkUnderShading) {
  for (const auto& tone : kSkinTones)
    for (double gain : {0.45, 1.0, 1.15}) {
      std::array<int, 3> c;
      for (int k = 0; k < 3; ++k) c[k] = std::min(255, static_cast<int>(std::lround(tone[k] * gain)));
      const Image<std::uint8_t> m = skin_mask(flat(c));
      EXPECT_EQ(m.at(1, 1), 255) << "tone " << tone[0] << "," << tone[1] << "," << tone[2] << " x" << gain;
    }
}

TEST(SkinMask, RejectsBackgroundColours) {
  const std::vector<std::array<int, 3>> others = {
      {40, 80, 200},  {50, 160, 60},  {30, 150, 150}, {120, 60, 160}, {128, 128, 128}, {250, 250, 250},
      {5, 5, 5},      {200, 210, 40}, {255, 0, 0},    {70, 90, 110},  {20, 30, 60},    {180, 200, 230}};
  for (const auto& c : others) EXPECT_EQ(skin_mask(flat(c)).at(1, 1), 0) << c[0] << "," << c[1] << "," << c[2];
}

TEST(SkinMask, ThresholdsComeFromTheParams) {
  GestureParams p;
  const ColourImage green = flat({50, 160, 60});  // hue about 127 deg: fraction 0.85
  EXPECT_EQ(skin_mask(green, p).at(0, 0), 0);
  p.hue_min = 0.8, p.hue_max = 0.9;
  EXPECT_EQ(skin_mask(green, p).at(0, 0), 255);
  p.saturation_max = 0.4;  // S of that green is 0.44
  EXPECT_EQ(skin_mask(green, p).at(0, 0), 0);
  p = {};
  p.hue_max = 0.3;
  EXPECT_THROW(skin_mask(green, p), std::invalid_argument);
  EXPECT_THROW(skin_mask(Image<std::uint8_t>(4, 4, 1)), std::invalid_argument);
}

TEST(SkinMask, EqualsEq8AndEq9PixelByPixel) {
  // Every pixel of a random image against rgb_to_hsi and the interval test, for several intervals
  // (also narrow ones inside one 60-degree sector and ones across 0 deg).
  ColourImage img(256, 256, 3);
  std::uint32_t x = 12345;
  for (auto& c : img.data) c = static_cast<std::uint8_t>((x = x * 1664525u + 1013904223u) >> 24);
  for (const auto& [lo, hi, offset] : std::vector<std::array<double, 3>>{
           {0.4, 0.6, 180}, {0.45, 0.46, 180}, {0.05, 0.3, 0}, {0.7, 0.99, 0}, {0.0, 1.0, 180}, {0.5, 0.52, 90}}) {
    GestureParams p;
    p.hue_min = lo, p.hue_max = hi, p.hue_offset_deg = offset;
    p.smoothing_sigma = 0;  // the test is per pixel
    const Image<std::uint8_t> m = hsi_skin_mask(img, p);
    int mismatches = 0, skin = 0;
    for (int v = 0; v < img.height; ++v)
      for (int u = 0; u < img.width; ++u) {
        const Hsi h = rgb_to_hsi(img.at(u, v, 0) / 255.0, img.at(u, v, 1) / 255.0, img.at(u, v, 2) / 255.0);
        double f = std::fmod(h.h_deg + offset, 360.0) / 360.0;
        if (f < 0) f += 1.0;
        const bool chroma = std::abs(img.at(u, v, 0) - img.at(u, v, 1)) + std::abs(img.at(u, v, 1) - img.at(u, v, 2)) > 0;
        const bool expected = chroma && h.i > p.intensity_min && h.s > p.saturation_min && (h.s < p.saturation_max || p.saturation_max >= 1 || h.i * 3 * 255 < 3 * 255 * p.dark_intensity) && f > lo && f < hi;
        // Pixels within 0.01 deg of an interval end may fall either way (float against double).
        const double dl = std::abs(f - lo) * 360, dh = std::abs(f - hi) * 360;
        if ((m.at(u, v) == 255) != expected && std::min(dl, dh) > 0.01 && std::abs(h.s - p.saturation_min) > 1e-5 &&
            std::abs(h.s - p.saturation_max) > 1e-5)
          ++mismatches;
        skin += expected;
      }
    EXPECT_EQ(mismatches, 0) << lo << " " << hi << " " << offset;
    EXPECT_GT(skin, 0);
  }
}

TEST(FingerCount, SyntheticHandsCountExactlyKUnderRotationAndScale) {
  int cases = 0;
  for (double radius : {18.0, 30.0, 45.0, 60.0})
    for (double rotation : {0.0, 25.0, -40.0, 90.0, 160.0, 215.0, 300.0})
      for (int k = 0; k <= 5; ++k) {
        SyntheticHand s;
        s.radius = radius;
        s.rotation_deg = rotation;
        s.fingers = natural(k);
        s.knuckles = k == 0;
        const GestureResult r = count_fingers_in_mask(draw(s));
        ASSERT_TRUE(r.hand_found);
        EXPECT_EQ(r.fingers, k) << "radius " << radius << " rotation " << rotation;
        ++cases;
      }
  EXPECT_EQ(cases, 4 * 7 * 6);
}

TEST(FingerCount, AnySubsetOfFingersCounts) {
  for (int bits = 0; bits < 32; ++bits) {
    SyntheticHand s;
    s.rotation_deg = 7.0 * bits;
    for (int f = 0; f < 5; ++f)
      if (bits & (1 << f)) s.fingers.push_back(f);
    EXPECT_EQ(count_fingers_in_mask(draw(s)).fingers, static_cast<int>(s.fingers.size())) << "fingers " << bits;
  }
}

TEST(FingerCount, ForearmIsNotAFingerAndWithoutTheWristRuleItWouldBe) {
  // A forearm no wider than a finger leaves through the image border; the wrist-side rule drops it, and
  // so does the border rule on its own.
  cv::Mat m = cv::Mat::zeros(kH, kW, CV_8UC1);
  cv::circle(m, cv::Point(320, 200), 40, 255, cv::FILLED);
  bar(m, cv::Point2d(320, 200), cv::Point2d(0, 1), 1000, 16);
  Image<std::uint8_t> mask(kW, kH, 1, 0);
  std::copy(m.data, m.data + kW * kH, mask.data.begin());
  GestureParams p;
  EXPECT_EQ(count_fingers_in_mask(mask, p).fingers, 0);
  p.wrist_side_deg = 0;
  EXPECT_EQ(count_fingers_in_mask(mask, p).fingers, 1);
  p.ignore_border_components = true;
  EXPECT_EQ(count_fingers_in_mask(mask, p).fingers, 0) << "the border rule alone also drops it";
}

TEST(FingerCount, AFingerCutByTheBorderAwayFromTheWristCounts) {
  // A hand filling the frame: the forearm leaves at the bottom, the index finger is cut by the top border.
  cv::Mat m = cv::Mat::zeros(kH, kW, CV_8UC1);
  const cv::Point2d c(320, 200);
  cv::circle(m, cv::Point(320, 200), 60, 255, cv::FILLED);
  bar(m, c, cv::Point2d(0, 1), 1000, 80);                        // forearm
  bar(m, c, cv::Point2d(0, -1), 400, 27);                        // index, through the top border
  bar(m, c, cv::Point2d(std::sin(0.6), -std::cos(0.6)), 170, 27);  // middle, inside the image
  Image<std::uint8_t> mask(kW, kH, 1, 0);
  std::copy(m.data, m.data + kW * kH, mask.data.begin());
  GestureParams p;
  const GestureResult r = count_fingers_in_mask(mask, p);
  EXPECT_EQ(r.fingers, 2);
  EXPECT_NEAR(r.forearm_direction.y(), 1.0, 0.02) << "the forearm's run of border pixels, not the finger's";
  p.ignore_border_components = true;
  EXPECT_EQ(count_fingers_in_mask(mask, p).fingers, 1);
}

TEST(FingerCount, FingersHeldTogetherCountByTheirTips) {
  // Index and middle side by side, overlapping at the knuckles and 4 degrees apart, so that they part
  // a little beyond the palm: one component of F_R with two tips.
  for (double radius : {20.0, 45.0}) {
    cv::Mat m = cv::Mat::zeros(kH, kW, CV_8UC1);
    const cv::Point2d c(320, 300);
    cv::circle(m, cv::Point(320, 300), static_cast<int>(radius), 255, cv::FILLED);
    bar(m, c, cv::Point2d(0, 1), 1000, 1.3 * radius);
    const double width = 0.45 * radius;
    for (double side : {-1.0, 1.0}) {
      const double a = side * 2.0 * std::numbers::pi / 180.0;
      bar(m, c + cv::Point2d(side * 0.4 * width, 0), cv::Point2d(std::sin(a), -std::cos(a)), 3.0 * radius, width);
    }
    Image<std::uint8_t> mask(kW, kH, 1, 0);
    std::copy(m.data, m.data + kW * kH, mask.data.begin());
    GestureParams p;
    const GestureResult r = count_fingers_in_mask(mask, p);
    EXPECT_EQ(r.fingers, 2) << radius;
    int components = 0;
    for (const auto& f : r.candidates) components += f.counted;
    EXPECT_EQ(components, 1) << "the two fingers are one component of F_R";
    p.split_min_tip = 0;
    EXPECT_EQ(count_fingers_in_mask(mask, p).fingers, 1) << radius;
  }
}

TEST(FingerCount, SizesAreRelativeToTheImageAndTheHand) {
  // The same hands in a 100 x 75 crop as in 640 x 480: every size is a fraction of the image or of the
  // palm, so the count holds (an area filter of 1500 px would reject the whole hand here).
  for (int k = 0; k <= 5; ++k) {
    SyntheticHand s;
    s.radius = 60;
    s.fingers = natural(k);
    s.knuckles = k == 0;
    const Image<std::uint8_t> big = draw(s);
    cv::Mat small;
    cv::resize(cv::Mat(kH, kW, CV_8UC1, const_cast<std::uint8_t*>(big.data.data())), small, cv::Size(100, 75), 0, 0, cv::INTER_AREA);
    Image<std::uint8_t> mask(100, 75, 1, 0);
    for (int i = 0; i < 100 * 75; ++i) mask.data[i] = small.data[i] >= 128 ? 255 : 0;
    const GestureResult r = count_fingers_in_mask(mask);
    ASSERT_TRUE(r.hand_found) << k;
    EXPECT_LT(r.hand_area_px, 1500);
    EXPECT_EQ(r.fingers, k);
  }
}

TEST(FingerCount, ForearmPiecesOnTheWristSideAreNotFingers) {
  // A ragged forearm: narrower than S (so it lands in F_R) with a wide lump that survives the opening, so
  // the piece between the palm and the lump does not touch the border. The wrist-side rule drops that
  // piece; the fingers, thumb included, still count.
  cv::Mat m = cv::Mat::zeros(kH, kW, CV_8UC1);
  const cv::Point2d c(320, 200);
  cv::circle(m, cv::Point(320, 200), 40, 255, cv::FILLED);
  bar(m, c, cv::Point2d(0, 1), 1000, 18);
  cv::rectangle(m, cv::Rect(290, 330, 60, 50), 255, cv::FILLED);  // the lump
  for (double deg : {-90.0, 0.0, 36.0}) {                         // thumb, index, middle
    const double a = deg * std::numbers::pi / 180.0;
    bar(m, c, cv::Point2d(std::sin(a), -std::cos(a)), (deg == -90.0 ? 2.6 : 3.0) * 40, 18);
  }
  Image<std::uint8_t> mask(kW, kH, 1, 0);
  std::copy(m.data, m.data + kW * kH, mask.data.begin());
  GestureParams p;
  const GestureResult r = count_fingers_in_mask(mask, p);
  EXPECT_EQ(r.fingers, 3);
  EXPECT_TRUE(r.forearm_found);
  EXPECT_NEAR(r.forearm_direction.y(), 1.0, 1e-6);
  int wrist = 0;
  for (const auto& f : r.candidates) wrist += f.wrist_side && !f.touches_border && f.area_px > 100;
  EXPECT_EQ(wrist, 1) << "the forearm piece between the palm and the gap";
  p.wrist_side_deg = 0;
  p.ignore_border_components = true;
  EXPECT_EQ(count_fingers_in_mask(mask, p).fingers, 4);
}

TEST(FingerCount, DistanceTransformMaximumIsThePalmRadiusAndCentre) {
  for (double radius : {15.0, 27.5, 40.0, 63.0})
    for (double rotation : {0.0, 50.0, 130.0}) {
      SyntheticHand s;
      s.radius = radius;
      s.rotation_deg = rotation;
      s.centre = {300.3, 251.7};
      s.fingers = natural(5);
      const GestureResult r = count_fingers_in_mask(draw(s));
      EXPECT_NEAR(r.palm_radius_px, radius, 1.0) << radius;
      EXPECT_NEAR(r.hand_width_px, 2 * r.palm_radius_px, 1e-12);
      EXPECT_NEAR((r.palm_centre_px - Eigen::Vector2d(300.3, 251.7)).norm(), 0.0, 1.0) << radius;
      EXPECT_NEAR(r.structuring_diameter_px, r.palm_radius_px, 1e-9) << "S = 2 finger widths = W / 2";
    }
}

TEST(FingerCount, FistKnucklesAndPalmCornersAreNotFingers) {
  SyntheticHand s;
  s.knuckles = true;
  const GestureResult r = count_fingers_in_mask(draw(s));
  EXPECT_EQ(r.fingers, 0);
  // A square palm (its rounded corners are what the opening trims) with no fingers either.
  cv::Mat m = cv::Mat::zeros(kH, kW, CV_8UC1);
  cv::rectangle(m, cv::Rect(260, 180, 100, 110), 255, cv::FILLED);
  bar(m, cv::Point2d(310, 240), cv::Point2d(0, 1), 1000, 60);
  Image<std::uint8_t> mask(kW, kH, 1, 0);
  std::copy(m.data, m.data + kW * kH, mask.data.begin());
  EXPECT_EQ(count_fingers_in_mask(mask).fingers, 0);
}

TEST(FingerCount, EmptyAndTinyMasksFindNoHand) {
  Image<std::uint8_t> empty(kW, kH, 1, 0);
  EXPECT_FALSE(count_fingers_in_mask(empty).hand_found);
  Image<std::uint8_t> speck(kW, kH, 1, 0);
  for (int v = 10; v < 20; ++v)
    for (int u = 10; u < 20; ++u) speck.at(u, v) = 255;
  const GestureResult r = count_fingers_in_mask(speck);
  EXPECT_FALSE(r.hand_found);
  EXPECT_EQ(r.rejected_components, 1);
  EXPECT_THROW(count_fingers_in_mask(Image<std::uint8_t>(4, 4, 3)), std::invalid_argument);
}

TEST(AreaFilter, RemovesSmallSkinColouredBlobsAndKeepsTheHand) {
  for (const auto& tone : kSkinTones) {
    SyntheticHand s;
    s.fingers = natural(3);
    const Image<std::uint8_t> hand = draw(s);
    // A colour image: the hand in this tone on blue, and skin-coloured blobs (each below the area
    // threshold, one of them larger than the hand's fingers) scattered on the background.
    ColourImage rgb(kW, kH, 3);
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u) {
        const std::array<int, 3> bg{40, 70, 170};
        for (int k = 0; k < 3; ++k) rgb.at(u, v, k) = static_cast<std::uint8_t>(hand.at(u, v) ? tone[k] : bg[k]);
      }
    cv::Mat view(kH, kW, CV_8UC3, rgb.data.data());
    const cv::Point blobs[4] = {{60, 60}, {580, 80}, {70, 400}, {560, 420}};
    const int radii[4] = {8, 14, 20, 12};
    for (int b = 0; b < 4; ++b) cv::circle(view, blobs[b], radii[b], cv::Scalar(tone[0], tone[1], tone[2]), cv::FILLED);
    GestureParams p;
    p.keep_debug = true;
    const GestureResult r = count_fingers(rgb, p);
    ASSERT_TRUE(r.hand_found);
    EXPECT_EQ(r.fingers, 3) << tone[0];
    EXPECT_EQ(r.skin_components, 5);
    EXPECT_EQ(r.rejected_components, 4);
    for (int b = 0; b < 4; ++b) {
      EXPECT_EQ(r.skin_mask.at(blobs[b].x, blobs[b].y), 255);
      EXPECT_EQ(r.hand_mask.at(blobs[b].x, blobs[b].y), 0);
    }
    EXPECT_EQ(r.hand_mask.at(320, 240), 255);
    // Without the filter threshold the largest component is still the hand: no blob outweighs it.
    p.min_hand_area = 1e-6;
    EXPECT_EQ(count_fingers(rgb, p).fingers, 3);
  }
}

namespace {

// A colour image of `mask`: `inside(u, v)` colours the hand, the rest is `wall`; per-pixel noise of
// `noise` levels (uniform, deterministic) on every channel.
template <class Colour>
ColourImage paint(const Image<std::uint8_t>& mask, Colour inside, std::array<int, 3> wall, int noise) {
  ColourImage rgb(mask.width, mask.height, 3);
  std::uint32_t x = 2463534242u;
  for (int v = 0; v < mask.height; ++v)
    for (int u = 0; u < mask.width; ++u) {
      const std::array<int, 3> c = mask.at(u, v) ? inside(u, v) : wall;
      for (int k = 0; k < 3; ++k) {
        x ^= x << 13, x ^= x >> 17, x ^= x << 5;
        const int n = noise ? static_cast<int>(x % (2 * noise + 1)) - noise : 0;
        rgb.at(u, v, k) = static_cast<std::uint8_t>(std::clamp(c[k] + n, 0, 255));
      }
    }
  return rgb;
}

}  // namespace

TEST(SkinMask, LightUnsaturatedSkinBeforeABrightWallIsFoundFromTheImagesOwnStatistics) {
  // The palm and forearm pass eq. 9 (S = 0.15); the fingers, lit more, are lighter and less saturated
  // (S = 0.095 < 0.1): under sensor noise only scattered pixels of them pass the paper's test. Refined
  // from the palm's own colours against the white wall's, the fingers are skin.
  SyntheticHand s;
  s.radius = 45;
  s.fingers = natural(3);
  const Image<std::uint8_t> hand = draw(s);
  const auto colour = [&](int u, int v) {
    const double d = std::hypot(u - s.centre.x, v - s.centre.y);
    return d < 1.3 * s.radius || v > s.centre.y ? std::array<int, 3>{205, 165, 145} : std::array<int, 3>{222, 195, 180};
  };
  const ColourImage rgb = paint(hand, colour, {240, 242, 246}, 8);
  GestureParams p;
  p.smoothing_sigma = 0;
  p.adapt_skin = false;
  const GestureResult paper = count_fingers(rgb, p);
  EXPECT_LT(paper.fingers, 3) << "the paper's test alone loses fingers";
  p.adapt_skin = true;
  EXPECT_EQ(count_fingers(rgb, p).fingers, 3);
  p.keep_debug = true;
  p.working_size = 0;  // the masks at full resolution, pixel for pixel
  const GestureResult r = count_fingers(rgb, p);
  EXPECT_TRUE(r.skin_adapted);
  EXPECT_EQ(r.fingers, 3);
  int wrong = 0;
  for (std::size_t i = 0; i < hand.data.size(); ++i) wrong += (r.skin_mask.data[i] != 0) != (hand.data[i] != 0);
  EXPECT_LT(wrong, static_cast<int>(0.02 * std::count(hand.data.begin(), hand.data.end(), 255)));
}

TEST(FingerCount, TheWristAboveASleeveIsNotAFinger) {
  // Two fingers, the bare wrist, then a navy sleeve to the bottom border: the skin does not reach the
  // border, so only the foreground (the sleeve is unlike the wall) tells where the arm leaves the image.
  SyntheticHand s;
  s.radius = 45;
  s.fingers = natural(2);
  s.forearm = false;
  Image<std::uint8_t> hand = draw(s);
  cv::Mat m(kH, kW, CV_8UC1, hand.data.data());
  bar(m, s.centre, cv::Point2d(0, 1), 2.4 * s.radius, 0.8 * s.radius);          // the wrist
  cv::Mat sleeve = cv::Mat::zeros(kH, kW, CV_8UC1);
  bar(sleeve, s.centre + cv::Point2d(0, 2.4 * s.radius), cv::Point2d(0, 1), 1000, 1.6 * s.radius);
  Image<std::uint8_t> arm(kW, kH, 1, 0);
  std::copy(sleeve.data, sleeve.data + kW * kH, arm.data.begin());
  for (std::size_t i = 0; i < arm.data.size(); ++i) arm.data[i] = arm.data[i] || hand.data[i] ? 255 : 0;
  const auto colour = [&](int u, int v) { return hand.at(u, v) ? std::array<int, 3>{170, 110, 80} : std::array<int, 3>{30, 40, 90}; };
  const ColourImage rgb = paint(arm, colour, {120, 125, 118}, 3);
  GestureParams p;
  const GestureResult r = count_fingers(rgb, p);
  EXPECT_TRUE(r.skin_adapted);
  EXPECT_TRUE(r.forearm_found);
  EXPECT_NEAR(r.forearm_direction.y(), 1.0, 0.02);
  EXPECT_EQ(r.fingers, 2);
  p.adapt_skin = false;  // no foreground: the hand does not reach the border and the wrist counts
  EXPECT_EQ(count_fingers(rgb, p).fingers, 3);
  // With the empty scene as the background frame the sleeve is foreground by its change from it.
  p = {};
  const ColourImage empty = paint(Image<std::uint8_t>(kW, kH, 1, 0), colour, {120, 125, 118}, 3);
  const ColourImage half(320, 240, 3);
  const GestureResult b = count_fingers(rgb, p, &empty);
  EXPECT_TRUE(b.forearm_found);
  EXPECT_EQ(b.fingers, 2);
  try {
    count_fingers(rgb, p, &half);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("the background frame is 320x240, the image 640x480"), std::string::npos) << e.what();
  }
}

}  // namespace gesture_test
