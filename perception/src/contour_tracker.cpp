#include "twinrig/perception/contour_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace twinrig::perception {

ContourTracker::ContourTracker(const ContourTrackerParams& params) : params_(params) {
  params_.level_set.wrap_rows = true;
  if (params_.rings < 2 || params_.angles < 8)
    throw std::invalid_argument("ContourTracker: log-polar size must be at least 2 rings x 8 angles, got " +
                                std::to_string(params_.rings) + " x " + std::to_string(params_.angles));
  level_set_ = FastLevelSet(params_.level_set);  // validates the level-set parameters
}

const ContourTrackStart& ContourTracker::start(const ColourImage& rgb, const DepthImage& depth_m,
                                               const CameraIntrinsics& k, const Eigen::Vector2d& fixation_px) {
  if (rgb.channels != 3 || rgb.width != depth_m.width || rgb.height != depth_m.height)
    throw std::invalid_argument("ContourTracker::start: colour must be 3-channel and the size of the depth image");
  started_ = false;
  map_.reset();
  start_ = ContourTrackStart{};
  start_.selection = select_object(depth_m, k, fixation_px, params_.selection);
  if (!start_.selection.ok()) return start_;
  const PixelBox& w = start_.selection.window;
  start_.window = PixelRect{w.left, w.top, w.width(), w.height()};
  width_ = rgb.width;
  height_ = rgb.height;

  // The log-polar map centred on the user's fixation point, reaching the farthest window side.
  const Eigen::Vector2d centre = fixation_px - Eigen::Vector2d(w.left, w.top);
  const double reach = std::max({centre.x(), w.width() - 1 - centre.x(), centre.y(), w.height() - 1 - centre.y(), 1.0});
  map_.emplace(centre, params_.rings, params_.angles, reach);

  ChromaSelection chroma = select_chroma_channel(rgb, start_.window);
  start_.channel = chroma.chosen;
  start_.std_u = chroma.std_u;
  start_.std_v = chroma.std_v;

  // Initial region: the object cluster's bounding box (all of it is the object near the fixation point).
  Image<std::uint8_t> mask(w.width(), w.height(), 1, 0);
  const PixelBox& b = start_.selection.bounding_box;
  for (int v = b.top; v <= b.bottom; ++v)
    for (int u = b.left; u <= b.right; ++u) mask.at(u - w.left, v - w.top) = 255;
  Image<std::uint8_t> lp_mask = resample_mask_to_log_polar(mask, *map_);
  if (std::none_of(lp_mask.data.begin(), lp_mask.data.end(), [](std::uint8_t x) { return x != 0; }))
    lp_mask.at(0, 0) = 255;  // a cluster box thinner than one log-polar pixel: start at the centre
  chroma_ = std::move(chroma.channel);
  start_.level_set = level_set_.segment(resample_to_log_polar(chroma_, *map_), lp_mask);
  started_ = true;
  return start_;
}


LevelSetRunStats ContourTracker::track(const ColourImage& rgb) {
  if (!started_) throw std::logic_error("ContourTracker::track before a successful start");
  if (rgb.width != width_ || rgb.height != height_)
    throw std::invalid_argument("ContourTracker::track: frame size " + std::to_string(rgb.width) + " x " +
                                std::to_string(rgb.height) + " differs from the first frame's");
  chroma_ = chroma_channel(rgb, start_.window, start_.channel);
  return level_set_.track(resample_to_log_polar(chroma_, *map_));
}

