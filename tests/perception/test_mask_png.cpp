#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "twinrig/perception/image_codec.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/perception/mask_png.hpp"

using namespace twinrig::perception;


// Runs of every length around deflate's match limits (1, 2, 3, 258, 259, 260, 261, whole rows and
// more), empty and full masks, a 1-pixel mask and random ones decode, by libpng and by OpenCV, to the mask.
TEST(MaskPng, DecodesToTheMaskByEveryDecoder) {
  std::vector<Image<std::uint8_t>> masks;
  masks.emplace_back(640, 480);                         // empty
  masks.emplace_back(1, 1);                             // one pixel, off
  masks.emplace_back(1, 1), masks.back().data[0] = 255;  // one pixel, on
  masks.emplace_back(300, 7);
  for (auto& c : masks.back().data) c = 255;  // full
  Image<std::uint8_t> lengths(700, 40);
  int v = 0;
  for (int n : {1, 2, 3, 4, 257, 258, 259, 260, 261, 516, 517, 699, 700}) {
    for (int u = 0; u < n; ++u) lengths.at(u, v) = 255;                // from the row's start
    for (int u = 0; u < n && u + 5 < 700; ++u) lengths.at(699 - u, v + 1) = 255;  // to its end
    ++(v += 2);
  }
  masks.push_back(lengths);
  std::mt19937 rng(7);
  for (int i = 0; i < 20; ++i) {
    Image<std::uint8_t> m(1 + rng() % 700, 1 + rng() % 60);
    const unsigned density = rng() % 100;
    int run = 0;
    bool on = false;
    for (auto& c : m.data) {
      if (run-- <= 0) on = rng() % 100 < density, run = static_cast<int>(rng() % (i < 10 ? 5 : 400));
      c = on ? 255 : 0;
    }
    masks.push_back(m);
  }
  for (std::size_t i = 0; i < masks.size(); ++i) {
    const Image<std::uint8_t>& mask = masks[i];
    const MaskSpans spans = spans_of(mask);
    long long on = 0;
    for (auto c : mask.data) on += c != 0;
    EXPECT_EQ(spans.pixels(), on);
    const std::vector<std::uint8_t> png = encode_mask_png(spans);
    const DecodedImage d = decode_image(png.data(), png.size(), "mask " + std::to_string(i));
    ASSERT_EQ(d.width, mask.width);
    ASSERT_EQ(d.height, mask.height);
    ASSERT_EQ(d.channels, 1);
    ASSERT_EQ(d.bits, 8);
    EXPECT_EQ(d.samples8, mask.data) << "mask " << i << " " << mask.width << " x " << mask.height;
    const cv::Mat cv_decoded = cv::imdecode(png, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(cv_decoded.type(), CV_8UC1);
    EXPECT_TRUE(std::equal(mask.data.begin(), mask.data.end(), cv_decoded.datastart)) << "mask " << i;
  }
}

// A typical recording mask (an object's few thousand pixels in a 640 x 480 frame), and an empty one, are
// within a quarter of what zlib makes of them.
TEST(MaskPng, ASparseMaskStaysSmall) {
  Image<std::uint8_t> mask(640, 480);
  for (int v = 200; v < 260; ++v)
    for (int u = 300 + (v % 7); u < 380 - (v % 5); ++u) mask.at(u, v) = 255;
  for (int empty = 0; empty < 2; ++empty) {
    if (empty) mask = Image<std::uint8_t>(640, 480);
    const auto runs = encode_mask_png(spans_of(mask)), zlib = grey_png(mask);
    EXPECT_LE(4 * runs.size(), 5 * zlib.size()) << runs.size() << " against " << zlib.size();
  }
}

TEST(MaskPng, BadSpansAreRefused) {
  MaskSpans m(10, 2);
  m.start_row();
  m.add(3, 5);
  m.add(4, 6);  // overlaps
  m.start_row();
  m.finish();
  EXPECT_THROW(encode_mask_png(m), std::invalid_argument);
  MaskSpans wide(10, 1);
  wide.start_row();
  wide.add(8, 11);
  wide.finish();
  EXPECT_THROW(encode_mask_png(wide), std::invalid_argument);
  MaskSpans short_rows(10, 3);
  short_rows.start_row();
  short_rows.finish();
  EXPECT_THROW(encode_mask_png(short_rows), std::invalid_argument);
  EXPECT_THROW(encode_mask_png(MaskSpans(0, 4)), std::invalid_argument);
}
