#include "rig_commands.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <map>
#include <cstdio>
#include <iostream>
#include <stdexcept>
#include <thread>

#include "twinrig/devices/kinect_source.hpp"
#include "twinrig/perception/card_enrolment.hpp"
#include "twinrig/devices/webcam.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/devices/xtion_source.hpp"
#include "twinrig/perception/tum_dataset.hpp"

namespace twinrig::cli {

namespace fs = std::filesystem;

namespace {

// The --grey option's conversion.
perception::CardGrey card_grey(const std::string& name) {
  return name == "luma" ? perception::CardGrey::kLuma : perception::CardGrey::kDarkestChannel;
}

// Reads recorded footage through the replay RgbdSource and prints what a perception client sees.
int replay_command(const fs::path& folder) {
  perception::TumReplaySource source(folder);
  const auto k = source.intrinsics();
  std::cout << folder.string() << ": " << source.size() << " frames, " << k.width << "x" << k.height << ", fx "
            << k.fx << " fy " << k.fy << " cx " << k.cx << " cy " << k.cy << ", depth "
            << (source.depth_format() == perception::DepthFormat::kRaw11 ? "raw11" : "metres") << "\n";
  double first = 0, last = 0;
  long long valid = 0, total = 0;
  double zsum = 0;
  int n = 0;
  while (auto f = source.next()) {
    if (n++ == 0) first = f->timestamp;
    last = f->timestamp;
    for (float z : perception::metric_depth(*f).data) {
      ++total;
      if (z > 0) ++valid, zsum += z;
    }
  }
  std::cout << "  " << n << " frames over " << last - first << " s; depth valid "
            << (total ? 100.0 * valid / total : 0.0) << " %, mean " << (valid ? zsum / valid : 0.0) << " m\n";
  return 0;
}

// A live device's frames for `duration_s` seconds, timestamps counted from its first frame (a device clock
// starts anywhere), so that --trial times are seconds into the take.
class LiveTake : public perception::RgbdSource {
 public:
  LiveTake(std::unique_ptr<perception::RgbdSource> device, double duration_s) : device_(std::move(device)), duration_s_(duration_s) {}
  std::optional<perception::RgbdFrame> next() override {
    auto f = device_->next();
    if (!f) return std::nullopt;
    if (!t0_) t0_ = f->timestamp;
    f->timestamp -= *t0_;
    if (f->timestamp > duration_s_) return std::nullopt;
    return f;
  }
  perception::CameraIntrinsics intrinsics() const override { return device_->intrinsics(); }

 private:
  std::unique_ptr<perception::RgbdSource> device_;
  double duration_s_;
  std::optional<double> t0_;
};

// Recorded frames delivered at the pace they were recorded (from the first frame), as the device gave
// them: a live program reads footage as it would read the camera.
class PacedReplay : public perception::RgbdSource {
 public:
  explicit PacedReplay(std::unique_ptr<perception::RgbdSource> recorded) : recorded_(std::move(recorded)) {}
  std::optional<perception::RgbdFrame> next() override {
    auto f = recorded_->next();
    if (!f) return std::nullopt;
    const auto now = std::chrono::steady_clock::now();
    if (!t0_) t0_ = f->timestamp, start_ = now;
    std::this_thread::sleep_until(start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                               std::chrono::duration<double>(f->timestamp - *t0_)));
    return f;
  }
  perception::CameraIntrinsics intrinsics() const override { return recorded_->intrinsics(); }

