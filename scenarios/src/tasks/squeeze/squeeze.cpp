// The material paper's experiment (Hui et al., sec. IV): the rig program (apps::MaterialCharacterisation)
// squeezes a deformable object with the simulated Barrett hand and releases it, several times, and
// classifies its material from the simulated Kinect's frames; scored from the simulator's ground truth on
// the object's length along the squeeze axis (peak compression and residual deformation of every cycle)
// and its true class.
#include <algorithm>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "twinrig/apps/material_characterisation.hpp"
#include "output/plot.hpp"
#include "core/task.hpp"
#include "tasks/squeeze/squeeze_plant.hpp"
#include "twinrig/perception/random.hpp"

namespace twinrig::scenarios {
namespace {

class Squeeze : public Task {
 public:
  Squeeze(const Scenario& sc, sim::MujocoWorld& world)
      : task_(sc.squeeze), world_(world), plant_(sc.squeeze, sc.seed, world), seed_(sc.seed), rate_hz_(sc.camera.rate_hz) {
    rest_length_ = length();
  }

  void set_output(const std::filesystem::path& out_dir, bool record) override {
    program_ = std::make_unique<apps::MaterialCharacterisation>(task_.characterise, task_.controller, plant_.hand(), task_.characterise.enabled,
                                                                record ? out_dir / "contours.avi" : std::filesystem::path(), rate_hz_);
    if (record) program_->log_hand(out_dir / "hand_log.csv");
  }

  void on_frame(const perception::RgbdFrame& frame, const sim::SimulatedRgbdCamera& camera) override {
    const apps::MaterialTrials* trials = program().trials();
    if (!trials) return;
    if (!trials->started() && !fixation_) fixation_ = user_click(frame, camera);
    program_->on_frame(frame, *fixation_);
  }

  void frame_labels(nlohmann::ordered_json& labels) const override {
    const double l = length();
    labels["object_length_mm"] = 1e3 * l;  // along the squeeze axis
    labels["object_rest_length_mm"] = 1e3 * rest_length_;
    labels["compression_pct"] = 100.0 * (rest_length_ - l) / rest_length_;
    if (task_.kind) labels["material"] = std::string(perception::to_string(*task_.kind));
    labels["squeeze_cycle"] = program().controller().cycle();
    // The object's instances (its slices' bodies): the union of their masks is its true outline in the image.
    labels["object_instances"] = plant_.object().slices();
  }

  void before_step(long long step) override {
    if (step > 0) plant_.after_step();
    const double l = length();
    const int cycle = program().controller().cycle();
    if (cycle < task_.controller.cycles) {
      if (static_cast<int>(cycles_.size()) <= cycle) cycles_.push_back({l, l, l});
      Cycle& c = cycles_[cycle];
      c.min_length = std::min(c.min_length, l);
      c.end_length = l;
    }
    // Deepest contact between the object and anything else (MuJoCo contacts are soft: a little
    // penetration is how they carry force; much more would be an object crushed through a finger).
    const mjData* d = world_.data();
    const mjModel* m = world_.model();
    for (int k = 0; k < d->ncon; ++k) {
      const int b1 = m->geom_bodyid[d->contact[k].geom1], b2 = m->geom_bodyid[d->contact[k].geom2];
      const std::vector<int>& slices = plant_.object().slices();
      const bool object1 = std::find(slices.begin(), slices.end(), b1) != slices.end();
      const bool object2 = std::find(slices.begin(), slices.end(), b2) != slices.end();
      if (object1 != object2) max_penetration_ = std::max(max_penetration_, -d->contact[k].dist);
    }
    program_->control_step();
    plant_.hand().before_step();
    log_t_.push_back(world_.time());
    log_l_.push_back(1e3 * l);
  }

