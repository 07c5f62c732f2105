// RANSAC homography of the parallel-manipulator paper, sec. 3.2, with oracles: exact correspondences,
// collinear samples, outliers and noise side by side with cv::findHomography.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <random>

#include "twinrig/perception/homography.hpp"

using namespace twinrig::perception;

namespace {

// A card seen in perspective: a plausible image-from-template homography.
Eigen::Matrix3d card_homography() {
  Eigen::Matrix3d h;
  h << 0.82, -0.21, 240.0, 0.17, 0.91, 130.0, 0.00031, -0.00022, 1.0;
  return h;
}

double relative_error(Eigen::Matrix3d a, Eigen::Matrix3d b) {
  a /= a(2, 2);
  b /= b(2, 2);
  return (a - b).norm() / b.norm();
}

struct Data {
  std::vector<Eigen::Vector2d> src, dst;
  std::vector<bool> outlier;
};

Data correspondences(int n, double outlier_fraction, double noise_px, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, noise_px);
  const Eigen::Matrix3d h = card_homography();
  Data d;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d p(300 * u(rng), 420 * u(rng));  // template pixels of a 300 x 420 card
    const bool out = u(rng) < outlier_fraction;
    Eigen::Vector2d q = apply_homography(h, p);
    if (out) q = Eigen::Vector2d(640 * u(rng), 480 * u(rng));
    else q += Eigen::Vector2d(g(rng), g(rng));
    d.src.push_back(p);
    d.dst.push_back(q);
    d.outlier.push_back(out);
  }
  return d;
}

// RMS transfer error of H over the true inliers, against the true mapping (px).
double rms_against_truth(const Eigen::Matrix3d& h, const Data& d) {
  double s = 0;
  int n = 0;
  for (std::size_t i = 0; i < d.src.size(); ++i)
    if (!d.outlier[i]) s += (apply_homography(h, d.src[i]) - apply_homography(card_homography(), d.src[i])).squaredNorm(), ++n;
  return std::sqrt(s / n);
}

}  // namespace

TEST(Homography, ExactCorrespondencesRecoverH) {
  const Data d = correspondences(20, 0.0, 0.0, 3);
  EXPECT_LT(relative_error(homography_dlt(d.src, d.dst), card_homography()), 1e-6);
  // Exactly four points determine it too.
  EXPECT_LT(relative_error(homography_dlt({d.src.begin(), d.src.begin() + 4}, {d.dst.begin(), d.dst.begin() + 4}), card_homography()), 1e-6);
  const HomographyFit f = ransac_homography(d.src, d.dst);
  ASSERT_TRUE(f.ok);
  EXPECT_EQ(f.inlier_count, 20);
  EXPECT_LT(relative_error(f.h, card_homography()), 1e-6);
  EXPECT_THROW(homography_dlt({d.src.begin(), d.src.begin() + 3}, {d.dst.begin(), d.dst.begin() + 3}), std::invalid_argument);
}

TEST(Homography, CollinearSamplesAreRejected) {
  EXPECT_TRUE(degenerate_sample({Eigen::Vector2d(0, 0), {1, 1}, {2, 2.001}, {5, 0}}, 0.01));
  EXPECT_TRUE(degenerate_sample({Eigen::Vector2d(0, 0), {0, 0}, {2, 7}, {5, 0}}, 0.01)) << "a repeated point";
  EXPECT_FALSE(degenerate_sample({Eigen::Vector2d(0, 0), {10, 0}, {10, 10}, {0, 10}}, 0.01));
  // Half the points on one line: RANSAC draws degenerate samples (about 3 in 10 samples), rejects them,
  // and still fits. Exact data ends the search at the first good sample, so over 20 sampler seeds.
  Data d = correspondences(40, 0.0, 0.0, 5);
  for (int i = 0; i < 20; ++i) {
    d.src[i] = Eigen::Vector2d(10 + 12 * i, 50 + 6 * i);
    d.dst[i] = apply_homography(card_homography(), d.src[i]);
  }
  int degenerate = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    HomographyRansacParams p;
    p.seed = seed;
    const HomographyFit f = ransac_homography(d.src, d.dst, p);
    ASSERT_TRUE(f.ok) << "seed " << seed;
    EXPECT_LT(relative_error(f.h, card_homography()), 1e-6) << "seed " << seed;
    degenerate += f.degenerate_samples;
  }
  EXPECT_GT(degenerate, 0);
}

