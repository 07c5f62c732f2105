// Tests of select_object (Hui et al., sec. III-A/B) on ray-cast synthetic depth images: a tilted
// table, optionally a raised mounting plate, and a box resting on the table.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>
#include <tuple>
#include <utility>
#include <vector>

#include "twinrig/perception/camera_intrinsics.hpp"
#include "twinrig/perception/image.hpp"
#include "twinrig/perception/object_selection.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace object_selection_test {

using namespace twinrig::perception;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Ground-truth surface of each pixel.
enum Surface : std::uint8_t { kNone = 0, kTable = 1, kPlate = 2, kBox = 3 };

// Plane n . p + d = 0, n unit and towards the camera, d > 0 (camera frame, metres).
struct TruePlane {
  Eigen::Vector3d n;
  double d;
};

// A rectangle on a plane: centre, in-plane unit axes, half sizes (metres).
struct Rectangle {
  TruePlane plane;
  Eigen::Vector3d centre;
  Eigen::Vector3d e1, e2;
  double half1, half2;
};

// An oriented box: centre, rotation (columns = box axes in the camera frame), half extents (metres).
struct Box {
  Eigen::Vector3d centre;
  Eigen::Matrix3d axes;
  Eigen::Vector3d half;
};

struct Scene {
  TruePlane table;
  std::optional<Rectangle> plate;
  Box box;
  DepthImage depth;
  Image<std::uint8_t> truth;  // Surface per pixel
};

const CameraIntrinsics kCam = kinect_v1_intrinsics();
const Eigen::Vector3d kTableNormal(0.08, -0.3, -1.0);
const Eigen::Vector3d kBoxHalf(0.06, 0.05, 0.05);

Eigen::Vector3d ray(double u, double v) { return {(u - kCam.cx) / kCam.fx, (v - kCam.cy) / kCam.fy, 1.0}; }

// Depth (z) at which the ray r (z component 1) meets the plane, or +inf.
double hit_plane(const TruePlane& p, const Eigen::Vector3d& r) {
  const double nr = p.n.dot(r);
  if (nr >= -1e-12) return std::numeric_limits<double>::infinity();
  return -p.d / nr;
}

double hit_rectangle(const Rectangle& q, const Eigen::Vector3d& r) {
  const double z = hit_plane(q.plane, r);
  if (!std::isfinite(z)) return z;
  const Eigen::Vector3d local = z * r - q.centre;
  if (std::abs(local.dot(q.e1)) > q.half1 || std::abs(local.dot(q.e2)) > q.half2)
    return std::numeric_limits<double>::infinity();
  return z;
}

