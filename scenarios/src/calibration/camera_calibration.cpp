#include "calibration/camera_calibration.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>
#include <nlopt.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "twinrig/perception/raw_depth.hpp"

namespace twinrig::scenarios {

namespace {

template <typename T>
T median_of(std::vector<T>& v) {
  if (v.empty()) return T{};
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

std::string percent(double f) {
  std::ostringstream o;
  o.precision(3);
  o << 100.0 * f << " %";
  return o.str();
}

// Depth of every frame in metres (raw codes through eq. 14, as perception reads them); empty when the
// recording has no depth.
std::vector<perception::DepthImage> metric_depths(const std::vector<perception::RgbdFrame>& frames, int w, int h) {
  std::vector<perception::DepthImage> out;
  for (const auto& f : frames) {
    perception::DepthImage d = perception::metric_depth(f);
    if (d.width == 0) return {};
    if (d.width != w || d.height != h) return {};
    out.push_back(std::move(d));
  }
  return out;
}

// The depth half of the measurement over still pixels.
void measure_depth(const std::vector<perception::DepthImage>& depth, const std::vector<std::uint8_t>& still, const StillRecordingParams& p,
                   StillRecordingNoise& out) {
  const int k = static_cast<int>(depth.size());
  const int w = depth[0].width, h = depth[0].height;
  const int bins = static_cast<int>(std::ceil(p.depth_max_m / p.depth_bin_m));
  std::vector<double> var_sum(bins, 0.0), hole_frames(bins, 0.0);
  std::vector<std::int64_t> full(bins, 0), some(bins, 0);
  std::vector<std::vector<float>> gaps(bins);
  out.mean_depth = perception::DepthImage(w, h, 1);
  // Depth edges (a neighbour's mean depth more than max(2 cm, 2 %) away) are left out of the curves: their
  // spread is the lateral flicker between two surfaces, not a surface's noise.
  const std::size_t n = static_cast<std::size_t>(w) * h;
  std::vector<float> mean_all(n, 0.0f);
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& range) {
    for (std::size_t i = static_cast<std::size_t>(range.start) * w; i < static_cast<std::size_t>(range.end) * w; ++i) {
      double sum = 0;
      int valid = 0;
      for (int f = 0; f < k; ++f)
        if (depth[f].data[i] > 0) sum += depth[f].data[i], ++valid;
      if (valid) mean_all[i] = static_cast<float>(sum / valid);
      // The twin's scene: every pixel that reads in any frame, moving and flickering ones too (a hole there
      // would be one the twin's lateral noise reaches and the device's does not).
      out.mean_depth.data[i] = mean_all[i];
    }
  });
  const auto edge = [&](std::size_t i) {
    const int u = static_cast<int>(i % w), v = static_cast<int>(i / w);
    const float zi = mean_all[i], limit = std::max(0.02f, 0.02f * zi);
    const auto far = [&](std::size_t j) { return mean_all[j] > 0 && std::abs(mean_all[j] - zi) > limit; };
    return (u > 0 && far(i - 1)) || (u + 1 < w && far(i + 1)) || (v > 0 && far(i - w)) || (v + 1 < h && far(i + w));
  };
  // Each row's sums apart, merged in row order: the figures do not depend on the thread split.
  struct RowSums {
    std::int64_t still = 0, never = 0;
    std::vector<std::pair<int, double>> var, holes;  // (bin, pixel's variance), (bin, frames without a reading)
    std::vector<std::pair<int, float>> gaps;         // (bin, pixel's smallest gap)
  };
  std::vector<RowSums> rows(h);
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& range) {
    std::vector<float> z;
    for (int v = range.start; v < range.end; ++v) {
      RowSums& row = rows[v];
      for (std::size_t i = static_cast<std::size_t>(v) * w; i < static_cast<std::size_t>(v + 1) * w; ++i) {
        if (!still[i]) continue;
        ++row.still;
        z.clear();
        for (int f = 0; f < k; ++f)
          if (depth[f].data[i] > 0) z.push_back(depth[f].data[i]);
        if (z.empty()) {
          ++row.never;
          continue;
        }
        double sum = 0;
        for (float x : z) sum += x;
        const double mean = sum / static_cast<double>(z.size());
        const int b = static_cast<int>(mean / p.depth_bin_m);
        if (b < 0 || b >= bins || edge(i)) continue;
        row.holes.emplace_back(b, k - static_cast<double>(z.size()));
        if (static_cast<int>(z.size()) < k) continue;
        double ss = 0;
        for (float x : z) ss += (x - mean) * (x - mean);
        row.var.emplace_back(b, ss / (k - 1));
        std::sort(z.begin(), z.end());
        float gap = std::numeric_limits<float>::infinity();
        for (std::size_t j = 1; j < z.size(); ++j)
          if (z[j] - z[j - 1] > 1e-6f) gap = std::min(gap, z[j] - z[j - 1]);
        if (std::isfinite(gap)) row.gaps.emplace_back(b, gap);
      }
    }
  });
  std::int64_t still_pixels = 0, never = 0;
  for (const RowSums& row : rows) {
    still_pixels += row.still, never += row.never;
    for (const auto& [b, frames] : row.holes) ++some[b], hole_frames[b] += frames;
    for (const auto& [b, var] : row.var) var_sum[b] += var, ++full[b];
    for (const auto& [b, gap] : row.gaps) gaps[b].push_back(gap);
  }
  out.depth.clear();
  for (int b = 0; b < bins; ++b) {
    DepthNoiseBin d;
    d.lo_m = b * p.depth_bin_m, d.hi_m = (b + 1) * p.depth_bin_m;
    d.pixels = full[b];
    d.sd_m = full[b] ? std::sqrt(var_sum[b] / static_cast<double>(full[b])) : 0.0;
    d.step_pixels = static_cast<std::int64_t>(gaps[b].size());
    d.step_m = median_of(gaps[b]);
    d.hole_pixels = some[b];
    d.hole_fraction = some[b] ? hole_frames[b] / (static_cast<double>(some[b]) * k) : 0.0;
    out.depth.push_back(d);
  }
  out.never_valid_fraction = still_pixels ? static_cast<double>(never) / static_cast<double>(still_pixels) : 0.0;
}

}  // namespace

