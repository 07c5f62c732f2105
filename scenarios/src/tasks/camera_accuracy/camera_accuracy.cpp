#include "tasks/camera_accuracy/camera_accuracy.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <limits>

#include "twinrig/sim/structured_light.hpp"

namespace twinrig::scenarios {

CameraAccuracyScorer::CameraAccuracyScorer(const Scenario& sc, const sim::MujocoWorld& world)
    : scenario_(sc), world_(world), table_geom_(world.id(mjOBJ_GEOM, sc.camera_accuracy.table_geom)),
      settings_(sc.camera_accuracy.noise_settings.size()) {
  const mjModel* m = world.model();
  if (m->geom_type[table_geom_] != mjGEOM_BOX)
    throw ScenarioError(sc.file.string() + ": task.table_geom: geom '" + sc.camera_accuracy.table_geom +
                        "' must be a box (its top face is the reference plane)");
  for (const auto& name : sc.camera_accuracy.markers) marker_geoms_.push_back(world.id(mjOBJ_GEOM, name));
}

void CameraAccuracyScorer::on_frame(const perception::RgbdFrame& frame, const sim::SimulatedRgbdCamera& camera) {
  const sim::IdealFrame& truth = camera.last_truth();
  const sim::RgbdRenderer& renderer = camera.renderer();
  const sim::MujocoWorld& world = world_;
  const perception::CameraIntrinsics& k = frame.intrinsics;
  const mjModel* m = world.model();
  const mjData* d = world.data();
  double rc[9], pc[3];
  renderer.camera_pose(rc, pc);
  const Eigen::Matrix3d r_wc = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rc);
  const Eigen::Vector3d p_wc(pc[0], pc[1], pc[2]);
  const auto to_camera = [&](const Eigen::Vector3d& p_world) -> Eigen::Vector3d { return r_wc.transpose() * (p_world - p_wc); };

