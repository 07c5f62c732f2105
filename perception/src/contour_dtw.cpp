#include "twinrig/perception/contour_dtw.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace twinrig::perception {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

int size_as_int(std::size_t n) { return static_cast<int>(n); }

// Screen angle about the centre: 0 along +x, increasing counter-clockwise as seen on screen
// (image y points down, so the y difference is negated).
double screen_angle(const Eigen::Vector2d& p, const Eigen::Vector2d& c) {
  return std::atan2(-(p.y() - c.y()), p.x() - c.x());
}

// Index of the sequence's first pixel: right of the centre and closest in angle to the +x ray;
// ties go to the farther pixel, then the lower index. Falls back to all pixels when none lies
// to the right (degenerate contours).
std::size_t start_index(const Contour& pts, const Eigen::Vector2d& c, const std::vector<double>& theta,
                        const std::vector<double>& radius) {
  bool any_right = false;
  for (const auto& p : pts) any_right = any_right || p.x() > c.x();
  std::size_t best = pts.size();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (any_right && !(pts[i].x() > c.x())) continue;
    if (best == pts.size()) {
      best = i;
      continue;
    }
    const double a = std::abs(theta[i]);
    const double b = std::abs(theta[best]);
    if (a < b || (a == b && radius[i] > radius[best])) best = i;
  }
  return best;
}

// Twice the signed shoelace area in image coordinates; negative = counter-clockwise on screen.
double twice_signed_area(const Contour& pts) {
  double s = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto& p = pts[i];
    const auto& q = pts[(i + 1) % pts.size()];
    s += p.x() * q.y() - q.x() * p.y();
  }
  return s;
}

bool is_closed_chain(const Contour& pts, double max_step) {
  if (pts.size() < 3) return false;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if ((pts[(i + 1) % pts.size()] - pts[i]).norm() > max_step) return false;
  }
  return true;
}

// Banded DTW over an M x N grid with a local-cost callable; `rooted` takes the square root of the
// accumulated total at the end. The band is the Sakoe-Chiba radius |i - j| <= band (< 0 = none).
template <typename LocalCost>
DtwResult banded_dtw(int m, int n, int band, LocalCost&& local, bool rooted) {
  DtwResult r;
  const int widest = std::max(m, n);
  if (band < 0 || band > widest) band = widest;
  r.accumulated = Eigen::MatrixXd::Constant(m, n, kInf);
  Eigen::MatrixXd& acc = r.accumulated;

  // Fill the in-band cells row by row from the three predecessors.
  for (int i = 0; i < m; ++i) {
    const int j_lo = std::max(0, i - band);
    const int j_hi = std::min(n - 1, i + band);
    for (int j = j_lo; j <= j_hi; ++j) {
      double best = kInf;
      if (i == 0 && j == 0) {
        best = 0.0;
      } else {
        if (i > 0 && j > 0) best = std::min(best, acc(i - 1, j - 1));
        if (i > 0) best = std::min(best, acc(i - 1, j));
        if (j > 0) best = std::min(best, acc(i, j - 1));
      }
      if (best < kInf) acc(i, j) = best + local(i, j);
    }
  }

  const double total = acc(m - 1, n - 1);
  if (!(total < kInf)) {
    r.distance = kInf;
    return r;
  }
  r.distance = rooted ? std::sqrt(total) : total;

  // Walk back from the end along the cheapest predecessors (diagonal first on ties).
  int i = m - 1;
  int j = n - 1;
  r.path.emplace_back(i, j);
  while (i > 0 || j > 0) {
    int bi = -1;
    int bj = -1;
    double best = kInf;
    const auto consider = [&](int ci, int cj) {
      if (ci < 0 || cj < 0) return;
      if (acc(ci, cj) < best) {
        best = acc(ci, cj);
        bi = ci;
        bj = cj;
      }
    };
    consider(i - 1, j - 1);
    consider(i - 1, j);
    consider(i, j - 1);
    i = bi;
    j = bj;
    r.path.emplace_back(i, j);
  }
  std::reverse(r.path.begin(), r.path.end());
  return r;
}

}  // namespace

