// ContourTracker (Hui et al., sec. III-A to III-C end to end) on synthetic RGB-D frames: a red box
// top 5 cm above a grey table seen from 1 m; the contour must lie on the box outline and follow it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "twinrig/perception/contour_tracker.hpp"

using namespace twinrig::perception;

namespace {

struct Frame {
  ColourImage rgb;
  DepthImage depth;
};

// Box top covering columns [left, left + 120) and rows [200, 280); with `bar`, a grey bar 5 cm above
// the box over columns [300, 330) down to row 250 (a finger lying over the object). With `shadow_px`,
// the bar is nearer than the sensor's minimum range (no depth) and casts a projector shadow that wide
// on the box to its left (no depth there either), as a Kinect's projector 7.5 cm to the right of its
// camera does.
Frame scene(int left, bool bar = false, int shadow_px = 0) {
  Frame f{ColourImage(640, 480, 3), DepthImage(640, 480, 1, 1.0f)};
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const bool box = u >= left && u < left + 120 && v >= 200 && v < 280;
      const std::uint8_t c[3] = {static_cast<std::uint8_t>(box ? 200 : 128), static_cast<std::uint8_t>(box ? 40 : 128),
                                 static_cast<std::uint8_t>(box ? 30 : 120)};
      for (int k = 0; k < 3; ++k) f.rgb.at(u, v, k) = c[k];
      if (box) f.depth.at(u, v) = 0.95f;
      if (bar && u >= 300 && u < 330 && v < 250) {
        for (int k = 0; k < 3; ++k) f.rgb.at(u, v, k) = 140;
        f.depth.at(u, v) = shadow_px > 0 ? 0.0f : 0.90f;
      }
      if (bar && box && u >= 300 - shadow_px && u < 300 && v < 250) f.depth.at(u, v) = 0.0f;
    }
  return f;
}

// Distance (px) from p to the outline of the box, whose pixel centres span [left, left + 119] x [200, 279];
// the outline runs half a pixel outside them.
double outline_distance(const Eigen::Vector2d& p, int left) {
  const double x0 = left - 0.5, x1 = left + 119.5, y0 = 199.5, y1 = 279.5;
  const double dx = std::max({x0 - p.x(), 0.0, p.x() - x1}), dy = std::max({y0 - p.y(), 0.0, p.y() - y1});
  if (dx > 0 || dy > 0) return std::hypot(dx, dy);
  return std::min({p.x() - x0, x1 - p.x(), p.y() - y0, y1 - p.y()});
}

// Middle of the contour's horizontal extent (the samples are not uniform along the outline).
double middle_x(const Contour& c) {
  double lo = 1e9, hi = -1e9;
  for (const auto& p : c) lo = std::min(lo, p.x()), hi = std::max(hi, p.x());
  return (lo + hi) / 2;
}

}  // namespace

TEST(ContourTracker, FindsTheBoxOutlineAndFollowsIt) {
  ContourTrackerParams params;
  params.selection.pixel_stride = 4;
  ContourTracker tracker(params);
  const Frame first = scene(260);
  const auto& s = tracker.start(first.rgb, first.depth, kinect_v1_intrinsics(), {320, 240});
  ASSERT_TRUE(s.selection.ok()) << s.selection.message;
  ASSERT_EQ(s.selection.planes.size(), 1u) << "the table is removed, the box top kept";
  EXPECT_EQ(s.channel, ChromaChannel::kV) << "red on grey varies most in V";
  EXPECT_TRUE(s.level_set.converged);
  const Contour c = tracker.contour();
  ASSERT_GT(c.size(), 100u);
  // Radial resolution of the 93-ring map near the box corners (r ~ 72 px, r_max ~ 110 px) is
  // (r + 1) ln(r_max + 1) / 93 ~ 3.7 px; a zero crossing lies half a ring from the boundary pixel.
  double worst = 0;
  for (const auto& p : c) worst = std::max(worst, outline_distance(p, 260));
  EXPECT_LT(worst, 2.5);

  // The box moves 4 px to the right: tracking starts from the previous curve and follows.
  const Frame next = scene(264);
  tracker.track(next.rgb);
  const Contour moved = tracker.contour();
  worst = 0;
  for (const auto& p : moved) worst = std::max(worst, outline_distance(p, 264));
  EXPECT_LT(worst, 2.5);
  EXPECT_NEAR(middle_x(moved) - middle_x(c), 4.0, 1.0);
}