std::vector<ContourTracker::Crossing> ContourTracker::crossings() const {
  std::vector<Crossing> out;
  if (!started_) return out;
  const Image<std::int8_t>& phi = level_set_.phi();
  const Eigen::Vector2d origin(start_.window.x, start_.window.y);
  std::vector<Eigen::Vector2d> mids = level_set_.zero_crossings();
  if (params_.outer_contour_only) {
    // The object's outer contour: per theta row, the crossing beyond the region's outermost pixel.
    std::vector<int> outer(static_cast<std::size_t>(phi.height), -1);
    for (int t = 0; t < phi.height; ++t)
      for (int r = phi.width - 1; r >= 0; --r)
        if (phi.at(r, t) < 0) {
          outer[t] = r;
          break;
        }
    std::vector<Eigen::Vector2d> kept;
    for (const Eigen::Vector2d& c : mids) {
      const int t = static_cast<int>(c.y());
      if (c.x() != std::floor(c.x()) && c.y() == std::floor(c.y()) && static_cast<int>(std::floor(c.x())) == outer[t])
        kept.push_back(c);
    }
    std::sort(kept.begin(), kept.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.y() < b.y(); });
    mids = std::move(kept);
  }
  out.reserve(mids.size());
  for (const Eigen::Vector2d& c : mids) {
    // Halfway between an inside and an outside log-polar pixel, along rho or along theta.
    Eigen::Vector2i a, b;
    if (c.x() != std::floor(c.x())) {
      a = {static_cast<int>(std::floor(c.x())), static_cast<int>(c.y())};
      b = {a.x() + 1, a.y()};
    } else {
      a = {static_cast<int>(c.x()), static_cast<int>(std::floor(c.y()))};
      b = {a.x(), (a.y() + 1) % phi.height};
    }
    if (phi.at(a.x(), a.y()) > 0) std::swap(a, b);
    out.push_back({map_->from_log_polar(c) + origin, map_->from_log_polar(a.x(), a.y()) + origin,
                   map_->from_log_polar(b.x(), b.y()) + origin});
  }
  return out;
}

Contour ContourTracker::contour() const {
  const std::vector<Crossing> cs = crossings();
  Contour out;
  out.reserve(cs.size());
  if (!params_.subpixel_contour) {
    for (const Crossing& c : cs) out.push_back(c.mid);
    return out;
  }
  // Sub-pixel edge: along the segment from the inside to the outside sample, where the chroma crosses
  // halfway between the region means (the log-polar rings are ~3 px apart at the object's ends).
  const double threshold = 0.5 * (level_set_.inside_mean() + level_set_.outside_mean());
  const bool inside_above = level_set_.inside_mean() > level_set_.outside_mean();
  const Eigen::Vector2d origin(start_.window.x, start_.window.y);
  const int w = chroma_.width, h = chroma_.height;
  const auto sample = [&](const Eigen::Vector2d& p_img) {
    const Eigen::Vector2d p = p_img - origin;
    const double x = std::clamp(p.x(), 0.0, w - 1.0), y = std::clamp(p.y(), 0.0, h - 1.0);
    const int u = std::min(static_cast<int>(x), w - 2 < 0 ? 0 : w - 2), v = std::min(static_cast<int>(y), h - 2 < 0 ? 0 : h - 2);
    const double fx = x - u, fy = y - v;
    const int u1 = std::min(u + 1, w - 1), v1 = std::min(v + 1, h - 1);
    return (1 - fy) * ((1 - fx) * chroma_.at(u, v) + fx * chroma_.at(u1, v)) + fy * ((1 - fx) * chroma_.at(u, v1) + fx * chroma_.at(u1, v1));
  };
  constexpr int kSteps = 12;
  for (const Crossing& c : cs) {
    Eigen::Vector2d edge = c.mid;
    double prev = sample(c.inside);
    for (int k = 1; k <= kSteps; ++k) {
      const Eigen::Vector2d q = c.inside + (c.outside - c.inside) * (static_cast<double>(k) / kSteps);
      const double cur = sample(q);
      const bool was_in = inside_above ? prev > threshold : prev < threshold;
      const bool now_in = inside_above ? cur > threshold : cur < threshold;
      if (was_in && !now_in) {
        const double t = (threshold - prev) / (cur - prev);
        edge = c.inside + (c.outside - c.inside) * ((k - 1 + t) / kSteps);
        break;
      }
      prev = cur;
    }
    out.push_back(edge);
  }
  return out;
}

}  // namespace twinrig::perception