namespace {

ContourSequence order_impl(const Contour& pixels, const std::vector<std::uint8_t>* occluded, double max_chain_step_px) {
  if (pixels.empty()) throw std::invalid_argument("order_contour: the contour has no pixels");
  if (occluded && occluded->size() != pixels.size())
    throw std::invalid_argument("order_contour: " + std::to_string(occluded->size()) + " occlusion flags for " +
                                std::to_string(pixels.size()) + " pixels");
  ContourSequence out;
  const std::size_t n = pixels.size();

  // Centre and principal axes (Hui et al., sec. III-D: centre by principal component analysis), of
  // the object's own outline when occluding edges are marked (and some of it is not).
  const auto counts = [&](std::size_t i) { return !occluded || (*occluded)[i] == 0; };
  std::size_t used = 0;
  for (std::size_t i = 0; i < n; ++i) used += counts(i);
  const bool all = used == 0;
  if (all) used = n;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < n; ++i)
    if (all || counts(i)) mean += pixels[i];
  mean /= static_cast<double>(used);
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (std::size_t i = 0; i < n; ++i)
    if (all || counts(i)) cov += (pixels[i] - mean) * (pixels[i] - mean).transpose();
  cov /= static_cast<double>(used);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  out.centre = mean;
  out.axis_variances = Eigen::Vector2d(eig.eigenvalues()(1), eig.eigenvalues()(0));
  out.axes.col(0) = eig.eigenvectors().col(1);
  out.axes.col(1) = eig.eigenvectors().col(0);
  // Fix the sign of each axis so the result does not depend on the solver: x >= 0, else y > 0.
  for (int k = 0; k < 2; ++k) {
    const auto a = out.axes.col(k);
    if (a.x() < 0.0 || (a.x() == 0.0 && a.y() < 0.0)) out.axes.col(k) = -out.axes.col(k);
  }

  // Screen angles and distances about the centre; the start pixel.
  std::vector<double> theta(n);
  std::vector<double> radius(n);
  for (std::size_t i = 0; i < n; ++i) {
    theta[i] = screen_angle(pixels[i], mean);
    radius[i] = (pixels[i] - mean).norm();
  }
  const std::size_t start = start_index(pixels, mean, theta, radius);

  std::vector<std::size_t> order(n);
  if (is_closed_chain(pixels, max_chain_step_px)) {
    // Keep the chain's traversal, counter-clockwise on screen, rotated to the start pixel.
    out.method = ContourOrderMethod::kChain;
    const bool reverse = twice_signed_area(pixels) > 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t step = reverse ? (n - k) % n : k;
      order[k] = (start + step) % n;
    }
  } else {
    // Sort by screen angle measured from the start pixel's angle, in [0, 2 pi).
    out.method = ContourOrderMethod::kAngleSort;
    constexpr double kTwoPi = 2.0 * std::numbers::pi;
    std::vector<double> key(n);
    for (std::size_t i = 0; i < n; ++i) {
      double k = theta[i] - theta[start];
      if (k < 0.0) k += kTwoPi;
      if (k >= kTwoPi) k -= kTwoPi;
      key[i] = k;
    }
    for (std::size_t i = 0; i < n; ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      if (key[a] != key[b]) return key[a] < key[b];
      if ((a == start) != (b == start)) return a == start;
      if (radius[a] != radius[b]) return radius[a] > radius[b];
      return a < b;
    });
  }
  out.points.reserve(n);
  for (const std::size_t i : order) out.points.push_back(pixels[i]);
  out.source = std::move(order);
  if (occluded) {
    out.occluded.resize(n);
    for (std::size_t k = 0; k < n; ++k) out.occluded[k] = (*occluded)[out.source[k]];
  }
  return out;
}

}  // namespace

ContourSequence order_contour(const Contour& pixels, double max_chain_step_px) {
  return order_impl(pixels, nullptr, max_chain_step_px);
}

ContourSequence order_contour(const Contour& pixels, const std::vector<std::uint8_t>& occluded, double max_chain_step_px) {
  return order_impl(pixels, &occluded, max_chain_step_px);
}