 private:
  std::unique_ptr<perception::RgbdSource> recorded_;
  std::optional<double> t0_;
  std::chrono::steady_clock::time_point start_;
};

// The source characterise reads: footage, a fakenect dump through the Kinect backend, or a live device.
// `take`: a live device's frames for --duration s with times from its first frame (footage mode);
// false: the device as it is (a live program runs until its hand is done).
std::unique_ptr<perception::RgbdSource> characterise_source(const RigCommands& c, bool take = true) {
  const int given = !c.characterise_folder.empty() + c.kinect + c.xtion + !c.fakenect_dump.empty();
  if (given != 1)
    throw std::runtime_error("characterise: give exactly one source: a footage folder, --kinect, --xtion or --fakenect DIR");
  if (!c.characterise_folder.empty()) return std::make_unique<perception::TumReplaySource>(c.characterise_folder);
  if (!c.fakenect_dump.empty()) {
    devices::KinectConfig k;
    k.fakenect_dump = c.fakenect_dump;
    k.timeout_s = c.device_timeout_s;
    return std::make_unique<devices::KinectSource>(k);
  }
  if (take && !(c.duration_s > 0))
    throw std::runtime_error("characterise --kinect / --xtion: --duration S (seconds of frames to take) is required");
  std::unique_ptr<perception::RgbdSource> device;
  if (c.kinect) {
    devices::KinectConfig k;
    k.timeout_s = c.device_timeout_s;
    device = std::make_unique<devices::KinectSource>(k);
  } else {
    devices::XtionConfig x;
    x.timeout_s = c.device_timeout_s;
    device = std::make_unique<devices::XtionSource>(x);
  }
  if (!take) return device;
  return std::make_unique<LiveTake>(std::move(device), c.duration_s);
}

std::string source_name(const RigCommands& c) {
  if (!c.characterise_folder.empty()) return c.characterise_folder.string();
  if (!c.fakenect_dump.empty()) return c.fakenect_dump.string();
  return c.kinect ? "kinect" : "xtion";
}

// Prints the trials' classes (or why not) and the vote; exit status 0 once a class is voted.
int print_characterisation(const apps::FootageCharacterisation& result, const std::string& name, const fs::path& out) {
  for (std::size_t i = 0; i < result.trials.size(); ++i)
    std::cout << "  trial " << i + 1 << "  "
              << (result.trials[i] ? std::string(perception::to_string(*result.trials[i])) : "not classified: " + result.reasons[i]) << "\n";
  std::cout << name << ": " << (result.voted ? perception::to_string(*result.voted) : "not classified") << " (" << result.frames
            << " frames) -> " << (out / "report.json").string() << "\n";
  return result.voted ? 0 : 1;
}

// The material program live: the hand squeezes (the twin's hand until a Barrett driver exists) while the
// source's frames arrive; the trials are taken at the hand's phases, not at --trial times.
int characterise_live_command(const RigCommands& c, const ScenarioHooks& hooks, const apps::MaterialCharacterisationParams& params) {
  if (c.hand != "twin") throw std::runtime_error("characterise --hand '" + c.hand + "': the hand backends are: twin (no Barrett driver in this build)");
  if (!hooks.twin_hand) throw std::runtime_error("characterise --hand twin: this build has no simulator");
  if (c.characterise_scenario.file.empty()) throw std::runtime_error("characterise --hand twin: --scenario squeeze.yaml (the twin's hand and the squeeze) is required");
  if (!c.trials.empty()) throw std::runtime_error("characterise --hand: the live program takes its trials at the hand's phases; give no --trial");
  TwinHand twin = hooks.twin_hand(c.characterise_scenario);
  const std::string name = source_name(c);
  const fs::path out = c.characterise_out.empty() ? fs::path("renders") / "characterise" / (fs::path(name).filename().string() + "_live") : c.characterise_out;
  apps::MaterialCharacterisation program(params, twin.squeeze, *twin.hand, true, out / "contours.avi", 30.0);
  fs::create_directories(out);
  program.log_hand(out / "hand_log.csv");
  std::unique_ptr<perception::RgbdSource> source = characterise_source(c, false);
  if (!c.kinect && !c.xtion) source = std::make_unique<PacedReplay>(std::move(source));
  apps::LiveRunParams live;
  live.control_rate_hz = twin.control_rate_hz;
  if (c.duration_s > 0) live.max_duration_s = c.duration_s;
  return print_characterisation(apps::characterise_live(program, *source, {c.click[0], c.click[1]}, live, {out, name + " (live, twin hand)"}),
                                name, out);
}

// The material program on recorded footage (e.g. a real Kinect's, in the TUM layout) or a device: the user's click,
// the trials' bw0 / bw1 / bw2 frame times; parameters from a squeeze scenario's task.characterise, or
// the paper's defaults.
int characterise_command(const RigCommands& c, const ScenarioHooks& hooks) {
  apps::MaterialCharacterisationParams params;
  if (!c.characterise_scenario.file.empty()) {
    if (!hooks.characterise_params) throw std::runtime_error("characterise --scenario: this build has no simulator scenarios");
    params = hooks.characterise_params(c.characterise_scenario);
  } else if (!c.characterise_scenario.settings.empty() || !c.characterise_scenario.overlays.empty()) {
    throw std::runtime_error("characterise: --set and --overlay need the squeeze scenario: give it with --scenario");
  }
  if (c.click.size() != 2) throw std::runtime_error("--click: expected U,V (pixels)");
  if (!c.hand.empty()) return characterise_live_command(c, hooks, params);
  if (c.trials.empty()) throw std::runtime_error("characterise: --trial T0,T1,T2 is required on footage (or --hand for a live run)");
  std::vector<std::array<double, 3>> times;
  for (const std::string& t : c.trials) {
    std::array<double, 3> x{};
    char a = 0, b = 0, rest = 0;
    if (std::sscanf(t.c_str(), "%lf%c%lf%c%lf%c", &x[0], &a, &x[1], &b, &x[2], &rest) != 5 || a != ',' || b != ',' ||
        !(x[0] <= x[1] && x[1] <= x[2]))
      throw std::runtime_error("--trial '" + t + "': expected T0,T1,T2 (s, bw0 <= bw1 <= bw2: initial, most deformed, released)");
    times.push_back(x);
  }
  const auto source = characterise_source(c);
  const std::string name = source_name(c);
  const fs::path out = c.characterise_out.empty() ? fs::path("renders") / "characterise" / fs::path(name).filename() : c.characterise_out;
  return print_characterisation(apps::characterise_footage(*source, params, {c.click[0], c.click[1]}, times, {out, name}), name, out);
}

// `twinrig cards enrol`: each photo's card found, rectified to a face and written as <label>.png; the photos
// where none is found are named with the reason. Exit status 0 when every photo gave a face.
int enrol_command(const RigCommands& c) {
  std::error_code ec;
  std::vector<fs::path> photos;
  for (const auto& e : fs::directory_iterator(c.enrol_photos, ec)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
    if (e.is_regular_file() && (ext == ".jpg" || ext == ".jpeg" || ext == ".png")) photos.push_back(e.path());
  }
  if (ec) throw std::runtime_error(c.enrol_photos.string() + ": cannot list the folder: " + ec.message());
  std::sort(photos.begin(), photos.end());
  if (photos.empty()) throw std::runtime_error(c.enrol_photos.string() + ": no JPEG or PNG photos");
  // Labels: a CSV of file,label, or the file names.
  std::map<std::string, std::string> label_of;
  const fs::path csv = !c.enrol_labels.empty() ? c.enrol_labels : c.enrol_photos / "labels.csv";
  if (fs::exists(csv, ec)) {
    for (const apps::LabelledFile& row : apps::read_labels_file(csv, c.enrol_photos)) {
      std::string label = row.label;
      if (label == "king" || label == "queen" || label == "jack" || label.size() == 1)
        label = std::string(1, static_cast<char>(std::toupper(static_cast<unsigned char>(label[0])))) + "_" + fs::path(row.file).stem().string();
      label_of[row.file] = label;
    }
  }
  const int width = c.enrol_width, height = static_cast<int>(std::lround(width * 88.0 / 63.0));
  fs::create_directories(c.enrol_out, ec);
  if (ec) throw std::runtime_error(c.enrol_out.string() + ": cannot create the database folder: " + ec.message());
  int written = 0;
  std::vector<std::string> missed;
  std::vector<perception::ColourImage> thumbnails;  // what the finder saw, for found.png
  for (const fs::path& photo : photos) {
    const std::string file = photo.filename().string();
    std::string label = photo.stem().string();
    if (!label_of.empty()) {
      const auto it = label_of.find(file);
      if (it == label_of.end()) continue;  // not listed: not a card of the deck
      label = it->second;
    }
    if (label.empty() || (label[0] != 'K' && label[0] != 'Q' && label[0] != 'J'))
      throw std::runtime_error(photo.string() + ": label '" + label + "' does not start with a court rank K, Q or J");
    std::string why;
    const perception::ColourImage image = perception::read_colour_image(photo);
    const auto outline = perception::find_card(image, {}, &why);
    thumbnails.push_back(perception::card_thumbnail(image, outline, 160));
    if (!outline) {
      std::cout << "  " << file << ": no card (" << why << ")\n";
      missed.push_back(file);
      continue;
    }
    perception::write_colour_png(c.enrol_out / (label + ".png"), perception::rectify_card(image, *outline, width, height));
    std::cout << "  " << file << " -> " << label << ".png (card " << std::lround(100 * outline->area_fraction) << " % of the photo)\n";
    ++written;
  }
  // found.png beside the database (not in it: the database reads every PNG of its folder): the thumbnails
  // eight a row, in the photos' order.
  const fs::path found = c.enrol_out.parent_path() / (c.enrol_out.filename().string() + "_found.png");
  if (!thumbnails.empty()) {
    int cell_h = 0;
    for (const auto& t : thumbnails) cell_h = std::max(cell_h, t.height);
    const int cols = std::min<int>(8, static_cast<int>(thumbnails.size()));
    const int rows = (static_cast<int>(thumbnails.size()) + cols - 1) / cols;
    perception::ColourImage mosaic(cols * 164, rows * (cell_h + 4), 3);
    std::fill(mosaic.data.begin(), mosaic.data.end(), std::uint8_t{255});
    for (std::size_t i = 0; i < thumbnails.size(); ++i) {
      const int x0 = static_cast<int>(i % cols) * 164 + 2, y0 = static_cast<int>(i / cols) * (cell_h + 4) + 2;
      const auto& t = thumbnails[i];
      for (int v = 0; v < t.height; ++v)
        for (int u = 0; u < t.width; ++u)
          for (int ch = 0; ch < 3; ++ch) mosaic.at(x0 + u, y0 + v, ch) = t.at(u, v, ch);
    }
    perception::write_colour_png(found, mosaic);
  }
  std::cout << c.enrol_out.string() << ": " << written << " faces from " << written + missed.size() << " photos"
            << (missed.empty() ? "" : ", " + std::to_string(missed.size()) + " without a card found") << "; what was found: " << found.string()
            << "\n";
  return missed.empty() && written > 0 ? 0 : 1;
}

// `twinrig cards`: the card program's perception on the rig's cameras, without the manipulator (there is
// no driver for its DAQ here): the survey frame's cards recognised and numbered left to right
// (cards_labelled.png, as the program draws them) and, with a webcam, one finger count choosing a card
// (gesture_1.png). Parameters from a pick_and_place scenario's task, or the program's defaults.
int cards_command(const RigCommands& c, const ScenarioHooks& hooks) {
  apps::CardPickAndPlaceParams params;
  if (!c.cards_scenario.file.empty()) {
    if (!hooks.pick_and_place_params) throw std::runtime_error("cards --scenario: this build has no simulator scenarios");
    params = hooks.pick_and_place_params(c.cards_scenario);
  } else if (!c.cards_scenario.settings.empty() || !c.cards_scenario.overlays.empty()) {
    throw std::runtime_error("cards: --set and --overlay need the pick_and_place scenario: give it with --scenario");
  }
  if (!c.cards_database.empty()) params.card_database = c.cards_database;
  if (params.card_database.empty()) throw std::runtime_error("cards: --database DIR (the card faces, <label>.png) is required");
  if (!c.grey.empty()) params.database_params.grey = card_grey(c.grey);
  const int given = !c.cards_footage.empty() + c.cards_xtion + c.cards_kinect;
  if (given != 1) throw std::runtime_error("cards: give exactly one source: a footage folder, --xtion or --kinect");
  if (c.webcam_index && !c.webcam_file.empty()) throw std::runtime_error("cards: give --webcam N or --webcam-file F, not both");
  const perception::CardDatabase db = perception::CardDatabase::load_folder(params.card_database, {}, params.database_params);

  std::unique_ptr<perception::RgbdSource> source;
  std::string name = c.cards_footage.string();
  int passed = 0;  // frames before the survey frame passed over unread
  if (!c.cards_footage.empty()) {
    auto replay = std::make_unique<perception::TumReplaySource>(c.cards_footage);
    passed = static_cast<int>(replay->skip(static_cast<std::size_t>(c.cards_frame)));
    source = std::move(replay);
  } else if (c.cards_xtion) {
    source = std::make_unique<devices::XtionSource>(devices::XtionConfig{});
    name = "xtion";
  } else {
    source = std::make_unique<devices::KinectSource>(devices::KinectConfig{});
    name = "kinect";
  }
  std::optional<perception::RgbdFrame> frame;
  for (int i = passed; i <= c.cards_frame; ++i)
    if (!(frame = source->next()))
      throw std::runtime_error(name + ": no frame " + std::to_string(c.cards_frame) + " (the source ended after " + std::to_string(i) + ")");
  const fs::path out = c.cards_out.empty() ? fs::path("renders") / "cards" : c.cards_out;
  const std::vector<perception::CardDetection> cards = apps::number_cards(perception::recognise_cards(frame->colour, db, params.recognition));
  perception::write_colour_png(out / "cards_labelled.png", apps::draw_card_labels(frame->colour, cards));
  std::cout << name << " frame " << c.cards_frame << ": " << cards.size() << (cards.size() == 1 ? " card" : " cards");
  for (std::size_t i = 0; i < cards.size(); ++i) std::cout << (i ? " " : ": ") << i + 1 << ":" << cards[i].label;
  std::cout << " -> " << (out / "cards_labelled.png").string() << "\n";
  if (!c.webcam_index && c.webcam_file.empty()) return 0;

  devices::WebcamConfig wc;
  if (c.webcam_index) wc.device_index = *c.webcam_index;
  wc.video_file = c.webcam_file;
  devices::Webcam webcam(wc);
  const std::optional<perception::ColourImage> view = webcam.capture();
  if (!view) throw std::runtime_error(webcam.name() + ": no frame");
  const perception::GestureResult g = perception::count_fingers(*view, params.gestures);
  perception::write_colour_png(out / "gesture_1.png", apps::draw_gesture(*view, g));
  const int numbered = static_cast<int>(std::min<std::size_t>(cards.size(), 5));
  std::cout << webcam.name() << ": counted " << g.fingers << " -> "
            << (g.fingers >= 1 && g.fingers <= numbered ? "card " + cards[static_cast<std::size_t>(g.fingers - 1)].label
                                                        : std::string("no numbered card (the program asks again)"))
            << ", " << (out / "gesture_1.png").string() << "\n";
  return g.fingers >= 1 && g.fingers <= numbered ? 0 : 1;
}

// `twinrig validate`: the unmodified perception over a labelled real folder; per-class rates, the
// confusion matrix, the worst cases and a mosaic of the misses.
int validate_command(const RigCommands& c, const ScenarioHooks& hooks) {
  if (c.task == "depth") {
    std::cout << apps::format_depth_report(apps::measure_depth_steps(c.validate_folder, c.focal_px, c.baseline_m, 8, perception::tum_depth_scale(c.validate_folder)));
    return 0;
  }
  ValidationParams params;
  const bool scenario = !c.validate_scenario.file.empty();
  if (scenario) {
    if (!hooks.validation_params) throw std::runtime_error("validate --scenario: this build has no simulator scenarios");
    params = hooks.validation_params(c.validate_scenario, c.task);
  } else if (c.twin || !c.validate_scenario.settings.empty() || !c.validate_scenario.overlays.empty()) {
    throw std::runtime_error("validate: --twin, --set and --overlay need the twin scenario: give it with --scenario");
  }
  const fs::path out = c.out.empty() ? fs::path("renders") / "validate" / (c.task + "_" + c.validate_folder.filename().string()) : c.out;
  apps::ClassificationReport r;
  if (c.task == "gestures") {
    r = apps::validate_gestures(c.validate_folder, params.gesture, c.masks ? out / "masks" : fs::path(), c.background);
  } else {
    if (c.database.empty()) throw std::runtime_error("validate --task cards: --database DIR (the card faces, <label>.png) is required");
    if (!c.grey.empty()) params.database.grey = card_grey(c.grey);
    r = apps::validate_cards(c.validate_folder, c.database, params.database, params.recognition);
  }
  std::optional<apps::ClassificationReport> twin;
  ScenarioRef twin_scenario = c.validate_scenario;
  if (c.match) {
    // The twin under the folder's conditions, measured from its images alone (docs/validation.md).
    if (c.task != "gestures") throw std::runtime_error("validate --match: only --task gestures measures a folder's conditions");
    if (!c.twin) throw std::runtime_error("validate --match: the matched twin runs with --twin");
    if (!hooks.gesture_match) throw std::runtime_error("validate --match: this build has no simulator scenarios");
    const apps::HandSetConditions conditions = apps::measure_hand_conditions(c.validate_folder, params.gesture, c.background);
    std::cout << apps::format_conditions(conditions) << "  matched twin:";
    for (const std::string& s : hooks.gesture_match(conditions)) {
      twin_scenario.settings.push_back(s);
      std::cout << " --set " << s;
    }
    std::cout << "\n";
  }
  if (c.twin) twin = hooks.twin_run(twin_scenario, c.task, out / "twin");
  std::cout << apps::format_report(r, twin ? &*twin : nullptr, c.worst);
  if (apps::write_miss_mosaic(r, c.validate_folder, out / "misses.png")) std::cout << "  mosaic of the misses -> " << (out / "misses.png").string() << "\n";
  return 0;
}

}  // namespace