// Slab test in the box frame; the ray starts at the camera centre.
double hit_box(const Box& b, const Eigen::Vector3d& r) {
  const Eigen::Vector3d o = b.axes.transpose() * (-b.centre);
  const Eigen::Vector3d dir = b.axes.transpose() * r;
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (std::abs(dir[i]) < 1e-12) {
      if (std::abs(o[i]) > b.half[i]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double a = (-b.half[i] - o[i]) / dir[i];
    double c = (b.half[i] - o[i]) / dir[i];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  return t0;  // r has z = 1, so the ray parameter is the depth
}

TruePlane make_plane(Eigen::Vector3d n, double d) { return {n.normalized(), d}; }

// In-plane axes of a plane, e1 close to the camera x axis.
std::pair<Eigen::Vector3d, Eigen::Vector3d> plane_axes(const Eigen::Vector3d& n) {
  const Eigen::Vector3d e1 = (Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(n) * n).normalized();
  return {e1, n.cross(e1)};
}

// Point of the plane hit by the ray through pixel (u, v).
Eigen::Vector3d on_plane(const TruePlane& p, double u, double v) { return hit_plane(p, ray(u, v)) * ray(u, v); }

// A box of half extents `half` resting on `support` under pixel (u, v), turned by `yaw` about the normal.
Box box_on(const TruePlane& support, double u, double v, const Eigen::Vector3d& half, double yaw) {
  const auto [e1, e2] = plane_axes(support.n);
  const Eigen::Vector3d a1 = std::cos(yaw) * e1 + std::sin(yaw) * e2;
  const Eigen::Vector3d a2 = support.n.cross(a1);
  Box b;
  b.axes.col(0) = a1;
  b.axes.col(1) = a2;
  b.axes.col(2) = support.n;
  b.half = half;
  b.centre = on_plane(support, u, v) + half.z() * support.n;
  return b;
}

// Ray-casts the scene; uniform depth noise of +-noise_m (seeded), 0 where nothing is hit.
void render(Scene& s, double noise_m, std::uint32_t seed) {
  s.depth = DepthImage(kCam.width, kCam.height, 1, 0.0f);
  s.truth = Image<std::uint8_t>(kCam.width, kCam.height, 1, kNone);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> noise(-noise_m, noise_m);
  for (int v = 0; v < kCam.height; ++v) {
    for (int u = 0; u < kCam.width; ++u) {
      const Eigen::Vector3d r = ray(u, v);
      double z = hit_plane(s.table, r);
      std::uint8_t what = std::isfinite(z) ? kTable : kNone;
      if (s.plate) {
        const double zp = hit_rectangle(*s.plate, r);
        if (zp < z) z = zp, what = kPlate;
      }
      const double zb = hit_box(s.box, r);
      if (zb < z) z = zb, what = kBox;
      if (what == kNone) continue;
      s.depth.at(u, v) = static_cast<float>(z + noise(rng));
      s.truth.at(u, v) = what;
    }
  }
}

// Tilted table about 0.95 m away (normal 17 degrees off the optical axis); a 12 x 10 x 10 cm box
// on it, turned 20 degrees.
Scene table_scene(double box_u = 330.0, double box_v = 250.0) {
  Scene s;
  s.table = make_plane(kTableNormal, 0.9);
  s.box = box_on(s.table, box_u, box_v, kBoxHalf, 20.0 * kPi / 180.0);
  render(s, 0.001, 7u);
  return s;
}

// Same table and a 40 x 30 cm mounting plate 6 cm above it, tilted 12 degrees against it, on the
// left of the image; the box stands on the table on the right. The plate is tilted so that its plane,
// extended, passes below the table under the box: a plane that cut through the box would (rightly,
// for RANSAC) take the slice of the box within the threshold with it.
Scene two_plane_scene() {
  Scene s;
  s.table = make_plane(kTableNormal, 0.9);
  const Eigen::Vector3d n_plate =
      (Eigen::AngleAxisd(-12.0 * kPi / 180.0, Eigen::Vector3d::UnitY()) * s.table.n).normalized();
  const Eigen::Vector3d c = on_plane(s.table, 190.0, 260.0) + 0.06 * s.table.n;
  Rectangle plate;
  plate.plane = {n_plate, -n_plate.dot(c)};
  plate.centre = c;
  std::tie(plate.e1, plate.e2) = plane_axes(n_plate);
  plate.half1 = 0.20;
  plate.half2 = 0.15;
  s.plate = plate;
  s.box = box_on(s.table, 420.0, 250.0, kBoxHalf, -15.0 * kPi / 180.0);
  render(s, 0.001, 11u);
  return s;
}

// Pixel of the centre of the box's top face.
Eigen::Vector2d top_centre_px(const Box& b) { return kCam.project(b.centre + b.half.z() * b.axes.col(2)); }

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / kPi;
}

// Pixel-bounding box of one surface in the ground truth.
PixelBox truth_box(const Scene& s, std::uint8_t what) {
  PixelBox box{kCam.width, kCam.height, -1, -1};
  for (int v = 0; v < kCam.height; ++v)
    for (int u = 0; u < kCam.width; ++u)
      if (s.truth.at(u, v) == what) {
        box.left = std::min(box.left, u);
        box.right = std::max(box.right, u);
        box.top = std::min(box.top, v);
        box.bottom = std::max(box.bottom, v);
      }
  return box;
}

struct LabelStats {
  double recall;          // fraction of the surface's pixels labelled with the plane
  double object_share;    // fraction of the box's pixels labelled with the plane
  double object_height;   // largest distance (m) to the true plane of a box pixel labelled with it
};

LabelStats plane_stats(const Scene& s, const ObjectSelection& sel, int plane, std::uint8_t surface,
                       const TruePlane& truth) {
  const auto label = static_cast<std::uint8_t>(kLabelFirstPlane + plane);
  int surface_n = 0, surface_hit = 0, box_n = 0, box_hit = 0;
  double height = 0.0;
  for (int v = 0; v < kCam.height; ++v) {
    for (int u = 0; u < kCam.width; ++u) {
      const bool hit = sel.labels.at(u, v) == label;
      const std::uint8_t what = s.truth.at(u, v);
      if (what == surface) ++surface_n, surface_hit += hit;
      if (what != kBox) continue;
      ++box_n;
      if (!hit) continue;
      ++box_hit;
      const Eigen::Vector3d p = kCam.back_project(u, v, s.depth.at(u, v));
      height = std::max(height, std::abs(truth.n.dot(p) + truth.d));
    }
  }
  return {static_cast<double>(surface_hit) / surface_n, static_cast<double>(box_hit) / box_n, height};
}

double cluster_purity(const Scene& s, const ObjectSelection& sel) {
  int on_box = 0;
  for (const auto& p : sel.cluster_pixels) on_box += s.truth.at(p.x(), p.y()) == kBox;
  return sel.cluster_pixels.empty() ? 0.0 : static_cast<double>(on_box) / sel.cluster_pixels.size();
}

PixelBox expected_window(const PixelBox& b, int border) {
  return {std::max(0, b.left - border), std::max(0, b.top - border), std::min(kCam.width - 1, b.right + border),
          std::min(kCam.height - 1, b.bottom + border)};
}

const Scene& shared_table_scene() {
  static const Scene s = table_scene();
  return s;
}

}  // namespace

