#include "twinrig/scenarios/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>
#include <set>
#include <sstream>

#include "core/model_checks.hpp"
#include "twinrig/sim/mujoco_world.hpp"
#include "core/yaml_paths.hpp"

namespace twinrig::scenarios {
namespace {

// Reads one YAML mapping against a schema: every key must be asked for exactly by name; keys left
// over at the end are unknown and reported with their line.
class Section {
 public:
  // `lines`: report line numbers (off when overrides are merged in: their lines are not the file's).
  Section(const std::string& file, YAML::Node node, std::string path, bool lines = true)
      : file_(file), node_(node), path_(std::move(path)), lines_(lines) {
    if (!node_.IsMap()) fail(node_, path_.empty() ? "the file must be a mapping of keys" : "expected a mapping of keys");
  }

  [[noreturn]] void fail(const YAML::Node& at, const std::string& what) const {
    fail_at(at.Mark().line, what);
  }
  [[noreturn]] void fail_at(int line, const std::string& what) const {
    std::ostringstream msg;
    msg << file_;
    if (line >= 0 && lines_) msg << ":" << line + 1;
    msg << ": " << (path_.empty() ? "" : path_ + ": ") << what;
    throw ScenarioError(msg.str());
  }
  [[noreturn]] void fail_key(const std::string& key, const std::string& what) const {
    const YAML::Node n = node_[key];
    std::ostringstream msg;
    msg << file_;
    if (lines_) msg << ":" << (n ? n.Mark().line : node_.Mark().line) + 1;
    msg << ": " << full(key) << ": " << what;
    throw ScenarioError(msg.str());
  }

  bool has(const std::string& key) const { return static_cast<bool>(node_[key]); }
  YAML::Node raw(const std::string& key) {
    used_.insert(key);
    return node_[key];
  }
  std::string full(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  Section section(const std::string& key, bool required = false) {
    used_.insert(key);
    YAML::Node n = node_[key];
    if (!n) {
      if (required) fail_at(node_.Mark().line, "missing required key '" + full(key) + "'");
      return Section(file_, YAML::Node(YAML::NodeType::Map), full(key), lines_);
    }
    return Section(file_, n, full(key), lines_);
  }

  double number(const std::string& key, std::optional<double> fallback, double lo, double hi,
                bool lo_open = false) {
    used_.insert(key);
    const YAML::Node n = node_[key];
    if (!n) {
      if (!fallback) fail_at(node_.Mark().line, "missing required key '" + full(key) + "'");
      return *fallback;
    }
    double v;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v))
      fail_key(key, "expected a number, got " + describe(n));
    if (v < lo || v > hi || (lo_open && v == lo)) {
      std::ostringstream r;
      r << "value " << v << " out of range: expected " << (lo_open ? "> " : ">= ") << lo << " and <= " << hi;
      fail_key(key, r.str());
    }
    return v;
  }
  std::int64_t integer(const std::string& key, std::optional<std::int64_t> fallback, std::int64_t lo,
                       std::int64_t hi) {
    used_.insert(key);
    const YAML::Node n = node_[key];
    if (!n) {
      if (!fallback) fail_at(node_.Mark().line, "missing required key '" + full(key) + "'");
      return *fallback;
    }
    long long v;
    if (!n.IsScalar() || !YAML::convert<long long>::decode(n, v))
      fail_key(key, "expected an integer, got " + describe(n));
    if (v < lo || v > hi)
      fail_key(key, "value " + std::to_string(v) + " out of range: expected " + std::to_string(lo) + ".." + std::to_string(hi));
    return v;
  }
  bool boolean(const std::string& key, bool fallback) {
    used_.insert(key);
    const YAML::Node n = node_[key];
    if (!n) return fallback;
    bool v;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) fail_key(key, "expected true or false, got " + describe(n));
    return v;
  }
  std::string text(const std::string& key, std::optional<std::string> fallback) {
    used_.insert(key);
    const YAML::Node n = node_[key];
    if (!n) {
      if (!fallback) fail_at(node_.Mark().line, "missing required key '" + full(key) + "'");
      return *fallback;
    }
    if (!n.IsScalar() || n.Scalar().empty()) fail_key(key, "expected a non-empty string, got " + describe(n));
    return n.Scalar();
  }
  std::string choice(const std::string& key, std::optional<std::string> fallback, const std::vector<std::string>& options) {
    const std::string v = text(key, fallback);
    for (const auto& o : options)
      if (v == o) return v;
    std::string list;
    for (const auto& o : options) list += (list.empty() ? "" : ", ") + o;
    fail_key(key, "'" + v + "' is not one of: " + list);
  }
  std::vector<std::string> strings(const std::string& key) {
    used_.insert(key);
    const YAML::Node n = node_[key];
    std::vector<std::string> out;
    if (!n) return out;
    if (!n.IsSequence()) fail_key(key, "expected a list of strings, got " + describe(n));
    for (const auto& e : n) {
      if (!e.IsScalar() || e.Scalar().empty()) fail(e, full(key) + ": expected a list of strings");
      out.push_back(e.Scalar());
    }
    return out;
  }

  /// A list of three numbers, each within [-limit, limit].
  std::array<double, 3> point(const std::string& key, std::array<double, 3> fallback, double limit) {
    used_.insert(key);
    const YAML::Node n = node_[key];
    if (!n) return fallback;
    if (!n.IsSequence() || n.size() != 3) fail_key(key, "expected a list of three numbers [x, y, z]");
    std::array<double, 3> out{};
    for (std::size_t i = 0; i < 3; ++i) {
      if (!n[i].IsScalar() || !YAML::convert<double>::decode(n[i], out[i]) || !std::isfinite(out[i]))
        fail_key(key, "element " + std::to_string(i) + " is not a number");
      if (std::abs(out[i]) > limit) fail_key(key, "element " + std::to_string(i) + " out of range: expected |value| <= " + std::to_string(limit));
    }
    return out;
  }

  /// A list of [r, g, b] colours, each component in [0, 1]; `fallback` when the key is absent.
  std::vector<std::array<double, 3>> colours(const std::string& key, const std::vector<std::array<double, 3>>& fallback) {
    used_.insert(key);
    const YAML::Node n = node_[key];
    if (!n) return fallback;
    if (!n.IsSequence() || n.size() == 0) fail_key(key, "expected a non-empty list of [r, g, b] colours");
    std::vector<std::array<double, 3>> out;
    for (std::size_t e = 0; e < n.size(); ++e) {
      const YAML::Node c = n[e];
      if (!c.IsSequence() || c.size() != 3) fail(c, full(key) + ": element " + std::to_string(e) + ": expected [r, g, b]");
      std::array<double, 3> rgb{};
      for (std::size_t i = 0; i < 3; ++i)
        if (!c[i].IsScalar() || !YAML::convert<double>::decode(c[i], rgb[i]) || !(rgb[i] >= 0.0 && rgb[i] <= 1.0))
          fail(c, full(key) + ": element " + std::to_string(e) + ": components must be numbers in [0, 1]");
      out.push_back(rgb);
    }
    return out;
  }

