#pragma once
// The card pick-and-place program of the parallel-manipulator rig (paper sec. 6): hand-eye calibration
// with the red marker (sec. 5.3), the cards recognised by SURF and RANSAC (sec. 3) and numbered as in its
// Fig. 18, the operator's finger count choosing each card (sec. 4), the card's position from the Xtion's
// raw depth (sec. 5.2) mapped by the calibration, quintic moves (eq. 19) under the pneumatic servo, the
// suction cup, and placement at the targets. It runs on device interfaces only: the manipulator, the
// suction cup, the Xtion's frames, the webcam and the operator; it never learns which card was wanted or
// where the cards truly lie (the scenario's scorer does).
#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "twinrig/control/card_operator_io.hpp"
#include "twinrig/control/manipulator_controller.hpp"
#include "twinrig/control/rig_log.hpp"
#include "twinrig/control/manipulator_io.hpp"
#include "twinrig/control/parallel_kinematics.hpp"
#include "twinrig/control/pneumatic_servo.hpp"
#include "twinrig/control/suction_io.hpp"
#include "twinrig/perception/card_recognition.hpp"
#include "twinrig/perception/colour_camera.hpp"
#include "twinrig/perception/gesture.hpp"
#include "twinrig/perception/hand_eye.hpp"
#include "twinrig/perception/rgbd_frame.hpp"

namespace twinrig::apps {

/// The hand-eye calibration (paper sec. 5.3): the end effector visits `poses`, the Xtion finds the red
/// marker at each and eq. 17 is solved.
struct HandEyeCalibrationParams {
  std::vector<std::array<double, 3>> poses;   ///< end-effector points, m, manipulator frame (paper: ten)
  double move_time_s = 0.8;                   ///< quintic move between poses
  double settle_s = 0.4;                      ///< rest before the frame is taken
  std::array<double, 3> marker_offset{0.065, 0.0375, 0.0};  ///< marker centre from the end-effector point, m
  double marker_radius_m = 0.010;
  perception::HandEyeMethod method = perception::HandEyeMethod::kLeastSquares;
};

/// The program's parameters: the rig's controller, the calibration, the moves and where each pick goes.
struct CardPickAndPlaceParams {
  std::filesystem::path urdf;                 ///< the manipulator's kinematic description
  double control_rate_hz = 1000.0;            ///< rate control_step() is called at (paper sec. 2.2: 1 kHz)
  control::PneumaticServoGains gains;
  double piston_area_m2 = 0.0;                ///< the cylinders' piston area (the servo's force model)
  double table_z_m = 0.0;                     ///< height of the table surface, m, manipulator frame
  HandEyeCalibrationParams calibration;
  std::array<double, 3> park{-0.15, 0.20, -0.05};  ///< end effector out of the camera's view of the cards, m
  double move_time_s = 1.0;                   ///< each transfer move
  double approach_height_m = 0.05;            ///< above a card / target before descending
  double descend_time_s = 0.5;
  double settle_s = 0.3;                      ///< rest before the guarded descent and before the release
  double search_depth_m = 0.008;              ///< guarded descent below the expected face before giving up
  double search_speed_m_s = 0.01;             ///< guarded descent speed
  double vacuum_wait_s = 0.3;                 ///< longest wait for the vacuum switch
  double release_wait_s = 0.3;
  /// One pick per entry: where the chosen card goes (its centre x, y on the table, m).
  std::vector<std::array<double, 2>> places;
  std::filesystem::path card_database;        ///< folder of card face PNGs <label>.png
  perception::CardDatabaseParams database_params;
  perception::CardRecognitionParams recognition;  ///< how the survey frame's cards are read
  perception::GestureParams gestures;
  /// Times the operator is asked to show a wish when the count names no card to pick (0, more than the
  /// cards numbered, or a card already placed): the first showing included.
  int gesture_attempts = 3;
};

/// The calibration routine: plans the visits of the calibration poses on the manipulator's path, takes
/// the marker's camera position from the first frame after each rest and its end-effector position from
/// the encoders, then fits H (eq. 17).
class HandEyeCalibrationRun {
 public:
  /// Appends the visits to `path`. @throws std::invalid_argument with fewer than 4 poses.
  HandEyeCalibrationRun(const HandEyeCalibrationParams& params, control::CartesianPath& path);
  /// A frame; `end_effector_m` is the measured end-effector point at its time. Returns true once every
  /// pose has had its frame (the fit, if any, is then made).
  bool on_frame(const perception::RgbdFrame& frame, const Eigen::Vector3d& end_effector_m);
  bool done() const { return next_pose_ >= capture_after_.size(); }
  /// Pairs found (marker seen with depth) and the fits (none if fewer than 4 pairs or degenerate).
  std::size_t points() const { return cam_points_.size(); }
  const std::optional<perception::HandEyeFit>& fit() const { return fit_; }
  const std::optional<perception::HandEyeFit>& rigid_fit() const { return rigid_fit_; }

