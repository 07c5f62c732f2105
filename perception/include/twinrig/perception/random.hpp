#pragma once
// The project's one random generator, splitmix64 (Steele, Lea and Flood, OOPSLA 2014), and the transforms
// every random draw goes through. Both are fixed by this file, unlike std::*_distribution, whose results
// differ between standard libraries: the same seed gives the same bytes with libstdc++ and libc++.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string_view>

namespace twinrig::perception {

/// splitmix64's output function: a bijective mix of 64 bits, also a good hash finaliser.
constexpr std::uint64_t splitmix64_mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// One splitmix64 step from `state` (the Weyl increment, then the mix), as a pure function of the state.
constexpr std::uint64_t splitmix64(std::uint64_t state) { return splitmix64_mix(state + 0x9E3779B97F4A7C15ull); }

/// FNV-1a, 64 bits: a name (a scenario key) as a number to seed from.
constexpr std::uint64_t fnv1a(std::string_view s) {
  std::uint64_t h = 1469598103934665603ull;
  for (const char c : s) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  return h;
}

/// Uniform in [0, 1) as a function of (seed, draw, key) alone: a draw of one key does not depend on which
/// other keys are drawn or in what order (sweeps' random keys, tuning ensembles).
constexpr double keyed_unit(std::uint64_t seed, std::uint64_t draw, std::string_view key) {
  const std::uint64_t x = splitmix64(splitmix64(seed ^ fnv1a(key)) + 0x632BE59BD9B4E019ull * (draw + 1));
  return static_cast<double>(x >> 11) * 0x1.0p-53;
}

/// A seeded stream of draws. Small (24 bytes), copyable, no allocation.
class SplitMix64 {
 public:
  explicit constexpr SplitMix64(std::uint64_t seed) : state_(seed) {}

  /// 64 random bits.
  constexpr std::uint64_t next() {
    state_ += 0x9E3779B97F4A7C15ull;
    return splitmix64_mix(state_);
  }
  /// Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [0, n) for n >= 1, without bias: draws below 2^64 mod n are redrawn, so that every
  /// residue has as many draws.
  std::uint64_t below(std::uint64_t n) {
    const std::uint64_t threshold = (0 - n) % n;
    std::uint64_t x = next();
    while (x < threshold) x = next();
    return x % n;
  }
  /// Standard normal (Box-Muller; both values of a pair are used, the second on the next call).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u = 1.0 - uniform();  // (0, 1]: the logarithm stays finite
    const double r = std::sqrt(-2.0 * std::log(u)), a = 2.0 * std::numbers::pi * uniform();
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }
  double normal(double mean, double sigma) { return mean + sigma * normal(); }

 private:
  std::uint64_t state_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

/// Shuffles [first, last) in place (Fisher-Yates from the back), every order equally likely.
template <class RandomIt>
void shuffle(RandomIt first, RandomIt last, SplitMix64& rng) {
  for (auto n = last - first; n > 1; --n) std::iter_swap(first + (n - 1), first + static_cast<decltype(n)>(rng.below(static_cast<std::uint64_t>(n))));
}

}  // namespace twinrig::perception
