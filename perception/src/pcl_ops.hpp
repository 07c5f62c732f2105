#pragma once
// The PCL parts of object selection (seeded RANSAC plane segmentation, the k-d tree), built as the module
// libtwinrig_pcl_ops.so and opened on the first selection: PCL's libraries take about 0.09 s and 35 MiB
// to load, which no command that never selects an object should pay for.
#include <cstdint>
#include <string>
#include <vector>

namespace twinrig::perception::pcl_ops {

struct Point {
  float x, y, z;
};

struct PlaneSearch {
  std::uint32_t seed = 0;
  double distance_threshold_m = 0.01;
  int max_iterations = 1000;
  double probability = 0.99;
  bool refine = true;
};

struct PlaneFound {
  std::vector<int> inliers;        ///< ascending indices; empty if no plane was found
  std::vector<double> coefficients;  ///< a, b, c, d of a x + b y + c z + d = 0 (4 values when found)
};

/// The module's functions; each returns an empty string or the error it caught (no exception crosses).
struct Api {
  std::string (*fit_plane)(const std::vector<Point>& points, const PlaneSearch& search, PlaneFound& found);
  /// The k nearest points to `query`, nearest first.
  std::string (*k_nearest)(const std::vector<Point>& points, Point query, int k, std::vector<int>& nearest);
};

/// The module's API (opened on the first call). @throws std::runtime_error if it cannot be loaded.
const Api& api();

}  // namespace twinrig::perception::pcl_ops

extern "C" const twinrig::perception::pcl_ops::Api* twinrig_pcl_ops_api();
