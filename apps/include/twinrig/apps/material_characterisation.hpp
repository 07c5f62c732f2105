#pragma once
// The material characterisation program of the squeeze rig (Hui et al., sec. III and IV): the hand
// squeezes and releases the object several times, the contour tracker follows it on every Kinect frame,
// the contours bw0 / bw1 / bw2 of every squeeze-release trial are captured at the hand controller's phase
// changes, each trial is classified (sec. III-D), the grasp adapts to the class and the trials are
// voted. Runs only on what the devices deliver (the hand's HandIO readings, the Kinect's colour, depth
// and intrinsics) and the user's fixation point; it never sees the true material (the scenario's scorer
// compares its classes with the truth).
#include <array>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "twinrig/control/hand_io.hpp"
#include "twinrig/control/rig_log.hpp"
#include "twinrig/control/squeeze_controller.hpp"
#include "twinrig/perception/contour_tracker.hpp"
#include "twinrig/perception/rgbd_frame.hpp"
#include "twinrig/perception/rgbd_source.hpp"
#include "twinrig/perception/contour_dtw.hpp"

namespace twinrig::apps {

/// The program's parameters: how the tracked contour is prepared for the comparison, the tracker, the
/// classifier, and the grasp adapting to the material.
struct MaterialCharacterisationParams {
  /// Occluding edges and blocked rays marked, divided to the paper's pixel chain
  /// (perception::ContourTracker::outline).
  perception::OutlineParams outline;
  perception::ContourTrackerParams tracker;
  perception::MaterialClassifierParams classifier;
  /// The grasp adapting to the material (the paper's motivation): squeeze torque (N m) for the trials
  /// after one is classified as this class, e.g. a gentler squeeze for plastic objects.
  std::map<perception::Material, double> adapt_torque_nm;
};

class ContourVideo;

/// What the perception made of footage: the voted class (none if no trial was classified), each
/// trial's class and, for a trial without one, why not.
struct FootageCharacterisation {
  std::optional<perception::Material> voted;
  std::vector<std::optional<perception::Material>> trials;
  std::vector<std::string> reasons;  ///< per trial: empty when classified
  int frames = 0;                    ///< frames read
  double first_t = 0, last_t = 0;    ///< their first and last timestamps, s
};

/// Where characterise_footage shows its work: `out_dir` gets each trial's contour and DTW images, the
/// footage with the tracked contour (contours.avi) and report.json; empty: nothing is written.
struct FootageOutput {
  std::filesystem::path out_dir;
  std::string source_name;  ///< named in report.json
};

/// The material paper's perception on recorded footage, unchanged: every frame of `source` in order,
/// the user's click `fixation_px`, and for every trial the times (s, the footage's clock) of its bw0,
/// bw1 and bw2: each is taken from the first frame at or after its time (a live run reports its
/// frames' times as trial_N.initial_t, ...).
FootageCharacterisation characterise_footage(perception::RgbdSource& source, const MaterialCharacterisationParams& params,
                                             const Eigen::Vector2d& fixation_px,
                                             const std::vector<std::array<double, 3>>& capture_times,
                                             const FootageOutput& output = {});

/// The trials' perception, frame by frame: the tracked contour, each trial's bw0 / bw1 / bw2 when told
/// (capture()), the trial classified once it has all three, the vote. `params` must outlive it.
class MaterialTrials {
 public:
  /// `video`: a path for the footage with the tracked contour drawn over the colour frames, or empty.
  MaterialTrials(const MaterialCharacterisationParams& params, int trials, const std::filesystem::path& video, double rate_hz);
  ~MaterialTrials();

  /// A device frame; `fixation_px` is the user's click, used on the first frame only.
  void on_frame(const perception::RgbdFrame& frame, const Eigen::Vector2d& fixation_px);
  bool started() const { return tracker_.started(); }

  /// The latest frame's contour becomes trial `trial`'s initial (bw0), most deformed (bw1) or released
  /// (bw2) contour. A trial with all three is classified at once.
  enum class Stage { kInitial, kDeformed, kReleased };
  void capture(int trial, Stage stage);
  /// The class of trial `trial` once classified.
  std::optional<perception::Material> trial_class(int trial) const;
  /// Why trial `trial` has no class (empty once classified): a capture without a contour (no object
  /// selected at the click yet, or the tracker lost it), or the stages never captured.
  std::string unclassified_reason(int trial) const;
  int trials() const { return static_cast<int>(trials_.size()); }
  /// The vote over the classified trials (none while no trial is classified).
  std::optional<perception::Material> voted() const;

  /// The program's results: per trial its class, frame times and comparisons (metrics trial_N.*), the
  /// tracking figures (perception.*), material.trials_classified and material.class; its images
  /// (trial_N_contours.png, trial_N_dtw.png) and the contour video into `out_dir`.
  void finish(std::map<std::string, double>& metrics, std::map<std::string, std::string>& labels,
              std::map<std::string, double>& timing, const std::filesystem::path& out_dir,
              std::map<std::string, std::string>& outputs);