TEST(Homography, OutliersAndNoiseSideBySideWithOpenCv) {
  for (const double outliers : {0.2, 0.4, 0.6}) {
    const Data d = correspondences(200, outliers, 0.5, 11);
    const HomographyFit f = ransac_homography(d.src, d.dst);
    ASSERT_TRUE(f.ok);
    int tp = 0, fp = 0, fn = 0;
    for (std::size_t i = 0; i < d.src.size(); ++i) {
      tp += f.inliers[i] && !d.outlier[i];
      fp += f.inliers[i] && d.outlier[i];
      fn += !f.inliers[i] && !d.outlier[i];
    }
    std::vector<cv::Point2f> s, t;
    for (std::size_t i = 0; i < d.src.size(); ++i)
      s.emplace_back(static_cast<float>(d.src[i].x()), static_cast<float>(d.src[i].y())),
          t.emplace_back(static_cast<float>(d.dst[i].x()), static_cast<float>(d.dst[i].y()));
    cv::Mat mask;
    const cv::Mat hc = cv::findHomography(s, t, cv::RANSAC, 3.0, mask);
    Eigen::Matrix3d ho;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) ho(r, c) = hc.at<double>(r, c);
    int cv_tp = 0, cv_fp = 0;
    for (std::size_t i = 0; i < d.src.size(); ++i) cv_tp += mask.at<uchar>(static_cast<int>(i)) && !d.outlier[i], cv_fp += mask.at<uchar>(static_cast<int>(i)) && d.outlier[i];
    const double ours = rms_against_truth(f.h, d), theirs = rms_against_truth(ho, d);
    std::printf("outliers %.0f %%: twinrig inliers %d (false %d, missed %d), RMS %.3f px, %d samples | OpenCV inliers %d (false %d), RMS %.3f px\n",
                100 * outliers, tp, fp, fn, ours, f.iterations, cv_tp, cv_fp, theirs);
    EXPECT_LE(fp, 2) << outliers;
    EXPECT_GE(tp, (tp + fn) * 95 / 100) << outliers;
    EXPECT_LT(ours, 0.3) << "0.5 px noise over ~" << tp << " inliers";
    EXPECT_LT(ours, 1.5 * theirs + 0.05) << "no worse than OpenCV's";
  }
}

TEST(Homography, DeterministicForASeedAndCardCentreIsTheMeanOfItsCorners) {
  const Data d = correspondences(100, 0.3, 0.5, 17);
  const HomographyFit a = ransac_homography(d.src, d.dst), b = ransac_homography(d.src, d.dst);
  EXPECT_EQ(a.inliers, b.inliers);
  EXPECT_EQ(a.h, b.h);
  const std::array<Eigen::Vector2d, 4> corners = {Eigen::Vector2d(0, 0), {300, 0}, {300, 420}, {0, 420}};
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& c : corners) mean += apply_homography(card_homography(), c) / 4.0;
  EXPECT_LT((projected_centre(card_homography(), corners) - mean).norm(), 1e-12);
  HomographyRansacParams bad;
  bad.confidence = 1.0;
  EXPECT_THROW(ransac_homography(d.src, d.dst, bad), std::invalid_argument);
}

// The result should depend on the data, not on which sample won: with the features on the middle of the
// card only (a court card's portrait) the card's corners are extrapolated, and one re-fit on the winning
// sample's inliers leaves the projected centre wandering with the sampler's seed; re-fitting until the
// inliers settle keeps it within a fraction of a pixel.
TEST(Homography, CardCentreHardlyDependsOnTheSamplerSeed) {
  const std::array<Eigen::Vector2d, 4> corners = {Eigen::Vector2d(0, 0), {300, 0}, {300, 420}, {0, 420}};
  const Eigen::Vector2d truth = projected_centre(card_homography(), corners);
  double worst_spread[2] = {0, 0}, worst_error[2] = {0, 0};
  for (unsigned data_seed = 1; data_seed <= 10; ++data_seed) {
    std::mt19937 rng(data_seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::normal_distribution<double> g(0.0, 0.4);
    std::vector<Eigen::Vector2d> src, dst;
    for (int i = 0; i < 60; ++i) {
      const Eigen::Vector2d p(75 + 150 * u(rng), 105 + 210 * u(rng));
      Eigen::Vector2d q = apply_homography(card_homography(), p) + Eigen::Vector2d(g(rng), g(rng));
      if (u(rng) < 0.3) q = Eigen::Vector2d(640 * u(rng), 480 * u(rng));
      src.push_back(p), dst.push_back(q);
    }
    for (int variant = 0; variant < 2; ++variant) {
      std::vector<Eigen::Vector2d> centres;
      for (std::uint64_t seed = 1; seed <= 20; ++seed) {
        HomographyRansacParams p;
        p.threshold_px = 2.5;
        p.seed = seed;
        if (variant == 0) p.refit_rounds = 1;
        const HomographyFit fit = ransac_homography(src, dst, p);
        ASSERT_TRUE(fit.ok);
        centres.push_back(projected_centre(fit.h, corners));
      }
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      for (const auto& c : centres) mean += c / static_cast<double>(centres.size());
      for (const auto& c : centres) {
        worst_spread[variant] = std::max(worst_spread[variant], (c - mean).norm());
        worst_error[variant] = std::max(worst_error[variant], (c - truth).norm());
      }
    }
  }
  std::printf("centre over 20 sampler seeds x 10 data sets: one re-fit spread %.3f px, error %.3f px; "
              "re-fit until settled spread %.3f px, error %.3f px\n",
              worst_spread[0], worst_error[0], worst_spread[1], worst_error[1]);
  EXPECT_LT(worst_spread[1], 0.25);
  EXPECT_LT(worst_spread[1], worst_spread[0]);
}