  /// A required list of two numbers [x, y], each within [-limit, limit].
  std::array<double, 2> point2(const std::string& key, double limit) {
    used_.insert(key);
    const YAML::Node n = node_[key];
    if (!n || !n.IsSequence() || n.size() != 2) fail_key(key, "expected a list of two numbers [x, y]");
    std::array<double, 2> out{};
    for (std::size_t i = 0; i < 2; ++i)
      if (!n[i].IsScalar() || !YAML::convert<double>::decode(n[i], out[i]) || !std::isfinite(out[i]) || std::abs(out[i]) > limit)
        fail_key(key, "element " + std::to_string(i) + " is not a number within +-" + std::to_string(limit));
    return out;
  }

  /// A list of points [x, y, z], each element within [-limit, limit].
  std::vector<std::array<double, 3>> points(const std::string& key, double limit) {
    used_.insert(key);
    const YAML::Node n = node_[key];
    if (!n || !n.IsSequence()) fail_key(key, "expected a list of points [x, y, z]");
    std::vector<std::array<double, 3>> out;
    for (const auto& e : n) {
      std::array<double, 3> p{};
      if (!e.IsSequence() || e.size() != 3) fail(e, full(key) + ": expected [x, y, z]");
      for (std::size_t i = 0; i < 3; ++i)
        if (!e[i].IsScalar() || !YAML::convert<double>::decode(e[i], p[i]) || !std::isfinite(p[i]) || std::abs(p[i]) > limit)
          fail(e, full(key) + ": element " + std::to_string(i) + " is not a number within +-" + std::to_string(limit));
      out.push_back(p);
    }
    return out;
  }

  /// Every key not asked for is an error (typos must not be silently ignored).
  void finish() const {
    for (const auto& kv : node_) {
      const std::string key = kv.first.as<std::string>();
      if (!used_.count(key)) {
        std::ostringstream msg;
        msg << file_;
        if (lines_) msg << ":" << kv.first.Mark().line + 1;
        msg << ": unknown key '" << full(key) << "'";
        throw ScenarioError(msg.str());
      }
    }
  }
  const YAML::Node& node() const { return node_; }
  const std::string& path() const { return path_; }

 private:
  std::string file_;
  YAML::Node node_;
  std::string path_;
  std::set<std::string> used_;
  bool lines_ = true;
};

// True when every character of `s` is a letter, a digit or one of `extra`.
bool is_identifier(const std::string& s, std::string_view extra) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [&](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || extra.find(c) != std::string_view::npos;
  });
}

// Existence tests that answer false, not throw, for a path the system refuses (e.g. a name too long).
bool path_exists(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::exists(p, ec);
}
bool folder_exists(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_directory(p, ec);
}

// The manipulator keys shared by every task that drives it.
void read_manipulator_rig(Section& t, const std::filesystem::path& file, double timestep_s, ManipulatorRig& rig) {
  const std::string urdf = t.text("urdf", std::nullopt);
  rig.urdf = std::filesystem::path(urdf).is_absolute() ? std::filesystem::path(urdf) : file.parent_path() / urdf;
  if (!path_exists(rig.urdf)) t.fail_key("urdf", "URDF file '" + rig.urdf.string() + "' does not exist");
  rig.control_rate_hz = t.number("control_rate", rig.control_rate_hz, 0.0, 100000.0, true);
  if (rig.control_rate_hz * timestep_s > 1.0 + 1e-9)
    t.fail_key("control_rate", "control rate exceeds the physics rate (1 / physics.timestep)");
  rig.pressure_noise_pa = t.number("pressure_noise", rig.pressure_noise_pa, 0.0, 1e5);
  Section g = t.section("gains");
  control::PneumaticServoGains& k = rig.gains;
  k.kp = g.number("kp", k.kp, 0.0, 1e6);
  k.ki = g.number("ki", k.ki, 0.0, 1e8);
  k.kv = g.number("kv", k.kv, 0.0, 1e5);
  k.kvff = g.number("kvff", k.kvff, 0.0, 1e5);
  k.kaff = g.number("kaff", k.kaff, 0.0, 1e4);
  k.kf = g.number("kf", k.kf, 0.0, 10.0);
  k.dead_zone_comp = g.number("dead_zone_comp", k.dead_zone_comp, 0.0, 5.0);
  k.integral_limit = g.number("integral_limit", k.integral_limit, 0.0, 1.0);
  k.velocity_filter_hz = g.number("velocity_filter_hz", k.velocity_filter_hz, 0.0, 1e4, true);
  k.pressure_highpass_hz = g.number("pressure_highpass_hz", k.pressure_highpass_hz, 0.0, 1e3, true);
  g.finish();
  Section p = t.section("pneumatics");
  sim::PneumaticCylinderParams& c = rig.cylinder;
  c.supply_pressure = p.number("supply_pressure", c.supply_pressure, 1.5e5, 1.2e6);
  c.coulomb_friction = p.number("coulomb_friction", c.coulomb_friction, 0.0, 500.0);
  c.static_friction = p.number("static_friction", c.static_friction, 0.0, 500.0);
  if (c.static_friction < c.coulomb_friction) p.fail_key("static_friction", "must not be below coulomb_friction");
  c.spool_time_constant = p.number("spool_time_constant", c.spool_time_constant, 0.0, 1.0, true);
  c.dead_volume_1 = c.dead_volume_2 = p.number("dead_volume", c.dead_volume_1, 0.0, 1e-3, true);
  p.finish();
}

sim::StructuredLightConfig read_sensor(Section& s, sim::StructuredLightConfig c) {
  c.baseline_m = s.number("baseline", c.baseline_m, -1.0, 1.0);
  c.quantise_disparity = s.boolean("quantise_disparity", c.quantise_disparity);
  c.disparity_step_px = s.number("disparity_step", c.disparity_step_px, 0.0, 10.0, true);
  c.ir_focal_px = s.number("ir_focal", c.ir_focal_px, 0.0, 5000.0);
  c.axial_noise = s.boolean("axial_noise", c.axial_noise);
  c.lateral_noise = s.boolean("lateral_noise", c.lateral_noise);
  c.grazing_holes = s.boolean("grazing_holes", c.grazing_holes);
  c.max_incidence_deg = s.number("max_incidence_deg", c.max_incidence_deg, 0.0, 90.0, true);
  c.shadows = s.boolean("shadows", c.shadows);
  c.range_limits = s.boolean("range_limits", c.range_limits);
  c.min_range_m = s.number("min_range", c.min_range_m, 0.0, 100.0);
  c.max_range_m = s.number("max_range", c.max_range_m, 0.0, 100.0, true);
  if (c.min_range_m >= c.max_range_m) s.fail_key("max_range", "must be greater than min_range");
  return c;
}

