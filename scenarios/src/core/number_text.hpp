#pragma once
// Numbers as the text that scenario keys, sweeps and tuning hand to runs and write to reports.
#include <array>
#include <charconv>
#include <string>

namespace twinrig::scenarios {

/// The shortest text that reads back as exactly `v`.
inline std::string shortest_text(double v) {
  std::array<char, 64> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

/// `v` to `digits` significant digits.
inline std::string rounded_text(double v, int digits) {
  std::array<char, 64> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::general, digits);
  return std::string(buf.data(), r.ptr);
}

}  // namespace twinrig::scenarios
