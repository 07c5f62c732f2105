// What the rig subcommands (apps/cli: characterise, validate) take from twin scenarios and twin runs.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "cli/command.hpp"
#include "tasks/squeeze/squeeze_plant.hpp"
#include "twinrig/scenarios/runner.hpp"
#include "twinrig/sim/mujoco_world.hpp"

namespace twinrig::cli {
namespace {

namespace fs = std::filesystem;

// The twin's per-class outcome from a gesture_counting or card_recognition run's metrics: the
// confusion of the finger counts, or per rank the answer for each card: its rank, another rank (a wrong
// label on it) or none.
apps::ClassificationReport twin_report(const scenarios::Report& run, const std::string& task, const fs::path& folder) {
  apps::ClassificationReport r;
  r.task = task;
  r.source = (folder / "report.json").string();
  const auto metric = [&](const std::string& key) {
    const auto it = run.metrics.find(key);
    if (it == run.metrics.end()) throw std::runtime_error(r.source + ": the twin run reported no " + key);
    return it->second;
  };
  if (task == "gestures") {
    for (int k = 0; k <= 5; ++k)
      for (int c = 0; c <= 6; ++c) {
        const int n = static_cast<int>(metric("gesture.confusion.k" + std::to_string(k) + "_as_" + std::to_string(c)));
        for (int i = 0; i < n; ++i) r.cases.push_back({"render", std::to_string(k), c == 6 ? "6+" : std::to_string(c), {}});
      }
    return r;
  }
  for (const char* rank : {"K", "Q", "J"})
    for (const char* answer : {"K", "Q", "J", "none"}) {
      const int n = static_cast<int>(std::lround(metric(std::string("recognition.answer.") + rank + "_as_" + answer)));
      const std::string said = std::string(answer) == "none" ? std::string(apps::kNoAnswer) : apps::rank_name(answer);
      for (int i = 0; i < n; ++i) r.cases.push_back({"card", apps::rank_name(rank), said, {}});
    }
  return r;
}

// The twin's palm half-width as the counter measures it (distance-transform maximum x distance / focal
// length, 0.043-0.048 m over the scenario's renders): turns a measured palm radius into a distance.
constexpr double kTwinPalmRadiusM = 0.045;
constexpr double kWebcamFx640 = 554.0;
// The gap between neighbouring fingers' components the counter measures on the twin's renders against
// the hand's spread (seed 1 of the scenario: 18 deg at spread 0.5, 23.5 at 1.1).
constexpr double kGapAtNoSpreadDeg = 14.0, kGapPerSpreadDeg = 8.5;
constexpr double kPlainWallSpread = 30.0;  // levels: a border spread wider than this within a photo is clutter, not a wall  // the scenario's webcam at 640 px: 60 deg across

std::string number(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

// sRGB (0-255) to linear albedo (0-1), clamped to what a painted or skin surface reflects.
std::string linear_colour(const std::array<double, 3>& srgb) {
  std::string out = "[";
  for (int k = 0; k < 3; ++k) {
    const double c = srgb[k] / 255.0;
    const double lin = c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
    out += (k ? ", " : "") + number(std::clamp(lin, 0.02, 0.95));
  }
  return out + "]";
}

// The gesture_counting settings for a hand set's conditions: the webcam at the photos' size with the
// scenario's field of view, distances that give the measured palm radii, the palm where it is in the
// photos, the measured wall (plain, as a painted wall, little jitter) and skin, the share of bare arms,
// the fingers' spread from the gaps between them; no distractors before a plain wall.
std::vector<std::string> gesture_match_settings(const apps::HandSetConditions& c) {
  const double fx = kWebcamFx640 * c.width / 640.0, shorter = std::min(c.width, c.height);
  const auto distance = [&](double radius_fraction) { return std::clamp(fx * kTwinPalmRadiusM / (radius_fraction * shorter), 0.1, 3.0); };
  const double half_width_m = distance(c.palm_radius[1]) * 0.5 * c.width / fx;  // at the median distance
  std::vector<std::string> s = {"task.webcam.width=" + std::to_string(c.width), "task.webcam.height=" + std::to_string(c.height),
                                "task.webcam.fx=" + number(fx), "task.webcam.fy=" + number(fx),
                                "task.randomise.distance_min=" + number(distance(c.palm_radius[2])),
                                "task.randomise.distance_max=" + number(distance(c.palm_radius[0])),
                                "task.wall_colours=[" + linear_colour(c.wall_srgb) + "]", "task.randomise.wall_probability=1",
                                "task.skin_tones=[" + linear_colour(c.skin_srgb[0]) + ", " + linear_colour(c.skin_srgb[1]) + ", " +
                                    linear_colour(c.skin_srgb[2]) + "]",
                                "task.randomise.bare_arm_probability=" + number(c.skin_at_border),
                                "task.randomise.cut_probability=0",  // the measured placement already cuts what it cuts
                                "task.randomise.palm_height=" + number(c.palm_height),
                                "task.randomise.offset=" + number(std::min(0.3, c.palm_across * half_width_m)),
                                "task.randomise.background_jitter=0.02"};
  if (c.wall_spread < kPlainWallSpread) s.push_back("task.randomise.distractors_max=0");
  if (c.finger_gap_deg[0] > 0) {
    // The twin's spread that gives the measured gaps between neighbouring fingers' components.
    const auto spread = [](double gap_deg) { return std::clamp((gap_deg - kGapAtNoSpreadDeg) / kGapPerSpreadDeg, 0.3, 2.0); };
    s.push_back("task.randomise.spread_min=" + number(spread(c.finger_gap_deg[0])));
    s.push_back("task.randomise.spread_max=" + number(std::max(spread(c.finger_gap_deg[0]), spread(c.finger_gap_deg[2]))));
  }
  return s;
}

// The squeeze rig's simulated hand as a live program's hand: the scenario's world keeps up with the wall
// clock from the first command, each command held over the physics steps until the next (at least one;
// the object's springs and the divergence checks included), as a real hand moves on between samples.
class TwinSqueezeHand : public control::HandIO {
 public:
  explicit TwinSqueezeHand(const scenarios::Scenario& sc)
      : world_(*sim::cached_model(sc.model), sc.model, sc.timestep_s), plant_(sc.squeeze, sc.seed, world_) {}
  control::HandReading read() override { return plant_.hand().read(); }
  void write(const control::HandCommand& command) override {
    const auto now = std::chrono::steady_clock::now();
    if (!started_) start_ = now, started_ = true;
    const double wall = std::chrono::duration<double>(now - start_).count();
    plant_.hand().write(command);
    // At most kMaxSteps per command: on a machine too slow for real time the twin falls behind instead
    // of spending ever longer catching up.
    for (int n = 0; n == 0 || (n < kMaxSteps && world_.time() < wall); ++n) {
      plant_.hand().before_step();
      world_.step();
      plant_.after_step();
    }
  }

 private:
  static constexpr int kMaxSteps = 20;
  sim::MujocoWorld world_;
  scenarios::SqueezePlant plant_;
  bool started_ = false;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace

ScenarioHooks scenario_hooks() {
  const auto load = [](const ScenarioRef& ref) {
    scenarios::ScenarioOverrides o;
    o.overlays = ref.overlays;
    o.settings = ref.settings;
    return scenarios::load_scenario(ref.file, o);
  };
  const auto expect_task = [](const scenarios::Scenario& sc, const std::string& task) {
    const std::string want = task == "gestures" ? "gesture_counting" : "card_recognition";
    if (sc.task_type != want)
      throw std::runtime_error(sc.file.string() + ": task: expected a " + want + " scenario for --task " + task + ", got " + sc.task_type);
  };
  ScenarioHooks h;
  h.characterise_params = [load](const ScenarioRef& ref) -> apps::MaterialCharacterisationParams {
    const scenarios::Scenario sc = load(ref);
    if (sc.task_type != "squeeze" || !sc.squeeze.characterise.enabled)
      throw std::runtime_error(ref.file.string() + ": task: expected a squeeze scenario with a 'characterise' section");
    return sc.squeeze.characterise;
  };
  h.twin_hand = [load](const ScenarioRef& ref) -> TwinHand {
    const scenarios::Scenario sc = load(ref);
    if (sc.task_type != "squeeze") throw std::runtime_error(ref.file.string() + ": task: expected a squeeze scenario for --hand twin");
    try {
      return TwinHand{std::make_unique<TwinSqueezeHand>(sc), sc.squeeze.controller, 1.0 / sc.timestep_s};
    } catch (const sim::ModelError& e) {
      throw std::runtime_error(sc.file.string() + ": model: " + e.what());
    }
  };
  h.pick_and_place_params = [load](const ScenarioRef& ref) -> apps::CardPickAndPlaceParams {
    const scenarios::Scenario sc = load(ref);
    if (sc.task_type != "pick_and_place") throw std::runtime_error(ref.file.string() + ": task: expected a pick_and_place scenario");
    return sc.pick_and_place.program;
  };
  h.validation_params = [load, expect_task](const ScenarioRef& ref, const std::string& task) {
    const scenarios::Scenario sc = load(ref);
    expect_task(sc, task);
    return ValidationParams{sc.gesture_counting.perception, sc.card_recognition.database, sc.card_recognition.recognition};
  };
  h.twin_run = [load, expect_task](const ScenarioRef& ref, const std::string& task, const fs::path& out) {
    const scenarios::Scenario sc = load(ref);
    expect_task(sc, task);
    scenarios::RunOptions opt;
    opt.out_dir = out;
    opt.progress = ::isatty(STDERR_FILENO);
    const scenarios::Report run = scenarios::run_scenario(sc, opt);
    if (!run.error.empty()) throw std::runtime_error("the twin run failed: " + run.error);
    return twin_report(run, task, out);
  };
  h.gesture_match = gesture_match_settings;
  return h;
}


}  // namespace twinrig::cli