// The photometric colour model of a camera: an optional preset, then any of its keys overridden. A
// photometric section switches the model on unless it says `enabled: false`.
sim::PhotometricConfig read_photometric(Section& p) {
  sim::PhotometricConfig c;
  if (p.has("preset")) c = sim::photometric_preset(p.choice("preset", std::nullopt, sim::photometric_preset_names()));
  c.enabled = p.boolean("enabled", true);
  c.blur = p.boolean("blur", c.blur);
  c.blur_sigma_px = p.number("blur_sigma", c.blur_sigma_px, 0.0, 20.0);
  c.vignetting = p.boolean("vignetting", c.vignetting);
  c.vignetting_strength = p.number("vignetting_strength", c.vignetting_strength, 0.0, 1.0);
  c.exposure = p.number("exposure", c.exposure, 0.0, 100.0, true);
  c.analog_gain = p.number("analog_gain", c.analog_gain, 1.0, 64.0);
  c.auto_exposure = p.boolean("auto_exposure", c.auto_exposure);
  c.ae_target = p.number("ae_target", c.ae_target, 0.0, 0.99, true);
  c.ae_speed = p.number("ae_speed", c.ae_speed, 0.0, 1.0, true);
  c.exposure_min = p.number("exposure_min", c.exposure_min, 0.0, 100.0, true);
  c.exposure_max = p.number("exposure_max", c.exposure_max, 0.0, 100.0, true);
  if (c.exposure_max < c.exposure_min) p.fail_key("exposure_max", "must not be below exposure_min");
  c.noise = p.boolean("noise", c.noise);
  c.full_well_e = p.number("full_well", c.full_well_e, 1.0, 1e7);
  c.read_noise_e = p.number("read_noise", c.read_noise_e, 0.0, 1e4);
  c.quantise_raw = p.boolean("quantise_raw", c.quantise_raw);
  c.adc_bits = static_cast<int>(p.integer("adc_bits", c.adc_bits, 8, 16));
  c.white_balance = p.boolean("white_balance", c.white_balance);
  const std::array<double, 3> wb = p.point("white_balance_gains", c.white_balance_gains, 8.0);
  for (std::size_t i = 0; i < 3; ++i)
    if (!(wb[i] > 0)) p.fail_key("white_balance_gains", "element " + std::to_string(i) + " must be > 0");
  c.white_balance_gains = wb;
  c.bayer = p.boolean("bayer", c.bayer);
  static const char* kPatterns[] = {"rggb", "bggr", "grbg", "gbrg"};
  const std::string pattern = p.choice("pattern", kPatterns[static_cast<int>(c.pattern)], {"rggb", "bggr", "grbg", "gbrg"});
  for (int i = 0; i < 4; ++i)
    if (pattern == kPatterns[i]) c.pattern = static_cast<sim::BayerPattern>(i);
  c.demosaic = p.choice("demosaic", c.demosaic == sim::DemosaicMethod::kBilinear ? "bilinear" : "edge_aware",
                        {"bilinear", "edge_aware"}) == "bilinear"
                   ? sim::DemosaicMethod::kBilinear
                   : sim::DemosaicMethod::kEdgeAware;
  c.tone_curve = p.boolean("tone_curve", c.tone_curve);
  c.tone_contrast = p.number("tone_contrast", c.tone_contrast, -1.0, 1.0);
  c.tone_knee = p.number("tone_knee", c.tone_knee, 0.0, 1.0, true);
  c.tone_knee_slope = p.number("tone_knee_slope", c.tone_knee_slope, 0.0, 1.0, true);
  c.jpeg = p.boolean("jpeg", c.jpeg);
  c.jpeg_quality = static_cast<int>(p.integer("jpeg_quality", c.jpeg_quality, 1, 100));
  p.finish();
  return c;
}

}  // namespace

std::vector<std::string> Scenario::metric_names() const {
  std::vector<std::string> names;
  if (task_type == "camera_accuracy") {
    for (const auto& s : camera_accuracy.noise_settings)
      for (const char* m : {"mean_error_mm", "std_mm", "model_std_mm", "std_ratio", "max_abs_error_mm",
                            "valid_fraction", "pixels"})
        names.push_back("table_depth." + s.name + "." + m);
    for (const char* m : {"projection.max_error_px", "projection.mean_error_px", "projection.markers_seen",
                          "frames.captured", "frames.dropped", "frames.scored"})
      names.push_back(m);
  } else if (task_type == "squeeze") {
    for (const char* m : {"squeeze.cycles_completed", "squeeze.peak_compression_pct.max", "squeeze.peak_compression_pct.min",
                          "squeeze.kept_fraction.min", "squeeze.kept_fraction.max", "squeeze.residual_pct.final",
                          "contact.max_penetration_mm"})
      names.push_back(m);
    for (int i = 1; i <= squeeze.controller.cycles; ++i)
      for (const char* m : {"peak_compression_pct", "residual_pct", "kept_fraction"})
        names.push_back("cycle_" + std::to_string(i) + "." + m);
    if (squeeze.characterise.enabled) {
      for (const char* m : {"material.recognised", "material.class", "material.truth", "material.trials_classified",
                            "material.trials_correct", "perception.selection_ok", "perception.frames_tracked",
                            "perception.contour_points.min", "perception.fixation_u", "perception.fixation_v",
                            "grasp.adapted_after_trial", "grasp.squeeze_torque_final"})
        names.push_back(m);
      for (int i = 1; i <= squeeze.controller.cycles; ++i)
        for (const char* m : {"class", "initial_t", "deformed_t", "released_t", "initial_vs_deformed.score", "initial_vs_deformed.longest_run",
                              "initial_vs_released.score", "initial_vs_released.longest_run",
                              "deformed_vs_released.score", "deformed_vs_released.longest_run"})
          names.push_back("trial_" + std::to_string(i) + "." + m);
    }
  } else if (task_type == "gesture_counting") {
    for (const char* m : {"gesture.accuracy", "gesture.renders", "gesture.correct", "gesture.hand_found_fraction",
                          "gesture.palm_radius_px.min", "gesture.palm_radius_px.max", "gesture.distractors_shown",
                          "gesture.components_rejected", "gesture.pose_error_rad.max"})
      names.push_back(m);
    for (int k = 0; k <= 5; ++k) {
      names.push_back("gesture.accuracy_k" + std::to_string(k));
      for (int c = 0; c <= 6; ++c) names.push_back("gesture.confusion.k" + std::to_string(k) + "_as_" + std::to_string(c));
    }
    for (std::size_t t = 0; t < gesture_counting.skin_tones.size(); ++t)
      names.push_back("gesture.accuracy_tone" + std::to_string(t));
  } else if (task_type == "card_recognition") {
    for (const char* m : {"recognition.rate", "recognition.rate_K", "recognition.rate_Q", "recognition.rate_J",
                          "recognition.cards", "recognition.cards_K", "recognition.cards_Q", "recognition.cards_J",
                          "recognition.missed", "recognition.wrong_labels", "recognition.false_detections",
                          "centre_error_px.mean", "centre_error_px.max", "corner_error_px.max", "card_short_side_px.min",
                          "layouts.scored", "frames.captured", "frames.dropped"})
      names.push_back(m);
  } else if (task_type == "pick_and_place") {
    for (const char* m : {"hand_eye.poses_used", "hand_eye.rms_residual_mm", "hand_eye.max_residual_mm", "hand_eye.rotation_error_deg",
                          "hand_eye.translation_error_mm", "hand_eye.mapping_error_mm.max", "hand_eye.rms_residual_rigid_mm",
                          "cards.on_table", "cards.recognised", "cards.wrong_label", "cards.missed", "cards.centre_error_px.max",
                          "gesture.correct", "gesture.shown", "selection.correct", "localisation.error_mm.max", "localisation.error_mm.mean",
                          "picks.attempted", "picks.held", "placement.error_mm.max", "placement.error_mm.mean", "placement.placed"})
      names.push_back(m);
    for (std::size_t i = 1; i <= pick_and_place.wanted.size(); ++i)
      for (const char* m : {"localisation_error_mm", "placement_error_mm", "fingers_counted"})
        names.push_back("pick_" + std::to_string(i) + "." + m);
  } else if (task_type == "manipulator_tracking") {
    for (const char* axis : {"a", "b", "c"})
      for (const char* m : {"rms_error_mm", "max_error_mm"}) names.push_back(std::string("axis_") + axis + "." + m);
    for (const char* m : {"end_effector.rms_error_mm", "end_effector.max_error_mm", "end_effector.final_error_mm",
                          "end_effector_true.rms_error_mm", "end_effector_true.max_error_mm",
                          "valve.saturated_fraction", "controller.steps"})
      names.push_back(m);
  }
  return names;
}

