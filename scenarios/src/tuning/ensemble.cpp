#include "tuning/ensemble.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "core/number_text.hpp"
#include "core/yaml_paths.hpp"
#include "twinrig/perception/random.hpp"
#include "twinrig/scenarios/scenario.hpp"

namespace twinrig::scenarios {
namespace fs = std::filesystem;

namespace {

constexpr int kMaxPlants = 1000;
constexpr int kMaxRedraws = 100;
constexpr std::uint64_t kValidationStream = 1ull << 32;  // validation plant v is draw stream 2^32 + v

[[noreturn]] void fail(const fs::path& file, const YAML::Node& at, const std::string& key, const std::string& what) {
  std::ostringstream m;
  m << file.string();
  if (at && at.Mark().line >= 0) m << ":" << at.Mark().line + 1;
  m << ": " << (key.empty() ? "" : key + ": ") << what;
  throw ScenarioError(m.str());
}

std::optional<double> number(const YAML::Node& n) {
  double v = 0.0;
  if (!n || !n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::string rounded(double v) { return rounded_text(v, kTrialValueDigits); }

// v as the runs will get it: to kTrialValueDigits significant digits.
double as_handed(double v) {
  const std::string t = rounded(v);
  double r = 0.0;
  std::from_chars(t.data(), t.data() + t.size(), r);
  return r;
}

int count(const fs::path& file, const YAML::Node& root, const char* key, int fallback, int lo) {
  const YAML::Node n = root[key];
  if (!n) return fallback;
  long long v = 0;
  if (!n.IsScalar() || !YAML::convert<long long>::decode(n, v) || v < lo || v > kMaxPlants)
    fail(file, n, key, "expected an integer " + std::to_string(lo) + ".." + std::to_string(kMaxPlants) + ", got " + describe(n));
  return static_cast<int>(v);
}

// The identified parameters of a `twinrig identify` report: each identifiable one uniform within its 95 %
// interval; the others listed as kept.
void read_identified(Ensemble& e, const fs::path& report, const YAML::Node& at) {
  std::ifstream in(report);
  if (!in) fail(e.file, at, "identified", "cannot read the identify report '" + report.string() + "'");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const std::exception& ex) {
    fail(e.file, at, "identified", report.string() + " is not JSON: " + ex.what());
  }
  if (!j.is_object() || !j.contains("parameters") || !j["parameters"].is_array())
    fail(e.file, at, "identified", report.string() + ": no 'parameters' list (a twinrig identify report has one)");
  for (std::size_t i = 0; i < j["parameters"].size(); ++i) {
    const nlohmann::json& p = j["parameters"][i];
    const std::string where = report.string() + ": parameters[" + std::to_string(i) + "]";
    const auto text = [&](const char* k) {
      if (!p.contains(k) || !p[k].is_string()) fail(e.file, at, "identified", where + "." + k + ": expected text");
      return p[k].get<std::string>();
    };
    const auto value = [&](const char* k) {
      if (!p.contains(k) || !p[k].is_number() || !std::isfinite(p[k].get<double>()))
        fail(e.file, at, "identified", where + "." + k + ": expected a finite number");
      return p[k].get<double>();
    };
    if (!p.is_object()) fail(e.file, at, "identified", where + ": expected an object");
    const std::string key = text("key");
    if (!p.contains("identifiable") || !p["identifiable"].is_boolean())
      fail(e.file, at, "identified", where + ".identifiable: expected true or false");
    if (!p["identifiable"].get<bool>()) {
      e.kept.push_back(key + ": not identifiable from the log" + (p.contains("why") && p["why"].is_string() ? " (" + p["why"].get<std::string>() + ")" : ""));
      continue;
    }
    const double v = value("value"), half = value("half_width_95");
    if (half < 0) fail(e.file, at, "identified", where + ".half_width_95: must not be negative");
    if (half == 0) {
      e.kept.push_back(key + ": identified without spread (half width 0)");
      continue;
    }
    e.keys.push_back({key, v - half, v + half, "", report.filename().string()});
  }
}

void read_ranges(Ensemble& e, const YAML::Node& ranges) {
  if (!ranges.IsMap()) fail(e.file, ranges, "ranges", "expected a mapping of scenario keys to {uniform: [lo, hi]}");
  for (const auto& kv : ranges) {
    const std::string key = kv.first.as<std::string>();
    const std::string where = "ranges." + key;
    if (!is_key_path(key)) fail(e.file, kv.first, "ranges", "'" + key + "' is not a key path (letters, digits, '_' and '-' joined by '.')");
    if (key == "seed") fail(e.file, kv.first, where, "each plant has its own seed already (drawn from the ensemble's seed)");
    const YAML::Node spec = kv.second;
    if (!spec.IsMap() || !spec["uniform"])
      fail(e.file, spec, where, "expected {uniform: [lo, hi]} or {uniform: [lo, hi], times: other.key}");
    for (const auto& field : spec) {
      const std::string f = field.first.as<std::string>();
      if (f != "uniform" && f != "times") fail(e.file, field.first, where + "." + f, "unknown; expected uniform and, optionally, times");
    }
    const YAML::Node u = spec["uniform"];
    if (!u.IsSequence() || u.size() != 2) fail(e.file, u, where + ".uniform", "expected [lo, hi]");
    const auto lo = number(u[0]), hi = number(u[1]);
    if (!lo) fail(e.file, u, where + ".uniform", "lower end " + describe(u[0]) + " is not a number");
    if (!hi) fail(e.file, u, where + ".uniform", "upper end " + describe(u[1]) + " is not a number");
    if (!(*lo < *hi)) fail(e.file, u, where + ".uniform", "lower end " + u[0].Scalar() + " must be below upper end " + u[1].Scalar());
    EnsembleKey k{key, *lo, *hi, "", "ranges"};
    if (const YAML::Node t = spec["times"]) {
      if (!t.IsScalar() || !is_key_path(t.Scalar())) fail(e.file, t, where + ".times", "expected a scenario key");
      if (t.Scalar() == key) fail(e.file, t, where + ".times", "a key cannot be drawn relative to itself");
      k.times = t.Scalar();
    }
    // A range replaces an identified interval for the same key.
    const auto same = std::find_if(e.keys.begin(), e.keys.end(), [&](const EnsembleKey& x) { return x.key == key; });
    if (same != e.keys.end() && same->source == "ranges") fail(e.file, kv.first, where, "is given twice");
    if (same != e.keys.end()) e.keys.erase(same);
    std::erase_if(e.kept, [&](const std::string& note) { return note.rfind(key + ":", 0) == 0; });
    e.keys.push_back(k);
  }
  // A relative key needs its reference drawn first (or fixed by the scenario): no cycles.
  for (const EnsembleKey& k : e.keys) {
    if (k.times.empty()) continue;
    const auto ref = std::find_if(e.keys.begin(), e.keys.end(), [&](const EnsembleKey& x) { return x.key == k.times; });
    if (ref != e.keys.end() && !ref->times.empty())
      fail(e.file, ranges[k.key], "ranges." + k.key + ".times", k.times + " is itself drawn relative to " + ref->times + ": draw it absolutely");
  }
}

}  // namespace

std::vector<std::string> EnsemblePlant::settings() const {
  std::vector<std::string> s;
  for (const auto& [key, value] : values) s.push_back(key + "=" + value);
  return s;
}

double Ensemble::objective(const std::vector<double>& v) const {
  if (v.empty()) return std::nan("");
  if (aggregate == EnsembleAggregate::kWorst) return *std::max_element(v.begin(), v.end());
  double mean = 0.0;
  for (double x : v) mean += x / static_cast<double>(v.size());
  double ss = 0.0;
  for (double x : v) ss += (x - mean) * (x - mean);
  const double sd = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
  return mean + k * sd;
}

std::string Ensemble::objective_name() const {
  if (aggregate == EnsembleAggregate::kWorst) return "worst case";
  std::ostringstream s;
  s << "mean + " << k << " sd";
  return s.str();
}

Ensemble load_ensemble(const fs::path& file, const fs::path& scenario, const std::vector<fs::path>& overlays,
                       std::uint64_t default_seed) {
  Ensemble e;
  e.file = file;
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::BadFile&) {
    throw ScenarioError(file.string() + ": cannot read the ensemble file");
  } catch (const YAML::Exception& ex) {
    throw ScenarioError(file.string() + ":" + std::to_string(ex.mark.line + 1) + ": " + ex.msg);
  }
  if (!root.IsMap()) fail(file, root, "", "expected a mapping (plants, validation_plants, seed, objective, k, identified, ranges)");
  for (const auto& kv : root) {
    const std::string k = kv.first.as<std::string>();
    static const std::set<std::string> known{"plants", "validation_plants", "seed", "objective", "k", "identified", "ranges"};
    if (!known.count(k))
      fail(file, kv.first, k, "unknown key; expected plants, validation_plants, seed, objective, k, identified, ranges");
  }
  e.plants = count(file, root, "plants", e.plants, 1);
  e.validation_plants = count(file, root, "validation_plants", e.validation_plants, 0);
  e.seed = default_seed;
  if (const YAML::Node s = root["seed"]) {
    std::uint64_t v = 0;
    if (!s.IsScalar() || !YAML::convert<std::uint64_t>::decode(s, v)) fail(file, s, "seed", "expected a non-negative integer, got " + describe(s));
    e.seed = v;
  }
  if (const YAML::Node o = root["objective"]) {
    const std::string name = o.IsScalar() ? o.Scalar() : "";
    if (name == "worst")
      e.aggregate = EnsembleAggregate::kWorst;
    else if (name == "mean_plus_k_sd")
      e.aggregate = EnsembleAggregate::kMeanPlusKSd;
    else
      fail(file, o, "objective", "expected worst or mean_plus_k_sd, got " + describe(o));
  }
  if (const YAML::Node k = root["k"]) {
    const auto v = number(k);
    if (!v || *v < 0 || *v > 10) fail(file, k, "k", "expected a number in [0, 10], got " + describe(k));
    if (e.aggregate != EnsembleAggregate::kMeanPlusKSd) fail(file, k, "k", "only for objective: mean_plus_k_sd");
    e.k = *v;
  }
  if (const YAML::Node id = root["identified"]) {
    if (!id.IsScalar() || id.Scalar().empty()) fail(file, id, "identified", "expected the path of a twinrig identify report");
    fs::path p = id.Scalar();
    e.identified = p.is_absolute() ? p : (file.parent_path() / p).lexically_normal();
    read_identified(e, e.identified, id);
  }
  if (const YAML::Node r = root["ranges"]) read_ranges(e, r);
  if (e.keys.empty()) fail(file, root, "", "nothing to draw: give ranges, or an identify report with identified parameters");