TEST(ObjectSelection, PaperConstants) {
  const ObjectSelectionParams p;
  EXPECT_EQ(p.k_neighbours, 100);
  EXPECT_EQ(p.window_border_px, 50);
  EXPECT_EQ(p.max_planes, 2);
}

TEST(ObjectSelection, RemovesTiltedTablePlane) {
  const Scene& s = shared_table_scene();
  const ObjectSelection sel = select_object(s.depth, kCam, top_centre_px(s.box));
  ASSERT_TRUE(sel.ok()) << sel.message;
  // Only the table qualifies: the box's top face is far below 5 % of the points and holds the
  // fixation point.
  ASSERT_EQ(sel.planes.size(), 1u);
  EXPECT_NE(sel.plane_stop, PlaneRemovalStop::kMaxPlanes);
  const RemovedPlane& p = sel.planes[0];
  const double angle = angle_deg(p.normal, s.table.n);
  const double offset_err = std::abs(p.offset_m - s.table.d);
  const LabelStats st = plane_stats(s, sel, 0, kTable, s.table);
  std::printf("[ table ] normal error %.4f deg, offset error %.3f mm, inliers %d of %d points, "
              "table recall %.4f, box pixels in plane %.4f (all within %.2f mm of the table), stop %d\n",
              angle, offset_err * 1e3, p.inlier_count, sel.cloud_size, st.recall, st.object_share,
              st.object_height * 1e3, static_cast<int>(sel.plane_stop));
  EXPECT_LT(angle, 1.0);
  EXPECT_LT(offset_err, 0.005);
  EXPECT_GT(st.recall, 0.98);
  // With the 1 cm threshold the bottom centimetre of the box goes with the table (a property of any
  // inlier threshold, not an error): nothing higher, and under 2 % of the box's pixels here.
  EXPECT_LT(st.object_share, 0.02);
  EXPECT_LE(st.object_height, 0.0105);
  EXPECT_NEAR(p.normal.norm(), 1.0, 1e-12);
  EXPECT_GE(p.offset_m, 0.0);
}

TEST(ObjectSelection, ClusterIsOnTheObjectAndHasKPoints) {
  const Scene& s = shared_table_scene();
  const ObjectSelection sel = select_object(s.depth, kCam, top_centre_px(s.box));
  ASSERT_TRUE(sel.ok()) << sel.message;
  ASSERT_EQ(sel.cluster_points.size(), 100u);
  ASSERT_EQ(sel.cluster_pixels.size(), 100u);
  const double purity = cluster_purity(s, sel);
  std::printf("[ cluster ] purity %.3f, bounding box [%d..%d] x [%d..%d], window [%d..%d] x [%d..%d]\n", purity,
              sel.bounding_box.left, sel.bounding_box.right, sel.bounding_box.top, sel.bounding_box.bottom,
              sel.window.left, sel.window.right, sel.window.top, sel.window.bottom);
  EXPECT_GE(purity, 0.95);
  // Sorted by distance to the fixation point; each point is the back-projection of its pixel.
  double last = 0.0;
  for (std::size_t i = 0; i < sel.cluster_points.size(); ++i) {
    const double dist = (sel.cluster_points[i] - sel.fixation_point).norm();
    EXPECT_GE(dist, last - 1e-9);
    last = dist;
    const Eigen::Vector2d px = kCam.project(sel.cluster_points[i]);
    EXPECT_NEAR(px.x(), sel.cluster_pixels[i].x(), 1e-3);
    EXPECT_NEAR(px.y(), sel.cluster_pixels[i].y(), 1e-3);
    EXPECT_EQ(sel.labels.at(sel.cluster_pixels[i].x(), sel.cluster_pixels[i].y()), kLabelCluster);
  }
  // The fixation point is the back-projection of the (valid) fixation pixel.
  const Eigen::Vector2d f = top_centre_px(s.box);
  EXPECT_EQ(sel.fixation_pixel, Eigen::Vector2i(static_cast<int>(std::lround(f.x())), static_cast<int>(std::lround(f.y()))));
  EXPECT_NEAR(sel.fixation_point.z(), s.depth.at(sel.fixation_pixel.x(), sel.fixation_pixel.y()), 1e-6);
}

