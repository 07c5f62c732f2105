#pragma once
// The scenario schema's reader: a YAML mapping read key by key with ranges and line numbers, and the
// readers of the sections several tasks share (camera sensor, photometric model, manipulator rig).
// Each task's own `task` keys are read in its folder (tasks/<task>/<task>_schema.cpp).
#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "core/yaml_paths.hpp"
#include "twinrig/scenarios/scenario.hpp"

namespace twinrig::scenarios {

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
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  YAML::Node node_;
  std::string path_;
  std::set<std::string> used_;
  bool lines_ = true;
};

/// True when every character of `s` is a letter, a digit or one of `extra`.
bool is_identifier(const std::string& s, std::string_view extra);

/// Existence tests that answer false, not throw, for a path the system refuses (e.g. a name too long).
bool path_exists(const std::filesystem::path& p);
bool folder_exists(const std::filesystem::path& p);

/// `text` as a path: absolute as given, else relative to the folder of the scenario file `file`.
std::filesystem::path resolve_against(const std::filesystem::path& file, const std::string& text);

/// What a task's reader may look at besides its own `task` section.
struct SchemaContext {
  const std::filesystem::path& file;  ///< the scenario file (relative paths resolve against its folder)
  Section& top;                       ///< the whole file, for errors about other sections
  Scenario& scenario;                 ///< filled so far: name, seed, model, duration, physics, camera
};

/// The depth sensor keys (`sensor`, `task.noise_settings.<name>`) over `c`.
sim::StructuredLightConfig read_sensor(Section& s, sim::StructuredLightConfig c);

/// The photometric colour model of a camera: `base`, or the section's `preset` (a shipped name or a camera
/// preset file), then any of its keys overridden. A photometric section switches the model on unless it
/// says `enabled: false`.
/// `still_scenes`: the camera renders single states (the gesture webcam), so motion blur is an error.
sim::PhotometricConfig read_photometric(Section& p, bool still_scenes = false, const sim::PhotometricConfig* base = nullptr);

/// A camera preset: a shipped device name (its photometric preset; the sensor model's defaults) or a
/// camera preset file (YAML with `photometric` and `sensor` mappings of those sections' keys, as
/// `twinrig calibrate camera` writes it).
struct CameraPreset {
  sim::PhotometricConfig photometric;
  std::optional<sim::StructuredLightConfig> sensor;  ///< a file's `sensor` section, when it has one
};
/// Reads the preset named by `key` of `at`: a shipped name, or a path ending in .yaml (relative to the
/// scenario file's folder). @throws ScenarioError naming the key, or the preset file and its line.
CameraPreset read_camera_preset(Section& at, const std::string& key);
/// Reads a camera preset file. @throws ScenarioError naming the file and line.
CameraPreset read_camera_preset_file(const std::filesystem::path& file);
/// A camera preset file's text: every key of both sections, after `comment` (lines starting '# ').
std::string camera_preset_yaml(const sim::PhotometricConfig& photometric, const sim::StructuredLightConfig& sensor,
                               const std::string& comment);

/// The manipulator keys shared by every task that drives it.
void read_manipulator_rig(Section& t, const std::filesystem::path& file, double timestep_s, ManipulatorRig& rig);

/// A `recognition` section: the card database and the SURF + RANSAC recognition (card_recognition and
/// pick_and_place read cards with the same keys).
void read_card_recognition(Section& r, perception::CardDatabaseParams& database, perception::CardRecognitionParams& recognition);

}  // namespace twinrig::scenarios