FlaggedContour densify_closed_contour(const FlaggedContour& contour, double spacing_px, double max_step_px) {
  if (!(spacing_px > 0.0) || !(max_step_px > 0.0))
    throw std::invalid_argument("densify_closed_contour: spacing and largest step must be positive, got " +
                                std::to_string(spacing_px) + " and " + std::to_string(max_step_px));
  const std::size_t n = contour.points.size();
  const std::vector<std::uint8_t>& in = contour.left_out;
  if (!in.empty() && in.size() != n)
    throw std::invalid_argument("densify_closed_contour: " + std::to_string(in.size()) + " flags for " +
                                std::to_string(n) + " points");
  const auto left_out = [&](std::size_t i) { return !in.empty() && in[i] != 0; };
  FlaggedContour out;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t next = (i + 1) % n;
    const Eigen::Vector2d& a = contour.points[i];
    const Eigen::Vector2d& b = contour.points[next];
    const double length = (b - a).norm();
    const int steps = n > 1 ? std::max(1, static_cast<int>(std::ceil(length / spacing_px - 1e-9))) : 1;
    const bool unseen = left_out(i) || left_out(next) || length > max_step_px;
    for (int k = 0; k < steps; ++k) {
      out.points.push_back(a + (static_cast<double>(k) / steps) * (b - a));
      out.left_out.push_back(k == 0 ? left_out(i) : unseen);
    }
  }
  return out;
}

int default_band(int m, int n) {
  // Hui et al., sec. III-D: v = max(max(M, N) / 5, |M - N|)
  return std::max(std::max(m, n) / kBandDivisor, std::abs(m - n));
}

DtwResult dtw(const std::vector<double>& a, const std::vector<double>& b, int band, DtwCost cost) {
  if (a.empty() || b.empty()) throw std::invalid_argument("dtw: both sequences need at least one value");
  const int m = size_as_int(a.size());
  const int n = size_as_int(b.size());
  if (cost == DtwCost::kAbsolute) {
    return banded_dtw(m, n, band, [&](int i, int j) { return std::abs(a[i] - b[j]); }, false);
  }
  return banded_dtw(
      m, n, band,
      [&](int i, int j) {
        const double d = a[i] - b[j];
        return d * d;
      },
      true);
}

DtwResult dtw_contours(const ContourSequence& c1, const ContourSequence& c2, std::optional<int> band,
                       bool about_centres) {
  if (c1.points.empty() || c2.points.empty()) {
    throw std::invalid_argument("dtw_contours: both contour sequences need at least one point");
  }
  const int m = size_as_int(c1.points.size());
  const int n = size_as_int(c2.points.size());
  const int v = band.value_or(default_band(m, n));
  // Hui et al., sec. III-D: local cost = Euclidean distance between p_m and q_n (px).
  const Eigen::Vector2d offset = about_centres ? Eigen::Vector2d(c2.centre - c1.centre) : Eigen::Vector2d::Zero();
  return banded_dtw(
      m, n, v, [&](int i, int j) { return (c1.points[i] + offset - c2.points[j]).norm(); }, false);
}

std::vector<double> centre_distance_differences(const ContourSequence& c1, const ContourSequence& c2,
                                                const WarpPath& path) {
  const int m = size_as_int(c1.points.size());
  const int n = size_as_int(c2.points.size());
  std::vector<double> dist;
  dist.reserve(path.size());
  for (const auto& [i, j] : path) {
    if (i < 0 || i >= m || j < 0 || j >= n) {
      throw std::out_of_range("centre_distance_differences: path entry (" + std::to_string(i) + ", " +
                              std::to_string(j) + ") outside " + std::to_string(m) + " x " +
                              std::to_string(n));
    }
    // Hui et al., sec. III-D: DIST_l = |Dp_l - Dq_l|, Dp_l = ||p_m - cntr1||, Dq_l = ||q_n - cntr2||
    const double dp = (c1.points[i] - c1.centre).norm();
    const double dq = (c2.points[j] - c2.centre).norm();
    dist.push_back(std::abs(dp - dq));
  }
  return dist;
}

double warping_score(const std::vector<double>& dist) {
  if (dist.empty()) return 1.0;
  double sum = 0.0;
  for (const double d : dist) sum += d;
  // Hui et al., eq. 7: score = exp(-(1/L) sum_l DIST_l)
  return std::exp(-sum / static_cast<double>(dist.size()));
}