  void finish(std::map<std::string, double>& metrics, const std::filesystem::path& out,
              std::map<std::string, std::string>& outputs) override {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    double peak_max = 0, peak_min = 1e9, kept_min = 1e9, kept_max = -1e9;
    // A cycle is complete once the fingers touch the released object again.
    const control::SqueezeController& controller = program().controller();
    int done = 0;
    for (int i = 0; i < static_cast<int>(cycles_.size()); ++i)
      if (controller.cycle() > i + 1 || (controller.cycle() == i + 1 && controller.phase() != control::SqueezePhase::kClosing)) done = i + 1;
    for (int i = 0; i < static_cast<int>(cycles_.size()); ++i) {
      const Cycle& c = cycles_[i];
      // Peak and residual against the object's original length; the kept fraction is the trial's
      // own: of the compression this squeeze added, the part still there after its release.
      const double peak = 100.0 * (rest_length_ - c.min_length) / rest_length_;
      const double residual = 100.0 * (rest_length_ - c.end_length) / rest_length_;
      const double added = c.start_length - c.min_length;
      const double kept = added > 1e-6 * rest_length_ ? (c.start_length - c.end_length) / added : nan;
      const std::string p = "cycle_" + std::to_string(i + 1) + ".";
      metrics[p + "peak_compression_pct"] = peak;
      metrics[p + "residual_pct"] = residual;
      metrics[p + "kept_fraction"] = kept;
      if (i < done) {
        peak_max = std::max(peak_max, peak), peak_min = std::min(peak_min, peak);
        if (std::isfinite(kept)) kept_min = std::min(kept_min, kept), kept_max = std::max(kept_max, kept);
      }
    }
    metrics["squeeze.cycles_completed"] = done;
    metrics["squeeze.peak_compression_pct.max"] = done ? peak_max : nan;
    metrics["squeeze.peak_compression_pct.min"] = done ? peak_min : nan;
    metrics["squeeze.kept_fraction.min"] = kept_min < 1e9 ? kept_min : nan;
    metrics["squeeze.kept_fraction.max"] = kept_max > -1e9 ? kept_max : nan;
    // After the last release, fingers open (the final touch presses a little on a soft object).
    const double final_length = cycles_.empty() ? length() : cycles_.back().end_length;
    metrics["squeeze.residual_pct.final"] = 100.0 * (rest_length_ - final_length) / rest_length_;
    metrics["contact.max_penetration_mm"] = 1e3 * max_penetration_;
    program_->finish(metrics, labels_, timing_, out, outputs);
    if (const apps::MaterialTrials* trials = program_->trials()) {
      // Scoring: the program's classes against the object's true class.
      const perception::Material truth = *task_.kind;
      int correct = 0;
      for (int t = 0; t < trials->trials(); ++t) correct += trials->trial_class(t) == truth;
      metrics["material.trials_correct"] = correct;
      metrics["material.truth"] = static_cast<double>(truth);
      labels_["material.truth"] = std::string(perception::to_string(truth));
      metrics["material.recognised"] = trials->voted() == truth ? 1.0 : 0.0;
    }
    write_plot(out / "squeeze_length.png",
               {{"object length along the squeeze axis (ground truth)", "t [s]", "mm", {{"length", log_t_, log_l_, 0x1f77b4}}}});
    outputs["plot_length"] = "squeeze_length.png";
  }

 private:
  struct Cycle {
    double start_length, min_length, end_length;
  };
  double length() const { return plant_.object().length(); }

  void annotate(std::map<std::string, std::string>& labels, std::map<std::string, double>& timing) override {
    labels.insert(labels_.begin(), labels_.end());
    timing.insert(timing_.begin(), timing_.end());
  }

  // The paper's user clicks near the object's centre: the true centre of its top face projected into
  // the image, moved by a uniform random offset in a disc of `fixation_jitter` pixels (seeded).
  Eigen::Vector2d user_click(const perception::RgbdFrame& frame, const sim::SimulatedRgbdCamera& camera) const {
    const Eigen::Vector3d top = plant_.object().top_centre();
    double rc[9], pc[3];
    camera.renderer().camera_pose(rc, pc);
    const Eigen::Matrix3d r_wc = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rc);
    const Eigen::Vector2d centre = frame.intrinsics.project(r_wc.transpose() * (top - Eigen::Vector3d(pc[0], pc[1], pc[2])));
    perception::SplitMix64 rng(seed_ ^ 0x6669786174696f6eULL);  // "fixation"
    const double r = task_.characterise.fixation_jitter_px * std::sqrt(rng.uniform()), a = 2 * M_PI * rng.uniform();
    return centre + r * Eigen::Vector2d(std::cos(a), std::sin(a));
  }

  apps::MaterialCharacterisation& program() const {
    if (!program_) throw std::logic_error("squeeze task: the program is made by set_output(), before the first step");
    return *program_;
  }

  const SqueezeTask& task_;
  sim::MujocoWorld& world_;
  SqueezePlant plant_;  // the hand and the object's slices (their true length)
  double rest_length_ = 0, max_penetration_ = 0;
  std::vector<Cycle> cycles_;
  std::vector<double> log_t_, log_l_;
  std::uint64_t seed_;
  double rate_hz_;
  std::unique_ptr<apps::MaterialCharacterisation> program_;  // the rig program on the simulated hand and Kinect
  std::optional<Eigen::Vector2d> fixation_;  // the simulated user's click
  std::map<std::string, std::string> labels_;
  std::map<std::string, double> timing_;
};

}  // namespace

std::unique_ptr<Task> make_squeeze(const Scenario& sc, sim::MujocoWorld& world) {
  return std::make_unique<Squeeze>(sc, world);
}

}  // namespace twinrig::scenarios