TEST(ContourTracker, ReportsAFailedSelectionAndRefusesToTrack) {
  ContourTracker tracker;
  const Frame f = scene(260);
  const auto& s = tracker.start(f.rgb, f.depth, kinect_v1_intrinsics(), {900, 240});
  EXPECT_FALSE(s.selection.ok());
  EXPECT_FALSE(tracker.started());
  EXPECT_TRUE(tracker.contour().empty());
  EXPECT_THROW(tracker.track(f.rgb), std::logic_error);
  ContourTrackerParams bad;
  bad.rings = 1;
  EXPECT_THROW(ContourTracker{bad}, std::invalid_argument);
}

TEST(ContourTracker, MarksTheEdgesOfAnOccluderButNotTheObjectOutline) {
  ContourTrackerParams params;
  params.selection.pixel_stride = 4;
  ContourTracker tracker(params);
  const Frame f = scene(260, true);
  ASSERT_TRUE(tracker.start(f.rgb, f.depth, kinect_v1_intrinsics(), {320, 265}).selection.ok());
  const Contour c = tracker.contour();
  const std::vector<std::uint8_t> occluded = tracker.occluding_edges(f.depth, 0.01);
  ASSERT_EQ(occluded.size(), c.size());
  int on_bar = 0, on_bar_marked = 0, outline = 0, outline_marked = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector2d& p = c[i];
    const bool near_bar = p.x() > 297 && p.x() < 333 && p.y() > 199 && p.y() < 253 &&
                          (std::abs(p.x() - 299.5) < 2.5 || std::abs(p.x() - 329.5) < 2.5 || std::abs(p.y() - 249.5) < 2.5);
    if (near_bar) {
      ++on_bar;
      on_bar_marked += occluded[i] != 0;
    } else if (outline_distance(p, 260) < 2.5) {
      ++outline;
      outline_marked += occluded[i] != 0;
    }
  }
  EXPECT_GT(on_bar, 8) << "the bar's lower edge is outer contour (the rays beyond it end on the bar)";
  EXPECT_GE(on_bar_marked, on_bar * 9 / 10) << "the bar's edges are occluding edges";
  EXPECT_GT(outline, 100);
  EXPECT_EQ(outline_marked, 0) << "the box's own outline (the table is farther) is not";
}

TEST(ContourTracker, MarksAnOccluderEdgeAcrossItsProjectorShadowOnTheObject) {
  ContourTrackerParams params;
  params.selection.pixel_stride = 4;
  ContourTracker tracker(params);
  // The click left of the bar: rays from it cross the bar's left edge, and inwards from there they run
  // through the bar's 10 px projector shadow on the box (16-21 px along the rays).
  const Frame f = scene(260, true, 10);
  ASSERT_TRUE(tracker.start(f.rgb, f.depth, kinect_v1_intrinsics(), {265, 265}).selection.ok());
  const Contour c = tracker.contour();
  const std::vector<std::uint8_t> occluded = tracker.occluding_edges(f.depth, 0.005);
  const std::vector<std::uint8_t> occluded_6px = tracker.occluding_edges(f.depth, 0.005, 6);
  ASSERT_EQ(occluded.size(), c.size());
  int on_edge = 0, marked = 0, marked_6px = 0, outline = 0, outline_marked = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector2d& p = c[i];
    if (std::abs(p.x() - 299.5) < 2.5 && p.y() > 205 && p.y() < 245) {
      ++on_edge;
      marked += occluded[i] != 0;
      marked_6px += occluded_6px[i] != 0;
    } else if (outline_distance(p, 260) < 2.5 && (p.x() < 280 || p.x() > 335)) {
      ++outline;
      outline_marked += occluded[i] != 0;
    }
  }
  EXPECT_GT(on_edge, 5) << "the rays from the click end on the bar's left edge";
  EXPECT_GE(marked, on_edge * 9 / 10) << "the bar's edge is an occluding edge";
  EXPECT_LE(marked_6px, on_edge / 10) << "searching 6 px inwards ends in the shadow, without the object's depth";
  EXPECT_GT(outline, 60);
  EXPECT_EQ(outline_marked, 0) << "the box's own outline is not";
  EXPECT_THROW(tracker.occluding_edges(f.depth, 0.005, -1), std::invalid_argument);
}

