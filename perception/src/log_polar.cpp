#include "twinrig/perception/log_polar.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace twinrig::perception {

namespace {

constexpr double kFullCircleRad = 2.0 * std::numbers::pi;

// One bilinear tap: the pixel if inside, otherwise the border rule.
inline float tap(const Image<float>& src, int u, int v, LogPolarBorder border, float fill) {
  if (u >= 0 && v >= 0 && u < src.width && v < src.height) return src.at(u, v);
  if (border == LogPolarBorder::kConstant) return fill;
  return src.at(std::clamp(u, 0, src.width - 1), std::clamp(v, 0, src.height - 1));
}

float sample_bilinear(const Image<float>& src, double x, double y, LogPolarBorder border, float fill) {
  // Far outside: every tap is a border tap.
  if (border == LogPolarBorder::kConstant &&
      (x <= -1.0 || y <= -1.0 || x >= src.width || y >= src.height || !std::isfinite(x) ||
       !std::isfinite(y))) {
    return fill;
  }
  if (border == LogPolarBorder::kReplicate) {
    x = std::clamp(x, 0.0, static_cast<double>(src.width - 1));
    y = std::clamp(y, 0.0, static_cast<double>(src.height - 1));
  }
  const double fx = std::floor(x);
  const double fy = std::floor(y);
  const int u = static_cast<int>(fx);
  const int v = static_cast<int>(fy);
  const double a = x - fx;
  const double b = y - fy;
  const double top = (1.0 - a) * tap(src, u, v, border, fill) + a * tap(src, u + 1, v, border, fill);
  const double bottom =
      (1.0 - a) * tap(src, u, v + 1, border, fill) + a * tap(src, u + 1, v + 1, border, fill);
  return static_cast<float>((1.0 - b) * top + b * bottom);
}

void require_single_channel(const auto& image, const char* what) {
  if (image.empty() || image.width <= 0 || image.height <= 0 || image.channels != 1) {
    throw std::invalid_argument(std::string(what) + ": expected a non-empty single-channel image, got " +
                                std::to_string(image.width) + "x" + std::to_string(image.height) + "x" +
                                std::to_string(image.channels));
  }
}

}  // namespace

LogPolarMap::LogPolarMap(const Eigen::Vector2d& centre, int rings, int angles, double max_radius)
    : centre_(centre), rings_(rings), angles_(angles), max_radius_(max_radius), scale_(0.0) {
  if (rings < 1 || angles < 1) {
    throw std::invalid_argument("LogPolarMap: rings and angles must be >= 1, got rings = " +
                                std::to_string(rings) + ", angles = " + std::to_string(angles));
  }
  if (!(max_radius > 0.0) || !std::isfinite(max_radius) || !centre.allFinite()) {
    throw std::invalid_argument("LogPolarMap: max_radius must be finite and > 0 and the centre finite, got "
                                "max_radius = " + std::to_string(max_radius));
  }
  scale_ = rings / std::log1p(max_radius);
}

double LogPolarMap::rho_of_radius(double r) const { return scale_ * std::log1p(r); }

double LogPolarMap::radius_of_rho(double rho) const { return std::expm1(rho / scale_); }

Eigen::Vector2d LogPolarMap::to_log_polar(const Eigen::Vector2d& xy) const {
  const Eigen::Vector2d d = xy - centre_;
  const double rho = rho_of_radius(std::hypot(d.x(), d.y()));
  double theta = angles_ * std::atan2(d.y(), d.x()) / kFullCircleRad;
  // Wrap into [0, T); adding T to a tiny negative value can round to T itself.
  if (theta < 0.0) theta += angles_;
  if (theta >= angles_) theta = 0.0;
  return {rho, theta};
}

Eigen::Vector2d LogPolarMap::from_log_polar(double rho, double theta) const {
  const double r = radius_of_rho(rho);
  const double angle = kFullCircleRad * theta / angles_;
  return {centre_.x() + r * std::cos(angle), centre_.y() + r * std::sin(angle)};
}

Image<float> resample_to_log_polar(const Image<float>& source, const LogPolarMap& map,
                                   LogPolarBorder border, float fill) {
  require_single_channel(source, "resample_to_log_polar");
  const int rings = map.rings();
  const int angles = map.angles();
  Image<float> out(rings, angles, 1);

  // Radii per column and directions per row are shared by the whole grid.
  std::vector<double> radius(static_cast<std::size_t>(rings));
  for (int c = 0; c < rings; ++c) radius[static_cast<std::size_t>(c)] = map.radius_of_rho(c);
  for (int t = 0; t < angles; ++t) {
    const double angle = kFullCircleRad * t / angles;
    const double ca = std::cos(angle);
    const double sa = std::sin(angle);
    for (int c = 0; c < rings; ++c) {
      const double r = radius[static_cast<std::size_t>(c)];
      out.at(c, t) = sample_bilinear(source, map.centre().x() + r * ca, map.centre().y() + r * sa, border, fill);
    }
  }
  return out;
}