 private:
  const HandEyeCalibrationParams& params_;
  std::vector<double> capture_after_;
  std::size_t next_pose_ = 0;
  std::vector<Eigen::Vector3d> cam_points_, ee_points_;
  std::optional<perception::HandEyeFit> fit_, rigid_fit_;
};

/// The cards of a survey frame numbered as the paper's Fig. 18 does: left to right in the image.
std::vector<perception::CardDetection> number_cards(std::vector<perception::CardDetection> cards);
/// `colour` with each card's outline and "<number> <label>" drawn on it.
perception::ColourImage draw_card_labels(const perception::ColourImage& colour, const std::vector<perception::CardDetection>& numbered);

/// The webcam's view with the finger count ("counted N") and the palm circle drawn on it (gesture_<i>.png).
perception::ColourImage draw_gesture(const perception::ColourImage& view, const perception::GestureResult& g);

/// One pick as the program saw it.
struct PickRecord {
  int fingers_counted = 0;                     ///< the operator's answer as counted on the webcam
  std::string card;                            ///< the card the count chose ("" = none)
  std::optional<Eigen::Vector3d> estimate;     ///< card face centre from depth + hand-eye, m (none: not located)
  Eigen::Vector2d target = Eigen::Vector2d::Zero();  ///< where it goes, m
  bool held = false;                           ///< the vacuum switch closed during the guarded descent
  double pick_z = 0.0;                         ///< end-effector height when it closed, m
  bool released = false;                       ///< the switch opened again over the target
};

/// The program, driven by the rig's clock: control_step() at the control rate, on_frame() for every
/// Xtion frame. @throws std::invalid_argument naming the parameter (e.g. "places[1]") when a point is
/// outside the manipulator's workspace or there are fewer than 4 calibration poses; the card database's
/// errors as perception::CardDatabase::load_folder throws them.
class CardPickAndPlace {
 public:
  CardPickAndPlace(const CardPickAndPlaceParams& params, control::ManipulatorIO& manipulator, control::SuctionIO& suction,
                   perception::ColourCamera& webcam, control::CardOperatorIO& person);
  ~CardPickAndPlace();

  /// Images (cards_labelled.png, gesture_<i>.png) go to `out_dir` as they are made; empty: none.
  void set_output(const std::filesystem::path& out_dir);

  /// One controller sample: read the manipulator, servo along the planned path, run the pick sequence.
  void control_step();
  /// Logs every control sample from now on to `file` (the manipulator log, control/rig_log.hpp).
  /// @throws std::runtime_error naming the file when it cannot be created.
  void log_manipulator(const std::filesystem::path& file);
  /// Closes the log. @throws std::runtime_error naming it on a write failure.
  void close_manipulator_log() {
    if (log_) log_->close();
  }
  /// One Xtion frame: the calibration marker while calibrating, the card survey when parked after it.
  void on_frame(const perception::RgbdFrame& frame);

  enum class Phase { kCalibrating, kSurvey, kApproach, kSearch, kPlace, kRelease, kFinished };
  Phase phase() const { return phase_; }
  const control::ParallelManipulatorGeometry& geometry() const { return geometry_; }

  const HandEyeCalibrationRun& calibration() const { return calibration_; }
  /// Whether the survey frame was taken, and the cards it found numbered left to right (Fig. 18).
  bool surveyed() const { return surveyed_; }
  const std::vector<perception::CardDetection>& cards() const { return cards_; }
  /// Index of the pick in progress (or last), -1 before the first.
  int current_pick() const { return static_cast<int>(picks_.size()) - 1; }
  const std::vector<PickRecord>& picks() const { return picks_; }
  /// Images written: name -> file name in the output folder.
  const std::map<std::string, std::string>& images() const { return images_; }

 private:
  void calibration_frame(const perception::RgbdFrame& frame);
  void survey(const perception::RgbdFrame& frame);
  void next_pick();
  int read_gesture(std::size_t index);
  void advance();
  void save_image(const std::string& name, const perception::ColourImage& rgb);
  bool pickable(int count) const;

  const CardPickAndPlaceParams& params_;
  control::ManipulatorIO& manipulator_;
  control::SuctionIO& suction_;
  perception::ColourCamera& webcam_;
  control::CardOperatorIO& person_;
  control::ParallelManipulatorGeometry geometry_;
  control::ManipulatorController controller_;
  std::unique_ptr<control::RigLogWriter> log_;
  control::CartesianPath path_;
  HandEyeCalibrationRun calibration_;
  perception::CardDatabase database_;
  std::filesystem::path out_dir_;
  std::map<std::string, std::string> images_;
  double now_ = 0.0;
  Eigen::Vector3d measured_ = Eigen::Vector3d::Zero();
  Phase phase_ = Phase::kCalibrating;

  double survey_after_ = 0.0;
  bool surveyed_ = false;
  std::optional<perception::RgbdFrame> survey_frame_;
  std::vector<perception::CardDetection> cards_;

  std::vector<PickRecord> picks_;
  double search_from_ = 0, search_until_ = 0, place_at_ = 0, release_until_ = 0;
};

}  // namespace twinrig::apps
