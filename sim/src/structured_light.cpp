#include "twinrig/sim/structured_light.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "counter_random.hpp"
#include "parallel_rows.hpp"
#include "twinrig/perception/raw_depth.hpp"

namespace twinrig::sim {
namespace {

constexpr double kHalfPi = std::numbers::pi / 2;

using detail::counter_bits;
using detail::counter_key;
using detail::normal_table;

std::uint64_t counter_hash(std::uint64_t seed, std::uint64_t a, std::uint64_t b, unsigned stream) {
  return counter_bits(counter_key(seed, a), b, stream);
}

// Depth of each raw code by eq. 14 over the monotonic span, for the inverse mapping.
struct RawTable {
  static constexpr double kBinsPerMetre = 1000.0;  // 1 mm bins; a bin may hold several codes
  static constexpr double kMaxDepth = 50.0;        // codes beyond 50 m are never emitted
  std::vector<double> depth;     // depth[code], metres, strictly increasing over [0, last]
  std::vector<int> code_at_bin;  // last code whose depth is <= the bin's lower edge
  int last = 0;
};
const RawTable& raw_table() {
  static const RawTable table = [] {
    RawTable t;
    for (int c = 0; c < perception::kRawNoReading; ++c) {
      const double z = perception::raw_code_to_metres(static_cast<std::uint16_t>(c));
      if ((!t.depth.empty() && z <= t.depth.back()) || z > RawTable::kMaxDepth) break;
      t.depth.push_back(z);
    }
    t.last = static_cast<int>(t.depth.size()) - 1;
    const std::size_t bins = static_cast<std::size_t>((t.depth.back() - t.depth.front()) * RawTable::kBinsPerMetre) + 1;
    t.code_at_bin.resize(bins);
    int c = 0;
    for (std::size_t b = 0; b < bins; ++b) {
      const double edge = t.depth.front() + b / RawTable::kBinsPerMetre;
      while (c < t.last && t.depth[c + 1] <= edge) ++c;
      t.code_at_bin[b] = c;
    }
    return t;
  }();
  return table;
}

}  // namespace

double counter_uniform(std::uint64_t seed, std::uint64_t a, std::uint64_t b, unsigned stream) {
  return (counter_hash(seed, a, b, stream) >> 11) * 0x1.0p-53;
}

double counter_normal(std::uint64_t seed, std::uint64_t a, std::uint64_t b, unsigned stream) {
  const std::uint64_t h = counter_hash(seed, a, b, stream / 4);
  return normal_table()[(h >> (16 * (stream % 4))) & 0xFFFF];
}

// The incidence terms of Nguyen's model grow without bound at 90 degrees; beyond 85 degrees (where
// the device has no depth anyway) they are held at their 85-degree value.
constexpr double kMaxModelIncidence = 85.0 * std::numbers::pi / 180.0;

double axial_noise_sigma(double z, double theta, const StructuredLightConfig& c) {
  const double t = std::min(theta, kMaxModelIncidence);
  const double r = t / (kHalfPi - t), d = z - c.axial_vertex_m;
  return c.axial_sigma_m + c.axial_quadratic_per_m * d * d + c.axial_incidence_m / std::sqrt(z) * r * r;
}

double lateral_noise_sigma_px(double theta, const StructuredLightConfig& c) {
  const double t = std::min(theta, kMaxModelIncidence);
  return c.lateral_sigma_px + c.lateral_incidence_px * t / (kHalfPi - t);
}

std::uint16_t metres_to_raw_code(double z) {
  const RawTable& t = raw_table();
  if (!(z >= t.depth.front()) || z > t.depth.back()) return perception::kRawNoReading;
  // Start from the last code at or below z's bin, then step to the nearest code.
  const std::size_t bin = static_cast<std::size_t>((z - t.depth.front()) * RawTable::kBinsPerMetre);
  int c = t.code_at_bin[std::min(bin, t.code_at_bin.size() - 1)];
  while (c < t.last && t.depth[c + 1] <= z) ++c;
  if (c < t.last && t.depth[c + 1] - z < z - t.depth[c]) ++c;
  return static_cast<std::uint16_t>(c);
}

double raw_code_min_depth() { return raw_table().depth.front(); }
double raw_code_max_depth() { return raw_table().depth.back(); }

namespace {

// Raw codes by fine disparity step, for the noise pass: n = round(kSteps / z) (1/z in steps far finer
// than a code everywhere the codes reach), code[n] within one code of the nearest, which the midpoints
// between codes settle. The lookup vectorises where the search of metres_to_raw_code cannot.
struct CodeSteps {
  static constexpr float kSteps = 2560.0f;  // n per 1/m: at 5 m z^2 / 2 kSteps = 5 mm, a code is 80 mm
  std::vector<std::uint16_t> code;          // code[n], kRawNoReading where kSteps / n has none
  std::vector<float> depth, mid;            // depth[c]; mid[c] = (depth[c] + depth[c + 1]) / 2, the last infinite
};
const CodeSteps& code_steps() {
  static const CodeSteps t = [] {
    CodeSteps s;
    const RawTable& r = raw_table();
    const int max_steps = static_cast<int>(CodeSteps::kSteps / r.depth.front()) + 1;
    s.code.assign(max_steps + 1, perception::kRawNoReading);
    for (int n = 1; n <= max_steps; ++n) s.code[n] = metres_to_raw_code(CodeSteps::kSteps / n);
    for (int c = 0; c <= r.last; ++c) {
      s.depth.push_back(static_cast<float>(r.depth[c]));
      s.mid.push_back(c < r.last ? static_cast<float>(0.5 * (r.depth[c] + r.depth[c + 1])) : std::numeric_limits<float>::infinity());
    }
    return s;
  }();
  return t;
}

// Round half away from zero without a libm call (the per-pixel loop's hot spot otherwise).
inline int round_to_int(float x) { return x >= 0 ? static_cast<int>(x + 0.5f) : -static_cast<int>(0.5f - x); }

// Incidence-dependent model terms tabulated over cos(theta) in [0, 1], so the per-pixel loop needs
// no acos: the incidence ratio theta / (pi/2 - theta) of the lateral sigma and its square (axial term).
struct IncidenceTables {
  static constexpr int kSize = 4096;
  std::vector<float> lateral_ratio, axial_ratio2;
  IncidenceTables() : lateral_ratio(kSize + 1), axial_ratio2(kSize + 1) {
    for (int i = 0; i <= kSize; ++i) {
      const double theta = std::acos(static_cast<double>(i) / kSize);
      const double t = std::min(theta, kMaxModelIncidence), r = t / (kHalfPi - t);
      lateral_ratio[i] = static_cast<float>(r);
      axial_ratio2[i] = static_cast<float>(r * r);
    }
  }
  static int index(float cos_theta) { return static_cast<int>(std::clamp(cos_theta, 0.0f, 1.0f) * kSize + 0.5f); }
};
const IncidenceTables& incidence_tables() {
  static const IncidenceTables t;
  return t;
}

// Quantised depths by disparity step count n, z = |f_ir b| / (n step): one table lookup per pixel.
// Kept per thread for the last (|f_ir b|, step) (a camera's constants).
struct QuantisedDepths {
  double fb = -1, step = -1;
  std::vector<float> depth;  // depth[n], metres; depth[0] unused
};
const QuantisedDepths& quantised_depths(double fb, double step) {
  thread_local QuantisedDepths t;
  if (t.fb == fb && t.step == step) return t;
  t.fb = fb, t.step = step;
  const int max_steps = fb > 0 && step > 0 ? static_cast<int>(fb / (0.05 * step)) + 2 : 0;  // down to 5 cm
  t.depth.assign(max_steps + 1, 0.0f);
  for (int n = 1; n <= max_steps; ++n) t.depth[n] = static_cast<float>(fb / (n * step));
  return t;
}

// cos(incidence) of one pixel of the ideal surface at depth z with neighbours left, right, up, down
// (0 = none): the normal from finite differences of back-projected points, taking on each axis the
// side with the smaller depth jump so that depth edges do not smear normals; 0 where there is no
// surface or no normal. Branch-free single precision, so that the row loop vectorises.
inline float incidence_cosine(float z, float zl, float zr, float zu, float zd, float rx, float ry, float ifx,
                              float ify) {
  const bool left = (zl > 0) & ((zr <= 0) | (std::abs(zl - z) < std::abs(zr - z)));  // & |: no branches
  const float zh = left ? zl : zr, sh = left ? -1.0f : 1.0f;
  const bool above = (zu > 0) & ((zd <= 0) | (std::abs(zu - z) < std::abs(zd - z)));
  const float zv = above ? zu : zd, sv = above ? -1.0f : 1.0f;
  // Tangents (difference of back-projected points) along u and v, oriented +u and +v.
  const float dxu = sh * (zh * (rx + sh * ifx) - z * rx), dyu = sh * (zh - z) * ry, dzu = sh * (zh - z);
  const float dxv = sv * (zv - z) * rx, dyv = sv * (zv * (ry + sv * ify) - z * ry), dzv = sv * (zv - z);
  const float nx = dyu * dzv - dzu * dyv, ny = dzu * dxv - dxu * dzv, nz = dxu * dyv - dyu * dxv;
  const float nn = nx * nx + ny * ny + nz * nz, pp = rx * rx + ry * ry + 1.0f;
  const bool valid = (z > 0) & (zh > 0) & (zv > 0) & (nn > 0);  // an isolated pixel has no normal: grazing
  const float c = std::abs(nx * rx + ny * ry + nz) / std::sqrt(valid ? nn * pp : 1.0f);
  return valid ? std::min(1.0f, c) : 0.0f;
}

// The branch-free loops are also compiled for AVX2 and chosen at load time (an ifunc): the same IEEE
// operations lane by lane (no FMA contraction), so the results are the same bits on any x86-64.
#if defined(__x86_64__) && defined(__GNUC__)
#define TWINRIG_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define TWINRIG_VECTOR_CLONES
#endif

// incidence_cosine of the interior pixels [1, w - 1) of a row with rows above and below.
TWINRIG_VECTOR_CLONES
void interior_incidence_cosines(const float* row, const float* up, const float* down, int w, float u0, float ry,
                                float fx_inv, float fy_inv, float* o) {
  for (int u = 1; u + 1 < w; ++u)
    o[u] = incidence_cosine(row[u], row[u - 1], row[u + 1], up[u], down[u], (u - u0) * fx_inv, ry, fx_inv, fy_inv);
}

// incidence_cosine of every pixel; the borders have no neighbour outside the image.
void incidence_cosines(const perception::CameraIntrinsics& k, const perception::DepthImage& ideal, std::vector<float>& out) {
  const int w = ideal.width, h = ideal.height;
  out.resize(static_cast<std::size_t>(w) * h);
  const float ifx = static_cast<float>(1.0 / k.fx), ify = static_cast<float>(1.0 / k.fy);
  const float cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);
  float* const cos_out = out.data();
  const float* const depth = ideal.data.data();
  parallel_rows(h, [=](int v) {
    // Locals, not the closure's members (which the stores to o might alias), so the loop vectorises.
    const float fx_inv = ifx, fy_inv = ify, u0 = cx;
    const float* row = depth + static_cast<std::size_t>(v) * w;
    float* o = cos_out + static_cast<std::size_t>(v) * w;
    const float ry = (v - cy) * fy_inv;
    const auto at = [&](int u) {
      const float zu = v > 0 ? row[u - w] : 0.0f, zd = v + 1 < h ? row[u + w] : 0.0f;
      return incidence_cosine(row[u], u > 0 ? row[u - 1] : 0.0f, u + 1 < w ? row[u + 1] : 0.0f, zu, zd,
                              (u - u0) * fx_inv, ry, fx_inv, fy_inv);
    };
    if (v == 0 || v + 1 == h || w < 3) {
      for (int u = 0; u < w; ++u) o[u] = at(u);
      return;
    }
    o[0] = at(0);
    interior_incidence_cosines(row, row - w, row + w, w, u0, ry, fx_inv, fy_inv, o);
    o[w - 1] = at(w - 1);
  });
}

// Axial noise on the depths z of a row (0: no reading), with the incidence terms r2 and normal draws n2;
// a depth the noise takes to <= 0 becomes no reading.
struct AxialCoefficients {
  float s0, s2, zv, si;
};
TWINRIG_VECTOR_CLONES
void add_axial_noise(float* z, const float* r2, const float* n2, int w, AxialCoefficients a) {
  for (int u = 0; u < w; ++u) {
    const float zu = z[u], d = zu - a.zv;
    // max and min rather than tests of zu > 0 and noisy > 0: GCC then vectorises the loop.
    const float sigma = a.s0 + a.s2 * d * d + a.si / std::sqrt(std::max(zu, 1e-30f)) * r2[u];
    const float noisy = zu + sigma * n2[u];
    z[u] = std::min(zu, noisy) > 0 ? noisy : 0.0f;
  }
}

// The disparity of each depth of a row in steps, fb_over_step / z rounded; 0 where z is no reading.
TWINRIG_VECTOR_CLONES
void disparity_steps(const float* z, float fb_over_step, int w, int* n) {
  for (int u = 0; u < w; ++u) n[u] = z[u] > 0 ? static_cast<int>(fb_over_step / (z[u] > 0 ? z[u] : 1.0f) + 0.5f) : 0;
}

// The per-pixel noise, holes and quantisation of one row (apply_structured_light's last pass), in single
// precision and in three passes so that the arithmetic between the gathers vectorises: (1) per pixel, the
// laterally displaced sample and its holes; (2) the axial noise and the disparity, branch-free over the
// row; (3) the quantised depth of each valid pixel: its disparity step's, or with raw codes out its code's.
struct NoiseRows {
  const float* in;
  float* depth_out;
  std::uint16_t* raw_out;  // null: no raw codes wanted
  const float* cosine;
  const std::uint8_t* shadow;
  const float* lateral_ratio;
  float lateral_sigma, lateral_incidence;
  const float* axial_ratio2;
  const float* normals;
  const float* z_of_steps;
  const CodeSteps* codes;  // with raw codes out
  std::uint64_t key, fixed_key;  // the frame's draws; the draws fixed in time (which pixels flicker)
  int w, h, max_steps;
  bool lateral, axial, grazing, ranged, quantise, flicker;
  float flicker_fraction, flicker_quadratic, flicker_dropout;
  AxialCoefficients axial_coefficients;
  float z_min, z_max, fb_over_step, cos_max_incidence;