int longest_displaced_run(const std::vector<double>& dist, double threshold_px, bool wrap_around) {
  const int len = size_as_int(dist.size());
  int longest = 0;
  int current = 0;
  for (const double d : dist) {
    current = d > threshold_px ? current + 1 : 0;
    longest = std::max(longest, current);
  }
  if (wrap_around && longest < len && len > 0 && dist.front() > threshold_px && dist.back() > threshold_px) {
    // Join the run at the end with the run at the start (the contour is closed).
    int head = 0;
    while (head < len && dist[head] > threshold_px) ++head;
    int tail = 0;
    while (tail < len && dist[len - 1 - tail] > threshold_px) ++tail;
    longest = std::max(longest, std::min(len, head + tail));
  }
  return longest;
}

bool is_deformed(const std::vector<double>& dist, double threshold_px, int max_undeformed_run, bool wrap_around) {
  // Hui et al., sec. III-D: deformed when more than 3 continuous pixels are displaced by more than 4 px.
  return longest_displaced_run(dist, threshold_px, wrap_around) > max_undeformed_run;
}

ContourComparison compare_contours(const ContourSequence& c1, const ContourSequence& c2,
                                   const MaterialClassifierParams& params) {
  if (c1.points.empty() || c2.points.empty()) {
    throw std::invalid_argument("compare_contours: both contour sequences need at least one point");
  }
  if (params.band_divisor <= 0) {
    throw std::invalid_argument("compare_contours: band_divisor must be positive, got " +
                                std::to_string(params.band_divisor));
  }
  const int m = size_as_int(c1.points.size());
  const int n = size_as_int(c2.points.size());
  // Hui et al., sec. III-D: v = max(M, N) / 5, then v = max(v, |M - N|)
  const int v = std::max(params.band.value_or(std::max(m, n) / params.band_divisor), std::abs(m - n));

  // Occluded points, widened by occlusion_dilation samples on either side along the closed contour:
  // the pixels right beside a finger's edge are its shadow and its blurred silhouette as much as object.
  const auto widen = [&](const ContourSequence& c) {
    std::vector<std::uint8_t> w(c.points.size(), 0);
    if (c.occluded.empty()) return w;
    const int n = static_cast<int>(c.points.size());
    for (int i = 0; i < n; ++i)
      if (c.occluded[i])
        for (int k = -params.occlusion_dilation; k <= params.occlusion_dilation; ++k) w[((i + k) % n + n) % n] = 1;
    return w;
  };
  const std::vector<std::uint8_t> hidden1 = widen(c1), hidden2 = widen(c2);
  const auto hidden = [&](const ContourSequence& c, int i) {
    const std::vector<std::uint8_t>& h = &c == &c1 ? hidden1 : hidden2;
    return !h.empty() && h[i] != 0;
  };
  DtwResult d = dtw_contours(c1, c2, v, params.align_about_centres);
  Eigen::Vector2d shift = c2.centre - c1.centre;
  if (params.shift_from_path) {
    // The object's shift between the frames, found like ICP: align, take the median displacement of
    // the paired (unoccluded) points, align the second contour moved back by it, again, until it settles.
    const auto median = [](std::vector<double>& x) {
      std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(x.size() / 2), x.end());
      return x[x.size() / 2];
    };
    Eigen::Vector2d t = Eigen::Vector2d::Zero();
    ContourSequence moved = c2;
    for (int iteration = 0; iteration < 8; ++iteration) {
      std::vector<double> dx, dy;
      for (const auto& [i, j] : d.path)
        if (!params.skip_occluded || (!hidden(c1, i) && !hidden(c2, j))) {
          dx.push_back(c2.points[j].x() - c1.points[i].x());
          dy.push_back(c2.points[j].y() - c1.points[i].y());
        }
      if (dx.empty()) break;
      const Eigen::Vector2d next(median(dx), median(dy));
      const bool settled = (next - t).norm() < 0.05;
      t = next;
      if (settled) break;
      for (std::size_t k = 0; k < moved.points.size(); ++k) moved.points[k] = c2.points[k] - t;
      moved.centre = c2.centre - t;
      d = dtw_contours(c1, moved, v, params.align_about_centres);
    }
    shift = t;
  }
  ContourComparison out;
  out.band = v;
  out.dtw_distance = d.distance;
  out.path = d.path;
  out.shift = shift;
  if (params.shift_from_path) {
    ContourSequence shifted = c2;
    shifted.centre = c1.centre + shift;
    out.dist = centre_distance_differences(c1, shifted, out.path);
  } else {
    out.dist = centre_distance_differences(c1, c2, out.path);
  }
  if (params.skip_occluded && (!c1.occluded.empty() || !c2.occluded.empty())) {
    // Skipped entries leave the score; for the runs they are breaks (an occluder interrupts the
    // outline, so displaced stretches on its two sides are not one continuous run).
    std::vector<double> kept, for_runs;
    kept.reserve(out.dist.size());
    for_runs.reserve(out.dist.size());
    for (std::size_t l = 0; l < out.path.size(); ++l) {
      const bool skip = hidden(c1, out.path[l].first) || hidden(c2, out.path[l].second);
      if (!skip) kept.push_back(out.dist[l]);
      for_runs.push_back(skip ? 0.0 : out.dist[l]);
    }
    out.skipped = static_cast<int>(out.dist.size() - kept.size());
    out.dist = std::move(kept);
    out.longest_run = longest_displaced_run(for_runs, params.displacement_threshold_px, params.runs_wrap_around);
  } else {
    out.longest_run = longest_displaced_run(out.dist, params.displacement_threshold_px, params.runs_wrap_around);
  }
  out.deformed = out.longest_run > params.max_undeformed_run;
  out.score = warping_score(out.dist);
  return out;
}