StillRecordingNoise measure_still_recording(const std::vector<perception::RgbdFrame>& frames, const StillRecordingParams& p,
                                            const std::string& who, const std::vector<std::uint8_t>* mask) {
  const int k = static_cast<int>(frames.size());
  if (k < p.min_frames)
    throw std::runtime_error(who + ": " + std::to_string(k) + " frames; a camera's temporal noise needs at least " + std::to_string(p.min_frames));
  const int w = frames[0].colour.width, h = frames[0].colour.height;
  for (int f = 0; f < k; ++f) {
    const auto& c = frames[f].colour;
    if (c.width != w || c.height != h || c.channels != 3 || c.data.size() != static_cast<std::size_t>(w) * h * 3)
      throw std::runtime_error(who + ": frame " + std::to_string(f) + " has colour " + std::to_string(c.width) + " x " + std::to_string(c.height) + " x " +
                               std::to_string(c.channels) + "; the first frame's is " + std::to_string(w) + " x " + std::to_string(h) + " x 3");
  }
  const std::size_t n = static_cast<std::size_t>(w) * h;
  StillRecordingNoise out;
  out.frames = k, out.width = w, out.height = h;
  const std::vector<perception::DepthImage> depth = metric_depths(frames, w, h);
  out.has_depth = !depth.empty();

  // Per pixel and channel: the temporal median, standard deviation and the largest departure.
  std::vector<std::uint8_t> med(3 * n), maxdev(3 * n);
  std::vector<float> spread(3 * n);
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& rows) {
    std::vector<int> v(k), d(k), s(k);
    for (int y = rows.start; y < rows.end; ++y)
      for (std::size_t i = static_cast<std::size_t>(y) * w * 3; i < static_cast<std::size_t>(y + 1) * w * 3; ++i) {
        for (int f = 0; f < k; ++f) v[f] = frames[f].colour.data[i];
        s = v;
        const int m = median_of(s);
        int dmax = 0;
        double sum = 0, sum2 = 0;
        for (int f = 0; f < k; ++f) d[f] = std::abs(v[f] - m), dmax = std::max(dmax, d[f]), sum += v[f], sum2 += static_cast<double>(v[f]) * v[f];
        med[i] = static_cast<std::uint8_t>(m), maxdev[i] = static_cast<std::uint8_t>(dmax);
        spread[i] = static_cast<float>(std::sqrt(std::max(0.0, (sum2 - sum * sum / k) / (k - 1))));
      }
  });

  // Still pixels: no sample far from the pixel's median (in noise of its level -- the bin's median temporal sd,
  // which motion in part of the view does not move -- or in depth). Motion is a blob: lone pixels over the
  // limit are the noise's tail and are dropped (an opening) before the rest grows.
  std::vector<std::uint8_t> still(n, 1);
  if (mask) {
    if (mask->size() != n) throw std::runtime_error(who + ": the still-pixel mask is not the frames' size");
    still = *mask;
  } else {
    const int bins = p.level_bins;
    std::array<std::vector<float>, 3> noise_of_bin;
    std::array<std::vector<std::vector<float>>, 3> by_bin;
    for (int c = 0; c < 3; ++c) by_bin[c].assign(bins, {});
    for (std::size_t i = 0; i < 3 * n; ++i) by_bin[i % 3][med[i] * bins / 256].push_back(spread[i]);
    for (int c = 0; c < 3; ++c) {
      noise_of_bin[c].resize(bins);
      for (int b = 0; b < bins; ++b) noise_of_bin[c][b] = median_of(by_bin[c][b]);
    }
    // Depth: each pixel's temporal sd over its readings, and the median of them per depth bin.
    std::vector<float> depth_spread(n, 0.0f), depth_noise_of_bin;
    if (out.has_depth) {
      const int dbins = static_cast<int>(std::ceil(p.depth_max_m / p.depth_bin_m));
      std::vector<std::vector<float>> by_depth(dbins);
      for (std::size_t i = 0; i < n; ++i) {
        double sum = 0, sum2 = 0;
        int valid = 0;
        for (const auto& d : depth)
          if (d.data[i] > 0) sum += d.data[i], sum2 += static_cast<double>(d.data[i]) * d.data[i], ++valid;
        if (valid < 2) continue;
        const double mean = sum / valid;
        depth_spread[i] = static_cast<float>(std::sqrt(std::max(0.0, (sum2 - sum * mean) / (valid - 1))));
        const int b = static_cast<int>(mean / p.depth_bin_m);
        if (b >= 0 && b < dbins) by_depth[b].push_back(depth_spread[i]);
      }
      for (auto& v : by_depth) depth_noise_of_bin.push_back(median_of(v));
    }
    cv::Mat moving(h, w, CV_8U, cv::Scalar(0));
    for (std::size_t i = 0; i < n; ++i) {
      bool m = false;
      for (int c = 0; c < 3 && !m; ++c) {
        const std::size_t j = 3 * i + c;
        const double limit = std::max(p.motion_floor_levels,
                                      std::min(p.motion_ceiling_levels, p.motion_sigmas * noise_of_bin[c][med[j] * bins / 256]));
        // A slow move (a person sitting, breathing) jumps little but spreads more than the noise.
        m = maxdev[j] > limit || spread[j] > p.motion_spread_ratio * std::max(0.5f, noise_of_bin[c][med[j] * bins / 256]);
      }
      if (!m && out.has_depth) {
        std::vector<float> z;
        for (const auto& d : depth)
          if (d.data[i] > 0) z.push_back(d.data[i]);
        if (!z.empty()) {
          std::vector<float> s = z;
          const float zm = median_of(s);
          const double limit = std::max(p.depth_jump_m, p.depth_jump_fraction * zm);
          for (float v : z) m = m || std::abs(v - zm) > limit;
          const int b = static_cast<int>(zm / p.depth_bin_m);
          m = m || (b >= 0 && b < static_cast<int>(depth_noise_of_bin.size()) && depth_spread[i] > p.motion_spread_ratio * 1.5 * depth_noise_of_bin[b]);
        }
      }
      if (m) moving.data[i] = 1;
    }
    cv::morphologyEx(moving, moving, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
    if (p.motion_dilate_px > 0) {
      const int r = p.motion_dilate_px;
      cv::dilate(moving, moving, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
    }
    for (std::size_t i = 0; i < n; ++i) still[i] = moving.data[i] ? 0 : 1;
  }
  out.static_mask = still;
  for (std::uint8_t s : still) out.static_pixels += s;
  out.static_fraction = static_cast<double>(out.static_pixels) / static_cast<double>(n);
  if (out.static_fraction < p.min_static_fraction)
    throw std::runtime_error(who + ": only " + percent(out.static_fraction) + " of the pixels stay still over the " + std::to_string(k) +
                             " frames (at least " + percent(p.min_static_fraction) +
                             " needed): the camera moved, or the whole view did; record with the camera standing still");

  // The exposure's drift over the recording: each frame's mean over still pixels, per channel.
  for (int c = 0; c < 3; ++c) {
    std::vector<double> means(k, 0.0);
    for (int f = 0; f < k; ++f) {
      double s = 0;
      for (std::size_t i = 0; i < n; ++i)
        if (still[i]) s += frames[f].colour.data[3 * i + c];
      means[f] = s / static_cast<double>(out.static_pixels);
    }
    double all = 0;
    for (double m : means) all += m / k;
    for (double m : means) out.exposure_drift[c] = std::max(out.exposure_drift[c], all > 0 ? std::abs(m / all - 1.0) : 0.0);
  }

  // Colour: each still pixel's temporal mean and variance (pixels that touch an end of the device's output
  // range are clipped), binned.
  out.mean_colour = perception::ColourImage(w, h, 3);
  std::array<std::vector<double>, 3> motion_limit;  // per channel and bin: 4 x the median variance
  for (int c = 0; c < 3; ++c) {
    std::array<int, 2>& range = out.output_range[c];
    range = {255, 0};
    for (int f = 0; f < k; ++f)
      for (std::size_t i = 0; i < n; ++i)
        if (still[i]) {
          const int v = frames[f].colour.data[3 * i + c];
          range[0] = std::min(range[0], v), range[1] = std::max(range[1], v);
        }
    std::vector<std::vector<float>> var(p.level_bins);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = 3 * i + c;
      double s = 0, ss = 0;
      int lo = 255, hi = 0;
      for (int f = 0; f < k; ++f) {
        const int v = frames[f].colour.data[j];
        s += v, ss += static_cast<double>(v) * v, lo = std::min(lo, v), hi = std::max(hi, v);
      }
      const double mean = s / k;
      out.mean_colour.data[j] = static_cast<std::uint8_t>(std::lround(mean));
      if (!still[i] || lo <= range[0] || hi >= range[1]) continue;
      ++out.level_pixels[c][static_cast<int>(std::lround(mean))];
      var[std::min(p.level_bins - 1, static_cast<int>(mean * p.level_bins / 256.0))].push_back(
          static_cast<float>(std::max(0.0, (ss - s * mean) / (k - 1))));
    }
    // The channel's saturation: the level below which 99.9 % of its still pixels lie.
    std::int64_t all = 0, seen = 0;
    for (std::int64_t count : out.level_pixels[c]) all += count;
    out.top_level[c] = 255;
    for (int level = 0; level < 256 && all > 0; ++level)
      if ((seen += out.level_pixels[c][level]) >= 0.999 * static_cast<double>(all)) {
        out.top_level[c] = level;
        break;
      }
    out.colour[c].clear();
    for (int b = 0; b < p.level_bins; ++b) {
      ColourNoiseBin bin;
      bin.lo = 256.0 * b / p.level_bins, bin.hi = 256.0 * (b + 1) / p.level_bins;
      bin.pixels = static_cast<std::int64_t>(var[b].size());
      // The mean variance (unbiased for any number of frames, as the fit's chart measures it) of the pixels
      // within 4 times the median: motion the still-pixel test let through stays out.
      const double limit = 4.0 * median_of(var[b]);
      motion_limit[c].push_back(limit);
      double sum = 0;
      std::int64_t used = 0;
      for (float v : var[b])
        if (v <= limit) sum += v, ++used;
      bin.sd = used ? std::sqrt(sum / static_cast<double>(used)) : 0.0;
      out.colour[c].push_back(bin);
    }
  }
  // Between channels, on the pixels the curves measure (no channel clipped or over its bin's motion limit).
  std::vector<std::array<double, 6>> moments(p.level_bins, std::array<double, 6>{});  // var r, g, b; cov rg, rb, gb
  out.correlation.assign(p.level_bins, {});
  for (std::size_t i = 0; i < n; ++i) {
    if (!still[i]) continue;
    std::array<double, 3> s{};
    std::array<double, 6> ss{};
    bool clipped = false;
    for (int f = 0; f < k; ++f) {
      const std::uint8_t* x = &frames[f].colour.data[3 * i];
      for (int c = 0; c < 3; ++c) clipped |= x[c] <= out.output_range[c][0] || x[c] >= out.output_range[c][1], s[c] += x[c];
      ss[0] += x[0] * x[0], ss[1] += x[1] * x[1], ss[2] += x[2] * x[2];
      ss[3] += x[0] * x[1], ss[4] += x[0] * x[2], ss[5] += x[1] * x[2];
    }
    if (clipped) continue;
    static constexpr int kPair[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
    std::array<double, 6> cov{};
    for (int q = 0; q < 6; ++q) cov[q] = (ss[q] - s[kPair[q][0]] * s[kPair[q][1]] / k) / (k - 1);
    bool moving = false;
    for (int c = 0; c < 3; ++c) moving |= cov[c] > motion_limit[c][std::min(p.level_bins - 1, static_cast<int>(s[c] / k * p.level_bins / 256.0))];
    if (moving) continue;
    const int b = std::min(p.level_bins - 1, static_cast<int>(s[1] / k * p.level_bins / 256.0));
    for (int q = 0; q < 6; ++q) moments[b][q] += cov[q];
    ++out.correlation[b].pixels;
  }
  for (int b = 0; b < p.level_bins; ++b) {
    ChannelCorrelationBin& bin = out.correlation[b];
    const std::array<double, 6>& m = moments[b];
    bin.lo = 256.0 * b / p.level_bins, bin.hi = 256.0 * (b + 1) / p.level_bins;
    const auto corr = [](double cov, double va, double vb) { return va > 0 && vb > 0 ? cov / std::sqrt(va * vb) : 0.0; };
    bin.red_green = corr(m[3], m[0], m[1]), bin.red_blue = corr(m[4], m[0], m[2]), bin.green_blue = corr(m[5], m[1], m[2]);
  }
  if (out.has_depth) measure_depth(depth, still, p, out);
  return out;
}

namespace {

constexpr double kChartFocalPx = 500.0;  // vignetting is off for the fit; any focal length

// The colour model's noise-free output level of every input code, per channel (flat 4 x 4 patches).
std::array<std::array<int, 256>, 3> forward_levels(sim::PhotometricConfig c, std::uint64_t seed) {
  c.noise = false, c.jpeg = false;
  perception::ColourImage ramp(64, 64, 3);
  for (int v = 0; v < 64; ++v)
    for (int u = 0; u < 64; ++u)
      for (int ch = 0; ch < 3; ++ch) ramp.at(u, v, ch) = static_cast<std::uint8_t>((v / 4) * 16 + u / 4);
  sim::PhotometricCamera cam(c, seed);
  cam.apply(ramp, 0, kChartFocalPx);
  std::array<std::array<int, 256>, 3> f{};
  for (int code = 0; code < 256; ++code)
    for (int ch = 0; ch < 3; ++ch) f[ch][code] = ramp.at((code % 16) * 4 + 1, (code / 16) * 4 + 1, ch);
  return f;
}

// Per channel, the input code whose noise-free output is nearest each level.
std::array<std::array<std::uint8_t, 256>, 3> inverse_levels(const std::array<std::array<int, 256>, 3>& f) {
  std::array<std::array<std::uint8_t, 256>, 3> inv{};
  for (int ch = 0; ch < 3; ++ch)
    for (int level = 0; level < 256; ++level) {
      int best = 0;
      for (int code = 1; code < 256; ++code)
        if (std::abs(f[ch][code] - level) < std::abs(f[ch][best] - level)) best = code;
      inv[ch][level] = static_cast<std::uint8_t>(best);
    }
  return inv;
}

// The model as the fit runs it: the recording already holds the scene's optics and exposure.
sim::PhotometricConfig fit_form(sim::PhotometricConfig c) {
  c.enabled = true;
  c.blur = false, c.vignetting = false, c.auto_exposure = false, c.motion_blur = false;
  return c;
}

// The twin's temporal noise variance at each output level and channel: flat 8 x 8 patches of every level
// (through the inverse of the noise-free map) over `frames` frames, the 4 x 4 centre of each measured.
struct ChartNoise {
  std::array<std::array<double, 256>, 3> var{};
  std::array<std::array<bool, 256>, 3> usable{};
};
ChartNoise chart_noise(const sim::PhotometricConfig& config, int frames, std::uint64_t seed) {
  const sim::PhotometricConfig c = fit_form(config);
  const auto inv = inverse_levels(forward_levels(c, seed));
  perception::ColourImage chart(128, 128, 3);
  for (int v = 0; v < 128; ++v)
    for (int u = 0; u < 128; ++u)
      for (int ch = 0; ch < 3; ++ch) chart.at(u, v, ch) = inv[ch][(v / 8) * 16 + u / 8];
  // Per pixel, as the recording is measured: a pixel whose samples touch an end of the output range is left out.
  std::array<std::array<double, 16>, 768> sum{}, sum2{};
  std::array<std::array<bool, 16>, 768> clipped{};
  sim::PhotometricCamera cam(c, seed);
  perception::ColourImage frame;
  for (int f = 0; f < frames; ++f) {
    frame = chart;
    cam.apply(frame, f, kChartFocalPx);
    for (int level = 0; level < 256; ++level)
      for (int q = 0; q < 16; ++q) {
        const int u = (level % 16) * 8 + 2 + q % 4, v = (level / 16) * 8 + 2 + q / 4;
        for (int ch = 0; ch < 3; ++ch) {
          const int x = frame.at(u, v, ch);
          sum[3 * level + ch][q] += x, sum2[3 * level + ch][q] += static_cast<double>(x) * x;
          if (x <= c.output_min || x >= c.output_max) clipped[3 * level + ch][q] = true;
        }
      }
  }
  ChartNoise out;
  for (int level = 0; level < 256; ++level)
    for (int ch = 0; ch < 3; ++ch) {
      double var = 0;
      int used = 0;
      for (int q = 0; q < 16; ++q) {
        if (clipped[3 * level + ch][q]) continue;
        const double s = sum[3 * level + ch][q], ss = sum2[3 * level + ch][q];
        var += std::max(0.0, (ss - s * s / frames) / (frames - 1)), ++used;
      }
      out.var[ch][level] = used ? var / used : 0.0;
      out.usable[ch][level] = used > 0;
    }
  return out;
}

// The bins the fit compares: neither end bin, none within 8 levels of where the channel saturates (its raw
// signal clips there, which quiets it), enough still pixels.
bool compared_bin(const StillRecordingNoise& r, int c, int b, const StillRecordingParams& p) {
  return b > 0 && b + 1 < p.level_bins && r.colour[c][b].hi <= r.top_level[c] - 8 && r.colour[c][b].pixels >= p.min_bin_pixels;
}

// log(twin sd / recording sd) of every compared colour bin; the twin's bin is its chart variance at the
// recording's levels, weighted as the recording's pixels are.
std::vector<double> colour_residuals(const StillRecordingNoise& r, const ChartNoise& chart, const StillRecordingParams& p) {
  std::vector<double> out;
  for (int c = 0; c < 3; ++c)
    for (int b = 0; b < p.level_bins; ++b) {
      if (!compared_bin(r, c, b, p)) continue;
      double wsum = 0, vsum = 0;
      for (int level = static_cast<int>(r.colour[c][b].lo); level < static_cast<int>(r.colour[c][b].hi); ++level) {
        if (!chart.usable[c][level]) continue;
        wsum += static_cast<double>(r.level_pixels[c][level]);
        vsum += static_cast<double>(r.level_pixels[c][level]) * chart.var[c][level];
      }
      if (wsum <= 0 || vsum <= 0 || r.colour[c][b].sd <= 0) {
        out.push_back(2.0);  // the twin cannot make that level or has no noise there: far off
        continue;
      }
      out.push_back(0.5 * std::log(vsum / wsum) - std::log(r.colour[c][b].sd));
    }
  return out;
}

// The colour fit's free parameters, mapped to the model: ln full well; kappa = read noise^2 / full well (the
// signal, in full-scale units, at which read and shot noise are equal: the noise scales as 1 / full well at
// fixed kappa); ln of the red and blue channel responses (green is the reference); tone contrast.
constexpr int kColourParams = 5;
// Values are clamped to the model's ranges (the Jacobian's steps may reach past the bounds).
sim::PhotometricConfig with_colour(sim::PhotometricConfig c, const std::vector<double>& x) {
  c.full_well_e = std::clamp(std::exp(x[0]), 1.0, 1e7);
  c.read_noise_e = std::clamp(std::sqrt(std::max(0.0, x[1]) * c.full_well_e), 0.0, 1e4);
  c.channel_response = {std::clamp(std::exp(x[2]), 1e-3, 4.0), 1.0, std::clamp(std::exp(x[3]), 1e-3, 4.0)};
  c.tone_contrast = std::clamp(x[4], -1.0, 1.0);
  return c;
}

struct ColourProblem {
  const StillRecordingNoise* recording;
  const CameraCalibrationParams* params;
  sim::PhotometricConfig base;
  int evaluations = 0;
  std::vector<double> residuals(const std::vector<double>& x) {
    ++evaluations;
    return colour_residuals(*recording, chart_noise(with_colour(base, x), params->chart_frames, params->seed), params->measure);
  }
};

double colour_objective(const std::vector<double>& x, std::vector<double>&, void* data) {
  double s = 0;
  for (double r : static_cast<ColourProblem*>(data)->residuals(x)) s += r * r;
  return s;
}

// Least-squares standard deviations of the parameters from the central-difference Jacobian at x.
template <typename Residuals>
Eigen::VectorXd parameter_sd(Residuals&& residuals, const std::vector<double>& x, const std::vector<double>& steps, bool& singular) {
  const std::vector<double> r0 = residuals(x);
  const int m = static_cast<int>(r0.size()), np = static_cast<int>(x.size());
  Eigen::MatrixXd jac(m, np);
  for (int j = 0; j < np; ++j) {
    std::vector<double> xp = x, xm = x;
    xp[j] += steps[j], xm[j] -= steps[j];
    const std::vector<double> rp = residuals(xp), rm = residuals(xm);
    for (int i = 0; i < m; ++i) jac(i, j) = (rp[i] - rm[i]) / (2 * steps[j]);
  }
  double rss = 0;
  for (double r : r0) rss += r * r;
  const double s2 = m > np ? rss / (m - np) : rss;
  const Eigen::MatrixXd jtj = jac.transpose() * jac;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(jtj);
  singular = eig.eigenvalues().minCoeff() <= 1e-12 * std::max(1.0, eig.eigenvalues().maxCoeff());
  const Eigen::MatrixXd cov = s2 * jtj.completeOrthogonalDecomposition().pseudoInverse();
  return cov.diagonal().cwiseMax(0.0).cwiseSqrt();
}

void fit_colour(const StillRecordingNoise& r, const CameraCalibrationParams& p, CameraCalibration& out) {
  ColourProblem problem{&r, &p, p.base_photometric};
  const sim::PhotometricConfig& b = p.base_photometric;
  std::vector<double> x = {std::log(b.full_well_e), b.read_noise_e * b.read_noise_e / b.full_well_e, std::log(b.channel_response[0] / b.channel_response[1]),
                           std::log(b.channel_response[2] / b.channel_response[1]), b.tone_contrast};
  const std::vector<double> lo = {std::log(20.0), 0.0, std::log(0.05), std::log(0.05), -1.0};
  const std::vector<double> hi = {std::log(1e6), 0.5, std::log(4.0), std::log(4.0), 1.0};
  for (int i = 0; i < kColourParams; ++i) x[i] = std::clamp(x[i], lo[i], hi[i]);
  // At a fixed kappa each channel's noise scales as 1 / sqrt(full well), and with its response, which leaves
  // the curve's shape to the tone contrast and kappa. The fit profiles them: for a (contrast, read noise) pair, steps that match
  // each channel's mean residual set the full well and the responses; a grid and a simplex search over the
  // pair find the best profile, and a local search over all five polishes it.
  const auto channel_means = [&](const std::vector<double>& res) {
    std::array<double, 3> sum{}, count{};
    std::size_t i = 0;
    for (int c = 0; c < 3; ++c)
      for (int bin = 0; bin < p.measure.level_bins; ++bin)
        if (compared_bin(r, c, bin, p.measure)) sum[c] += res[i++], ++count[c];
    for (int c = 0; c < 3; ++c) sum[c] = count[c] ? sum[c] / count[c] : 0.0;
    return sum;
  };
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_x = x, scales = x;
  const auto profile = [&](double contrast, double rho) {
    std::vector<double> g = scales;
    g[4] = std::clamp(contrast, lo[4], hi[4]), g[1] = std::clamp(rho, lo[1], hi[1]);
    double here = std::numeric_limits<double>::infinity();
    for (int step = 0; step < 5; ++step) {
      const std::vector<double> res = problem.residuals(g);
      double v = 0;
      for (double e : res) v += e * e;
      if (v < here) here = v, scales = g;
      if (v < best) best = v, best_x = g;
      if (step == 4) break;
      const std::array<double, 3> m = channel_means(res);
      g[0] = std::clamp(g[0] + 2 * m[1], lo[0], hi[0]);
      // A response's noise goes as its -1/2 power where shot noise rules and its -1 where read noise does:
      // a step of 1.5 x the residual contracts in both.
      g[2] = std::clamp(g[2] + 1.5 * (m[0] - m[1]), lo[2], hi[2]);
      g[3] = std::clamp(g[3] + 1.5 * (m[2] - m[1]), lo[3], hi[3]);
    }
    return here;
  };
  double grid_best = std::numeric_limits<double>::infinity();
  std::vector<double> pair = {x[4], x[1]};
  for (double rho : {0.0, 0.003, 0.01, 0.03, 0.1, 0.3})
    for (double contrast : {-0.8, -0.6, -0.4, -0.2, 0.0, 0.2, 0.4, 0.6, 0.8}) {
      const double v = profile(contrast, rho);
      if (v < grid_best) grid_best = v, pair = {contrast, rho};
    }
  scales = best_x;
  nlopt::opt shape(nlopt::LN_NELDERMEAD, 2);
  shape.set_lower_bounds(std::vector<double>{lo[4], lo[1]}), shape.set_upper_bounds(std::vector<double>{hi[4], hi[1]});
  shape.set_initial_step(std::vector<double>{0.1, 0.01});
  shape.set_xtol_abs(std::vector<double>{0.005, 2e-4});
  shape.set_maxeval(40);
  shape.set_min_objective(
      [](const std::vector<double>& v, std::vector<double>&, void* f) { return (*static_cast<decltype(profile)*>(f))(v[0], v[1]); },
      const_cast<void*>(static_cast<const void*>(&profile)));
  double shape_best = 0;
  try {
    shape.optimize(pair, shape_best);
  } catch (const nlopt::roundoff_limited&) {
  }
  x = best_x;
  nlopt::opt opt(nlopt::LN_BOBYQA, kColourParams);
  opt.set_lower_bounds(lo), opt.set_upper_bounds(hi);
  opt.set_min_objective(colour_objective, &problem);
  opt.set_initial_step(std::vector<double>{0.05, 0.005, 0.03, 0.03, 0.03});
  opt.set_xtol_abs(std::vector<double>{1e-3, 1e-4, 1e-3, 1e-3, 1e-3});
  opt.set_maxeval(120);
  double polished = best;
  try {
    opt.optimize(x, polished);
  } catch (const nlopt::roundoff_limited&) {
  }
  if (!(polished <= best)) x = best_x;
  // The channel scales once more at the polished shape.
  scales = x, best = std::min(best, polished), best_x = x;
  profile(x[4], x[1]);
  x = best_x;
  out.photometric = with_colour(b, x);
  bool singular = false;
  const Eigen::VectorXd sd = parameter_sd([&](const std::vector<double>& v) { return problem.residuals(v); }, x,
                                          {0.05, 0.005, 0.03, 0.03, 0.03}, singular);
  const sim::PhotometricConfig& f = out.photometric;
  const auto add = [&](const std::string& key, double value, double s, double rel_limit, const std::string& note) {
    FittedValue v{key, value, s, std::isfinite(s) && s <= rel_limit * std::max(std::abs(value), 1e-9), note};
    if (!v.identifiable && v.note.empty()) v.note = "the recording's noise curves hardly change with it";
    out.values.push_back(v);
  };
  add("photometric.full_well", f.full_well_e, f.full_well_e * sd[0], 0.5, "electrons at full scale, effective (gain and light of the recording)");
  // sd of sqrt(kappa N) from kappa's (the full well's share is small beside it).
  add("photometric.read_noise", f.read_noise_e, 0.5 * std::sqrt(f.full_well_e / std::max(x[1], 1e-12)) * sd[1], 0.5, "");
  add("photometric.channel_response[0]", f.channel_response[0], f.channel_response[0] * sd[2], 0.5, "red filter's raw response / green's");
  add("photometric.channel_response[2]", f.channel_response[2], f.channel_response[2] * sd[3], 0.5, "blue filter's raw response / green's");
  out.values.push_back({"photometric.tone_contrast", f.tone_contrast, sd[4], sd[4] <= 0.3, sd[4] <= 0.3 ? "" : "the noise curve's shape does not pin it down"});
  out.values.push_back({"photometric.fit_evaluations", static_cast<double>(problem.evaluations), 0, true, "twin chart runs of the colour fit"});
}

// The twin's depth frames of the recording's scene: the structured-light model on the recording's mean
// depth, as the device delivers it (raw codes through eq. 14 when the recording has codes).
std::vector<perception::DepthImage> twin_depths(const perception::DepthImage& scene, const perception::CameraIntrinsics& k,
                                                const sim::StructuredLightConfig& config, bool raw, int frames, std::uint64_t seed) {
  std::vector<perception::DepthImage> out;
  perception::RawDepthImage codes(scene.width, scene.height, 1);
  for (int f = 0; f < frames; ++f) {
    perception::DepthImage d(scene.width, scene.height, 1);
    sim::apply_structured_light(config, k, scene, seed, f, d, raw ? &codes : nullptr);  // with codes, d is their depth
    out.push_back(std::move(d));
  }
  return out;
}

// The scene's depth for the twin: each pixel's temporal mean averaged over its 5 x 5 neighbours on
// the same surface (within max(2 cm, 3 %)). A pixel's own mean leans towards the quantisation step it
// flickered around most; where the noise is below a step that would quiet the twin's flicker.
perception::DepthImage scene_depth(const perception::DepthImage& mean) {
  perception::DepthImage out(mean.width, mean.height, 1);
  for (int v = 0; v < mean.height; ++v)
    for (int u = 0; u < mean.width; ++u) {
      const float z = mean.at(u, v);
      if (z <= 0) continue;
      const float limit = std::max(0.02f, 0.03f * z);
      double sum = 0;
      int n = 0;
      for (int dv = -2; dv <= 2; ++dv)
        for (int du = -2; du <= 2; ++du) {
          const int x = u + du, y = v + dv;
          if (x < 0 || y < 0 || x >= mean.width || y >= mean.height) continue;
          const float zn = mean.at(x, y);
          if (zn > 0 && std::abs(zn - z) <= limit) sum += zn, ++n;
        }
      out.at(u, v) = static_cast<float>(sum / n);
    }
  return out;
}

// The model as the depth fit runs it on the recording's mean depth: holes come from the recording's scene (its
// mean depth has them), not twice; and no incidence terms, whose normals would come from the mean's
// pixel-to-pixel quantisation residue (a flat wall reads as steep).
sim::StructuredLightConfig depth_fit_form(sim::StructuredLightConfig c) {
  c.shadows = false, c.grazing_holes = false, c.range_limits = false;
  c.axial_incidence_m = 0.0, c.lateral_incidence_px = 0.0;
  return c;
}

sim::StructuredLightConfig scaled_axial(sim::StructuredLightConfig c, double s) {
  c.axial_sigma_m *= s, c.axial_quadratic_per_m *= s, c.axial_incidence_m *= s;
  return c;
}

bool compared_depth_bin(const StillRecordingNoise& r, std::size_t b, const StillRecordingParams& p) {
  return b < r.depth.size() && r.depth[b].pixels >= p.min_bin_pixels && r.depth[b].sd_m > 0;
}

// Axial noise for `form` (the other effects as given): per bin, the scale of form's curve that reproduces the
// recording's sd (the twin's sd at the given scales, interpolated in logs), then s0 + s2 (z - zv)^2 through the
// scaled curve's values. Writes the fitted coefficients into `form`; false (and why) when no bin qualifies.
bool fit_axial(const StillRecordingNoise& r, const perception::DepthImage& scene, const perception::CameraIntrinsics& k, bool raw,
               const CameraCalibrationParams& p, const std::vector<double>& scales, sim::StructuredLightConfig& form,
               std::vector<FittedValue>& values, std::string& why) {
  std::vector<std::vector<double>> twin_sd(scales.size());
  for (std::size_t s = 0; s < scales.size(); ++s) {
    StillRecordingNoise t;
    measure_depth(twin_depths(scene, k, depth_fit_form(scaled_axial(form, scales[s])), raw, p.twin_depth_frames, p.seed), r.static_mask,
                  p.measure, t);
    for (const auto& d : t.depth) twin_sd[s].push_back(d.sd_m);
  }
  std::vector<double> zs, sigma;
  for (std::size_t b = 0; b < r.depth.size(); ++b) {
    if (!compared_depth_bin(r, b, p.measure)) continue;
    const double want = std::log(r.depth[b].sd_m);
    double scale = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t s = 0; s + 1 < scales.size(); ++s) {
      if (twin_sd[s][b] <= 0 || twin_sd[s + 1][b] <= 0) continue;
      const double a = std::log(twin_sd[s][b]), c = std::log(twin_sd[s + 1][b]);
      const bool first = s == 0, last = s + 2 == scales.size();
      if ((want >= a || first) && (want <= c || last) && c > a) {
        const double t = (want - a) / (c - a);
        scale = std::exp(std::log(scales[s]) + t * (std::log(scales[s + 1]) - std::log(scales[s])));
        if (want >= a && want <= c) break;
      }
    }
    if (!std::isfinite(scale)) continue;
    const double z = 0.5 * (r.depth[b].lo_m + r.depth[b].hi_m);
    zs.push_back(z), sigma.push_back(scale * sim::axial_noise_sigma(z, 0.0, form));
  }
  if (zs.empty()) {
    why = "no depth bin with " + std::to_string(p.measure.min_bin_pixels) + " still pixels that read depth in every frame";
    return false;
  }
  // Linear least squares in (s0, s2); with one distance only the scale of the curve.
  const double zv = form.axial_vertex_m;
  const int m = static_cast<int>(zs.size());
  Eigen::MatrixXd a(m, 2);
  Eigen::VectorXd y(m);
  // Relative errors count: each row weighted by 1 / sigma (the near bins' millimetres beside the far bins' centimetres).
  for (int i = 0; i < m; ++i) {
    const double wt = 1.0 / sigma[i];
    a(i, 0) = wt, a(i, 1) = wt * (zs[i] - zv) * (zs[i] - zv), y(i) = 1.0;
  }
  const double span = *std::max_element(zs.begin(), zs.end()) - *std::min_element(zs.begin(), zs.end());
  if (m >= 3 && span >= 0.5) {
    Eigen::Vector2d c = a.colPivHouseholderQr().solve(y);
    if (c[0] < 0) c[0] = 0, c[1] = a.col(1).dot(y) / a.col(1).squaredNorm();
    if (c[1] < 0) c[1] = 0, c[0] = a.col(0).dot(y) / a.col(0).squaredNorm();
    const Eigen::VectorXd res = y - a * c;
    const double s2 = res.squaredNorm() / std::max(1.0, m - 2.0);
    const Eigen::Matrix2d cov = s2 * (a.transpose() * a).inverse();
    form.axial_sigma_m = c[0], form.axial_quadratic_per_m = c[1];
    const double sd0 = std::sqrt(std::max(0.0, cov(0, 0))), sd1 = std::sqrt(std::max(0.0, cov(1, 1)));
    // Below half a quantisation step the measured spread is mostly the steps' flicker, which hides the floor.
    std::size_t nearest = 0;
    while (nearest < r.depth.size() && !compared_depth_bin(r, nearest, p.measure)) ++nearest;
    const double z_near = 0.5 * (r.depth[nearest].lo_m + r.depth[nearest].hi_m), step = r.depth[nearest].step_m;
    const bool floor_seen = c[0] + c[1] * (z_near - zv) * (z_near - zv) >= 0.5 * step;
    values.push_back({"sensor.axial_sigma", c[0], sd0, floor_seen && sd0 <= 0.5 * std::max(c[0], 1e-6),
                      floor_seen ? "m, depth noise at axial_vertex"
                                 : "m, depth noise at axial_vertex; below half the quantisation step at the nearest depth (" +
                                       std::to_string(1000 * step).substr(0, 4) + " mm at " + std::to_string(z_near).substr(0, 4) +
                                       " m), where the spread is mostly the steps' flicker"});
    values.push_back({"sensor.axial_quadratic", c[1], sd1, sd1 <= 0.5 * std::max(c[1], 1e-9), "1/m, its growth with (z - axial_vertex)^2"});
    return true;
  }
  double num = 0, den = 0;
  for (int i = 0; i < m; ++i) {
    const double model = sim::axial_noise_sigma(zs[i], 0.0, form);
    num += model * sigma[i], den += model * model;
  }
  const double scale = num / den;
  form = scaled_axial(form, scale);
  values.push_back({"sensor.axial_sigma", form.axial_sigma_m, 0, false,
                    "the base curve scaled by " + std::to_string(scale) + ": the recording's depths span " + std::to_string(span) + " m in " +
                        std::to_string(m) + " bins (3 bins over 0.5 m separate s0 from s2)"});
  values.push_back({"sensor.axial_quadratic", form.axial_quadratic_per_m, 0, false, "scaled with axial_sigma"});
  return true;
}

// Flickering holes: per bin, the share of pixels that miss a reading in some frames beyond the twin's own
// (its lateral noise reaching the scene's holes), and how often such a pixel misses. Over k frames a pixel
// that drops with probability q misses some frame with probability 1 - (1 - q)^k, and then q / (1 - (1 - q)^k)
// of its frames: the pooled share of frames lost by the pixels that miss any gives q, each bin's excess share
// of such pixels the flickering share there, and a weighted least-squares line in z^2 through those shares
// flicker_fraction and flicker_quadratic.
void fit_flicker(const StillRecordingNoise& r, const perception::DepthImage& scene, const perception::CameraIntrinsics& k, bool raw,
                 const CameraCalibrationParams& p, CameraCalibration& out) {
  const int frames = r.frames;
  sim::StructuredLightConfig none = depth_fit_form(out.sensor);
  none.flicker_fraction = none.flicker_quadratic_per_m2 = 0.0;
  StillRecordingNoise own;
  measure_depth(twin_depths(scene, k, none, raw, frames, p.seed), r.static_mask, p.measure, own);
  double lost = 0, missing = 0;
  std::vector<double> zs, share, weight;
  for (std::size_t b = 0; b < r.depth.size(); ++b) {
    const DepthNoiseBin& d = r.depth[b];
    if (d.hole_pixels < p.measure.min_bin_pixels) continue;
    const double some = static_cast<double>(d.hole_pixels), misses = some - static_cast<double>(d.pixels);
    const DepthNoiseBin& t = own.depth[b];
    const double own_share = t.hole_pixels > 0 ? 1.0 - static_cast<double>(t.pixels) / static_cast<double>(t.hole_pixels) : 0.0;
    lost += d.hole_fraction * some * frames, missing += misses * frames;
    zs.push_back(0.5 * (d.lo_m + d.hi_m));
    share.push_back(own_share < 1.0 ? std::max(0.0, (misses / some - own_share) / (1.0 - own_share)) : 0.0);
    weight.push_back(some);
  }
  if (zs.size() < 2 || missing <= 0) {
    out.not_fitted.push_back("sensor.flicker_fraction, flicker_quadratic, flicker_dropout: " +
                             std::string(zs.size() < 2 ? "fewer than two depth bins with enough still pixels" : "no still pixel misses a frame"));
    return;
  }
  const auto hole_share = [frames](double q) { return q / (1.0 - std::pow(1.0 - q, frames)); };  // rises from 1 / k to 1
  const double pooled = lost / missing;
  double lo = 1e-6, hi = 1.0;
  for (int i = 0; i < 60; ++i) (hole_share(0.5 * (lo + hi)) < pooled ? lo : hi) = 0.5 * (lo + hi);
  const double q = 0.5 * (lo + hi);
  // Its sd from the binomial spread of the pooled share, through the curve's slope.
  const double slope = (hole_share(std::min(1.0, q + 1e-4)) - hole_share(std::max(1e-6, q - 1e-4))) / (std::min(1.0, q + 1e-4) - std::max(1e-6, q - 1e-4));
  const double q_sd = std::sqrt(std::max(0.0, pooled * (1.0 - pooled)) / missing) / std::max(slope, 1e-9);
  const double some_frame = 1.0 - std::pow(1.0 - q, frames);
  const int m = static_cast<int>(zs.size());
  Eigen::MatrixXd a(m, 2);
  Eigen::VectorXd y(m);
  for (int i = 0; i < m; ++i) {
    const double wt = std::sqrt(weight[i]);
    a(i, 0) = wt, a(i, 1) = wt * zs[i] * zs[i], y(i) = wt * share[i] / some_frame;
  }
  Eigen::Vector2d c = a.colPivHouseholderQr().solve(y);
  if (c[0] < 0) c[0] = 0, c[1] = a.col(1).dot(y) / a.col(1).squaredNorm();
  if (c[1] < 0) c[1] = 0, c[0] = a.col(0).dot(y) / a.col(0).squaredNorm();
  const Eigen::VectorXd res = y - a * c;
  const Eigen::Matrix2d cov = res.squaredNorm() / std::max(1.0, m - 2.0) * (a.transpose() * a).inverse();
  const double sd0 = std::sqrt(std::max(0.0, cov(0, 0))), sd2 = std::sqrt(std::max(0.0, cov(1, 1)));
  out.sensor.flicker_fraction = std::min(1.0, c[0]), out.sensor.flicker_quadratic_per_m2 = std::min(1.0, c[1]);
  out.sensor.flicker_dropout = q;
  const bool seen0 = sd0 <= 0.5 * std::max(c[0], 1e-6), seen2 = sd2 <= 0.5 * std::max(c[1], 1e-9);
  out.values.push_back({"sensor.flicker_fraction", out.sensor.flicker_fraction, sd0, seen0,
                        "share of pixels that flicker, at 0 m (" + std::to_string(m) + " depth bins)"});
  out.values.push_back({"sensor.flicker_quadratic", out.sensor.flicker_quadratic_per_m2, sd2, seen2, "1/m^2, its growth with z^2"});
  out.values.push_back({"sensor.flicker_dropout", q, q_sd, q_sd <= 0.5 * q && (seen0 || seen2),
                        seen0 || seen2 ? "a flickering pixel's chance of no reading in a frame"
                                       : "a flickering pixel's chance of no reading in a frame; no share of flickering pixels is seen"});
}

void fit_depth(const StillRecordingNoise& r, const perception::CameraIntrinsics& k, bool raw, const CameraCalibrationParams& p,
               CameraCalibration& out) {
  sim::StructuredLightConfig base = p.base_sensor;
  base.axial_noise = true;
  out.sensor = base;
  // Quantisation: each bin's step z^2 step_px / (f_ir b) gives the infrared focal length.
  std::vector<double> focal;
  for (const auto& d : r.depth)
    if (d.step_pixels >= p.measure.min_bin_pixels && d.step_m > 0) {
      const double z = 0.5 * (d.lo_m + d.hi_m);
      focal.push_back(z * z * base.disparity_step_px / (std::abs(base.baseline_m) * d.step_m));
    }
  if (raw) {
    out.not_fitted.push_back("sensor.ir_focal: kept (raw codes: the device's steps are the codes' own, which the twin's codes reproduce)");
  } else if (!focal.empty() && base.quantise_disparity && base.baseline_m != 0) {
    std::vector<double> s = focal;
    const double f = median_of(s);
    double spread = 0;
    for (double v : focal) spread += (v - f) * (v - f);
    const double sd = focal.size() > 1 ? std::sqrt(spread / static_cast<double>(focal.size() - 1)) : f;
    out.sensor.ir_focal_px = f;
    out.values.push_back({"sensor.ir_focal", f, sd, focal.size() > 1 && sd < 0.2 * f,
                          std::to_string(focal.size()) + " depth bins' quantisation steps"});
  } else {
    out.not_fitted.push_back("sensor.ir_focal: no depth bin shows two distinct depths at enough still pixels");
  }

  // The temporal noise: the axial noise fitted for each candidate lateral sigma (coarse scales from the fit
  // without lateral noise, then finer ones), each candidate scored on the twin's curve. Both raise the noise
  // of sloped surfaces; where candidates score alike the recording does not separate them.
  const perception::DepthImage scene = scene_depth(r.mean_depth);
  sim::StructuredLightConfig no_lateral = out.sensor;
  no_lateral.lateral_noise = false;
  std::vector<FittedValue> values;
  std::string why;
  if (!fit_axial(r, scene, k, raw, p, {0.25, 0.5, 1.0, 2.0, 4.0}, no_lateral, values, why)) {
    out.not_fitted.push_back("sensor.axial_sigma, sensor.axial_quadratic, sensor.lateral_sigma: " + why);
    return;
  }
  struct Candidate {
    sim::StructuredLightConfig sensor;
    std::vector<FittedValue> values;
    double score = std::numeric_limits<double>::infinity();
  };
  std::vector<Candidate> candidates;
  for (double l : {0.0, 0.2, 0.4, 0.8, 1.6}) {
    Candidate c{no_lateral, {}, std::numeric_limits<double>::infinity()};
    c.sensor.lateral_noise = l > 0, c.sensor.lateral_sigma_px = l;
    if (!fit_axial(r, scene, k, raw, p, {0.6, 0.8, 1.0, 1.25, 1.6}, c.sensor, c.values, why)) continue;
    StillRecordingNoise t;
    measure_depth(twin_depths(scene, k, depth_fit_form(c.sensor), raw, p.twin_depth_frames, p.seed), r.static_mask, p.measure, t);
    double score = 0;
    int bins = 0;
    for (std::size_t b = 0; b < r.depth.size(); ++b)
      if (compared_depth_bin(r, b, p.measure))
        score += t.depth[b].sd_m > 0 ? std::pow(std::log(t.depth[b].sd_m / r.depth[b].sd_m), 2) : 4.0, ++bins;
    c.score = bins ? score / bins : score;
    candidates.push_back(std::move(c));
  }
  if (candidates.empty()) {
    out.not_fitted.push_back("sensor.axial_sigma, sensor.axial_quadratic, sensor.lateral_sigma: " + why);
    return;
  }
  const auto best = std::min_element(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) { return a.score < b.score; });
  // Candidates within 2 % rms of the best fit the recording as well: their spread is the uncertainty.
  constexpr double kAlike = 0.02 * 0.02;
  double lat_lo = best->sensor.lateral_sigma_px, lat_hi = lat_lo;
  std::array<double, 2> lo{best->sensor.axial_sigma_m, best->sensor.axial_quadratic_per_m}, hi = lo;
  for (const Candidate& c : candidates)
    if (c.score <= best->score + kAlike) {
      lat_lo = std::min(lat_lo, c.sensor.lateral_sigma_px), lat_hi = std::max(lat_hi, c.sensor.lateral_sigma_px);
      lo[0] = std::min(lo[0], c.sensor.axial_sigma_m), hi[0] = std::max(hi[0], c.sensor.axial_sigma_m);
      lo[1] = std::min(lo[1], c.sensor.axial_quadratic_per_m), hi[1] = std::max(hi[1], c.sensor.axial_quadratic_per_m);
    }
  out.sensor = best->sensor;
  const bool separated = lat_lo == lat_hi;
  for (FittedValue v : best->values) {
    const int i = v.key == "sensor.axial_sigma" ? 0 : 1;
    if (!separated && hi[i] > lo[i]) {
      v.sd = std::max(v.sd, 0.5 * (hi[i] - lo[i]));
      v.identifiable = v.identifiable && v.sd <= 0.1 * std::max(std::abs(v.value), 1e-9);
      if (!v.identifiable) v.note += "; traded against lateral_sigma (the recording's surfaces do not separate them)";
    }
    out.values.push_back(v);
  }
  out.values.push_back({"sensor.lateral_sigma", best->sensor.lateral_sigma_px, separated ? 0.0 : 0.5 * (lat_hi - lat_lo), separated,
                        separated ? "px, the best of 0, 0.2, 0.4, 0.8, 1.6 for the temporal noise (the rest of a real sensor's lateral error is fixed in time)"
                                  : "px, the best of 0, 0.2, 0.4, 0.8, 1.6; " + std::to_string(lat_lo).substr(0, 4) + " to " +
                                        std::to_string(lat_hi).substr(0, 4) + " fit within 2 % rms (the recording's surfaces do not separate it from axial_sigma)"});
  out.not_fitted.push_back("sensor.axial_incidence, sensor.axial_vertex, sensor.lateral_incidence: kept (a still scene's surfaces do not separate incidence from distance)");
  fit_flicker(r, scene, k, raw, p, out);
}

}  // namespace