TEST(ObjectSelection, BoundingBoxAndWindow) {
  const Scene& s = shared_table_scene();
  const ObjectSelection sel = select_object(s.depth, kCam, top_centre_px(s.box));
  ASSERT_TRUE(sel.ok()) << sel.message;
  // The box is exactly the extrema of the cluster pixels.
  PixelBox ext{kCam.width, kCam.height, -1, -1};
  for (const auto& p : sel.cluster_pixels) {
    ext.left = std::min(ext.left, p.x());
    ext.right = std::max(ext.right, p.x());
    ext.top = std::min(ext.top, p.y());
    ext.bottom = std::max(ext.bottom, p.y());
  }
  EXPECT_EQ(sel.bounding_box, ext);
  EXPECT_EQ(sel.window, expected_window(sel.bounding_box, 50));
  // k = 100 points at full resolution cover a small patch of the top face, so the bounding box lies
  // inside the object's projection; the 50 px border makes the window contain the whole object.
  const PixelBox object = truth_box(s, kBox);
  std::printf("[ window ] object projection [%d..%d] x [%d..%d] (%d x %d px)\n", object.left, object.right, object.top,
              object.bottom, object.width(), object.height());
  EXPECT_TRUE(object.contains(sel.bounding_box.left, sel.bounding_box.top));
  EXPECT_TRUE(object.contains(sel.bounding_box.right, sel.bounding_box.bottom));
  EXPECT_TRUE(sel.window.contains(object.left, object.top));
  EXPECT_TRUE(sel.window.contains(object.right, object.bottom));
}

TEST(ObjectSelection, WindowIsClippedAtTheImageBorder) {
  // Box in the top-left corner: the enlarged window would leave the image on two sides.
  const Scene s = table_scene(45.0, 40.0);
  const ObjectSelection sel = select_object(s.depth, kCam, top_centre_px(s.box));
  ASSERT_TRUE(sel.ok()) << sel.message;
  EXPECT_GE(cluster_purity(s, sel), 0.95);
  EXPECT_LT(sel.bounding_box.left - 50, 0);
  EXPECT_LT(sel.bounding_box.top - 50, 0);
  EXPECT_EQ(sel.window.left, 0);
  EXPECT_EQ(sel.window.top, 0);
  EXPECT_EQ(sel.window.right, sel.bounding_box.right + 50);
  EXPECT_EQ(sel.window.bottom, sel.bounding_box.bottom + 50);
  // Bottom-right corner, with a larger border so it is clipped on the other two sides.
  const Scene t = table_scene(600.0, 445.0);
  ObjectSelectionParams p;
  p.window_border_px = 80;
  const ObjectSelection sel2 = select_object(t.depth, kCam, top_centre_px(t.box), p);
  ASSERT_TRUE(sel2.ok()) << sel2.message;
  EXPECT_EQ(sel2.window.right, kCam.width - 1);
  EXPECT_EQ(sel2.window.bottom, kCam.height - 1);
  EXPECT_EQ(sel2.window, expected_window(sel2.bounding_box, 80));
}