  // The table's top face as a plane n . X = offset in the camera frame.
  const Eigen::Matrix3d r_table = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->geom_xmat + 9 * table_geom_);
  const Eigen::Vector3d c_table(d->geom_xpos + 3 * table_geom_);
  const Eigen::Vector3d top = c_table + r_table.col(2) * m->geom_size[3 * table_geom_ + 2];
  const Eigen::Vector3d n = r_wc.transpose() * r_table.col(2);
  const double offset = n.dot(to_camera(top));

  // Scored table pixels: the table's own, at least edge_margin pixels from any other geom.
  const int w = k.width, h = k.height, margin = scenario_.camera_accuracy.edge_margin_px;
  std::vector<std::uint8_t> other(static_cast<std::size_t>(w) * h);
  for (std::size_t i = 0; i < other.size(); ++i) other[i] = truth.geom_id.data[i] != table_geom_;
  // Separable max filter (erosion of the table mask) of radius `margin`.
  std::vector<std::uint8_t> near_other = other, tmp(other.size());
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      std::uint8_t any = 0;
      for (int du = -margin; du <= margin && !any; ++du) any = other[v * w + std::clamp(u + du, 0, w - 1)];
      tmp[v * w + u] = any;
    }
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      std::uint8_t any = 0;
      for (int dv = -margin; dv <= margin && !any; ++dv) any = tmp[std::clamp(v + dv, 0, h - 1) * w + u];
      near_other[v * w + u] = any;
    }

  const auto& settings = scenario_.camera_accuracy.noise_settings;
  for (std::size_t s = 0; s < settings.size(); ++s) {
    perception::DepthImage measured;
    if (settings[s].name == "device") {
      measured = perception::metric_depth(frame);
    } else if (!settings[s].enabled) {
      measured = truth.depth;
    } else {
      sim::apply_structured_light(settings[s].sensor, k, truth.depth, scenario_.seed, frame.index, measured);
    }
    const sim::StructuredLightConfig& cfg = settings[s].sensor;
    const bool on = settings[s].enabled;
    Accumulator& a = settings_[s];
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * w + u;
        if (near_other[i]) continue;
        const Eigen::Vector3d ray((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
        const double denom = n.dot(ray);
        if (std::abs(denom) < 1e-9) continue;
        const double z_true = offset / denom;
        ++a.total;
        const double z = measured.data[i];
        if (z <= 0) continue;
        const double e = z - z_true;
        ++a.valid;
        a.sum += e;
        a.sum2 += e * e;
        a.max_abs = std::max(a.max_abs, std::abs(e));
        // The model's prediction for this pixel: axial noise plus disparity quantisation.
        double var = 0;
        if (on && cfg.axial_noise) {
          const double theta = std::acos(std::min(1.0, std::abs(denom) / ray.norm()));
          const double sz = sim::axial_noise_sigma(z_true, theta, cfg);
          var += sz * sz;
        }
        if (on && cfg.quantise_disparity && cfg.baseline_m != 0) {
          const double q = z_true * z_true / (k.fx * std::abs(cfg.baseline_m)) * cfg.disparity_step_px;
          var += q * q / 12.0;
        }
        a.model_var += var;
      }
  }

  // Markers: silhouette centroid against the projection of the geom's centre.
  int seen = 0;
  for (int g : marker_geoms_) {
    double su = 0, sv = 0;
    long long count = 0;
    bool touches_border = false;
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u)
        if (truth.geom_id.at(u, v) == g) {
          su += u;
          sv += v;
          ++count;
          touches_border |= u == 0 || v == 0 || u == w - 1 || v == h - 1;
        }
    if (count < 10 || touches_border) continue;
    const Eigen::Vector3d x = to_camera(Eigen::Vector3d(d->geom_xpos + 3 * g));
    if (x.z() <= 0) continue;
    const Eigen::Vector2d predicted = k.project(x);
    const double err = (Eigen::Vector2d(su / count, sv / count) - predicted).norm();
    projection_sum_ += err;
    projection_max_ = std::max(projection_max_, err);
    ++projection_count_;
    ++seen;
  }
  if (markers_seen_first_frame_ < 0) markers_seen_first_frame_ = seen;
  ++frames_;
}

void CameraAccuracyScorer::finish(std::map<std::string, double>& metrics, const std::filesystem::path&,
                                  std::map<std::string, std::string>&) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto& settings = scenario_.camera_accuracy.noise_settings;
  for (std::size_t s = 0; s < settings.size(); ++s) {
    const Accumulator& a = settings_[s];
    const std::string p = "table_depth." + settings[s].name + ".";
    const double mean = a.valid ? a.sum / a.valid : nan;
    const double var = a.valid > 1 ? (a.sum2 - a.sum * mean) / (a.valid - 1) : nan;
    const double model = a.valid ? std::sqrt(a.model_var / a.valid) : nan;
    metrics[p + "mean_error_mm"] = 1e3 * mean;
    metrics[p + "std_mm"] = 1e3 * std::sqrt(std::max(0.0, var));
    metrics[p + "model_std_mm"] = 1e3 * model;
    metrics[p + "std_ratio"] = model > 0 ? std::sqrt(std::max(0.0, var)) / model : nan;
    metrics[p + "max_abs_error_mm"] = a.valid ? 1e3 * a.max_abs : nan;
    metrics[p + "valid_fraction"] = a.total ? static_cast<double>(a.valid) / a.total : nan;
    metrics[p + "pixels"] = static_cast<double>(a.total);
  }
  metrics["projection.max_error_px"] = projection_count_ ? projection_max_ : nan;
  metrics["projection.mean_error_px"] = projection_count_ ? projection_sum_ / projection_count_ : nan;
  metrics["projection.markers_seen"] = std::max(0, markers_seen_first_frame_);
  metrics["frames.scored"] = static_cast<double>(frames_);
}

}  // namespace twinrig::scenarios
