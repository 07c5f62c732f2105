#pragma once
// A scenario file: which world, which devices, which task, which pass criteria. Format in
// docs/scenario_format.md. Parsing validates everything up front; a bad file never starts a run.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <array>
#include <string>
#include <vector>

#include "twinrig/control/pneumatic_servo.hpp"
#include "twinrig/control/squeeze_controller.hpp"
#include "twinrig/perception/card_recognition.hpp"
#include "twinrig/perception/contour_dtw.hpp"
#include "twinrig/perception/contour_tracker.hpp"
#include "twinrig/apps/card_pick_and_place.hpp"
#include "twinrig/apps/material_characterisation.hpp"
#include "twinrig/perception/gesture.hpp"
#include "twinrig/sim/card_layout.hpp"
#include "twinrig/perception/hand_eye.hpp"
#include "twinrig/sim/elasto_plastic.hpp"
#include "twinrig/sim/pneumatic_cylinder.hpp"
#include "twinrig/sim/simulated_camera.hpp"

namespace YAML {
class Node;
}

namespace twinrig::scenarios {

/// A scenario file that does not follow the schema: the message reads "file:line: key: problem".
struct ScenarioError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// One pass criterion on a metric: min <= value <= max (either bound optional).
struct Criterion {
  std::string metric;
  std::optional<double> min, max;
};

/// A named sensor setting scored on the same rendered frames as the device's own.
struct NoiseSetting {
  std::string name;
  bool enabled = true;  ///< false: ideal depth
  sim::StructuredLightConfig sensor;
};

/// The camera-accuracy task: depth on a known plane and projection of known points.
struct CameraAccuracyTask {
  std::string table_geom;              ///< box geom whose top face is the reference plane
  std::vector<std::string> markers;    ///< geoms whose centres must land on their predicted pixels
  std::vector<NoiseSetting> noise_settings;
  int edge_margin_px = 3;              ///< table pixels this close to another geom are not scored
};

/// The pneumatic manipulator as a scenario drives it: its kinematic description, the DAQ rate, the
/// servo gains and the cylinders (task keys urdf, control_rate, gains, pneumatics, pressure_noise,
/// command_delay).
struct ManipulatorRig {
  std::filesystem::path urdf;                 ///< kinematic description read by control/
  double control_rate_hz = 1000.0;            ///< DAQ / controller rate (paper sec. 2.2: 1 kHz)
  control::PneumaticServoGains gains;
  sim::PneumaticCylinderParams cylinder;
  double pressure_noise_pa = 500.0;
  double command_delay_s = 0.0;               ///< from the controller's write to the valves
};

/// The manipulator-tracking task: the parallel-manipulator paper's test move under the pneumatic
/// servo at the DAQ rate, scored on per-axis and end-effector tracking error.
struct ManipulatorTrackingTask {
  ManipulatorRig rig;
  std::array<double, 3> start{-0.150, -0.100, -0.150};  ///< m, manipulator frame (paper sec. 6)
  std::array<double, 3> goal{0.0, 0.0, 0.0};
  double hold_before_s = 0.5;                 ///< hold at the start before the move
  double move_time_s = 2.0;                   ///< quintic move duration (paper sec. 6: 2 s)
};

/// The card pick-and-place task (parallel-manipulator paper sec. 6): the rig program
/// apps::CardPickAndPlace on the simulated manipulator, suction cup, Xtion and webcam, with the simulated
/// operator, scored from ground truth.
struct PickAndPlaceTask {
  ManipulatorRig rig;
  /// The program's parameters; its controller's (urdf, rate, gains, piston area) and the table height
  /// are taken from `rig` and the model when the run starts.
  apps::CardPickAndPlaceParams program;
  /// The card the operator wants at each pick (by its face, e.g. KD; one per program.places entry). The
  /// operator reads the label numbers perception drew on the recognised cards (Fig. 18) and shows that
  /// many fingers.
  std::vector<std::string> wanted;
  /// Per wish, what the operator shows first (picks[i].first_showing): that many fingers, before the
  /// wanted card's number at the showings after it; -1 = the number from the start. A slip (a fist while
  /// the hand comes up) that the program must ask again about, whatever the counter's accuracy.
  std::vector<int> first_showings;
  /// Cards laid on the table at random from the seed (labels of model bodies card_<label>); the rest
  /// stay where the model parks them.
  std::vector<std::string> cards_on_table;
  std::string webcam = "webcam";              ///< MJCF camera the operator's hand is shown to (task.webcam.name)
  sim::PhotometricConfig webcam_photometric;  ///< its photometric model (task.webcam.photometric); off by default
};

/// The squeeze task: the material paper's squeeze-release cycles of the Barrett hand on a deformable
/// object, scored from ground truth on compression and residual deformation along the squeeze axis.
/// The squeeze scenario's material characterisation: the rig program's parameters (apps/) and the
/// simulated user who clicks on the object.
struct CharacteriseTask : apps::MaterialCharacterisationParams {
  bool enabled = false;                  ///< a `characterise` section was given
  double fixation_jitter_px = 0.0;       ///< the user's click: true object centre + uniform jitter in a disc
};

/// Variation of a squeeze run drawn from the scenario's seed (the material paper's repetitions): the
/// object's placement in the hand and the lighting. Zero: none.
struct SqueezeRandomisation {
  double along_m = 0.0;      ///< object offset along its long axis (x), uniform in [-along, along]
  double across_m = 0.0;     ///< offset along the squeeze axis (y)
  double yaw_deg = 0.0;      ///< turn about the vertical
  double light = 0.0;        ///< relative change of every light's intensity, uniform in [-light, light]
};

struct SqueezeTask {
  sim::ElastoPlasticParams material;     ///< springs between the object's slices
  std::optional<perception::Material> kind;  ///< the object's true class (scores the recognition)
  bool rigid = false;                    ///< lock the slices together instead (wood block)
  std::array<double, 3> colour{0.9, 0.8, 0.1};  ///< object RGB, 0..1
  control::SqueezeParams controller;
  CharacteriseTask characterise;
  SqueezeRandomisation randomise;
};

/// Ranges the gesture_counting task draws every render's scene from (seeded by the scenario's seed).
struct GestureRandomisation {
  double distance_min_m = 0.40, distance_max_m = 0.80;  ///< palm centre in front of the webcam
  double offset_m = 0.05;        ///< palm centre shifted up to this along each image axis
  /// The palm centre's height in the image, a fraction of the half-image (+ up): below the centre, so that
  /// the fingers stay in the image (and never higher than keeps the fingertips in view).
  double palm_height = -0.25;
  double roll_deg = 35.0;        ///< turn about the viewing axis, uniform in [-roll, roll]
  double pitch_deg = 15.0;       ///< fingertips towards / away from the camera
  double yaw_deg = 20.0;         ///< turn about the fingers' axis
  double light = 0.3;            ///< every light's intensity times a factor in [1 - light, 1]
  double texture_probability = 0.5;  ///< share of renders with the checker-textured backdrop
  double background_jitter = 0.04;   ///< added to each flat backdrop colour component, uniform in [-j, j]; a wall's times 1 + 2 U[-j, j]
  int distractors_max = 6;       ///< skin-coloured discs on the backdrop, 0..max per render
  double distractor_radius_min_m = 0.015, distractor_radius_max_m = 0.045;
  double spread_min = 1.0, spread_max = 1.0;   ///< factor on the fingers' modelled spread (sim::OperatorHandStyle)
  double thumb_swing_min_deg = 0.0, thumb_swing_max_deg = 0.0;  ///< added to the extended thumb's swing
  double wall_probability = 0.0;  ///< share of renders with a painted-wall backdrop (a colour of wall_colours, texture gesture_wall)
  double back_probability = 0.0;  ///< share of renders showing the back of the hand (turned 180 deg about the fingers)
  double bare_arm_probability = 0.0;  ///< share of renders with a bare forearm (the sleeve in the skin's colour)
  /// Share of renders where a border cuts the hand: the palm low in the image, the wrist and palm into
  /// the bottom border, the fingertips still in view.
  double cut_probability = 0.0;
  double thumb_over_fingers_probability = 0.0;  ///< share of folded thumbs over the curled fingers, not across the palm
};

/// The gesture_counting task: the parallel-manipulator paper's finger counting (sec. 4) on webcam
/// renders of the operator's hand showing k = 0..5 fingers, scored against the true k.
struct GestureCountingTask {
  std::string camera = "webcam";       ///< MJCF camera of the webcam
  perception::CameraIntrinsics intrinsics;  ///< 640 x 480 pinhole, no distortion
  int renders = 240;                   ///< k cycles through 0..5 in shuffled blocks of six
  int settle_steps = 5;                ///< physics steps between posing the hand and the render
  double colour_noise = 2.0;           ///< webcam pixel noise, standard deviation in 8-bit levels
  sim::PhotometricConfig photometric;  ///< the webcam's photometric model (task.webcam.photometric); off by default
  bool shadows = false;                ///< shadows of the lights that cast them (task.webcam.shadows)
  std::vector<std::array<double, 3>> skin_tones;   ///< hand colours (linear RGB 0..1), light to dark
  std::vector<std::array<double, 3>> backgrounds;  ///< backdrop colours
  std::vector<std::array<double, 3>> wall_colours; ///< painted-wall colours (randomise.wall_probability)
  std::vector<std::array<double, 3>> sleeve_colours;  ///< colours of the operator's sleeve, one drawn per render
  GestureRandomisation randomise;
  perception::GestureParams perception;
  int mosaic_tiles = 24;               ///< renders shown in gesture_mosaic.png (the first ones)
  int mosaic_columns = 6;
};

/// The card-recognition task (parallel-manipulator paper, sec. 3 and 6): cards laid out at random poses
/// on the manipulator's table, one layout per camera frame, recognised with SURF + RANSAC against the
/// card database and scored from the true card poses (docs/cards.md).
struct CardRecognitionTask {
  std::filesystem::path faces;               ///< folder of the reference faces <label>.png
  /// Folder of face images <label>.png printed on the model's cards (sim::set_card_faces), e.g. a real card
  /// design; empty: the model's own textures.
  std::filesystem::path printed_faces;
  std::vector<std::string> labels;           ///< cards that may be laid out (each must be in the model and the folder)
  int layouts = 20;                          ///< layouts, one per camera frame after the first
  int cards_min = 3, cards_max = 4;          ///< cards per layout, uniform in [min, max]
  sim::CardLayoutParams area;                ///< card area, yaw range, gap
  double colour_noise = 2.0;                 ///< std of Gaussian noise added to every colour value (8-bit levels)
  perception::CardDatabaseParams database;
  perception::CardRecognitionParams recognition;
};

struct Scenario {
  std::filesystem::path file;          ///< the scenario file itself
  std::string name;
  std::uint64_t seed = 0;
  std::filesystem::path model;         ///< resolved against the scenario file's folder
  double duration_s = 1.0;
  double timestep_s = 0.002;
  sim::GlBackend renderer = sim::GlBackend::osmesa;  ///< the GL provider of every camera of the run
  bool has_camera = false;             ///< a `camera` section was given
  sim::SimulatedCameraConfig camera;
  std::string task_type;
  CameraAccuracyTask camera_accuracy;
  ManipulatorTrackingTask manipulator_tracking;
  PickAndPlaceTask pick_and_place;
  SqueezeTask squeeze;
  GestureCountingTask gesture_counting;
  CardRecognitionTask card_recognition;
  std::vector<Criterion> criteria;

  /// Names of the metrics the task will report (criteria must name one of them).
  std::vector<std::string> metric_names() const;
};

/// Changes applied to a scenario file before validation: overlay files (YAML mappings merged over the
/// scenario, nested keys replacing the scenario's) and then single `key.path=value` settings (the value
/// is YAML: a number, a string, a list).
struct ScenarioOverrides {
  std::vector<std::filesystem::path> overlays;
  std::vector<std::string> settings;
  bool empty() const { return overlays.empty() && settings.empty(); }
};

/// Throws ScenarioError "file:line: key: the key is given twice (first on line N)" for any mapping of the
/// YAML document (at any depth) that names a key twice: YAML parsers keep one silently; and
/// "file:line: a key must be a name, ..." for a key that is a list, a mapping or null.
void reject_duplicate_keys(const YAML::Node& node, const std::string& file);

/// Loads and validates a scenario. @throws ScenarioError "file:line: key: what was expected"; with
/// overrides the file reads "file (with overrides)" and a line may refer to an overlay file.
Scenario load_scenario(const std::filesystem::path& file, const ScenarioOverrides& overrides = {});

}  // namespace twinrig::scenarios