namespace twinrig::perception {

std::vector<std::uint8_t> ContourTracker::blocked_rays(double radius_px) const {
  if (!started_) return {};
  const Eigen::Vector2d centre = map_->centre() + Eigen::Vector2d(start_.window.x, start_.window.y);
  const std::vector<Crossing> cs = crossings();
  std::vector<std::uint8_t> out(cs.size(), 0);
  for (std::size_t i = 0; i < cs.size(); ++i) out[i] = (cs[i].mid - centre).norm() < radius_px;
  return out;
}

FlaggedContour ContourTracker::outline(const DepthImage& depth_m, const OutlineParams& p) const {
  if (!(p.spacing_px >= 0) || !(p.blocked_ray_radius_px >= 0) || !(p.occlusion_margin_m >= 0) || !(p.max_step_px > 0))
    throw std::invalid_argument("ContourTracker::outline: spacing, blocked-ray radius and occlusion margin must be >= 0, "
                                "the largest step > 0");
  FlaggedContour c{contour(), {}};
  if (c.points.empty()) return c;
  std::vector<std::uint8_t> left_out = p.occlusion_margin_m > 0 ? occluding_edges(depth_m, p.occlusion_margin_m, p.occlusion_inward_search_px)
                                                                : std::vector<std::uint8_t>(c.points.size(), 0);
  if (p.blocked_ray_radius_px > 0) {
    const std::vector<std::uint8_t> blocked = blocked_rays(p.blocked_ray_radius_px);
    for (std::size_t i = 0; i < blocked.size(); ++i) left_out[i] = left_out[i] || blocked[i];
  }
  c.left_out = std::move(left_out);
  return p.spacing_px > 0 ? densify_closed_contour(c, p.spacing_px, p.max_step_px) : c;
}

std::vector<std::uint8_t> ContourTracker::occluding_edges(const DepthImage& depth_m, double margin_m,
                                                          int inward_search_px) const {
  if (!started_) return {};
  if (depth_m.width != width_ || depth_m.height != height_)
    throw std::invalid_argument("ContourTracker::occluding_edges: depth size differs from the frames'");
  if (inward_search_px < 0)
    throw std::invalid_argument("ContourTracker::occluding_edges: inward search must be >= 0 px, got " +
                                std::to_string(inward_search_px));
  // Nearest valid depth within 12 px from `from` along `dir`: structured light leaves holes at edges
  // (projector shadows, grazing incidence on a rounded occluder), and the silhouette of a rounded
  // occluder rises away from its edge. 0: none.
  const auto nearest_along = [&](const Eigen::Vector2d& from, const Eigen::Vector2d& dir) {
    float best = 0.0f;
    for (int k = 0; k <= 12; ++k) {
      const Eigen::Vector2d q = from + k * dir;
      const int u = static_cast<int>(std::lround(q.x())), v = static_cast<int>(std::lround(q.y()));
      if (u < 0 || v < 0 || u >= width_ || v >= height_) break;
      const float z = depth_m.at(u, v);
      if (z > 0 && std::isfinite(z) && (best == 0.0f || z < best)) best = z;
    }
    return best;
  };
  // First valid depth from `from` along `dir`, up to `inward_search_px`. 0: none. Beside an occluder
  // the object lies in the occluder's projector shadow, without readings: the Kinect's projector is
  // 7.5 cm to the side of its camera, and a finger 2-7 cm above the object casts a shadow 5-15 px wide
  // on it (fx b (1 / z_finger - 1 / z_object)), wider still along an oblique ray.
  const auto first_along = [&](const Eigen::Vector2d& from, const Eigen::Vector2d& dir) {
    for (int k = 0; k <= inward_search_px; ++k) {
      const Eigen::Vector2d q = from + k * dir;
      const int u = static_cast<int>(std::lround(q.x())), v = static_cast<int>(std::lround(q.y()));
      if (u < 0 || v < 0 || u >= width_ || v >= height_) return 0.0f;
      const float z = depth_m.at(u, v);
      if (z > 0 && std::isfinite(z)) return z;
    }
    return 0.0f;
  };
  const std::vector<Crossing> cs = crossings();
  std::vector<std::uint8_t> out(cs.size(), 0);
  for (std::size_t i = 0; i < cs.size(); ++i) {
    const Eigen::Vector2d step = cs[i].outside - cs[i].inside;
    if (step.norm() < 1e-9) continue;
    const Eigen::Vector2d dir = step.normalized();
    const float z_out = nearest_along(cs[i].outside, dir), z_in = first_along(cs[i].inside, -dir);
    // No reading anywhere beyond the edge while the object has one: an occluder nearer than the
    // sensor's minimum range (the Barrett fingers are 2-7 cm above the object, a Kinect in near mode
    // 0.46 m above it measures from 0.4 m). A background edge always has readings within 12 px: the
    // projector shadow beside an object is narrower.
    out[i] = z_in > 0 && (z_out == 0.0f || z_out < z_in - margin_m);
  }
  return out;
}

}  // namespace twinrig::perception