namespace {

// Deep merge: mappings merge key by key, anything else replaces.
void merge_into(YAML::Node target, const YAML::Node& overlay) {
  for (const auto& kv : overlay) {
    const std::string key = kv.first.as<std::string>();
    if (kv.second.IsMap() && target[key] && target[key].IsMap())
      merge_into(target[key], kv.second);
    else
      target[key] = kv.second;
  }
}

}  // namespace

void reject_duplicate_keys(const YAML::Node& node, const std::string& file) {
  if (node.IsSequence()) {
    for (const auto& item : node) reject_duplicate_keys(item, file);
    return;
  }
  if (!node.IsMap()) return;
  std::map<std::string, int> seen;  // key -> line (1-based)
  for (const auto& kv : node) {
    const int line = kv.first.Mark().line + 1;
    if (!kv.first.IsScalar())
      throw ScenarioError(file + ":" + std::to_string(line) + ": a key must be a name, got " +
                          (kv.first.IsSequence() ? "a list" : kv.first.IsMap() ? "a mapping" : "nothing"));
    const auto [it, fresh] = seen.emplace(kv.first.Scalar(), line);
    if (!fresh)
      throw ScenarioError(file + ":" + std::to_string(line) + ": " + kv.first.Scalar() + ": the key is given twice (first on line " +
                          std::to_string(it->second) + "); which one counts would be a guess");
    reject_duplicate_keys(kv.second, file);
  }
}