bool contours_match(const ContourComparison& comparison, const MaterialClassifierParams& params) {
  return !comparison.deformed || comparison.score >= params.score_threshold;
}

bool contours_match(const ContourSequence& c1, const ContourSequence& c2, const MaterialClassifierParams& params) {
  return contours_match(compare_contours(c1, c2, params), params);
}

std::string_view to_string(Material material) {
  switch (material) {
    case Material::kRigid: return "rigid";
    case Material::kElastic: return "elastic";
    case Material::kPlastic: return "plastic";
    case Material::kElastoPlastic: return "elasto-plastic";
  }
  return "unknown";
}

MaterialDecision classify_material(const ContourSequence& bw0, const ContourSequence& bw1,
                                   const ContourSequence& bw2, const MaterialClassifierParams& params) {
  MaterialDecision out;
  out.initial_vs_deformed = compare_contours(bw0, bw1, params);
  out.initial_vs_released = compare_contours(bw0, bw2, params);
  out.deformed_vs_released = compare_contours(bw1, bw2, params);
  // The FACTS.md reading of Hui et al., sec. III-D / Table I (Fig. 6 is missing).
  if (contours_match(out.initial_vs_deformed, params)) {
    out.material = Material::kRigid;
  } else if (contours_match(out.initial_vs_released, params)) {
    out.material = Material::kElastic;
  } else if (contours_match(out.deformed_vs_released, params)) {
    out.material = Material::kPlastic;
  } else {
    out.material = Material::kElastoPlastic;
  }
  return out;
}

Material vote_material(const std::vector<Material>& trials) {
  if (trials.empty()) throw std::invalid_argument("vote_material: no trials to vote over");
  constexpr std::size_t kClasses = 4;
  std::array<int, kClasses> votes{};
  std::array<std::size_t, kClasses> first_seen;
  first_seen.fill(trials.size());
  for (std::size_t t = 0; t < trials.size(); ++t) {
    const auto c = static_cast<std::size_t>(trials[t]);
    ++votes[c];
    first_seen[c] = std::min(first_seen[c], t);
  }
  // Most votes wins; a tie goes to the class seen first.
  std::size_t best = static_cast<std::size_t>(trials.front());
  for (std::size_t c = 0; c < kClasses; ++c) {
    if (votes[c] > votes[best] || (votes[c] == votes[best] && votes[c] > 0 && first_seen[c] < first_seen[best])) {
      best = c;
    }
  }
  return static_cast<Material>(best);
}

Material classify_trials(const std::vector<SqueezeTrial>& trials, const MaterialClassifierParams& params) {
  if (trials.empty()) throw std::invalid_argument("classify_trials: no trials to vote over");
  std::vector<Material> votes;
  votes.reserve(trials.size());
  for (const auto& t : trials) votes.push_back(classify_material(t.initial, t.most_deformed, t.released, params).material);
  return vote_material(votes);
}

}  // namespace twinrig::perception