Image<std::uint8_t> resample_mask_to_log_polar(const Image<std::uint8_t>& mask, const LogPolarMap& map) {
  require_single_channel(mask, "resample_mask_to_log_polar");
  Image<std::uint8_t> out(map.rings(), map.angles(), 1, 0);
  for (int t = 0; t < map.angles(); ++t) {
    for (int c = 0; c < map.rings(); ++c) {
      const Eigen::Vector2d xy = map.from_log_polar(c, t);
      const double u = std::round(xy.x());
      const double v = std::round(xy.y());
      if (u < 0 || v < 0 || u >= mask.width || v >= mask.height) continue;
      out.at(c, t) = mask.at(static_cast<int>(u), static_cast<int>(v));
    }
  }
  return out;
}

std::vector<Eigen::Vector2d> log_polar_points_to_image(std::span<const Eigen::Vector2d> rho_theta,
                                                       const LogPolarMap& map) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(rho_theta.size());
  for (const Eigen::Vector2d& p : rho_theta) out.push_back(map.from_log_polar(p));
  return out;
}

std::vector<Eigen::Vector2d> log_polar_points_to_image(std::span<const Eigen::Vector2i> pixels,
                                                       const LogPolarMap& map) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(pixels.size());
  for (const Eigen::Vector2i& p : pixels) out.push_back(map.from_log_polar(p.x(), p.y()));
  return out;
}

namespace {

// BT.601 U and V of every window pixel (either may be skipped), with their population standard deviations.
struct Chroma {
  Image<float> u, v;
  double std_u = 0, std_v = 0;
};

Chroma compute_chroma(const ColourImage& rgb, const PixelRect& region, bool want_u, bool want_v, const char* who) {
  if (rgb.channels != 3 || rgb.empty()) {
    throw std::invalid_argument(std::string(who) + ": expected a non-empty 3-channel RGB image, got " +
                                std::to_string(rgb.channels) + " channels");
  }
  if (region.width <= 0 || region.height <= 0 || region.x < 0 || region.y < 0 ||
      region.x + region.width > rgb.width || region.y + region.height > rgb.height) {
    throw std::invalid_argument(std::string(who) + ": window (" + std::to_string(region.x) + ", " +
                                std::to_string(region.y) + ", " + std::to_string(region.width) + " x " +
                                std::to_string(region.height) + ") is empty or not inside the " +
                                std::to_string(rgb.width) + " x " + std::to_string(rgb.height) + " image");
  }
  Chroma out;
  if (want_u) out.u = Image<float>(region.width, region.height, 1);
  if (want_v) out.v = Image<float>(region.width, region.height, 1);
  double su = 0, suu = 0, sv = 0, svv = 0;
  for (int y = 0; y < region.height; ++y) {
    const std::uint8_t* px = &rgb.at(region.x, region.y + y, 0);
    for (int x = 0; x < region.width; ++x, px += 3) {
      const double r = px[0], g = px[1], b = px[2];
      const double luma = 0.299 * r + 0.587 * g + 0.114 * b;
      const double u = 0.492 * (b - luma);
      const double v = 0.877 * (r - luma);
      if (want_u) out.u.at(x, y) = static_cast<float>(u);
      if (want_v) out.v.at(x, y) = static_cast<float>(v);
      su += u;
      suu += u * u;
      sv += v;
      svv += v * v;
    }
  }
  const double n = static_cast<double>(region.width) * region.height;
  out.std_u = std::sqrt(std::max(0.0, suu / n - (su / n) * (su / n)));
  out.std_v = std::sqrt(std::max(0.0, svv / n - (sv / n) * (sv / n)));
  return out;
}

}  // namespace

ChromaSelection select_chroma_channel(const ColourImage& rgb, const PixelRect& region) {
  Chroma c = compute_chroma(rgb, region, true, true, "select_chroma_channel");
  // Hui et al., sec. III-C: keep the chroma component with the larger standard deviation.
  ChromaSelection out;
  out.std_u = c.std_u;
  out.std_v = c.std_v;
  if (out.std_v > out.std_u) {
    out.chosen = ChromaChannel::kV;
    out.channel = std::move(c.v);
  } else {
    out.chosen = ChromaChannel::kU;
    out.channel = std::move(c.u);
  }
  return out;
}

Image<float> chroma_channel(const ColourImage& rgb, const PixelRect& region, ChromaChannel which) {
  Chroma c = compute_chroma(rgb, region, which == ChromaChannel::kU, which == ChromaChannel::kV, "chroma_channel");
  return which == ChromaChannel::kU ? std::move(c.u) : std::move(c.v);
}

ChromaSelection select_chroma_channel(const ColourImage& rgb) {
  return select_chroma_channel(rgb, PixelRect{0, 0, rgb.width, rgb.height});
}

}  // namespace twinrig::perception