  // A relative key's reference when it is not drawn: the last overlay that sets it, else the scenario file.
  std::vector<YAML::Node> sources;
  for (auto it = overlays.rbegin(); it != overlays.rend(); ++it) sources.push_back(YAML::LoadFile(it->string()));
  sources.push_back(YAML::LoadFile(scenario.string()));
  const auto fixed_value = [&](const std::string& key) -> std::optional<double> {
    for (const YAML::Node& src : sources)
      if (const auto node = find_key(src, key)) return number(*node);
    return std::nullopt;
  };
  const auto refusal = [&](const std::vector<std::string>& settings) -> std::optional<std::string> {
    try {
      load_scenario(scenario, ScenarioOverrides{overlays, settings});
      return std::nullopt;
    } catch (const ScenarioError& ex) {
      return std::string(ex.what());
    }
  };
  // The values of one plant from each key's position u in [0, 1] over its range.
  const auto settings_at = [&](const std::function<double(const EnsembleKey&)>& u, EnsemblePlant& plant) {
    std::map<std::string, double> drawn;
    for (const EnsembleKey& k : e.keys)
      if (k.times.empty()) drawn[k.key] = as_handed(std::clamp(k.lo + u(k) * (k.hi - k.lo), k.lo, k.hi));
    for (const EnsembleKey& k : e.keys) {
      if (k.times.empty()) continue;
      double ref = 0.0;
      if (const auto it = drawn.find(k.times); it != drawn.end()) {
        ref = it->second;
      } else if (const auto fixed = fixed_value(k.times)) {
        ref = *fixed;
      } else {
        fail(file, root["ranges"][k.key]["times"], "ranges." + k.key + ".times",
             k.times + " is neither drawn nor a number in " + scenario.string() + " or its overlays");
      }
      drawn[k.key] = as_handed(ref * (k.lo + u(k) * (k.hi - k.lo)));
    }
    plant.values.clear();
    for (const EnsembleKey& k : e.keys) plant.values.emplace_back(k.key, rounded(drawn[k.key]));
  };

