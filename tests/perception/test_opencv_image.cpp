#include <gtest/gtest.h>

#include "twinrig/perception/opencv_image.hpp"

using namespace twinrig::perception;

TEST(OpencvImage, AViewSharesThePixelsAndKeepsTheLayout) {
  Image<std::uint16_t> img(5, 3, 2);
  img.at(4, 2, 1) = 4242;
  cv::Mat m = mat_view(img);
  EXPECT_EQ(m.type(), CV_16UC2);
  EXPECT_EQ(m.cols, 5);
  EXPECT_EQ(m.rows, 3);
  EXPECT_EQ((m.at<cv::Vec<std::uint16_t, 2>>(2, 4)[1]), 4242);
  m.at<cv::Vec<std::uint16_t, 2>>(0, 1)[0] = 7;  // writes through
  EXPECT_EQ(img.at(1, 0, 0), 7);
}

TEST(OpencvImage, RgbToBgrAndBackIsExactAndSwapsChannels) {
  ColourImage rgb(7, 4, 3);
  for (std::size_t i = 0; i < rgb.data.size(); ++i) rgb.data[i] = static_cast<std::uint8_t>(i * 37 + 11);
  const cv::Mat bgr = to_bgr(rgb);
  ASSERT_EQ(bgr.type(), CV_8UC3);
  const cv::Vec3b p = bgr.at<cv::Vec3b>(3, 6);
  EXPECT_EQ(p[0], rgb.at(6, 3, 2));
  EXPECT_EQ(p[2], rgb.at(6, 3, 0));
  EXPECT_EQ(from_bgr(bgr).data, rgb.data);
  // A non-continuous region of interest copies out right too.
  const cv::Mat roi = bgr(cv::Rect(2, 1, 3, 2));
  const ColourImage part = from_bgr(roi);
  EXPECT_EQ(part.width, 3);
  EXPECT_EQ(part.at(0, 0, 1), rgb.at(2, 1, 1));
}

TEST(OpencvImage, WrongTypesAreRefused) {
  EXPECT_THROW(to_bgr(ColourImage(4, 4, 1)), std::invalid_argument);
  EXPECT_THROW(from_bgr(cv::Mat(4, 4, CV_8UC1)), std::invalid_argument);
  EXPECT_THROW(image_of<float>(cv::Mat(4, 4, CV_8UC1)), std::invalid_argument);
}