TEST(ObjectSelection, RemovesTableAndMountingPlate) {
  const Scene s = two_plane_scene();
  const ObjectSelection sel = select_object(s.depth, kCam, top_centre_px(s.box));
  ASSERT_TRUE(sel.ok()) << sel.message;
  ASSERT_EQ(sel.planes.size(), 2u);
  EXPECT_EQ(sel.plane_stop, PlaneRemovalStop::kMaxPlanes);
  // Largest first: the table, then the plate.
  const RemovedPlane& table = sel.planes[0];
  const RemovedPlane& plate = sel.planes[1];
  const LabelStats st_table = plane_stats(s, sel, 0, kTable, s.table);
  const LabelStats st_plate = plane_stats(s, sel, 1, kPlate, s.plate->plane);
  std::printf("[ 2 planes ] table: %.4f deg, %.3f mm, recall %.4f, box share %.4f (within %.2f mm); plate: %.4f deg, "
              "%.3f mm, recall %.4f, box share %.4f; cluster purity %.3f\n",
              angle_deg(table.normal, s.table.n), std::abs(table.offset_m - s.table.d) * 1e3, st_table.recall,
              st_table.object_share, st_table.object_height * 1e3, angle_deg(plate.normal, s.plate->plane.n),
              std::abs(plate.offset_m - s.plate->plane.d) * 1e3, st_plate.recall, st_plate.object_share,
              cluster_purity(s, sel));
  EXPECT_LT(angle_deg(table.normal, s.table.n), 1.0);
  EXPECT_LT(std::abs(table.offset_m - s.table.d), 0.005);
  EXPECT_LT(angle_deg(plate.normal, s.plate->plane.n), 1.0);
  EXPECT_LT(std::abs(plate.offset_m - s.plate->plane.d), 0.005);
  EXPECT_GT(st_table.recall, 0.98);
  EXPECT_GT(st_plate.recall, 0.98);
  // Only the box's bottom centimetre goes (with the table); the plate's plane misses the box.
  EXPECT_LE(st_table.object_height, 0.0105);
  EXPECT_LT(st_table.object_share, 0.05);
  EXPECT_EQ(st_plate.object_share, 0.0);
  EXPECT_GE(cluster_purity(s, sel), 0.95);
  EXPECT_EQ(sel.cluster_points.size(), 100u);

  // With N = 1 only the table goes; the plate stays in the cloud.
  ObjectSelectionParams one;
  one.max_planes = 1;
  const ObjectSelection sel1 = select_object(s.depth, kCam, top_centre_px(s.box), one);
  ASSERT_TRUE(sel1.ok()) << sel1.message;
  ASSERT_EQ(sel1.planes.size(), 1u);
  EXPECT_LT(angle_deg(sel1.planes[0].normal, s.table.n), 1.0);
  EXPECT_GT(plane_stats(s, sel1, 0, kTable, s.table).recall, 0.98);
  // N = 0: nothing removed, the cluster is still the k nearest points (all on the box top here).
  ObjectSelectionParams none;
  none.max_planes = 0;
  const ObjectSelection sel0 = select_object(s.depth, kCam, top_centre_px(s.box), none);
  ASSERT_TRUE(sel0.ok()) << sel0.message;
  EXPECT_TRUE(sel0.planes.empty());
  EXPECT_EQ(sel0.plane_stop, PlaneRemovalStop::kMaxPlanes);
}

TEST(ObjectSelection, IsDeterministic) {
  const Scene s = two_plane_scene();
  const Eigen::Vector2d f = top_centre_px(s.box);
  const ObjectSelection a = select_object(s.depth, kCam, f);
  const ObjectSelection b = select_object(s.depth, kCam, f);
  ASSERT_TRUE(a.ok());
  ASSERT_EQ(a.planes.size(), b.planes.size());
  for (std::size_t i = 0; i < a.planes.size(); ++i) {
    EXPECT_EQ(a.planes[i].coefficients(), b.planes[i].coefficients());
    EXPECT_EQ(a.planes[i].inlier_count, b.planes[i].inlier_count);
  }
  EXPECT_EQ(a.cluster_pixels, b.cluster_pixels);
  EXPECT_EQ(a.cluster_points, b.cluster_points);
  EXPECT_EQ(a.bounding_box, b.bounding_box);
  EXPECT_EQ(a.window, b.window);
  EXPECT_EQ(a.labels, b.labels);
  // Another seed draws other samples but finds the same planes within tolerance.
  ObjectSelectionParams p;
  p.ransac_seed = 987654321u;
  const ObjectSelection c = select_object(s.depth, kCam, f, p);
  ASSERT_TRUE(c.ok());
  ASSERT_EQ(c.planes.size(), 2u);
  EXPECT_LT(angle_deg(c.planes[0].normal, s.table.n), 1.0);
  EXPECT_LT(angle_deg(c.planes[1].normal, s.plate->plane.n), 1.0);
}