void add_rig_commands(CLI::App& app, RigCommands& c, bool with_scenarios) {
  c.replay = app.add_subcommand("replay", "Replay recorded footage (TUM layout) through the RgbdSource interface");
  c.replay->add_option("folder", c.replay_folder, "footage folder")->required();

  c.characterise = app.add_subcommand("characterise", "The material paper's perception on footage or a device: class of each squeeze-release trial and the vote");
  c.characterise->add_option("footage", c.characterise_folder, "footage folder (TUM RGB-D layout with camera.yaml); or a device option");
  c.characterise->add_flag("--kinect", c.kinect, "frames from a Kinect v1 (libfreenect); needs --duration, --trial times from its first frame");
  c.characterise->add_flag("--xtion", c.xtion, "frames from an Xtion (OpenNI2); needs --duration, --trial times from its first frame");
  c.characterise->add_option("--fakenect", c.fakenect_dump, "a fakenect dump (fakenect-record, or twinrig run --record-format fakenect), "
                                                             "played through libfreenect's fakenect library into the Kinect backend");
  c.characterise->add_option("--duration", c.duration_s, "live devices: seconds of frames to take")->check(CLI::PositiveNumber);
  c.characterise->add_option("--device-timeout", c.device_timeout_s, "devices: seconds without a frame that make an error (default 3)")
      ->check(CLI::PositiveNumber);
  c.characterise->add_option("--click", c.click, "the user's fixation point U,V in pixels, on the object")->required()->delimiter(',')->expected(2);
  c.characterise->add_option("--trial", c.trials, "times T0,T1,T2 (s) of one trial's bw0, bw1, bw2, each taken from the first frame at "
                                                  "or after it (repeatable; footage and --duration takes)");
  c.characterise->add_option("--out", c.characterise_out, "folder for report.json, the trials' contour and DTW images and contours.avi "
                                                          "(default renders/characterise/<source>)");
  if (with_scenarios) {
    c.characterise->add_option("--scenario", c.characterise_scenario.file, "take the parameters from this squeeze scenario's task.characterise");
    c.characterise->add_option("--overlay", c.characterise_scenario.overlays, "with --scenario: YAML merged over it (repeatable)");
    c.characterise->add_option("--set", c.characterise_scenario.settings, "with --scenario: key.path=value (repeatable), e.g. task.controller.cycles=1");
    c.characterise->add_option("--hand", c.hand, "run the trials live with this hand: twin (the scenario's simulated hand in real time, "
                                                  "until a Barrett driver exists); the frames come from the source meanwhile")
        ->check(CLI::IsMember({"twin"}));
  }

  c.cards = app.add_subcommand("cards", "The card program's perception on the rig's cameras: the cards recognised and numbered, "
                                        "and with a webcam the finger count choosing one (no manipulator)");
  auto* k = c.cards;
  k->add_option("footage", c.cards_footage, "footage folder (TUM RGB-D layout); or --xtion / --kinect")->check(CLI::ExistingDirectory);
  k->add_flag("--xtion", c.cards_xtion, "the survey frame from an Xtion (OpenNI2)");
  k->add_flag("--kinect", c.cards_kinect, "the survey frame from a Kinect v1 (libfreenect)");
  k->add_option("--frame", c.cards_frame, "index of the survey frame in the source (default 0)")->check(CLI::NonNegativeNumber);
  k->add_option("--database", c.cards_database, "folder of card faces <label>.png (default: the scenario's card_database)")
      ->check(CLI::ExistingDirectory);
  k->add_option("--webcam", c.webcam_index, "count the operator's fingers on /dev/video<N>")->check(CLI::NonNegativeNumber);
  k->add_option("--webcam-file", c.webcam_file, "count the fingers on the first frame of this video or image")->check(CLI::ExistingFile);
  k->add_option("--grey", c.grey, "grey image for SURF: darkest_channel or luma (default: the scenario's, else darkest_channel)")
      ->check(CLI::IsMember({"luma", "darkest_channel"}));
  k->add_option("--out", c.cards_out, "output folder (default renders/cards)");
  c.cards_enrol = k->add_subcommand("enrol", "The user's own deck: the card found in each photo (one a photo), rectified, written as a "
                                             "card database (<label>.png) that validate, cards and the twin read");
  c.cards_enrol->add_option("photos", c.enrol_photos, "folder of photos (JPEG or PNG), one card each")->required()->check(CLI::ExistingDirectory);
  c.cards_enrol->add_option("--out", c.enrol_out, "the database folder to write")->required();
  c.cards_enrol->add_option("--labels", c.enrol_labels,
                            "CSV of file,label (label: a rank king / queen / jack or K / Q / J, or a face label such as KH); default: "
                            "the photos' labels.csv if there is one, else each file name (KH.jpg -> KH)")
      ->check(CLI::ExistingFile);
  c.cards_enrol->add_option("--face-width", c.enrol_width, "width of the faces written, px (height x 88 / 63; default 360)")
      ->check(CLI::Range(64, 2000));
  if (with_scenarios) {
    k->add_option("--scenario", c.cards_scenario.file, "take the parameters from this pick_and_place scenario's task")->check(CLI::ExistingFile);
    k->add_option("--overlay", c.cards_scenario.overlays, "with --scenario: YAML merged over it (repeatable)");
    k->add_option("--set", c.cards_scenario.settings, "with --scenario: key.path=value (repeatable), e.g. task.recognition.min_inliers=12");
  }

  c.validate = app.add_subcommand("validate", "Run the unmodified perception over a labelled real folder (labels.csv): per-class rates, confusion, misses");
  auto* v = c.validate;
  v->add_option("folder", c.validate_folder, "dataset folder with labels.csv (depth: TUM layout)")->required()->check(CLI::ExistingDirectory);
  v->add_option("--task", c.task, "gestures, cards or depth")->required()->check(CLI::IsMember({"gestures", "cards", "depth"}));
  v->add_option("--database", c.database, "cards: folder of card faces <label>.png (e.g. K + suit letter)")->check(CLI::ExistingDirectory);
  v->add_option("--out", c.out, "folder for misses.png (default renders/validate/<task>_<folder>)");
  v->add_option("--focal", c.focal_px, "depth: the infrared camera's focal length in px (default 591, Kinect v1)")->check(CLI::PositiveNumber);
  v->add_option("--baseline", c.baseline_m, "depth: projector-camera baseline in m (default 0.075)")->check(CLI::PositiveNumber);
  if (with_scenarios) {
    v->add_option("--scenario", c.validate_scenario.file, "take the perception parameters from this twin scenario (gesture_counting or card_recognition)")
        ->check(CLI::ExistingFile);
    v->add_flag("--twin", c.twin, "with --scenario: also run that twin scenario and print its rates beside the real ones");
    v->add_flag("--match", c.match, "gestures, with --twin: measure the folder's conditions from its images (size, wall, skin, hand "
                                    "scale) and run the twin under them");
    v->add_option("--overlay", c.validate_scenario.overlays, "with --scenario: YAML merged over it (repeatable)");
    v->add_option("--set", c.validate_scenario.settings, "with --scenario: key.path=value (repeatable), e.g. task.perception.intensity_min=0.02");
  }
  v->add_option("--grey", c.grey, "cards: grey image for SURF, darkest_channel (min(R,G,B)) or luma (default: the scenario's, "
                                   "else darkest_channel)")
      ->check(CLI::IsMember({"luma", "darkest_channel"}));
  v->add_flag("--masks", c.masks, "gestures: write the masks of every miss to <out>/masks/");
  v->add_option("--background", c.background, "gestures: the fixed camera's frame of the empty scene (the photos' size)")
      ->check(CLI::ExistingFile);
  v->add_option("--worst", c.worst, "misses listed (default 10)")->check(CLI::NonNegativeNumber);
}

std::optional<int> run_rig_command(const RigCommands& c, const ScenarioHooks& hooks) {
  if (*c.replay) return replay_command(c.replay_folder);
  if (*c.characterise) return characterise_command(c, hooks);
  if (*c.cards_enrol) return enrol_command(c);
  if (*c.cards) return cards_command(c, hooks);
  if (*c.validate) return validate_command(c, hooks);
  return std::nullopt;
}

}  // namespace twinrig::cli
