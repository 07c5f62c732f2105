// User-guided object selection: fixation point, RANSAC plane removal, k-nearest cluster, window
// (Hui et al., sec. III-A/B). See object_selection.hpp.
#include "twinrig/perception/object_selection.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "pcl_ops.hpp"
#include "twinrig/perception/module_loader.hpp"

namespace twinrig::perception {
namespace {

void require_selection(bool condition, const char* what) {
  if (!condition) throw std::invalid_argument(std::string("select_object: ") + what);
}

void validate(const DepthImage& depth, const CameraIntrinsics& k, const ObjectSelectionParams& p) {
  require_selection(p.k_neighbours >= 1, "ObjectSelectionParams::k_neighbours must be >= 1");
  require_selection(p.window_border_px >= 0, "ObjectSelectionParams::window_border_px must be >= 0");
  require_selection(std::isfinite(p.plane_distance_threshold_m) && p.plane_distance_threshold_m > 0.0,
                    "ObjectSelectionParams::plane_distance_threshold_m must be > 0");
  require_selection(p.ransac_max_iterations >= 1, "ObjectSelectionParams::ransac_max_iterations must be >= 1");
  require_selection(p.ransac_probability > 0.0 && p.ransac_probability < 1.0,
                    "ObjectSelectionParams::ransac_probability must be in (0, 1)");
  require_selection(p.max_planes >= 0 && p.max_planes <= kMaxRemovedPlanes,
                    "ObjectSelectionParams::max_planes must be in [0, kMaxRemovedPlanes]");
  require_selection(p.min_plane_inliers >= 3, "ObjectSelectionParams::min_plane_inliers must be >= 3");
  require_selection(p.min_plane_fraction >= 0.0 && p.min_plane_fraction <= 1.0,
                    "ObjectSelectionParams::min_plane_fraction must be in [0, 1]");
  require_selection(std::isfinite(p.min_depth_m) && std::isfinite(p.max_depth_m) && p.min_depth_m > 0.0 &&
                    p.max_depth_m > p.min_depth_m,
                    "ObjectSelectionParams depth range must satisfy 0 < min_depth_m < max_depth_m");
  require_selection(p.pixel_stride >= 1, "ObjectSelectionParams::pixel_stride must be >= 1");
  require_selection(p.fixation_search_radius_px >= 0, "ObjectSelectionParams::fixation_search_radius_px must be >= 0");
  require_selection(depth.channels == 1, "depth image must have 1 channel");
  require_selection(depth.width == k.width && depth.height == k.height, "depth image size differs from the intrinsics");
  require_selection(depth.data.size() == static_cast<std::size_t>(depth.width) * depth.height,
                    "depth image buffer size differs from width * height");
}

bool valid_depth(float z, const ObjectSelectionParams& p) {
  return std::isfinite(z) && z >= p.min_depth_m && z <= p.max_depth_m;
}

ObjectSelection fail(ObjectSelection result, SelectionStatus status, std::string message) {
  result.status = status;
  result.message = std::move(message);
  return result;
}

// Plane from RANSAC coefficients (a, b, c, d), normalised and oriented so that d >= 0.
RemovedPlane to_plane(const std::vector<double>& c, int inliers) {
  Eigen::Vector3d n(c[0], c[1], c[2]);
  double d = c[3];
  const double norm = n.norm();
  n /= norm;
  d /= norm;
  if (d < 0.0) {
    n = -n;
    d = -d;
  }
  RemovedPlane plane;
  plane.normal = n;
  plane.offset_m = d;
  plane.inlier_count = inliers;
  return plane;
}

}  // namespace

std::string_view to_string(SelectionStatus status) {
  switch (status) {
    case SelectionStatus::kOk: return "ok";
    case SelectionStatus::kFixationOutsideImage: return "fixation_outside_image";
    case SelectionStatus::kNoDepthNearFixation: return "no_depth_near_fixation";
    case SelectionStatus::kTooFewPoints: return "too_few_points";
  }
  return "unknown";
}

namespace {

// The stride grid's valid pixels back-projected; each point keeps its pixel (linear index).
struct PixelCloud {
  std::vector<pcl_ops::Point> cloud;
  std::vector<int> pixel_of_point;
};

PixelCloud back_project_grid(const DepthImage& depth_m, const CameraIntrinsics& k, const ObjectSelectionParams& params) {
  const int w = depth_m.width, h = depth_m.height, s = params.pixel_stride;
  PixelCloud pc;
  const std::size_t expected = static_cast<std::size_t>((w + s - 1) / s) * ((h + s - 1) / s);
  pc.cloud.reserve(expected);
  pc.pixel_of_point.reserve(expected);
  for (int v = 0; v < h; v += s) {
    for (int u = 0; u < w; u += s) {
      const float z = depth_m.at(u, v);
      if (!valid_depth(z, params)) continue;
      const Eigen::Vector3d p = k.back_project(u, v, z);
      pc.cloud.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
      pc.pixel_of_point.push_back(v * w + u);
    }
  }
  return pc;
}

// Hui et al., sec. III-B: remove the dominant planes (table, mounting plate, ...) by RANSAC, the
// largest first, each only if it is large enough and is not a face of the object itself. Labels the
// planes' pixels and records the planes and why removal stopped in `result`.
void remove_planes(PixelCloud& pc, const ObjectSelectionParams& params, ObjectSelection& result) {
  auto& cloud = pc.cloud;
  auto& pixel_of_point = pc.pixel_of_point;
  const std::size_t min_inliers = std::max<std::size_t>(
      static_cast<std::size_t>(params.min_plane_inliers),
      static_cast<std::size_t>(std::ceil(params.min_plane_fraction * static_cast<double>(result.cloud_size))));
  result.plane_stop = PlaneRemovalStop::kMaxPlanes;
  for (int i = 0; i < params.max_planes; ++i) {
    if (cloud.size() < min_inliers) {
      result.plane_stop = cloud.size() < 3 ? PlaneRemovalStop::kNoPlaneFound : PlaneRemovalStop::kTooFewInliers;
      break;
    }
    pcl_ops::PlaneSearch search;
    search.seed = params.ransac_seed + static_cast<std::uint32_t>(i);
    search.distance_threshold_m = params.plane_distance_threshold_m;
    search.max_iterations = params.ransac_max_iterations;
    search.probability = params.ransac_probability;
    search.refine = params.refine_planes;
    pcl_ops::PlaneFound found;
    if (const std::string error = pcl_ops::api().fit_plane(cloud, search, found); !error.empty()) throw std::runtime_error(error);
    const std::vector<int>& inliers = found.inliers;
    if (inliers.empty() || found.coefficients.size() != 4) {
      result.plane_stop = PlaneRemovalStop::kNoPlaneFound;
      break;
    }
    if (inliers.size() < min_inliers) {
      result.plane_stop = PlaneRemovalStop::kTooFewInliers;
      break;
    }
    const RemovedPlane plane = to_plane(found.coefficients, static_cast<int>(inliers.size()));
    if (params.keep_plane_through_fixation &&
        std::abs(plane.signed_distance(result.fixation_point)) <= params.plane_distance_threshold_m) {
      result.plane_stop = PlaneRemovalStop::kPlaneThroughFixation;
      break;
    }
    result.planes.push_back(plane);
    const auto label = static_cast<std::uint8_t>(kLabelFirstPlane + i);
    for (const int idx : inliers)
      result.labels.data[static_cast<std::size_t>(pixel_of_point[static_cast<std::size_t>(idx)])] = label;

    // The cloud without the plane's inliers (in their order), and the pixels of the points kept.
    std::vector<bool> in_plane(cloud.size(), false);
    for (const int idx : inliers) in_plane[static_cast<std::size_t>(idx)] = true;
    std::vector<pcl_ops::Point> next;
    std::vector<int> next_pixels;
    next.reserve(cloud.size() - inliers.size());
    next_pixels.reserve(cloud.size() - inliers.size());
    for (std::size_t j = 0; j < cloud.size(); ++j) {
      if (in_plane[j]) continue;
      next.push_back(cloud[j]);
      next_pixels.push_back(pixel_of_point[j]);
    }
    cloud = std::move(next);
    pixel_of_point = std::move(next_pixels);
  }

}

}  // namespace

ObjectSelection select_object(const DepthImage& depth_m, const CameraIntrinsics& k, Eigen::Vector2d fixation_px,
                              const ObjectSelectionParams& params) {
  validate(depth_m, k, params);
  const int w = depth_m.width;
  const int h = depth_m.height;
  ObjectSelection result;

  // Hui et al., sec. III-A: the 2-D fixation point, rounded to the nearest pixel.
  if (!std::isfinite(fixation_px.x()) || !std::isfinite(fixation_px.y()) ||
      std::abs(fixation_px.x()) > 1e9 || std::abs(fixation_px.y()) > 1e9) {
    return fail(std::move(result), SelectionStatus::kFixationOutsideImage, "fixation point is not a finite pixel");
  }
  const int fu = static_cast<int>(std::floor(fixation_px.x() + 0.5));
  const int fv = static_cast<int>(std::floor(fixation_px.y() + 0.5));
  if (fu < 0 || fu >= w || fv < 0 || fv >= h) {
    std::ostringstream msg;
    msg << "fixation pixel (" << fixation_px.x() << ", " << fixation_px.y() << ") is outside the " << w << "x" << h
        << " image";
    return fail(std::move(result), SelectionStatus::kFixationOutsideImage, msg.str());
  }

  // Nearest pixel with valid depth within the search radius (the fixation pixel itself if valid).
  {
    const int r = params.fixation_search_radius_px;
    int best_d2 = std::numeric_limits<int>::max();
    for (int v = std::max(0, fv - r); v <= std::min(h - 1, fv + r); ++v) {
      for (int u = std::max(0, fu - r); u <= std::min(w - 1, fu + r); ++u) {
        const int d2 = (u - fu) * (u - fu) + (v - fv) * (v - fv);
        if (d2 > r * r || d2 >= best_d2 || !valid_depth(depth_m.at(u, v), params)) continue;
        best_d2 = d2;
        result.fixation_pixel = {u, v};
      }
    }
    if (best_d2 == std::numeric_limits<int>::max()) {
      std::ostringstream msg;
      msg << "no valid depth within " << r << " px of fixation pixel (" << fu << ", " << fv << ")";
      return fail(std::move(result), SelectionStatus::kNoDepthNearFixation, msg.str());
    }
  }
  // Hui et al., sec. III-A: 2-D to 3-D mapping with the depth camera's intrinsics (eq. 15).
  const int pu = result.fixation_pixel.x();
  const int pv = result.fixation_pixel.y();
  result.fixation_point = k.back_project(pu, pv, depth_m.at(pu, pv));

  // Back-project every valid pixel on the stride grid.
  PixelCloud pc = back_project_grid(depth_m, k, params);
  const auto& cloud = pc.cloud;
  const auto& pixel_of_point = pc.pixel_of_point;
  result.cloud_size = static_cast<int>(cloud.size());
  result.labels = Image<std::uint8_t>(w, h, 1, kLabelNoPoint);
  for (const int pix : pixel_of_point) result.labels.data[static_cast<std::size_t>(pix)] = kLabelKept;
  remove_planes(pc, params, result);

  // Hui et al., sec. III-B: the k nearest points to the 3-D fixation point, via a k-d tree.
  const int kn = params.k_neighbours;
  if (static_cast<int>(cloud.size()) < kn) {
    std::ostringstream msg;
    msg << cloud.size() << " points left after removing " << result.planes.size() << " plane(s), k = " << kn;
    return fail(std::move(result), SelectionStatus::kTooFewPoints, msg.str());
  }
  const pcl_ops::Point query{static_cast<float>(result.fixation_point.x()), static_cast<float>(result.fixation_point.y()),
                             static_cast<float>(result.fixation_point.z())};
  std::vector<int> nearest;
  if (const std::string error = pcl_ops::api().k_nearest(cloud, query, kn, nearest); !error.empty()) throw std::runtime_error(error);
  if (static_cast<int>(nearest.size()) != kn) {
    return fail(std::move(result), SelectionStatus::kTooFewPoints, "k-d tree returned fewer than k neighbours");
  }

  // Back to 2-D: the cluster pixels and their bounding box, enlarged by the border and clipped.
  result.cluster_points.reserve(static_cast<std::size_t>(kn));
  result.cluster_pixels.reserve(static_cast<std::size_t>(kn));
  PixelBox box{w, h, -1, -1};
  for (const int idx : nearest) {
    const pcl_ops::Point& q = cloud[static_cast<std::size_t>(idx)];
    const int pix = pixel_of_point[static_cast<std::size_t>(idx)];
    const int u = pix % w;
    const int v = pix / w;
    result.cluster_points.emplace_back(q.x, q.y, q.z);
    result.cluster_pixels.emplace_back(u, v);
    result.labels.data[static_cast<std::size_t>(pix)] = kLabelCluster;
    box.left = std::min(box.left, u);
    box.right = std::max(box.right, u);
    box.top = std::min(box.top, v);
    box.bottom = std::max(box.bottom, v);
  }
  result.bounding_box = box;
  const int b = params.window_border_px;
  result.window = {std::max(0, box.left - b), std::max(0, box.top - b), std::min(w - 1, box.right + b),
                   std::min(h - 1, box.bottom + b)};
  return result;
}

namespace pcl_ops {

const Api& api() {
  static const Api* const loaded = reinterpret_cast<const Api* (*)()>(module_function("twinrig_pcl_ops", "twinrig_pcl_ops_api"))();
  return *loaded;
}

}  // namespace pcl_ops

}  // namespace twinrig::perception