CameraCalibration calibrate_camera(const std::vector<perception::RgbdFrame>& frames, const CameraCalibrationParams& p, const std::string& who) {
  const auto start = std::chrono::steady_clock::now();
  CameraCalibration out;
  out.recording = measure_still_recording(frames, p.measure, who);
  const StillRecordingNoise& r = out.recording;
  const perception::CameraIntrinsics k = frames[0].intrinsics;
  const bool raw = frames[0].depth_format == perception::DepthFormat::kRaw11;

  fit_colour(r, p, out);
  if (r.has_depth) {
    fit_depth(r, k, raw, p, out);
  } else {
    out.sensor = p.base_sensor;
    out.not_fitted.push_back("sensor: the recording has no depth");
  }
  out.not_fitted.push_back("photometric.blur_sigma, vignetting_strength: kept (temporal noise does not show the optics)");
  out.not_fitted.push_back("photometric.white_balance_gains, exposure, analog_gain: kept (no known target; the gain is in full_well)");
  out.not_fitted.push_back("photometric.adc_bits, pattern, demosaic, jpeg, output_min, output_max: kept (the device's format; the recording's own range is its output_range)");
  out.not_fitted.push_back("sensor.min_range, max_range, max_incidence_deg, baseline: kept (a still scene shows its own depths, not the device's limits)");

  // The twin's frames of the recording's scene with the fitted models, measured on the recording's pixels.
  const sim::PhotometricConfig colour = fit_form(out.photometric);
  const auto inv = inverse_levels(forward_levels(colour, p.seed));
  perception::ColourImage scene = r.mean_colour;
  for (std::size_t i = 0; i < scene.data.size(); ++i) scene.data[i] = inv[i % 3][scene.data[i]];
  std::vector<perception::DepthImage> depth;
  if (r.has_depth) depth = twin_depths(scene_depth(r.mean_depth), k, depth_fit_form(out.sensor), raw, r.frames, p.seed);
  sim::PhotometricCamera cam(colour, p.seed);
  std::vector<perception::RgbdFrame> twin(r.frames);
  for (int f = 0; f < r.frames; ++f) {
    twin[f].index = f;
    twin[f].intrinsics = k;
    twin[f].colour = scene;
    cam.apply(twin[f].colour, f, k.fx);
    if (r.has_depth) twin[f].depth_m = std::move(depth[f]);
  }
  out.twin = measure_still_recording(twin, p.measure, who + " (twin)", &r.static_mask);
  for (int c = 0; c < 3; ++c)
    for (int b = 0; b < p.measure.level_bins; ++b)
      if (compared_bin(r, c, b, p.measure) && out.twin.colour[c][b].pixels >= p.measure.min_bin_pixels)
        out.colour_worst_bin = std::max(out.colour_worst_bin, std::abs(out.twin.colour[c][b].sd / r.colour[c][b].sd - 1.0));
  for (std::size_t b = 0; b < r.depth.size(); ++b)
    if (compared_depth_bin(r, b, p.measure) && compared_depth_bin(out.twin, b, p.measure))
      out.depth_worst_bin = std::max(out.depth_worst_bin, std::abs(out.twin.depth[b].sd_m / r.depth[b].sd_m - 1.0));
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace twinrig::scenarios
