#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "twinrig/perception/contour_dtw.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace contour_dtw_test {

using namespace twinrig::perception;

namespace {

constexpr double kPi = std::numbers::pi;

// Uniform in [0, 1) from the raw 32-bit output, so the numbers are the same with every standard library.
double uniform01(std::mt19937& rng) { return static_cast<double>(rng()) / 4294967296.0; }

// Standard normal by Box-Muller on uniform01.
double normal(std::mt19937& rng) {
  const double u1 = 1.0 - uniform01(rng);
  const double u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

std::vector<double> random_sequence(std::mt19937& rng, int n) {
  std::vector<double> s(static_cast<std::size_t>(n));
  for (auto& v : s) v = 10.0 * uniform01(rng);
  return s;
}

// Boundary pixels of an axis-aligned ellipse with semi-axes a (along x) and b (along y), centre
// (cx, cy), traversed counter-clockwise on screen from the +x ray, about one sample per pixel of
// perimeter; Gaussian noise of `sigma` px on each coordinate, then rounded to whole pixels.
Contour ellipse_pixels(double cx, double cy, double a, double b, double sigma = 0.0, std::uint32_t seed = 1) {
  std::mt19937 rng(seed);
  const double h = (a - b) * (a - b) / ((a + b) * (a + b));
  const double perimeter = kPi * (a + b) * (1.0 + 3.0 * h / (10.0 + std::sqrt(4.0 - 3.0 * h)));
  const int n = static_cast<int>(std::lround(perimeter));
  Contour c;
  for (int k = 0; k < n; ++k) {
    const double t = 2.0 * kPi * k / n;
    double x = cx + a * std::cos(t);
    double y = cy - b * std::sin(t);
    if (sigma > 0.0) {
      x += sigma * normal(rng);
      y += sigma * normal(rng);
    }
    const Eigen::Vector2d p(std::round(x), std::round(y));
    if (!c.empty() && c.back() == p) continue;
    c.push_back(p);
  }
  while (c.size() > 1 && c.back() == c.front()) c.pop_back();
  return c;
}

Contour circle_pixels(double cx, double cy, double r, double sigma = 0.0, std::uint32_t seed = 1) {
  return ellipse_pixels(cx, cy, r, r, sigma, seed);
}

// An ellipse squashed along y by `fraction` of the radius r: semi-axes r and r (1 - fraction).
ContourSequence squashed(double r, double fraction, double sigma = 0.0, std::uint32_t seed = 1, double dx = 0.0) {
  return order_contour(ellipse_pixels(200.0 + dx, 150.0, r, r * (1.0 - fraction), sigma, seed));
}

ContourSequence circle(double r, double sigma = 0.0, std::uint32_t seed = 1, double dx = 0.0) {
  return order_contour(circle_pixels(200.0 + dx, 150.0, r, sigma, seed));
}

double screen_angle(const Eigen::Vector2d& p, const Eigen::Vector2d& c) {
  return std::atan2(-(p.y() - c.y()), p.x() - c.x());
}

void expect_valid_path(const WarpPath& path, int m, int n) {
  ASSERT_FALSE(path.empty());
  EXPECT_EQ(path.front(), std::make_pair(0, 0));
  EXPECT_EQ(path.back(), std::make_pair(m - 1, n - 1));
  for (std::size_t k = 1; k < path.size(); ++k) {
    const int di = path[k].first - path[k - 1].first;
    const int dj = path[k].second - path[k - 1].second;
    EXPECT_TRUE((di == 1 && dj == 0) || (di == 0 && dj == 1) || (di == 1 && dj == 1))
        << "step " << k << ": (" << di << ", " << dj << ")";
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Scalar DTW: the FACTS.md sec. 4 oracles.

TEST(Dtw, RepeatedSampleCostsNothing) {
  const DtwResult r = dtw({1, 2, 3}, {1, 2, 2, 3}, -1, DtwCost::kAbsolute);
  EXPECT_DOUBLE_EQ(r.distance, 0.0);
  EXPECT_DOUBLE_EQ(dtw({1, 2, 3}, {1, 2, 2, 3}, default_band(3, 4), DtwCost::kAbsolute).distance, 0.0);
  expect_valid_path(r.path, 3, 4);
}

TEST(Dtw, ExtraTrailingSampleCostsItsDifference) {
  EXPECT_DOUBLE_EQ(dtw({1, 2, 3}, {1, 2, 2, 3, 4}, -1, DtwCost::kAbsolute).distance, 1.0);
  EXPECT_DOUBLE_EQ(dtw({1, 2, 3}, {1, 2, 2, 3, 4}, default_band(3, 5), DtwCost::kAbsolute).distance, 1.0);
}

TEST(Dtw, SquaredCostWithFinalRootMatchesDtaidistance) {
  const std::vector<double> s1 = {0, 0, 1, 2, 1, 0, 1, 0, 0};
  const std::vector<double> s2 = {0, 1, 2, 0, 0, 0, 0, 0, 0};
  EXPECT_DOUBLE_EQ(dtw(s1, s2, -1, DtwCost::kSquaredThenRoot).distance, std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(dtw(s1, s2, 9, DtwCost::kSquaredThenRoot).distance, std::sqrt(2.0));
  // Band radius 0: the diagonal only, sum of squared differences 8.
  const DtwResult diag = dtw(s1, s2, 0, DtwCost::kSquaredThenRoot);
  EXPECT_DOUBLE_EQ(diag.distance, std::sqrt(8.0));
  ASSERT_EQ(diag.path.size(), s1.size());
  for (std::size_t k = 0; k < diag.path.size(); ++k) EXPECT_EQ(diag.path[k].first, diag.path[k].second);
}

TEST(Dtw, DefaultBandIsPaperFormula) {
  // Hui et al., sec. III-D: v = max(max(M, N) / 5, |M - N|)
  EXPECT_EQ(default_band(100, 100), 20);
  EXPECT_EQ(default_band(100, 90), 20);
  EXPECT_EQ(default_band(100, 70), 30);
  EXPECT_EQ(default_band(3, 5), 2);
  EXPECT_EQ(default_band(4, 4), 0);
}

TEST(Dtw, BandNarrowerThanLengthDifferenceHasNoPath) {
  const DtwResult r = dtw({1, 2, 3}, {1, 2, 2, 3, 4}, 1, DtwCost::kAbsolute);
  EXPECT_TRUE(std::isinf(r.distance));
  EXPECT_TRUE(r.path.empty());
}

TEST(Dtw, OutOfBandCellsAreInfinite) {
  std::mt19937 rng(7);
  const auto a = random_sequence(rng, 12);
  const auto b = random_sequence(rng, 10);
  const int band = 3;
  const DtwResult r = dtw(a, b, band, DtwCost::kAbsolute);
  ASSERT_EQ(r.accumulated.rows(), 12);
  ASSERT_EQ(r.accumulated.cols(), 10);
  for (int i = 0; i < 12; ++i) {
    for (int j = 0; j < 10; ++j) {
      if (std::abs(i - j) > band) {
        EXPECT_TRUE(std::isinf(r.accumulated(i, j))) << i << ", " << j;
      } else {
        EXPECT_TRUE(std::isfinite(r.accumulated(i, j))) << i << ", " << j;
      }
    }
  }
  EXPECT_DOUBLE_EQ(r.accumulated(11, 9), r.distance);
}

TEST(Dtw, BandAsWideAsTheSequencesEqualsUnconstrained) {
  std::mt19937 rng(12345);
  for (int trial = 0; trial < 20; ++trial) {
    const int m = 5 + static_cast<int>(rng() % 30);
    const int n = 5 + static_cast<int>(rng() % 30);
    const auto a = random_sequence(rng, m);
    const auto b = random_sequence(rng, n);
    for (const DtwCost cost : {DtwCost::kAbsolute, DtwCost::kSquaredThenRoot}) {
      const double free = dtw(a, b, -1, cost).distance;
      EXPECT_DOUBLE_EQ(dtw(a, b, std::max(m, n), cost).distance, free);
      EXPECT_DOUBLE_EQ(dtw(a, b, std::max(m, n) - 1, cost).distance, free);
      EXPECT_DOUBLE_EQ(dtw(a, b, 1000, cost).distance, free);
    }
  }
}

TEST(Dtw, DistanceNeverIncreasesAsTheBandWidens) {
  std::mt19937 rng(2024);
  for (int trial = 0; trial < 20; ++trial) {
    const int m = 5 + static_cast<int>(rng() % 30);
    const int n = 5 + static_cast<int>(rng() % 30);
    const auto a = random_sequence(rng, m);
    const auto b = random_sequence(rng, n);
    for (const DtwCost cost : {DtwCost::kAbsolute, DtwCost::kSquaredThenRoot}) {
      double previous = std::numeric_limits<double>::infinity();
      for (int band = 0; band <= std::max(m, n); ++band) {
        const double d = dtw(a, b, band, cost).distance;
        EXPECT_LE(d, previous) << "band " << band << ", trial " << trial;
        if (band >= std::abs(m - n)) {
          EXPECT_TRUE(std::isfinite(d));
        }
        previous = d;
      }
    }
  }
}

TEST(Dtw, PathIsMonotoneAndCarriesTheDistance) {
  std::mt19937 rng(99);
  for (int trial = 0; trial < 20; ++trial) {
    const int m = 3 + static_cast<int>(rng() % 25);
    const int n = 3 + static_cast<int>(rng() % 25);
    const auto a = random_sequence(rng, m);
    const auto b = random_sequence(rng, n);
    const DtwResult r = dtw(a, b, default_band(m, n), DtwCost::kAbsolute);
    expect_valid_path(r.path, m, n);
    double along = 0.0;
    for (const auto& [i, j] : r.path) along += std::abs(a[i] - b[j]);
    EXPECT_NEAR(along, r.distance, 1e-9);
  }
}

TEST(Dtw, EmptySequenceThrows) {
  EXPECT_THROW(dtw({}, {1.0}, -1, DtwCost::kAbsolute), std::invalid_argument);
  EXPECT_THROW(order_contour({}), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Contour sequences.

TEST(ContourOrder, CircleStartsAtRightmostPixelAndRunsCounterClockwiseOnScreen) {
  const Contour pixels = circle_pixels(200, 150, 50);
  // Shuffled input: ordered by angle.
  Contour shuffled = pixels;
  std::mt19937 rng(3);
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  const ContourSequence s = order_contour(shuffled);
  EXPECT_EQ(s.method, ContourOrderMethod::kAngleSort);
  ASSERT_EQ(s.points.size(), pixels.size());
  EXPECT_NEAR(s.centre.x(), 200.0, 0.5);
  EXPECT_NEAR(s.centre.y(), 150.0, 0.5);
  EXPECT_EQ(s.points.front(), Eigen::Vector2d(250, 150));
  // Counter-clockwise on screen: the next pixels go up the screen (smaller y), still right.
  EXPECT_LT(s.points[3].y(), 150.0);
  EXPECT_GT(s.points[3].x(), 245.0);
  // A quarter of the way round the pixel is at the top of the screen.
  const Eigen::Vector2d quarter = s.points[s.points.size() / 4];
  EXPECT_NEAR(quarter.x(), 200.0, 3.0);
  EXPECT_NEAR(quarter.y(), 100.0, 1.0);
  // Screen angles increase along the sequence (unwrapped from 0 to 2 pi).
  double previous = -1e-9;
  for (const auto& p : s.points) {
    double t = screen_angle(p, s.centre);
    if (t < screen_angle(s.points.front(), s.centre)) t += 2.0 * kPi;
    EXPECT_GE(t, previous);
    previous = t;
  }
}

TEST(ContourOrder, OrderedChainKeepsTraversalAndIsReversedWhenClockwise) {
  // A dense chain of 8-connected pixels (one sample per ~0.7 px of perimeter, duplicates removed).
  Contour chain;
  for (int k = 0; k < 450; ++k) {
    const double t = 2.0 * kPi * k / 450 + 1.0;  // starts away from the +x ray
    const Eigen::Vector2d p(std::round(100 + 50 * std::cos(t)), std::round(80 + 50 * std::sin(t)));
    if (chain.empty() || chain.back() != p) chain.push_back(p);
  }
  while (chain.back() == chain.front()) chain.pop_back();
  // With y down, increasing t with +sin moves down the screen: clockwise on screen.
  const ContourSequence s = order_contour(chain);
  EXPECT_EQ(s.method, ContourOrderMethod::kChain);
  EXPECT_EQ(s.points.front(), Eigen::Vector2d(150, 80));
  EXPECT_LT(s.points[3].y(), 80.0);
  // Same as the sequence of the reversed (already counter-clockwise) chain.
  const Contour reversed(chain.rbegin(), chain.rend());
  EXPECT_EQ(order_contour(reversed).points, s.points);
  for (std::size_t k = 0; k < s.points.size(); ++k) {
    EXPECT_LE((s.points[(k + 1) % s.points.size()] - s.points[k]).norm(), std::sqrt(2.0) + 1e-12);
  }
}

TEST(ContourOrder, NonStarShapedChainKeepsNeighboursTogether) {
  // Boundary of a U-shaped block (a 40 x 40 square with a 10 x 30 slot cut from the top), walked
  // along its outline: the rays from its centre meet it more than once.
  const std::vector<Eigen::Vector2d> corners = {{0, 0},   {15, 0},  {15, 30}, {25, 30},
                                                {25, 0},  {40, 0},  {40, 40}, {0, 40}};
  Contour outline;
  for (std::size_t k = 0; k < corners.size(); ++k) {
    const Eigen::Vector2d a = corners[k];
    const Eigen::Vector2d b = corners[(k + 1) % corners.size()];
    const int steps = static_cast<int>(std::lround((b - a).cwiseAbs().maxCoeff()));
    for (int s = 0; s < steps; ++s) outline.push_back(a + (b - a) * s / steps);
  }
  const ContourSequence s = order_contour(outline);
  EXPECT_EQ(s.method, ContourOrderMethod::kChain);
  ASSERT_EQ(s.points.size(), outline.size());
  for (std::size_t k = 0; k < s.points.size(); ++k) {
    EXPECT_LE((s.points[(k + 1) % s.points.size()] - s.points[k]).norm(), 1.0 + 1e-12) << k;
  }
  EXPECT_GT(s.points.front().x(), s.centre.x());
}

TEST(ContourOrder, PrincipalAxesOfAnEllipse) {
  const ContourSequence s = order_contour(ellipse_pixels(100, 100, 60, 30));
  EXPECT_NEAR(std::abs(s.axes.col(0).x()), 1.0, 1e-3);
  EXPECT_NEAR(std::abs(s.axes.col(1).y()), 1.0, 1e-3);
  EXPECT_GT(s.axis_variances(0), s.axis_variances(1));
}

// ---------------------------------------------------------------------------------------------
// Comparison: eq. 7 and the deformation test.

TEST(ContourCompare, ScoreAndRuns) {
  EXPECT_DOUBLE_EQ(warping_score({1.0, 1.0, 1.0}), std::exp(-1.0));
  EXPECT_DOUBLE_EQ(warping_score({0.0, 2.0}), std::exp(-1.0));
  EXPECT_FALSE(is_deformed({5, 5, 5, 0, 0, 0}));
  EXPECT_TRUE(is_deformed({0, 5, 5, 5, 5, 0}));
  EXPECT_FALSE(is_deformed({0, 5, 5, 4, 5, 5, 0}));  // 4 px is not more than 4 px
  // A run across the end and the start of the closed contour.
  EXPECT_EQ(longest_displaced_run({5, 5, 0, 0, 5, 5}, 4.0, true), 4);
  EXPECT_EQ(longest_displaced_run({5, 5, 0, 0, 5, 5}, 4.0, false), 2);
  EXPECT_EQ(longest_displaced_run({5, 5, 5}, 4.0, true), 3);
}

TEST(ContourCompare, IdenticalContoursScoreOne) {
  const ContourSequence c = circle(50);
  const ContourComparison cmp = compare_contours(c, c);
  EXPECT_FALSE(cmp.deformed);
  EXPECT_DOUBLE_EQ(cmp.score, 1.0);
  EXPECT_DOUBLE_EQ(cmp.dtw_distance, 0.0);
  EXPECT_EQ(cmp.path.size(), c.points.size());
  EXPECT_TRUE(contours_match(c, c));
  const ContourSequence e = squashed(50, 0.3, 1.0, 5);
  EXPECT_DOUBLE_EQ(compare_contours(e, e).score, 1.0);
}

TEST(ContourCompare, ShiftedCircleIsNotDeformed) {
  const ContourSequence a = circle(50);
  const ContourSequence b = circle(50, 0.0, 1, 10.0);
  const ContourComparison cmp = compare_contours(a, b);
  expect_valid_path(cmp.path, static_cast<int>(a.points.size()), static_cast<int>(b.points.size()));
  EXPECT_FALSE(cmp.deformed) << "shift " << cmp.shift.transpose() << " run " << cmp.longest_run;
  EXPECT_TRUE(contours_match(cmp));
  // The shift is found and aligned away (shift_from_path).
  EXPECT_NEAR(cmp.shift.x(), 10.0, 1e-9);
  EXPECT_NEAR(cmp.shift.y(), 0.0, 1e-9);
  EXPECT_NEAR(cmp.dtw_distance, 0.0, 1e-9);
  // The paper's own comparison (image pixels aligned, each contour about its own centre) agrees.
  MaterialClassifierParams paper;
  paper.shift_from_path = false;
  const ContourComparison p = compare_contours(a, b, paper);
  EXPECT_FALSE(p.deformed);
  EXPECT_GT(p.dtw_distance, 0.0);  // the pixels did move
}

TEST(ContourCompare, AlignmentAboutCentresIgnoresAWholeContourShift) {
  // Not in the paper (it aligns image pixels): with align_about_centres an integer shift of the
  // whole contour changes nothing.
  MaterialClassifierParams params;
  params.align_about_centres = true;
  const ContourSequence a = squashed(50, 0.2, 1.0, 1);
  const ContourComparison still = compare_contours(a, squashed(50, 0.2, 1.0, 2), params);
  const ContourComparison moved = compare_contours(a, squashed(50, 0.2, 1.0, 2, 10.0), params);
  EXPECT_FALSE(moved.deformed);
  EXPECT_EQ(moved.path, still.path);
  EXPECT_DOUBLE_EQ(moved.score, still.score);
  EXPECT_NEAR(moved.dtw_distance, still.dtw_distance, 1e-9);
}

TEST(ContourCompare, CircleVersusSquashedEllipseIsDeformed) {
  const ContourSequence a = circle(50);
  const ContourSequence b = squashed(50, 0.2);
  const ContourComparison cmp = compare_contours(a, b);
  EXPECT_EQ(cmp.band, default_band(static_cast<int>(a.points.size()), static_cast<int>(b.points.size())));
  EXPECT_TRUE(cmp.deformed);
  EXPECT_LT(cmp.score, 0.75);
  EXPECT_GT(cmp.longest_run, 3);
  EXPECT_FALSE(contours_match(cmp));
}

TEST(ContourCompare, NoisyCirclesAreNotDeformed) {
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    const ContourComparison cmp = compare_contours(circle(50, 1.0, seed), circle(50, 1.0, seed + 100));
    EXPECT_FALSE(cmp.deformed) << "seed " << seed << ", run " << cmp.longest_run;
  }
}

// ---------------------------------------------------------------------------------------------
// Classification (FACTS.md reading of Hui et al., sec. III-D and Table I).

TEST(MaterialClassifier, Names) {
  EXPECT_EQ(to_string(Material::kRigid), "rigid");
  EXPECT_EQ(to_string(Material::kElastic), "elastic");
  EXPECT_EQ(to_string(Material::kPlastic), "plastic");
  EXPECT_EQ(to_string(Material::kElastoPlastic), "elasto-plastic");
}

TEST(MaterialClassifier, SyntheticTriples) {
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    const std::uint32_t s = 10 * seed;
    // Rigid: three circles r = 50 px with 1 px noise.
    EXPECT_EQ(classify_material(circle(50, 1.0, s), circle(50, 1.0, s + 1), circle(50, 1.0, s + 2)).material,
              Material::kRigid)
        << "seed " << seed;
    // Elastic: circle, ellipse squashed by 20 %, circle again.
    EXPECT_EQ(classify_material(circle(50, 1.0, s), squashed(50, 0.2, 1.0, s + 1), circle(50, 1.0, s + 2)).material,
              Material::kElastic)
        << "seed " << seed;
    // Plastic: circle, ellipse squashed by 20 %, the same ellipse.
    EXPECT_EQ(
        classify_material(circle(50, 1.0, s), squashed(50, 0.2, 1.0, s + 1), squashed(50, 0.2, 1.0, s + 2)).material,
        Material::kPlastic)
        << "seed " << seed;
    // Elasto-plastic: circle, ellipse squashed by 30 %, partly recovered to 15 %.
    EXPECT_EQ(
        classify_material(circle(50, 1.0, s), squashed(50, 0.3, 1.0, s + 1), squashed(50, 0.15, 1.0, s + 2)).material,
        Material::kElastoPlastic)
        << "seed " << seed;
  }
}

TEST(MaterialClassifier, DecisionCarriesTheThreeComparisons) {
  const MaterialDecision d = classify_material(circle(50), squashed(50, 0.3), squashed(50, 0.15));
  EXPECT_TRUE(d.initial_vs_deformed.deformed);
  EXPECT_TRUE(d.initial_vs_released.deformed);
  EXPECT_TRUE(d.deformed_vs_released.deformed);
  EXPECT_FALSE(d.initial_vs_deformed.path.empty());
}

TEST(MaterialClassifier, VoteIsMajorityWithFirstSeenTieBreak) {
  using M = Material;
  EXPECT_EQ(vote_material({M::kElastic, M::kPlastic, M::kElastic}), M::kElastic);
  EXPECT_EQ(vote_material({M::kPlastic, M::kElastoPlastic, M::kElastoPlastic}), M::kElastoPlastic);
  EXPECT_EQ(vote_material({M::kRigid}), M::kRigid);
  // Ties: the tied class voted first wins.
  EXPECT_EQ(vote_material({M::kPlastic, M::kElastic, M::kRigid}), M::kPlastic);
  EXPECT_EQ(vote_material({M::kElastoPlastic, M::kRigid, M::kRigid, M::kElastoPlastic}), M::kElastoPlastic);
  EXPECT_THROW(vote_material({}), std::invalid_argument);
}

TEST(MaterialClassifier, ThreeTrialsVoted) {
  // Two plastic trials and one that looks elastic (the released contour happened to recover).
  std::vector<SqueezeTrial> trials;
  trials.push_back({circle(50, 1.0, 1), squashed(50, 0.2, 1.0, 2), squashed(50, 0.2, 1.0, 3)});
  trials.push_back({circle(50, 1.0, 4), squashed(50, 0.2, 1.0, 5), circle(50, 1.0, 6)});
  trials.push_back({circle(50, 1.0, 7), squashed(50, 0.2, 1.0, 8), squashed(50, 0.2, 1.0, 9)});
  EXPECT_EQ(classify_trials(trials), Material::kPlastic);
  EXPECT_THROW(classify_trials({}), std::invalid_argument);
}

// Occluded points (ours, see MaterialClassifierParams::skip_occluded) leave the score and break runs:
// displaced stretches on the two sides of a finger are not one continuous deformation.
TEST(ContourCompare, OccludedEntriesBreakDisplacedRuns) {
  const ContourSequence a = circle(50);
  ContourSequence b = a;
  for (int k = 10; k <= 15; ++k) b.points[k] += 6.0 * (b.points[k] - b.centre).normalized();
  MaterialClassifierParams plain;
  plain.skip_occluded = false;
  EXPECT_TRUE(compare_contours(a, b, plain).deformed) << "six displaced entries in a row";
  b.occluded.assign(b.points.size(), 0);
  b.occluded[12] = b.occluded[13] = 1;
  const ContourComparison c = compare_contours(a, b);
  EXPECT_GE(c.skipped, 2);
  EXPECT_LE(c.longest_run, 3) << "two runs of two on either side of the occluder";
  EXPECT_FALSE(c.deformed);
}

// The paper's contour is the pixel chain of a binary image; a tracker's one point per angle is divided
// into steps of at most the spacing, closing the last segment back to the first point.
TEST(ContourDensify, DividesEverySegmentAndKeepsTheCorners) {
  const FlaggedContour square{{{0, 0}, {10, 0}, {10, 4}, {0, 4}}, {0, 1, 0, 0}};
  const FlaggedContour d = densify_closed_contour(square, 1.0);
  ASSERT_EQ(d.points.size(), 28u) << "a 10 x 4 square: 28 one-pixel steps";
  ASSERT_EQ(d.left_out.size(), d.points.size());
  for (std::size_t k = 0; k < d.points.size(); ++k)
    EXPECT_NEAR((d.points[(k + 1) % d.points.size()] - d.points[k]).norm(), 1.0, 1e-12) << k;
  // Every original point is kept, in order.
  EXPECT_EQ(d.points[0], Eigen::Vector2d(0, 0));
  EXPECT_EQ(d.points[10], Eigen::Vector2d(10, 0));
  EXPECT_EQ(d.points[14], Eigen::Vector2d(10, 4));
  EXPECT_EQ(d.points[24], Eigen::Vector2d(0, 4));
  // New points are left out where either end is: (10, 0) is, so are 1 .. 9 before it and 11 .. 13
  // after it, but not the corners next to it.
  for (std::size_t k = 0; k < d.points.size(); ++k) {
    const bool flagged = (k >= 1 && k <= 13);
    EXPECT_EQ(d.left_out[k] != 0, flagged) << k << " at " << d.points[k].transpose();
  }
  // A densified contour is a closed chain: order_contour keeps its traversal.
  EXPECT_EQ(order_contour(d.points, d.left_out).method, ContourOrderMethod::kChain);
  // Without flags, only segments longer than the largest step are left out: the two 10 px sides.
  const FlaggedContour jumps = densify_closed_contour({square.points, {}}, 1.0, 5.0);
  ASSERT_EQ(jumps.left_out.size(), 28u);
  for (std::size_t k = 0; k < jumps.points.size(); ++k) {
    const bool flagged = (k >= 1 && k <= 9) || (k >= 15 && k <= 23);
    EXPECT_EQ(jumps.left_out[k] != 0, flagged) << k;
  }
}

TEST(ContourDensify, ShortSegmentsStayAndBadInputThrows) {
  const FlaggedContour fine{{{0, 0}, {0.5, 0}, {0.5, 0.5}}, {}};
  EXPECT_EQ(densify_closed_contour(fine, 1.0).points, fine.points);
  EXPECT_EQ(densify_closed_contour(fine, 1.0).left_out, std::vector<std::uint8_t>(3, 0));
  const FlaggedContour one{{{3, 4}}, {1}};
  const FlaggedContour d = densify_closed_contour(one, 1.0);
  EXPECT_EQ(d.points, one.points);
  EXPECT_EQ(d.left_out, std::vector<std::uint8_t>{1});
  EXPECT_THROW(densify_closed_contour(fine, 0.0), std::invalid_argument);
  EXPECT_THROW(densify_closed_contour(fine, std::nan("")), std::invalid_argument);
  EXPECT_THROW(densify_closed_contour(fine, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(densify_closed_contour({{{0, 0}, {1, 1}}, {1}}, 1.0), std::invalid_argument);
}

// Why the comparison wants the pixel chain: an end of the object moved out by 6 px, seen as one point
// per angle (8 degrees apart here), is 3 entries in a row, "not deformed" by the paper's rule; as the
// pixel chain of the same outline it is 15 continuous pixels.
TEST(ContourDensify, AStretchDisplacedBySixPixelsIsDeformedAsAPixelChain) {
  const auto polygon = [](double stretch) {
    Contour c;
    for (int k = 0; k < 45; ++k) {
      const double t = 2.0 * kPi * k / 45;
      const double r = 50.0 + (k >= 10 && k <= 12 ? stretch : 0.0);
      c.emplace_back(100.0 + r * std::cos(t), 100.0 - r * std::sin(t));
    }
    return c;
  };
  const Contour a = polygon(0.0), b = polygon(6.0);
  const ContourComparison sparse = compare_contours(order_contour(a, 100.0), order_contour(b, 100.0));
  EXPECT_EQ(sparse.longest_run, 3);
  EXPECT_FALSE(sparse.deformed);
  const auto dense = [](const Contour& c) { return order_contour(densify_closed_contour({c, {}}, 1.0).points); };
  const ContourComparison chain = compare_contours(dense(a), dense(b));
  EXPECT_GT(chain.longest_run, 10);
  EXPECT_TRUE(chain.deformed);
}

}  // namespace contour_dtw_test