namespace {

void apply_overrides(YAML::Node& root, const std::string& f, const ScenarioOverrides& o) {
  for (const auto& path : o.overlays) {
    YAML::Node overlay;
    try {
      overlay = YAML::LoadFile(path.string());
    } catch (const YAML::BadFile&) {
      throw ScenarioError(path.string() + ": cannot read overlay file");
    } catch (const YAML::Exception& e) {
      throw ScenarioError(path.string() + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
    }
    if (!overlay.IsMap()) throw ScenarioError(path.string() + ": an overlay must be a mapping of scenario keys");
    reject_duplicate_keys(overlay, path.string());
    merge_into(root, overlay);
  }
  for (const std::string& setting : o.settings) {
    const auto eq = setting.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ScenarioError(f + ": --set '" + setting + "': expected key.path=value");
    const std::string path = setting.substr(0, eq);
    YAML::Node value;
    try {
      value = YAML::Load(setting.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      throw ScenarioError(f + ": --set '" + setting + "': the value is not valid YAML: " + e.msg);
    }
    reject_duplicate_keys(value, f + ": --set '" + setting + "': the value");
    try {
      set_key(root, path, value);
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(f + ": --set '" + setting + "': " + e.what());
    }
  }
}

}  // namespace

Scenario load_scenario(const std::filesystem::path& file, const ScenarioOverrides& overrides) {
  const std::string f = file.string() + (overrides.empty() ? "" : " (with overrides)");
  if (!path_exists(file)) throw ScenarioError(file.string() + ": no such scenario file");
  if (folder_exists(file)) throw ScenarioError(file.string() + ": is a folder, not a scenario file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::Exception& e) {
    std::ostringstream msg;
    msg << file.string() << ":" << e.mark.line + 1 << ": YAML syntax error: " << e.msg;
    throw ScenarioError(msg.str());
  }
  if (!root || root.IsNull()) throw ScenarioError(f + ": the file is empty");
  reject_duplicate_keys(root, file.string());
  if (!overrides.empty()) {
    if (!root.IsMap()) throw ScenarioError(f + ": the file must be a mapping of keys");
    apply_overrides(root, f, overrides);
  }

  Scenario sc;
  sc.file = file;
  Section top(f, root, "", overrides.empty());
  sc.name = top.text("name", std::nullopt);
  if (!is_identifier(sc.name, "_.-"))
    top.fail_key("name", "'" + sc.name + "' may contain only letters, digits, '_', '-' and '.'");
  sc.seed = static_cast<std::uint64_t>(top.integer("seed", std::nullopt, 0, std::numeric_limits<std::int64_t>::max()));
  const std::string model = top.text("model", std::nullopt);
  sc.model = std::filesystem::path(model).is_absolute() ? std::filesystem::path(model)
                                                         : file.parent_path() / model;
  if (!path_exists(sc.model)) top.fail_key("model", "model file '" + sc.model.string() + "' does not exist");
  // Compiled now (and kept for the run): a model MuJoCo refuses never starts a run.
  std::shared_ptr<const mjModel> compiled;
  try {
    compiled = sim::cached_model(sc.model);
  } catch (const sim::ModelError& e) {
    top.fail_key("model", e.what());
  }
  sc.duration_s = top.number("duration", std::nullopt, 0.0, 3600.0, true);

  {
    Section p = top.section("physics");
    sc.timestep_s = p.number("timestep", 0.002, 0.0, 0.1, true);
    p.finish();
  }

  sc.has_camera = top.has("camera");
  if (sc.has_camera) {
    Section c = top.section("camera", true);
    sim::SimulatedCameraConfig& cam = sc.camera;
    cam.camera = c.text("name", std::nullopt);
    cam.intrinsics.width = static_cast<int>(c.integer("width", 640, 16, 4096));
    cam.intrinsics.height = static_cast<int>(c.integer("height", 480, 16, 4096));
    cam.intrinsics.fx = c.number("fx", std::nullopt, 1.0, 1e5);
    cam.intrinsics.fy = c.number("fy", std::nullopt, 1.0, 1e5);
    cam.intrinsics.cx = c.number("cx", (cam.intrinsics.width - 1) / 2.0, -0.5, cam.intrinsics.width - 0.5);
    cam.intrinsics.cy = c.number("cy", (cam.intrinsics.height - 1) / 2.0, -0.5, cam.intrinsics.height - 0.5);
    cam.rate_hz = c.number("rate", 30.0, 0.0, 1000.0, true);
    cam.depth_format = c.choice("depth_format", "metres", {"metres", "raw11"}) == "raw11"
                           ? perception::DepthFormat::kRaw11
                           : perception::DepthFormat::kMetres;
    cam.render.near_m = c.number("near", 0.05, 0.0, 10.0, true);
    cam.render.far_m = c.number("far", 10.0, 0.0, 1000.0, true);
    if (cam.render.far_m <= cam.render.near_m) c.fail_key("far", "must be greater than near");
    cam.render.multisamples = static_cast<int>(c.integer("multisamples", 0, 0, 16));
    cam.render.shadows = c.boolean("shadows", false);
    if (c.has("photometric")) {
      Section p = c.section("photometric");
      cam.photometric = read_photometric(p);
    }
    c.finish();
    if (cam.rate_hz * sc.timestep_s > 1.0 + 1e-9)
      c.fail_key("rate", "camera rate exceeds the physics rate (1 / physics.timestep)");

    Section s = top.section("sensor");
    sc.camera.sensor_model = s.boolean("enabled", true);
    sc.camera.frame_drop_probability = s.number("frame_drop_probability", 0.0, 0.0, 1.0);
    sc.camera.sensor = read_sensor(s, {});
    s.finish();
    sc.camera.seed = sc.seed;
  } else if (top.has("sensor")) {
    top.fail_key("sensor", "a sensor section needs a camera section");
  }

  {
    Section t = top.section("task", true);
    sc.task_type = t.choice("type", std::nullopt, {"camera_accuracy", "card_recognition", "gesture_counting", "manipulator_tracking", "pick_and_place", "squeeze"});
    if (sc.task_type == "camera_accuracy") {
      if (!sc.has_camera) t.fail_key("type", "task camera_accuracy needs a camera section");
      CameraAccuracyTask& task = sc.camera_accuracy;
      task.table_geom = t.text("table_geom", std::nullopt);
      task.markers = t.strings("markers");
      task.edge_margin_px = static_cast<int>(t.integer("edge_margin", 3, 0, 50));
      // The device's own sensor setting is always scored, as "device".
      task.noise_settings.push_back({"device", sc.camera.sensor_model, sc.camera.sensor});
      Section ns = t.section("noise_settings");
      for (const auto& kv : ns.node()) {
        const std::string name = kv.first.as<std::string>();
        if (!is_identifier(name, "_") || name == "device")
          ns.fail(kv.first, "setting name '" + name + "' must be letters, digits or '_' and not 'device'");
        Section one = ns.section(name);
        NoiseSetting setting{name, one.boolean("enabled", true), {}};
        setting.sensor = read_sensor(one, sc.camera.sensor);
        one.finish();
        task.noise_settings.push_back(setting);
      }
      ns.finish();
    } else if (sc.task_type == "card_recognition") {
      if (!sc.has_camera) t.fail_key("type", "task card_recognition needs a camera section");
      CardRecognitionTask& task = sc.card_recognition;
      const std::string faces = t.text("faces", std::nullopt);
      task.faces = std::filesystem::path(faces).is_absolute() ? std::filesystem::path(faces) : file.parent_path() / faces;
      if (!folder_exists(task.faces)) t.fail_key("faces", "folder '" + task.faces.string() + "' does not exist");
      if (const std::string printed = t.text("printed_faces", std::string()); !printed.empty()) {
        task.printed_faces = std::filesystem::path(printed).is_absolute() ? std::filesystem::path(printed) : file.parent_path() / printed;
        if (!folder_exists(task.printed_faces))
          t.fail_key("printed_faces", "folder '" + task.printed_faces.string() + "' does not exist");
      }
      task.labels = t.strings("labels");
      if (task.labels.empty()) t.fail_key("labels", "expected a non-empty list of card labels (e.g. [KH, QD, JS])");
      if (!task.printed_faces.empty())
        for (const auto& l : task.labels)
          if (!path_exists(task.printed_faces / (l + ".png")))
            t.fail_key("printed_faces", "folder '" + task.printed_faces.string() + "' has no " + l + ".png for label " + l);
      for (const auto& l : task.labels) {
        if (l.size() != 2 || std::string("KQJ").find(l[0]) == std::string::npos || std::string("HDSC").find(l[1]) == std::string::npos)
          t.fail_key("labels", "'" + l + "' is not a court-card label (rank K, Q or J then suit H, D, S or C)");
        if (!path_exists(task.faces / (l + ".png")))
          t.fail_key("labels", "no face " + (task.faces / (l + ".png")).string());
      }
      task.layouts = static_cast<int>(t.integer("layouts", task.layouts, 1, 10000));
      task.cards_min = static_cast<int>(t.integer("cards_min", task.cards_min, 1, 12));
      task.cards_max = static_cast<int>(t.integer("cards_max", task.cards_max, 1, 12));
      if (task.cards_max < task.cards_min) t.fail_key("cards_max", "must not be below cards_min");
      if (task.cards_max > static_cast<int>(task.labels.size())) t.fail_key("cards_max", "exceeds the number of labels");
      if (t.has("area")) {
        const YAML::Node a = t.raw("area");
        if (!a.IsSequence() || a.size() != 4) t.fail_key("area", "expected [x_min, x_max, y_min, y_max] in metres");
        double v[4];
        for (std::size_t i = 0; i < 4; ++i)
          if (!a[i].IsScalar() || !YAML::convert<double>::decode(a[i], v[i]) || std::abs(v[i]) > 1.0)
            t.fail_key("area", "element " + std::to_string(i) + " is not a number within [-1, 1] m");
        if (!(v[1] > v[0]) || !(v[3] > v[2])) t.fail_key("area", "expected x_min < x_max and y_min < y_max");
        task.area.x_min = v[0], task.area.x_max = v[1], task.area.y_min = v[2], task.area.y_max = v[3];
      }
      const double yaw = t.number("yaw_range_deg", 180.0, 0.0, 180.0);
      task.area.yaw_min = -yaw * std::numbers::pi / 180.0, task.area.yaw_max = yaw * std::numbers::pi / 180.0;
      task.area.min_gap = t.number("min_gap", task.area.min_gap, 0.0, 0.1);
      task.colour_noise = t.number("colour_noise", task.colour_noise, 0.0, 50.0);
      if (task.layouts / sc.camera.rate_hz > sc.duration_s + 1e-9)
        t.fail_key("layouts", "needs layouts / camera.rate <= duration (one layout per camera frame after the first)");
      Section r = t.section("recognition");
      perception::CardRecognitionParams& k = task.recognition;
      task.database.face_width_px = static_cast<int>(r.integer("face_width", task.database.face_width_px, 32, 2000));
      if (r.has("extra_face_widths")) {
        task.database.extra_face_widths_px.clear();
        for (const std::string& w : r.strings("extra_face_widths")) {
          std::size_t used = 0;
          int v = 0;
          try {
            v = std::stoi(w, &used);
          } catch (const std::exception&) {
            used = 0;
          }
          if (used != w.size() || v < 32 || v > 2000)
            r.fail_key("extra_face_widths", "'" + w + "' is not a width in px within [32, 2000]");
          task.database.extra_face_widths_px.push_back(v);
        }
      }
      if (r.has("grey"))
        task.database.grey = r.choice("grey", std::nullopt, {"luma", "darkest_channel"}) == "luma"
                                 ? perception::CardGrey::kLuma
                                 : perception::CardGrey::kDarkestChannel;
      k.surf.hessian_threshold = r.number("hessian_threshold", k.surf.hessian_threshold, 0.0, 1e6, true);
      k.surf.octaves = static_cast<int>(r.integer("octaves", k.surf.octaves, 1, 6));
      k.max_ratio = r.number("max_ratio", k.max_ratio, 0.0, 1.0, true);
      k.ransac.threshold_px = r.number("ransac_threshold", k.ransac.threshold_px, 0.0, 50.0, true);
      k.min_inliers = static_cast<int>(r.integer("min_inliers", k.min_inliers, 4, 10000));
      k.min_inlier_ratio = r.number("min_inlier_ratio", k.min_inlier_ratio, 0.0, 1.0);
      k.min_distinct_inliers = static_cast<int>(r.integer("min_distinct_inliers", k.min_distinct_inliers, 0, 10000));
      k.shared_points_vote = r.boolean("shared_points_vote", k.shared_points_vote);
      r.finish();
    } else if (sc.task_type == "squeeze") {
      SqueezeTask& task = sc.squeeze;
      Section mat = t.section("material", true);
      task.rigid = mat.boolean("rigid", false);
      if (mat.has("kind")) {
        const std::string kind = mat.choice("kind", std::nullopt, {"rigid", "elastic", "plastic", "elasto-plastic"});
        for (auto k : {perception::Material::kRigid, perception::Material::kElastic, perception::Material::kPlastic,
                       perception::Material::kElastoPlastic})
          if (perception::to_string(k) == kind) task.kind = k;
      }
      task.material.stiffness = mat.number("stiffness", task.rigid ? 1e4 : std::optional<double>(), 1.0, 1e6);
      task.material.damping = mat.number("damping", 20.0, 0.0, 1e4);
      task.material.yield_force = mat.number("yield_force", 1e9, 0.0, 1e12, true);
      task.material.hardening = mat.number("hardening", 0.0, 0.0, 1e7);
      task.material.recovery_time = mat.number("recovery_time", 0.0, 0.0, 1e4);
      task.colour = mat.point("colour", task.colour, 1.0);
      for (double c : task.colour)
        if (c < 0) mat.fail_key("colour", "components must be in [0, 1]");
      mat.finish();
      Section c = t.section("controller");
      control::SqueezeParams& k = task.controller;
      k.cycles = static_cast<int>(c.integer("cycles", k.cycles, 1, 100));
      k.close_speed = c.number("close_speed", k.close_speed, 0.0, 1e6, true);
      k.squeeze_speed = c.number("squeeze_speed", k.squeeze_speed, 0.0, 1e6, true);
      k.open_speed = c.number("open_speed", k.open_speed, 0.0, 1e6, true);
      k.contact_torque_nm = c.number("contact_torque", k.contact_torque_nm, 0.0, 10.0, true);
      k.squeeze_torque_nm = c.number("squeeze_torque", k.squeeze_torque_nm, 0.0, 10.0, true);
      if (k.squeeze_torque_nm <= k.contact_torque_nm) c.fail_key("squeeze_torque", "must exceed contact_torque");
      k.contact_time_s = c.number("contact_time", k.contact_time_s, 0.0, 10.0);
      k.touch_s = c.number("touch", k.touch_s, 0.0, 60.0);
      k.hold_s = c.number("hold", k.hold_s, 0.0, 60.0);
      k.rest_s = c.number("rest", k.rest_s, 0.0, 60.0);
      c.finish();
      if (t.has("randomise")) {
        Section r = t.section("randomise");
        task.randomise.along_m = r.number("along", 0.0, 0.0, 0.02);
        task.randomise.across_m = r.number("across", 0.0, 0.0, 0.003);
        task.randomise.yaw_deg = r.number("yaw_deg", 0.0, 0.0, 3.0);
        task.randomise.light = r.number("light", 0.0, 0.0, 0.9);
        r.finish();
      }
      if (t.has("characterise")) {
        CharacteriseTask& ch = task.characterise;
        Section p = t.section("characterise");
        if (!sc.has_camera) t.fail_key("characterise", "characterising the material needs a camera section");
        if (!task.kind) t.fail_key("characterise", "needs material.kind, the true class to score against");
        ch.enabled = true;
        ch.fixation_jitter_px = p.number("fixation_jitter", 0.0, 0.0, 200.0);
        perception::OutlineParams& o = ch.outline;
        o.occlusion_margin_m = p.number("occlusion_margin", o.occlusion_margin_m, 0.0, 1.0);
        o.occlusion_inward_search_px = static_cast<int>(p.integer("occlusion_inward_search", o.occlusion_inward_search_px, 0, 200));
        o.blocked_ray_radius_px = p.number("blocked_ray_radius", o.blocked_ray_radius_px, 0.0, 1000.0);
        o.spacing_px = p.number("contour_spacing", o.spacing_px, 0.0, 100.0);
        o.max_step_px = p.number("contour_max_step", o.max_step_px, 0.0, 10000.0, true);
        if (p.has("adapt_torque")) {
          Section a = p.section("adapt_torque");
          for (auto k : {perception::Material::kRigid, perception::Material::kElastic, perception::Material::kPlastic,
                         perception::Material::kElastoPlastic}) {
            const std::string name(perception::to_string(k));
            if (a.has(name)) {
              const double tq = a.number(name, std::nullopt, 0.0, 10.0, true);
              if (tq <= task.controller.contact_torque_nm) a.fail_key(name, "must exceed controller.contact_torque");
              ch.adapt_torque_nm[k] = tq;
            }
          }
          a.finish();
        }
        perception::ObjectSelectionParams& os = ch.tracker.selection;
        os.k_neighbours = static_cast<int>(p.integer("k_neighbours", os.k_neighbours, 1, 100000));
        os.window_border_px = static_cast<int>(p.integer("window_border", os.window_border_px, 0, 1000));
        os.plane_distance_threshold_m = p.number("plane_threshold", os.plane_distance_threshold_m, 0.0, 1.0, true);
        os.max_planes = static_cast<int>(p.integer("max_planes", os.max_planes, 0, perception::kMaxRemovedPlanes));
        os.pixel_stride = static_cast<int>(p.integer("pixel_stride", os.pixel_stride, 1, 64));
        perception::FastLevelSetParams& ls = ch.tracker.level_set;
        ch.tracker.rings = static_cast<int>(p.integer("rings", ch.tracker.rings, 2, 2000));
        ch.tracker.angles = static_cast<int>(p.integer("angles", ch.tracker.angles, 8, 4000));
        ch.tracker.subpixel_contour = p.boolean("subpixel_contour", ch.tracker.subpixel_contour);
        ch.tracker.outer_contour_only = p.boolean("outer_contour_only", ch.tracker.outer_contour_only);
        ls.data_iterations = static_cast<int>(p.integer("data_iterations", ls.data_iterations, 0, 100000));
        ls.smoothing_iterations = static_cast<int>(p.integer("smoothing_iterations", ls.smoothing_iterations, 0, 1000));
        ls.gaussian_size = static_cast<int>(p.integer("gaussian_size", ls.gaussian_size, 1, 31));
        if (ls.gaussian_size % 2 == 0) p.fail_key("gaussian_size", "must be odd");
        ls.gaussian_sigma = p.number("gaussian_sigma", ls.gaussian_sigma, 0.0, 100.0, true);
        ls.max_outer_cycles = static_cast<int>(p.integer("max_outer_cycles", ls.max_outer_cycles, 1, 10000));
        perception::MaterialClassifierParams& cl = ch.classifier;
        cl.band_divisor = static_cast<int>(p.integer("band_divisor", cl.band_divisor, 1, 1000));
        cl.displacement_threshold_px = p.number("displacement_threshold", cl.displacement_threshold_px, 0.0, 1000.0, true);
        cl.max_undeformed_run = static_cast<int>(p.integer("max_undeformed_run", cl.max_undeformed_run, 0, 100000));
        cl.score_threshold = p.number("score_threshold", cl.score_threshold, 0.0, 1.0);
        cl.occlusion_dilation = static_cast<int>(p.integer("occlusion_dilation", cl.occlusion_dilation, 0, 100));
        p.finish();
      }
    } else if (sc.task_type == "gesture_counting") {
      if (sc.has_camera) top.fail_key("camera", "task gesture_counting renders through its own webcam (task.webcam); remove the camera section");
      GestureCountingTask& task = sc.gesture_counting;
      Section cam = t.section("webcam");
      task.camera = cam.text("name", task.camera);
      perception::CameraIntrinsics& k = task.intrinsics;
      k.width = static_cast<int>(cam.integer("width", 640, 16, 4096));
      k.height = static_cast<int>(cam.integer("height", 480, 16, 4096));
      k.fx = cam.number("fx", 554.0, 1.0, 1e5);  // 60 deg horizontal field of view at 640 px
      k.fy = cam.number("fy", k.fx, 1.0, 1e5);
      k.cx = cam.number("cx", (k.width - 1) / 2.0, -0.5, k.width - 0.5);
      k.cy = cam.number("cy", (k.height - 1) / 2.0, -0.5, k.height - 0.5);
      k.k1 = k.k2 = 0.0;
      task.shadows = cam.boolean("shadows", task.shadows);
      if (cam.has("photometric")) {
        Section p = cam.section("photometric");
        task.photometric = read_photometric(p);
      }
      cam.finish();
      task.renders = static_cast<int>(t.integer("renders", task.renders, 1, 100000));
      task.settle_steps = static_cast<int>(t.integer("settle_steps", task.settle_steps, 1, 10000));
      task.colour_noise = t.number("colour_noise", task.colour_noise, 0.0, 50.0);
      task.skin_tones = t.colours("skin_tones", {{0.95, 0.80, 0.70}, {0.88, 0.68, 0.56}, {0.78, 0.57, 0.44}, {0.65, 0.45, 0.32},
                                                 {0.55, 0.37, 0.25}, {0.42, 0.27, 0.18}, {0.30, 0.19, 0.13}, {0.22, 0.14, 0.10}});
      task.backgrounds = t.colours("backgrounds", {{0.25, 0.35, 0.60}, {0.25, 0.50, 0.30}, {0.50, 0.50, 0.50}, {0.20, 0.45, 0.45},
                                                   {0.40, 0.30, 0.55}, {0.18, 0.20, 0.25}, {0.75, 0.75, 0.78}, {0.35, 0.45, 0.20}});
      // Painted walls: the real plain wall of hands_plain_wall/ (sRGB 101, 107, 98: grey-green), off-white, pale blue-grey.
      task.wall_colours = t.colours("wall_colours", {{0.47, 0.50, 0.45}, {0.72, 0.72, 0.68}, {0.52, 0.56, 0.60}});
      task.sleeve_colours = t.colours("sleeve_colours", {{0.12, 0.16, 0.28}, {0.05, 0.05, 0.06}, {0.45, 0.47, 0.50}, {0.80, 0.80, 0.78},
                                                         {0.15, 0.28, 0.18}, {0.35, 0.10, 0.12}, {0.30, 0.42, 0.60}});
      const long long needed = static_cast<long long>(task.renders) * task.settle_steps;
      if (std::llround(sc.duration_s / sc.timestep_s) < needed) {
        std::ostringstream msg;
        msg << task.renders << " renders x " << task.settle_steps << " settle steps need duration >= "
            << needed * sc.timestep_s << " s (duration is " << sc.duration_s << " s)";
        t.fail_key("renders", msg.str());
      }
      {
        Section r = t.section("randomise");
        GestureRandomisation& g = task.randomise;
        g.distance_min_m = r.number("distance_min", g.distance_min_m, 0.1, 3.0);
        g.distance_max_m = r.number("distance_max", g.distance_max_m, 0.1, 3.0);
        if (g.distance_max_m < g.distance_min_m) r.fail_key("distance_max", "must not be below distance_min");
        g.offset_m = r.number("offset", g.offset_m, 0.0, 0.3);
        g.roll_deg = r.number("roll_deg", g.roll_deg, 0.0, 90.0);
        g.pitch_deg = r.number("pitch_deg", g.pitch_deg, 0.0, 45.0);
        g.yaw_deg = r.number("yaw_deg", g.yaw_deg, 0.0, 45.0);
        g.light = r.number("light", g.light, 0.0, 0.9);
        g.texture_probability = r.number("texture_probability", g.texture_probability, 0.0, 1.0);
        g.background_jitter = r.number("background_jitter", g.background_jitter, 0.0, 0.2);
        g.distractors_max = static_cast<int>(r.integer("distractors_max", g.distractors_max, 0, 64));
        g.distractor_radius_min_m = r.number("distractor_radius_min", g.distractor_radius_min_m, 0.001, 0.5);
        g.distractor_radius_max_m = r.number("distractor_radius_max", g.distractor_radius_max_m, 0.001, 0.5);
        if (g.distractor_radius_max_m < g.distractor_radius_min_m)
          r.fail_key("distractor_radius_max", "must not be below distractor_radius_min");
        g.spread_min = r.number("spread_min", g.spread_min, 0.0, 2.0);
        g.spread_max = r.number("spread_max", g.spread_max, 0.0, 2.0);
        if (g.spread_max < g.spread_min) r.fail_key("spread_max", "must not be below spread_min");
        g.thumb_swing_min_deg = r.number("thumb_swing_min_deg", g.thumb_swing_min_deg, -28.0, 28.0);
        g.thumb_swing_max_deg = r.number("thumb_swing_max_deg", g.thumb_swing_max_deg, -28.0, 28.0);
        if (g.thumb_swing_max_deg < g.thumb_swing_min_deg) r.fail_key("thumb_swing_max_deg", "must not be below thumb_swing_min_deg");
        g.back_probability = r.number("back_probability", g.back_probability, 0.0, 1.0);
        g.wall_probability = r.number("wall_probability", g.wall_probability, 0.0, 1.0);
        r.finish();
      }
      {
        Section p = t.section("perception");
        perception::GestureParams& g = task.perception;
        g.hue_min = p.number("hue_min", g.hue_min, 0.0, 1.0);
        g.hue_max = p.number("hue_max", g.hue_max, 0.0, 1.0);
        if (g.hue_max <= g.hue_min) p.fail_key("hue_max", "must exceed hue_min");
        g.hue_offset_deg = p.number("hue_offset_deg", g.hue_offset_deg, -360.0, 360.0);
        g.saturation_min = p.number("saturation_min", g.saturation_min, 0.0, 1.0);
        g.saturation_max = p.number("saturation_max", g.saturation_max, 0.0, 1.0);
        if (g.saturation_max <= g.saturation_min) p.fail_key("saturation_max", "must exceed saturation_min");
        g.intensity_min = p.number("intensity_min", g.intensity_min, 0.0, 0.99);
        g.dark_intensity = p.number("dark_intensity", g.dark_intensity, 0.0, 0.99);
        g.smoothing_sigma_px = p.number("smoothing_sigma", g.smoothing_sigma_px, 0.0, 20.0);
        g.closing_radius_px = static_cast<int>(p.integer("closing_radius", g.closing_radius_px, 0, 50));
        g.min_hand_area_px = static_cast<int>(p.integer("min_hand_area", g.min_hand_area_px, 1, 100000000));
        g.fill_holes = p.boolean("fill_holes", g.fill_holes);
        g.structuring_factor = p.number("structuring_factor", g.structuring_factor, 0.0, 8.0, true);
        g.dilation_factor = p.number("dilation_factor", g.dilation_factor, 0.5, 3.0);
        g.finger_min_area = p.number("finger_min_area", g.finger_min_area, 0.0, 100.0);
        g.finger_min_reach = p.number("finger_min_reach", g.finger_min_reach, 0.0, 20.0);
        g.finger_min_protrusion = p.number("finger_min_protrusion", g.finger_min_protrusion, 0.0, 20.0);
        g.ignore_border_components = p.boolean("ignore_border_components", g.ignore_border_components);
        g.wrist_side_deg = p.number("wrist_side_deg", g.wrist_side_deg, 0.0, 180.0);
        p.finish();
      }
      {
        Section mo = t.section("mosaic");
        task.mosaic_tiles = static_cast<int>(mo.integer("tiles", task.mosaic_tiles, 0, 400));
        task.mosaic_columns = static_cast<int>(mo.integer("columns", task.mosaic_columns, 1, 40));
        mo.finish();
      }
    } else if (sc.task_type == "manipulator_tracking") {
      ManipulatorTrackingTask& task = sc.manipulator_tracking;
      read_manipulator_rig(t, file, sc.timestep_s, task.rig);
      task.start = t.point("start", task.start, 2.0);
      task.goal = t.point("goal", task.goal, 2.0);
      task.hold_before_s = t.number("hold_before", task.hold_before_s, 0.0, 60.0);
      task.move_time_s = t.number("move_time", task.move_time_s, 0.0, 60.0, true);
    } else {
      PickAndPlaceTask& task = sc.pick_and_place;
      if (!sc.has_camera) t.fail_at(t.node().Mark().line, "task type pick_and_place needs a 'camera' section (the Xtion)");
      read_manipulator_rig(t, file, sc.timestep_s, task.rig);
      apps::CardPickAndPlaceParams& p = task.program;
      {
        Section c = t.section("calibration", true);
        apps::HandEyeCalibrationParams& cal = p.calibration;
        cal.poses = c.points("poses", 2.0);
        if (cal.poses.size() < 4) c.fail_key("poses", "the hand-eye fit needs at least 4 poses (the paper uses 10)");
        cal.move_time_s = c.number("move_time", cal.move_time_s, 0.0, 60.0, true);
        cal.settle_s = c.number("settle", cal.settle_s, 0.0, 60.0);
        cal.marker_offset = c.point("marker_offset", cal.marker_offset, 1.0);
        cal.marker_radius_m = c.number("marker_radius", cal.marker_radius_m, 0.0, 0.1);
        cal.method = c.choice("method", "least_squares", {"least_squares", "rigid"}) == "rigid" ? perception::HandEyeMethod::kRigid
                                                                                              : perception::HandEyeMethod::kLeastSquares;
        c.finish();
      }
      p.park = t.point("park", p.park, 2.0);
      p.move_time_s = t.number("move_time", p.move_time_s, 0.0, 60.0, true);
      p.approach_height_m = t.number("approach_height", p.approach_height_m, 0.0, 0.5, true);
      p.descend_time_s = t.number("descend_time", p.descend_time_s, 0.0, 60.0, true);
      p.settle_s = t.number("settle", p.settle_s, 0.0, 60.0);
      p.search_depth_m = t.number("search_depth", p.search_depth_m, 0.0, 0.1);
      p.search_speed_m_s = t.number("search_speed", p.search_speed_m_s, 0.0, 1.0, true);
      p.vacuum_wait_s = t.number("vacuum_wait", p.vacuum_wait_s, 0.0, 10.0, true);
      p.release_wait_s = t.number("release_wait", p.release_wait_s, 0.0, 10.0, true);
      task.cards_on_table = t.strings("cards_on_table");
      if (task.cards_on_table.empty() || task.cards_on_table.size() > 5)
        t.fail_key("cards_on_table", "expected 1 to 5 card labels (the operator counts at most five fingers)");
      for (const auto& c : task.cards_on_table)
        if (std::count(task.cards_on_table.begin(), task.cards_on_table.end(), c) > 1) t.fail_key("cards_on_table", "card '" + c + "' is listed twice");
      const std::string db = t.text("card_database", std::nullopt);
      p.card_database = std::filesystem::path(db).is_absolute() ? std::filesystem::path(db) : file.parent_path() / db;
      if (!folder_exists(p.card_database))
        t.fail_key("card_database", "folder '" + p.card_database.string() + "' does not exist");
      task.webcam = t.text("webcam", task.webcam);
      const YAML::Node picks = t.raw("picks");
      if (!picks || !picks.IsSequence() || picks.size() == 0) t.fail_key("picks", "expected a list of {card: <label>, place: [x, y]}");
      for (const auto& e : picks) {
        Section one(file.string(), e, t.full("picks"), true);
        const std::string card = one.text("card", std::nullopt);
        if (std::find(task.cards_on_table.begin(), task.cards_on_table.end(), card) == task.cards_on_table.end())
          one.fail_key("card", "card '" + card + "' is not in cards_on_table");
        task.wanted.push_back(card);
        p.places.push_back(one.point2("place", 2.0));
        one.finish();
      }
    }
    t.finish();
  }

  {
    const std::vector<std::string> known = sc.metric_names();
    Section cr = top.section("criteria", true);
    for (const auto& kv : cr.node()) {
      const std::string metric = kv.first.as<std::string>();
      if (std::find(known.begin(), known.end(), metric) == known.end())
        cr.fail(kv.first, "unknown metric '" + metric + "' for task " + sc.task_type);
      Section one = cr.section(metric);
      Criterion c{metric, std::nullopt, std::nullopt};
      if (one.has("min")) c.min = one.number("min", std::nullopt, -1e300, 1e300);
      if (one.has("max")) c.max = one.number("max", std::nullopt, -1e300, 1e300);
      if (!c.min && !c.max) one.fail(one.node(), "a criterion needs 'min', 'max' or both");
      if (c.min && c.max && *c.min > *c.max) one.fail_key("max", "must not be below min");
      one.finish();
      sc.criteria.push_back(c);
    }
    if (sc.criteria.empty()) cr.fail(cr.node(), "at least one criterion is required");
    cr.finish();
  }
  top.finish();

  const bool lines = overrides.empty();
  check_model_names(sc, *compiled, [&](const std::string& key) {
    // The key's line in the file, found by walking its dotted path.
    int line = -1;
    YAML::Node n = root;
    for (std::size_t start = 0; lines && n && n.IsMap();) {
      const auto dot = key.find('.', start);
      const YAML::Node next = static_cast<const YAML::Node&>(n)[key.substr(start, dot - start)];
      if (!next) break;
      n.reset(next);
      line = n.Mark().line;
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    return f + (line >= 0 ? ":" + std::to_string(line + 1) : "") + ": " + key;
  });
  return sc;
}

}  // namespace twinrig::scenarios
