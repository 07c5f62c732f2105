// libtwinrig_pcl_ops.so: object selection's RANSAC plane and k-d tree through PCL (pcl_ops.hpp).
#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/sample_consensus/sac_model_plane.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <exception>
#include <memory>

#include "pcl_ops.hpp"

namespace twinrig::perception::pcl_ops {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

// PCL's plane model seeds its sampler (boost::mt19937 rng_alg_) in its constructor with 12345, or
// with std::time() when "random" is requested; there is no setter. This subclass re-seeds it with a
// caller-chosen value right after construction, before any number is drawn. The sampler's
// variate_generator holds a reference to rng_alg_, so the new seed takes effect.
class SeededPlaneModel final : public pcl::SampleConsensusModelPlane<pcl::PointXYZ> {
 public:
  SeededPlaneModel(const PointCloudConstPtr& cloud, const pcl::Indices& indices, std::uint32_t seed)
      : pcl::SampleConsensusModelPlane<pcl::PointXYZ>(cloud, indices, /*random=*/false) {
    rng_alg_.seed(seed);
  }
};

// pcl::SACSegmentation whose plane model is a SeededPlaneModel; everything else (RANSAC, coefficient
// refinement, inlier re-selection) is PCL's own segment().
class SeededPlaneSegmentation final : public pcl::SACSegmentation<pcl::PointXYZ> {
 public:
  explicit SeededPlaneSegmentation(std::uint32_t seed) : pcl::SACSegmentation<pcl::PointXYZ>(/*random=*/false), seed_(seed) {}

 protected:
  bool initSACModel(const int model_type) override {
    if (model_type != pcl::SACMODEL_PLANE) return pcl::SACSegmentation<pcl::PointXYZ>::initSACModel(model_type);
    model_.reset(new SeededPlaneModel(input_, *indices_, seed_));
    return true;
  }

 private:
  std::uint32_t seed_;
};

std::shared_ptr<Cloud> cloud_of(const std::vector<Point>& points) {
  auto cloud = std::make_shared<Cloud>();
  cloud->reserve(points.size());
  for (const Point& p : points) cloud->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  cloud->width = static_cast<std::uint32_t>(cloud->size());
  cloud->height = 1;
  cloud->is_dense = true;
  return cloud;
}

std::string fit_plane(const std::vector<Point>& points, const PlaneSearch& search, PlaneFound& found) try {
  SeededPlaneSegmentation seg(search.seed);
  seg.setModelType(pcl::SACMODEL_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(search.distance_threshold_m);
  seg.setMaxIterations(search.max_iterations);
  seg.setProbability(search.probability);
  seg.setOptimizeCoefficients(search.refine);
  seg.setNumberOfThreads(-1);  // serial: PCL's parallel RANSAC draws samples in a racy order
  seg.setInputCloud(cloud_of(points));
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  seg.segment(inliers, coefficients);
  found.inliers.assign(inliers.indices.begin(), inliers.indices.end());
  found.coefficients.assign(coefficients.values.begin(), coefficients.values.end());
  return {};
} catch (const std::exception& e) {
  return std::string("PCL plane segmentation: ") + e.what();
}

std::string k_nearest(const std::vector<Point>& points, Point query, int k, std::vector<int>& nearest) try {
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setSortedResults(true);
  tree.setInputCloud(cloud_of(points));
  pcl::Indices found;
  std::vector<float> sq_dist;
  tree.nearestKSearch(pcl::PointXYZ(query.x, query.y, query.z), k, found, sq_dist);
  nearest.assign(found.begin(), found.end());
  return {};
} catch (const std::exception& e) {
  return std::string("PCL k-d tree: ") + e.what();
}

const Api kApi{&fit_plane, &k_nearest};

}  // namespace
}  // namespace twinrig::perception::pcl_ops

extern "C" __attribute__((visibility("default"))) const twinrig::perception::pcl_ops::Api* twinrig_pcl_ops_api() {
  return &twinrig::perception::pcl_ops::kApi;
}
