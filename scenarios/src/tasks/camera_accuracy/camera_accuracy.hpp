#pragma once
// Scorer of the camera_accuracy task: depth on a known plane per noise setting, and projection of
// known 3-D points. Ground truth comes from the model's geometry, not from the rendered depth.
#include <map>
#include <string>
#include <vector>

#include "twinrig/perception/rgbd_frame.hpp"
#include "twinrig/scenarios/scenario.hpp"
#include "core/task.hpp"
#include "twinrig/sim/rgbd_renderer.hpp"

namespace twinrig::scenarios {

class CameraAccuracyScorer : public Task {
 public:
  CameraAccuracyScorer(const Scenario& scenario, const sim::MujocoWorld& world);
  /// Scores one delivered frame against the truth rendered with it.
  void on_frame(const perception::RgbdFrame& frame, const sim::SimulatedRgbdCamera& camera) override;
  void finish(std::map<std::string, double>& metrics, const std::filesystem::path& out_dir,
              std::map<std::string, std::string>& outputs) override;

 private:
  struct Accumulator {
    double sum = 0, sum2 = 0, max_abs = 0, model_var = 0;
    long long valid = 0, total = 0;
  };
  const Scenario& scenario_;
  const sim::MujocoWorld& world_;
  int table_geom_;
  std::vector<int> marker_geoms_;
  std::vector<Accumulator> settings_;
  double projection_sum_ = 0, projection_max_ = 0;
  long long projection_count_ = 0;
  int markers_seen_first_frame_ = -1;
  long long frames_ = 0;
};

}  // namespace twinrig::scenarios
