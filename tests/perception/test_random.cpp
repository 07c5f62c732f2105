#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "twinrig/perception/random.hpp"

using namespace twinrig::perception;

TEST(SplitMix64, TheStreamIsFixedByTheSeed) {
  // splitmix64 from seed 0: the reference values of the algorithm (Steele, Lea and Flood 2014; Vigna's splitmix64.c).
  SplitMix64 r(0);
  EXPECT_EQ(r.next(), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(r.next(), 0x6E789E6AA1B965F4ull);
  EXPECT_EQ(splitmix64(0), 0xE220A8397B1DCDAFull);
}

TEST(SplitMix64, DrawsHaveTheirDistributions) {
  SplitMix64 r(42);
  const int n = 200000;
  double sum = 0, sum2 = 0, usum = 0;
  std::vector<int> counts(7, 0);
  for (int i = 0; i < n; ++i) {
    const double x = r.normal();
    sum += x, sum2 += x * x;
    const double u = r.uniform(-1.0, 3.0);
    ASSERT_GE(u, -1.0);
    ASSERT_LT(u, 3.0);
    usum += u;
    ++counts[r.below(7)];
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.015);
  EXPECT_NEAR(usum / n, 1.0, 0.01);
  for (int c : counts) EXPECT_NEAR(c, n / 7.0, 5 * std::sqrt(n / 7.0));
  EXPECT_EQ(r.below(1), 0u);
}

TEST(SplitMix64, ShuffleIsAPermutationAndEveryOrderComes) {
  SplitMix64 r(9);
  std::vector<int> counts(6, 0);  // the 3! orders of {0, 1, 2}
  for (int i = 0; i < 60000; ++i) {
    std::vector<int> v{0, 1, 2};
    shuffle(v.begin(), v.end(), r);
    std::vector<int> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    ASSERT_EQ(sorted, (std::vector<int>{0, 1, 2}));
    ++counts[v[0] * 2 + (v[1] > v[2] ? 1 : 0)];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);
  std::vector<int> one{7};
  shuffle(one.begin(), one.end(), r);
  EXPECT_EQ(one[0], 7);
}