  void operator()(int v) const {
    // Row scratch, one set per thread: the sample's depth (0: no reading), its axial term and draw.
    thread_local std::vector<float> zs, ratio, draw2;
    thread_local std::vector<int> steps;
    zs.resize(w), ratio.resize(w), draw2.resize(w), steps.resize(w);
    float* const z = zs.data();
    float* const r2 = ratio.data();
    float* const n2 = draw2.data();
    int* const n = steps.data();
    const std::size_t row = static_cast<std::size_t>(v) * w;

    // 1. Lateral noise (the device reports the depth of a laterally displaced surface point) and holes.
    for (int u = 0; u < w; ++u) {
      const std::size_t i = row + u;
      z[u] = 0.0f, r2[u] = 0.0f, n2[u] = 0.0f;
      if (in[i] <= 0) continue;
      const std::uint64_t bits = counter_bits(key, i, 0);
      const auto draw = [bits, this](int k) { return normals[(bits >> (16 * k)) & 0xFFFF]; };
      std::size_t j = i;
      if (lateral) {
        const float s = lateral_sigma + lateral_incidence * lateral_ratio[IncidenceTables::index(cosine[i])];
        const int su = std::clamp(round_to_int(static_cast<float>(u) + s * draw(0)), 0, w - 1);
        const int sv = std::clamp(round_to_int(static_cast<float>(v) + s * draw(1)), 0, h - 1);
        j = static_cast<std::size_t>(sv) * w + su;
      }
      const float zj = in[j];
      if (zj <= 0) continue;
      if (grazing && cosine[j] < cos_max_incidence) continue;
      if (shadow[j]) continue;
      if (ranged && (zj < z_min || zj > z_max)) continue;
      // The frame's draw first (16 bits left over by the three normals); the pixel's own only when it may drop.
      if (flicker && static_cast<float>(bits >> 48) * (1.0f / 65536.0f) < flicker_dropout &&
          static_cast<float>(counter_bits(fixed_key, i, 0) >> 40) * (1.0f / 16777216.0f) < flicker_fraction + flicker_quadratic * zj * zj)
        continue;
      z[u] = zj;
      if (axial) r2[u] = axial_ratio2[IncidenceTables::index(cosine[j])], n2[u] = draw(2);
    }

    // 2. Axial noise and the disparity in steps, rounded (0 where there is no reading).
    if (axial) add_axial_noise(z, r2, n2, w, axial_coefficients);
    if (quantise) disparity_steps(z, raw_out ? CodeSteps::kSteps : fb_over_step, w, n);

    // 3. The reported depth and raw code.
    for (int u = 0; u < w; ++u) {
      const float zu = z[u];
      if (zu <= 0) continue;
      const std::size_t i = row + u;
      if (quantise && raw_out) {
        // A raw-code device's code is its disparity measurement: the one quantisation.
        if (n[u] < 1 || n[u] >= static_cast<int>(codes->code.size())) continue;
        int c = codes->code[n[u]];
        if (c == perception::kRawNoReading) continue;
        c += (zu > codes->mid[c]) - (c > 0 && zu < codes->mid[c - 1]);
        raw_out[i] = static_cast<std::uint16_t>(c);
        depth_out[i] = codes->depth[c];
        continue;
      }
      if (quantise) {
        if (n[u] < 1 || n[u] > max_steps) continue;
        depth_out[i] = z_of_steps[n[u]];
        continue;
      }
      depth_out[i] = zu;
      if (raw_out) raw_out[i] = metres_to_raw_code(zu);
    }
  }
};

}  // namespace