 private:
  struct Snapshot {
    perception::ColourImage colour;
    perception::Contour contour;
    std::vector<std::uint8_t> occluded;  // per contour point
    perception::ContourSequence sequence;
  };
  struct Trial {
    std::optional<Snapshot> stage[3];
    std::optional<perception::MaterialDecision> decision;
    double time[3] = {0, 0, 0};  // frame timestamp of each stage
    std::string failed;          // the first capture that found no contour, and why
  };

  const MaterialCharacterisationParams& params_;
  perception::ContourTracker tracker_;
  std::vector<Trial> trials_;
  Snapshot latest_;
  double latest_t_ = 0;
  Eigen::Vector2d fixation_ = Eigen::Vector2d::Zero();
  bool have_latest_ = false;
  std::string selection_error_;
  int frames_tracked_ = 0;
  double track_ms_sum_ = 0, track_ms_max_ = 0;
  std::size_t min_points_ = 0;
  std::unique_ptr<ContourVideo> video_;
  double rate_hz_;
};

/// The program on the rig, driven by the rig's clock: control_step() at the hand's control rate,
/// on_frame() for every Kinect frame. The hand squeezes under control::SqueezeController; bw0 is taken
/// when a squeeze starts (the fingers resting on the object), bw1 when the hold ends, bw2 when the
/// fingers rest on the released object again (the next squeeze's start, or the final touch); once a
/// trial is classified, the squeezes still to come use its class's torque (params.adapt_torque_nm,
/// first class only). `params` must outlive it.
class MaterialCharacterisation {
 public:
  /// `perceive`: false squeezes without the camera (no trials classified). `video`: as MaterialTrials.
  /// @throws std::invalid_argument from the controller's parameters.
  MaterialCharacterisation(const MaterialCharacterisationParams& params, const control::SqueezeParams& squeeze, control::HandIO& hand,
                           bool perceive, const std::filesystem::path& video, double rate_hz);

  /// Logs every control sample from now on to `file` (the hand log, control/rig_log.hpp: the reading
  /// and the command written). @throws std::runtime_error naming the file when it cannot be created.
  void log_hand(const std::filesystem::path& file);
  /// One hand controller sample: the captures due at the controller's last phase change, then read, step,
  /// write (and log).
  void control_step();
  /// A Kinect frame; `fixation_px` is the user's click (used until the object is selected).
  void on_frame(const perception::RgbdFrame& frame, const Eigen::Vector2d& fixation_px);
  /// Every squeeze-release cycle and the final touch are done, and the last trial's bw2 taken.
  bool done() const { return controller_.done() && last_phase_ == control::SqueezePhase::kDone; }

  const control::SqueezeController& controller() const { return controller_; }
  /// The trials' perception; null when the program squeezes without the camera.
  const MaterialTrials* trials() const { return trials_.get(); }
  /// The trial (1-based) after which the grasp adapted, 0 if it did not.
  int adapted_after() const { return adapted_after_; }

  /// The trials' results (MaterialTrials::finish) and the grasp's: grasp.adapted_after_trial,
  /// grasp.squeeze_torque_final (N m).
  void finish(std::map<std::string, double>& metrics, std::map<std::string, std::string>& labels,
              std::map<std::string, double>& timing, const std::filesystem::path& out_dir,
              std::map<std::string, std::string>& outputs);

 private:
  void capture_at_phase_change();  // last_phase_ is the phase that just ended
  void adapt_grasp(int trial);

  const MaterialCharacterisationParams& params_;
  control::HandIO& hand_;
  control::SqueezeController controller_;
  std::unique_ptr<MaterialTrials> trials_;
  control::SqueezePhase last_phase_ = control::SqueezePhase::kClosing;
  int adapted_after_ = 0;
  std::unique_ptr<control::RigLogWriter> hand_log_;
};

/// How a live run paces the program on real devices.
struct LiveRunParams {
  double control_rate_hz = 1000.0;  ///< control_step() calls per second (the hand's control rate)
  double max_duration_s = 60.0;     ///< a run not done by then stops (an error: the hand never finished)
};

/// What a live run did.
struct LiveRunResult {
  bool done = false;          ///< every squeeze cycle and the final touch finished in time
  int frames = 0;             ///< camera frames handed to the program
  double duration_s = 0.0;    ///< wall time of the run
  std::string camera_error;   ///< why the camera stopped early, if it did (the hand runs on regardless)
};

/// Runs the program on live devices: a camera thread hands every frame of `camera` to on_frame() (with
/// the user's click `fixation_px`) while this thread calls control_step() at the control rate on the
/// steady clock, until the program is done or max_duration_s has passed. The two threads take turns on
/// the program (a mutex: the program is not thread-safe). The camera's end (no further frame, or an
/// error) does not stop the squeezes.
LiveRunResult run_live(MaterialCharacterisation& program, perception::RgbdSource& camera, const Eigen::Vector2d& fixation_px,
                       const LiveRunParams& params = {});

/// The program run live (run_live) and its results shown as characterise_footage shows them: `output`'s
/// folder gets report.json (with the run's frames, duration and camera error), the trials' images and
/// the contour video; `program` must have been made with that folder's contours.avi (or none). The
/// classes and reasons are returned as for footage.
FootageCharacterisation characterise_live(MaterialCharacterisation& program, perception::RgbdSource& camera,
                                          const Eigen::Vector2d& fixation_px, const LiveRunParams& params, const FootageOutput& output);

}  // namespace twinrig::apps
