#pragma once
// Counter-based randomness shared by the sensor models: every draw is a hash of (seed, frame, pixel,
// stream), so a frame depends only on its inputs, the seed and its index, never on evaluation order
// or on how rows are split over threads.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "twinrig/perception/random.hpp"

namespace twinrig::sim::detail {

using perception::splitmix64;
using perception::splitmix64_mix;

/// A key per (seed, a) (a: the frame index), computed once per frame.
inline std::uint64_t counter_key(std::uint64_t seed, std::uint64_t a) {
  return splitmix64_mix(splitmix64(seed) ^ (a * 0xd1b54a32d192ed03ULL));
}
/// 64 random bits for (key, b, stream) (b: the pixel index); one splitmix64 round.
inline std::uint64_t counter_bits(std::uint64_t key, std::uint64_t b, unsigned stream) {
  return splitmix64_mix(key + ((b << 8) + stream + 1) * 0x9e3779b97f4a7c15ULL);
}

/// Inverse normal CDF at the centres of 2^16 equal-probability bins: a standard normal draw is one
/// 16-bit lookup (four draws per 64 random bits). Unit variance to 3e-4, tails to 4.3 sigma.
inline const std::vector<float>& normal_table() {
  static const std::vector<float> table = [] {
    std::vector<float> t(1 << 16);
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double p = (i + 0.5) / t.size();
      // Newton on Phi(x) = p, Phi(x) = erfc(-x / sqrt 2) / 2.
      double x = 0;
      for (int it = 0; it < 60; ++it) {
        const double f = 0.5 * std::erfc(-x / std::numbers::sqrt2) - p;
        const double pdf = std::exp(-0.5 * x * x) / std::sqrt(2 * std::numbers::pi);
        const double step = f / std::max(pdf, 1e-300);
        x -= std::clamp(step, -1.0, 1.0);
        if (std::abs(step) < 1e-13) break;
      }
      t[i] = static_cast<float>(x);
    }
    return t;
  }();
  return table;
}

}  // namespace twinrig::sim::detail