void apply_structured_light(const StructuredLightConfig& cfg, const perception::CameraIntrinsics& k,
                            const perception::DepthImage& ideal, std::uint64_t seed, std::int64_t frame,
                            perception::DepthImage& out, perception::RawDepthImage* raw) {
  const int w = ideal.width, h = ideal.height;
  if (out.width != w || out.height != h || out.channels != 1) out = perception::DepthImage(w, h);
  std::fill(out.data.begin(), out.data.end(), 0.0f);
  if (raw && (raw->width != w || raw->height != h || raw->channels != 1)) *raw = perception::RawDepthImage(w, h);
  if (raw) std::fill(raw->data.begin(), raw->data.end(), perception::kRawNoReading);
  const std::vector<float>& normal = normal_table();
  const IncidenceTables& tables = incidence_tables();
  const std::uint64_t key = counter_key(seed, static_cast<std::uint64_t>(frame));
  const float cos_max_incidence = static_cast<float>(std::cos(cfg.max_incidence_deg * std::numbers::pi / 180.0));
  const double fb = k.fx * cfg.baseline_m;

  // Scratch buffers reused from frame to frame (one set per calling thread).
  thread_local std::vector<float> cosines;
  thread_local std::vector<std::uint8_t> shadowed;
  // Without incidence terms and grazing holes every surface may as well face the camera (cos 1).
  const bool need_angle = (cfg.axial_noise && cfg.axial_incidence_m != 0) || (cfg.lateral_noise && cfg.lateral_incidence_px != 0) || cfg.grazing_holes;
  if (need_angle) {
    incidence_cosines(k, ideal, cosines);
  } else if (cfg.axial_noise || cfg.lateral_noise) {
    cosines.assign(static_cast<std::size_t>(w) * h, 1.0f);
  }

  // Projector shadows: a pixel is lit when no surface nearer the projector covers its projector
  // column. With the projector at +b, projector column u_p = u - fx b / z grows along a lit row, so
  // scanning from the projector's side, a pixel whose u_p is not beyond all seen so far is shadowed.
  shadowed.assign(static_cast<std::size_t>(w) * h, 0);
  std::uint8_t* const shadow_mask = shadowed.data();  // the workers must not name the thread_local
  if (cfg.shadows && cfg.baseline_m != 0) {
    constexpr double kTolerancePx = 0.05;
    parallel_rows(h, [&](int v) {
      double extreme = cfg.baseline_m > 0 ? 1e30 : -1e30;
      for (int i = 0; i < w; ++i) {
        const int u = cfg.baseline_m > 0 ? w - 1 - i : i;
        const float z = ideal.at(u, v);
        if (z <= 0) continue;
        const double up = u - fb / z;
        if (cfg.baseline_m > 0 ? up < extreme + kTolerancePx : up > extreme - kTolerancePx) {
          extreme = cfg.baseline_m > 0 ? std::min(extreme, up) : std::max(extreme, up);
        } else {
          shadow_mask[static_cast<std::size_t>(v) * w + u] = 1;
        }
      }
    });
  }

  // Quantised depths by disparity step count n: z = f_ir b / (n step), one table lookup per pixel; the
  // disparity is measured in the infrared camera, whose focal length may differ from the colour camera's.
  const double fb_ir = (cfg.ir_focal_px > 0 ? cfg.ir_focal_px : k.fx) * cfg.baseline_m;
  const bool quantise = cfg.quantise_disparity && fb_ir != 0;
  const double step = cfg.disparity_step_px;
  const double fb_over_step = quantise ? std::abs(fb_ir) / step : 0.0;
  const QuantisedDepths& steps = quantised_depths(quantise ? std::abs(fb_ir) : 0.0, step);

  NoiseRows rows;
  rows.in = ideal.data.data();
  rows.depth_out = out.data.data();
  rows.raw_out = raw ? raw->data.data() : nullptr;
  rows.cosine = cosines.data();
  rows.shadow = shadow_mask;
  rows.lateral_ratio = tables.lateral_ratio.data();
  rows.lateral_sigma = static_cast<float>(cfg.lateral_sigma_px), rows.lateral_incidence = static_cast<float>(cfg.lateral_incidence_px);
  rows.axial_ratio2 = tables.axial_ratio2.data();
  rows.normals = normal.data();
  rows.z_of_steps = steps.depth.data();
  rows.codes = raw ? &code_steps() : nullptr;
  rows.key = key;
  rows.fixed_key = counter_key(seed, ~std::uint64_t{0});  // no frame's index
  rows.flicker = cfg.flicker_dropout > 0 && (cfg.flicker_fraction > 0 || cfg.flicker_quadratic_per_m2 > 0);
  rows.flicker_fraction = static_cast<float>(cfg.flicker_fraction), rows.flicker_quadratic = static_cast<float>(cfg.flicker_quadratic_per_m2);
  rows.flicker_dropout = static_cast<float>(cfg.flicker_dropout);
  rows.w = w, rows.h = h;
  rows.max_steps = static_cast<int>(steps.depth.size()) - 1;
  rows.lateral = cfg.lateral_noise, rows.axial = cfg.axial_noise, rows.grazing = cfg.grazing_holes;
  rows.ranged = cfg.range_limits, rows.quantise = quantise;
  rows.axial_coefficients = {static_cast<float>(cfg.axial_sigma_m), static_cast<float>(cfg.axial_quadratic_per_m),
                             static_cast<float>(cfg.axial_vertex_m), static_cast<float>(cfg.axial_incidence_m)};
  rows.z_min = static_cast<float>(cfg.min_range_m), rows.z_max = static_cast<float>(cfg.max_range_m);
  rows.fb_over_step = static_cast<float>(fb_over_step);
  rows.cos_max_incidence = cos_max_incidence;
  // A copy per call: its members are then locals the stores to the outputs cannot alias.
  parallel_rows(h, [rows](int v) {
    const NoiseRows local = rows;
    local(v);
  });
}

}  // namespace twinrig::sim