TEST(ContourTracker, MarksTheContourPointsNearTheClickAsBlockedRays) {
  ContourTrackerParams params;
  params.selection.pixel_stride = 4;
  params.subpixel_contour = false;  // contour() is then the crossings blocked_rays measures
  ContourTracker tracker(params);
  EXPECT_TRUE(tracker.blocked_rays().empty()) << "nothing before start";
  const Frame f = scene(260);
  const Eigen::Vector2d click(320, 240);
  ASSERT_TRUE(tracker.start(f.rgb, f.depth, kinect_v1_intrinsics(), click).selection.ok());
  const Contour c = tracker.contour();
  double nearest = 1e9;
  for (const auto& p : c) nearest = std::min(nearest, (p - click).norm());
  ASSERT_GT(nearest, 30.0) << "the box outline is far from its centre";
  const auto count = [](const std::vector<std::uint8_t>& v) { return std::count(v.begin(), v.end(), 1); };
  EXPECT_EQ(tracker.blocked_rays().size(), c.size());
  EXPECT_EQ(count(tracker.blocked_rays()), 0) << "the default radius keeps the whole outline";
  EXPECT_EQ(count(tracker.blocked_rays(nearest - 0.01)), 0);
  EXPECT_GE(count(tracker.blocked_rays(nearest + 0.01)), 1);
  EXPECT_EQ(count(tracker.blocked_rays(1000.0)), static_cast<long>(c.size()));
}

// outline(): the contour the comparison takes, divided to the paper's pixel chain with the occluding
// edges and blocked rays of the tracker's own points marked in one flag vector.
TEST(ContourTracker, OutlineIsThePixelChainWithTheLeftOutPointsMarked) {
  ContourTrackerParams params;
  params.selection.pixel_stride = 4;
  ContourTracker tracker(params);
  const Frame f = scene(260, true);
  EXPECT_TRUE(tracker.outline(f.depth).points.empty()) << "nothing before start";
  ASSERT_TRUE(tracker.start(f.rgb, f.depth, kinect_v1_intrinsics(), {320, 265}).selection.ok());
  const FlaggedContour sparse = tracker.outline(f.depth, {.occlusion_margin_m = 0.01, .spacing_px = 0.0});
  EXPECT_EQ(sparse.points, tracker.contour());
  EXPECT_EQ(sparse.left_out, tracker.occluding_edges(f.depth, 0.01)) << "no ray is blocked at 8 px here";
  const FlaggedContour chain = tracker.outline(f.depth, {.occlusion_margin_m = 0.01});
  ASSERT_EQ(chain.left_out.size(), chain.points.size());
  EXPECT_GT(chain.points.size(), 2 * sparse.points.size()) << "the box's 400 px outline, 1 px apart";
  for (std::size_t k = 0; k < chain.points.size(); ++k)
    EXPECT_LE((chain.points[(k + 1) % chain.points.size()] - chain.points[k]).norm(), 1.0 + 1e-9) << k;
  // Every original point is in the chain with its flag. Points divided along a step of the box's own
  // outline stay unmarked; along a jump (the bar cuts the tracked outline short of the box's top corners:
  // steps of 40-53 px) they are marked.
  std::size_t found = 0, on_outline = 0, on_outline_marked = 0, on_jumps = 0, on_jumps_marked = 0;
  for (std::size_t k = 0; k < chain.points.size(); ++k) {
    if (found < sparse.points.size() && chain.points[k] == sparse.points[found]) {
      EXPECT_EQ(chain.left_out[k], sparse.left_out[found]) << k;
      ++found;
      continue;
    }
    const Eigen::Vector2d& a = sparse.points[found - 1];
    const Eigen::Vector2d& b = sparse.points[found % sparse.points.size()];
    if ((b - a).norm() > kMaxOutlineStepPx) {
      ++on_jumps;
      on_jumps_marked += chain.left_out[k] != 0;
    } else if (!sparse.left_out[found - 1] && !sparse.left_out[found % sparse.points.size()]) {
      ++on_outline;
      on_outline_marked += chain.left_out[k] != 0;
      EXPECT_LT(outline_distance(chain.points[k], 260), 2.0) << chain.points[k].transpose();  // chords cut corners
    }
  }
  EXPECT_EQ(found, sparse.points.size());
  EXPECT_GT(on_outline, 150u);
  EXPECT_EQ(on_outline_marked, 0u);
  EXPECT_GT(on_jumps, 80u);
  EXPECT_EQ(on_jumps_marked, on_jumps);
  // A blocked-ray radius beyond the whole outline marks every point.
  const FlaggedContour all = tracker.outline(f.depth, {.blocked_ray_radius_px = 1000.0});
  EXPECT_EQ(std::count(all.left_out.begin(), all.left_out.end(), 1), static_cast<long>(all.points.size()));
  EXPECT_THROW(tracker.outline(f.depth, {.spacing_px = -1.0}), std::invalid_argument);
}