TEST(ObjectSelection, SeedDrivesTheSampler) {
  // One RANSAC iteration, no refinement: the plane is the one through the first random sample, so
  // different seeds give different coefficients and the same seed the same ones.
  const Scene& s = shared_table_scene();
  ObjectSelectionParams p;
  p.max_planes = 1;
  p.ransac_max_iterations = 1;
  p.refine_planes = false;
  p.min_plane_inliers = 3;
  p.min_plane_fraction = 0.0;
  p.keep_plane_through_fixation = false;
  std::vector<Eigen::Vector4d> found;
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    p.ransac_seed = seed;
    const ObjectSelection a = select_object(s.depth, kCam, top_centre_px(s.box), p);
    const ObjectSelection b = select_object(s.depth, kCam, top_centre_px(s.box), p);
    ASSERT_EQ(a.planes.size(), 1u);
    ASSERT_EQ(b.planes.size(), 1u);
    EXPECT_EQ(a.planes[0].coefficients(), b.planes[0].coefficients());
    found.push_back(a.planes[0].coefficients());
  }
  for (std::size_t i = 1; i < found.size(); ++i) EXPECT_NE(found[i], found[0]) << "seed " << i + 1;
}

TEST(ObjectSelection, KeepsAPlaneThroughTheFixationPoint) {
  // Without the size test the box's top face is the second-largest plane; it holds the fixation
  // point, so it is kept, and the cluster stays on it.
  const Scene& s = shared_table_scene();
  ObjectSelectionParams p;
  p.min_plane_fraction = 0.0;
  const ObjectSelection sel = select_object(s.depth, kCam, top_centre_px(s.box), p);
  ASSERT_TRUE(sel.ok()) << sel.message;
  EXPECT_EQ(sel.planes.size(), 1u);
  EXPECT_EQ(sel.plane_stop, PlaneRemovalStop::kPlaneThroughFixation);
  EXPECT_GE(cluster_purity(s, sel), 0.95);
  // Switched off, the top face is removed as the second plane.
  p.keep_plane_through_fixation = false;
  const ObjectSelection off = select_object(s.depth, kCam, top_centre_px(s.box), p);
  ASSERT_EQ(off.planes.size(), 2u);
  EXPECT_LT(std::abs(off.planes[1].signed_distance(off.fixation_point)), 0.01);
}

TEST(ObjectSelection, FixationOutsideImage) {
  const Scene& s = shared_table_scene();
  for (const Eigen::Vector2d& f : {Eigen::Vector2d(-0.6, 10.0), Eigen::Vector2d(639.5, 10.0), Eigen::Vector2d(10.0, 480.0),
                                  Eigen::Vector2d(std::nan(""), 10.0),
                                  Eigen::Vector2d(std::numeric_limits<double>::infinity(), 0.0)}) {
    const ObjectSelection sel = select_object(s.depth, kCam, f);
    EXPECT_FALSE(sel.ok());
    EXPECT_EQ(sel.status, SelectionStatus::kFixationOutsideImage);
    EXPECT_FALSE(sel.message.empty());
    EXPECT_TRUE(sel.cluster_points.empty());
  }
  // Just inside: rounds to the corner pixel.
  EXPECT_TRUE(select_object(s.depth, kCam, {-0.4, 479.4}).ok());
  EXPECT_EQ(to_string(SelectionStatus::kFixationOutsideImage), "fixation_outside_image");
}

TEST(ObjectSelection, NoDepthNearFixation) {
  Scene s = table_scene();
  const Eigen::Vector2d f = top_centre_px(s.box);
  // A hole of radius 25 px around the fixation point (the search radius is 10 px).
  for (int v = 0; v < kCam.height; ++v)
    for (int u = 0; u < kCam.width; ++u)
      if ((Eigen::Vector2d(u, v) - f).norm() <= 25.0) s.depth.at(u, v) = 0.0f;
  const ObjectSelection sel = select_object(s.depth, kCam, f);
  EXPECT_EQ(sel.status, SelectionStatus::kNoDepthNearFixation);
  EXPECT_FALSE(sel.message.empty());
  // No depth anywhere.
  const DepthImage empty(kCam.width, kCam.height, 1, 0.0f);
  EXPECT_EQ(select_object(empty, kCam, {320, 240}).status, SelectionStatus::kNoDepthNearFixation);
  // Out-of-range depth counts as no depth.
  const DepthImage far(kCam.width, kCam.height, 1, 9.0f);
  EXPECT_EQ(select_object(far, kCam, {320, 240}).status, SelectionStatus::kNoDepthNearFixation);
}