  // Each range's ends, the other keys in the middle of theirs: the scenario must take them (an unknown key,
  // a value out of the key's range).
  for (const EnsembleKey& end_key : e.keys)
    for (const double end : {0.0, 1.0}) {
      EnsemblePlant probe;
      settings_at([&](const EnsembleKey& k) { return &k == &end_key ? end : 0.5; }, probe);
      if (auto why = refusal(probe.settings()))
        fail(file, root["ranges"] && root["ranges"][end_key.key] ? root["ranges"][end_key.key] : root["identified"], end_key.key,
             std::string(end == 0.0 ? "lower" : "upper") + " end " + rounded(end == 0.0 ? end_key.lo : end_key.hi) + " (from " +
                 end_key.source + ", the other keys in the middle of their ranges): " + *why);
    }

  // The plants, tuning then validation: each a function of (seed, plant, redraw) alone.
  for (int p = 0; p < e.plants + e.validation_plants; ++p) {
    // Validation plants come from a stream of their own: the same ones whatever the number of tuning plants.
    const bool validation = p >= e.plants;
    EnsemblePlant plant;
    plant.index = validation ? p - e.plants : p;
    plant.validation = validation;
    const std::uint64_t stream = (validation ? kValidationStream : 0) + static_cast<std::uint64_t>(plant.index);
    plant.seed = perception::splitmix64(e.seed ^ perception::fnv1a("ensemble plant") ^ stream) >> 33;
    std::string last;
    for (int attempt = 0;; ++attempt) {
      if (attempt == kMaxRedraws)
        throw ScenarioError(file.string() + ": " + (validation ? "validation plant " : "plant ") + std::to_string(plant.index) +
                            ": none of " + std::to_string(kMaxRedraws) + " draws loads; the last: " + last);
      const std::uint64_t draw = stream * kMaxRedraws + static_cast<std::uint64_t>(attempt);
      settings_at([&](const EnsembleKey& k) { return perception::keyed_unit(e.seed, draw, k.key); }, plant);
      plant.redraws = attempt;
      auto why = refusal(plant.settings());
      if (!why) break;
      last = *why;
    }
    (validation ? e.validation : e.tuning).push_back(plant);
  }
  return e;
}

}  // namespace twinrig::scenarios
