#pragma once
// The subcommands of `twinrig` that the rig programs need and that build without the simulator:
// replay (recorded footage), characterise (the material program on footage), validate (perception on
// labelled real recordings). The simulator build adds its own subcommands and, through ScenarioHooks,
// parameters taken from twin scenarios and twin runs beside the real ones.
#include <CLI/CLI.hpp>

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "twinrig/apps/card_pick_and_place.hpp"
#include "twinrig/apps/material_characterisation.hpp"
#include "twinrig/apps/validation.hpp"

namespace twinrig::cli {

/// A twin scenario named on the command line with its --overlay files and --set changes.
struct ScenarioRef {
  std::filesystem::path file;
  std::vector<std::filesystem::path> overlays;
  std::vector<std::string> settings;
};

/// Perception parameters of a validation, from the defaults or a twin scenario.
struct ValidationParams {
  perception::GestureParams gesture;
  perception::CardDatabaseParams database;
  perception::CardRecognitionParams recognition;
};

/// A hand for the material program with the squeeze it runs (ScenarioHooks::twin_hand).
struct TwinHand {
  std::unique_ptr<control::HandIO> hand;
  control::SqueezeParams squeeze;
  double control_rate_hz = 1000.0;
};

/// What only the simulator build can do; an empty function means "not in this build".
struct ScenarioHooks {
  /// The material program's parameters from a squeeze scenario's task.characterise.
  std::function<apps::MaterialCharacterisationParams(const ScenarioRef&)> characterise_params;
  /// The squeeze rig's hand of a squeeze scenario's twin (sim::SimulatedHand on its world, kept on the
  /// wall clock), the squeeze the program runs and the control rate (1 / the scenario's timestep): the
  /// hand backend of a live run until a Barrett driver exists.
  std::function<TwinHand(const ScenarioRef&)> twin_hand;
  /// The card program's parameters of a pick_and_place scenario's task.
  std::function<apps::CardPickAndPlaceParams(const ScenarioRef&)> pick_and_place_params;
  /// The perception parameters of a gesture_counting or card_recognition scenario for `task`.
  std::function<ValidationParams(const ScenarioRef&, const std::string& task)> validation_params;
  /// Runs the twin scenario into `out` and returns its per-class outcome for `task`.
  std::function<apps::ClassificationReport(const ScenarioRef&, const std::string& task, const std::filesystem::path& out)> twin_run;
  /// The gesture_counting scenario's settings (key=value) that reproduce a hand set's measured conditions.
  std::function<std::vector<std::string>(const apps::HandSetConditions&)> gesture_match;
};

/// The options of the rig subcommands, filled by CLI11.
struct RigCommands {
  CLI::App* replay = nullptr;
  std::filesystem::path replay_folder;

  CLI::App* characterise = nullptr;
  std::filesystem::path characterise_folder;  // footage (TUM layout); or one of the device sources below
  bool kinect = false, xtion = false;         // a live Kinect v1 (libfreenect) / Xtion (OpenNI2)
  std::filesystem::path fakenect_dump;        // a fakenect dump played through libfreenect's fakenect library
  double duration_s = 0;                      // live devices: seconds of frames to take
  double device_timeout_s = 3.0;              // devices: no frame within this is an error
  std::vector<double> click;
  std::vector<std::string> trials;
  ScenarioRef characterise_scenario;
  std::filesystem::path characterise_out;
  std::string hand;  // characterise --hand: the live run's hand backend (twin)

  CLI::App* cards = nullptr;
  std::filesystem::path cards_footage;        // footage (TUM layout), or --xtion / --kinect
  bool cards_xtion = false, cards_kinect = false;
  int cards_frame = 0;                        // which frame of the source is the survey frame
  std::filesystem::path cards_database;
  std::optional<int> webcam_index;            // --webcam N: /dev/videoN
  std::filesystem::path webcam_file;          // --webcam-file F: a video or image
  std::filesystem::path cards_out;
  ScenarioRef cards_scenario;
  CLI::App* cards_enrol = nullptr;            // cards enrol: the user's own deck from photos
  std::filesystem::path enrol_photos, enrol_out, enrol_labels;
  int enrol_width = 360;

  CLI::App* validate = nullptr;
  std::filesystem::path validate_folder;
  std::string task;
  std::filesystem::path database, out;
  double focal_px = 591.0;  // the Kinect v1's infrared camera (docs/camera_model.md)
  double baseline_m = 0.075;
  int worst = 10;
  std::string grey;  // cards, validate --task cards: grey conversion (luma, darkest_channel); empty: the scenario's or the library default
  bool masks = false, twin = false, match = false;
  std::filesystem::path background;  ///< validate --background: the empty scene
  ScenarioRef validate_scenario;
};

/// Adds replay, characterise, cards and validate to `app`; `with_scenarios` adds the options that need a twin
/// scenario (--scenario, --set, --overlay, --twin).
void add_rig_commands(CLI::App& app, RigCommands& c, bool with_scenarios);

/// Runs the rig subcommand that was parsed, if any (its exit status); throws on bad input.
std::optional<int> run_rig_command(const RigCommands& c, const ScenarioHooks& hooks);

}  // namespace twinrig::cli