TEST(ObjectSelection, SmallHoleUsesNearestValidPixel) {
  Scene s = table_scene();
  const Eigen::Vector2d f = top_centre_px(s.box);
  const Eigen::Vector2i fi(static_cast<int>(std::lround(f.x())), static_cast<int>(std::lround(f.y())));
  for (int v = fi.y() - 3; v <= fi.y() + 3; ++v)
    for (int u = fi.x() - 3; u <= fi.x() + 3; ++u) s.depth.at(u, v) = 0.0f;
  const ObjectSelection sel = select_object(s.depth, kCam, f);
  ASSERT_TRUE(sel.ok()) << sel.message;
  EXPECT_EQ((sel.fixation_pixel - fi).cwiseAbs().maxCoeff(), 4);
  EXPECT_EQ((sel.fixation_pixel - fi).cwiseAbs().minCoeff(), 0);
  EXPECT_GE(cluster_purity(s, sel), 0.95);
}

TEST(ObjectSelection, TooFewPointsIsReported) {
  const Scene& s = shared_table_scene();
  ObjectSelectionParams p;
  p.k_neighbours = 1000000;
  const ObjectSelection sel = select_object(s.depth, kCam, top_centre_px(s.box), p);
  EXPECT_EQ(sel.status, SelectionStatus::kTooFewPoints);
  EXPECT_EQ(sel.planes.size(), 1u);  // the planes found before the failure are kept
  EXPECT_TRUE(sel.cluster_points.empty());
}

TEST(ObjectSelection, BadInputThrows) {
  const Scene& s = shared_table_scene();
  const Eigen::Vector2d f(320, 240);
  auto with = [](auto change) {
    ObjectSelectionParams p;
    change(p);
    return p;
  };
  EXPECT_THROW(select_object(s.depth, kCam, f, with([](auto& p) { p.k_neighbours = 0; })), std::invalid_argument);
  EXPECT_THROW(select_object(s.depth, kCam, f, with([](auto& p) { p.pixel_stride = 0; })), std::invalid_argument);
  EXPECT_THROW(select_object(s.depth, kCam, f, with([](auto& p) { p.plane_distance_threshold_m = 0; })),
               std::invalid_argument);
  EXPECT_THROW(select_object(s.depth, kCam, f, with([](auto& p) { p.max_planes = -1; })), std::invalid_argument);
  EXPECT_THROW(select_object(s.depth, kCam, f, with([](auto& p) { p.min_depth_m = 6.0; })), std::invalid_argument);
  CameraIntrinsics small = kCam;
  small.width = 320;
  EXPECT_THROW(select_object(s.depth, small, f), std::invalid_argument);
  const DepthImage two_channel(kCam.width, kCam.height, 2, 1.0f);
  EXPECT_THROW(select_object(two_channel, kCam, f), std::invalid_argument);
}

TEST(ObjectSelection, SubsampledCloudStillFindsPlaneAndObject) {
  const Scene& s = shared_table_scene();
  for (int stride : {2, 4}) {
    ObjectSelectionParams p;
    p.pixel_stride = stride;
    const ObjectSelection sel = select_object(s.depth, kCam, top_centre_px(s.box), p);
    ASSERT_TRUE(sel.ok()) << sel.message;
    ASSERT_EQ(sel.planes.size(), 1u);
    EXPECT_LT(angle_deg(sel.planes[0].normal, s.table.n), 1.0);
    EXPECT_LT(std::abs(sel.planes[0].offset_m - s.table.d), 0.005);
    EXPECT_EQ(sel.cluster_points.size(), 100u);
    EXPECT_GE(cluster_purity(s, sel), 0.95);
    for (const auto& px : sel.cluster_pixels) {
      EXPECT_EQ(px.x() % stride, 0);
      EXPECT_EQ(px.y() % stride, 0);
    }
    std::printf("[ stride %d ] %d points, purity %.3f, bounding box %d x %d px\n", stride, sel.cloud_size,
                cluster_purity(s, sel), sel.bounding_box.width(), sel.bounding_box.height());
  }
}

}  // namespace object_selection_test
