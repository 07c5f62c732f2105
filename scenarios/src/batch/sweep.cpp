// Sweep files: parsing, deterministic expansion into resolved runs, validation, shards.
#include "twinrig/scenarios/sweep.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "twinrig/perception/random.hpp"
#include "core/number_text.hpp"
#include "core/yaml_paths.hpp"

namespace twinrig::scenarios {
namespace fs = std::filesystem;

namespace {

using perception::splitmix64;

#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
// libFuzzer's convention for fuzz builds: a lower cap on what grows linearly with a number in the input,
// so the fuzzer explores the parser instead of million-run expansions (their cost: test_sweep, docs/sweeps.md).
constexpr std::size_t kMaxRuns = 10000;
#else
constexpr std::size_t kMaxRuns = 1000000;
#endif

// "file:line: key: what" in the style of the scenario parser.
[[noreturn]] void fail(const std::string& file, const YAML::Node& at, const std::string& key, const std::string& what) {
  std::ostringstream m;
  m << file;
  if (at && at.Mark().line >= 0) m << ":" << at.Mark().line + 1;
  m << ": " << (key.empty() ? "" : key + ": ") << what;
  throw ScenarioError(m.str());
}

// A node as one line of YAML (what --set takes).
std::string yaml_text(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  YAML::Emitter e;
  e.SetMapFormat(YAML::Flow);
  e.SetSeqFormat(YAML::Flow);
  e << n;
  return e.c_str();
}

std::optional<double> as_number(const YAML::Node& n) {
  double v;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) return std::nullopt;
  return v;
}

using perception::fnv1a;

// Uniform in [0, 1) for (sweep seed, draw, key): independent of the order of the keys in the file.
double draw_unit(std::uint64_t seed, std::size_t draw, const std::string& key) { return perception::keyed_unit(seed, draw, key); }

std::string integer_text(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.0f", v);
  return buf;
}

std::string number_text(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

// The value of a random parameter for one draw, as YAML text.
std::string draw_value(const SweepParameter& p, std::uint64_t seed, std::size_t draw) {
  const double u = draw_unit(seed, draw, p.key);
  switch (p.kind) {
    case SweepParameter::Kind::kUniform: {
      const double v = std::clamp(p.lo + u * (p.hi - p.lo), p.lo, p.hi);
      std::string t = number_text(v, 6);
      const double back = std::stod(t);
      if (back < p.lo) t = shortest_text(p.lo);
      if (back > p.hi) t = shortest_text(p.hi);
      return t;
    }
    case SweepParameter::Kind::kInt: {
      const double span = p.hi - p.lo + 1.0;
      return integer_text(std::min(p.hi, p.lo + std::floor(u * span)));
    }
    case SweepParameter::Kind::kChoice:
      return p.values[std::min(p.values.size() - 1, static_cast<std::size_t>(u * static_cast<double>(p.values.size())))];
    case SweepParameter::Kind::kGrid: break;
  }
  return {};
}

// The swept values that are checked one at a time: a grid's or choice's values, a range's ends and middle.
std::vector<std::string> probe_values(const SweepParameter& p) {
  switch (p.kind) {
    case SweepParameter::Kind::kGrid:
    case SweepParameter::Kind::kChoice: return p.values;
    case SweepParameter::Kind::kUniform: return {shortest_text(p.lo), shortest_text(p.hi), number_text(0.5 * (p.lo + p.hi), 6)};
    case SweepParameter::Kind::kInt: return {integer_text(p.lo), integer_text(p.hi)};
  }
  return {};
}

}  // namespace

namespace {

// The sweep file being read: its name for messages, its YAML, the keys fixed and swept so far.
struct SweepFile {
  std::string f;
  fs::path folder;
  YAML::Node root;
  std::set<std::string> fixed_keys, swept;
  fs::path resolve(const std::string& p) const { return fs::path(p).is_absolute() ? fs::path(p) : folder / p; }

  // A grid or random key: a key path not swept twice, not fixed, not the seed or the name.
  void check_key(const YAML::Node& at, const std::string& section, const std::string& key) {
    if (!is_key_path(key)) fail(f, at, section, "'" + key + "' is not a key path (letters, digits, '_' and '-' joined by '.')");
    if (key == "seed") fail(f, at, section + ".seed", "the run seed is swept with 'seeds:' (a count or a list)");
    if (key == "name") fail(f, at, section + ".name", "the scenario name cannot be swept");
    if (swept.count(key)) fail(f, at, section + "." + key, "is swept twice (grid and random)");
    if (fixed_keys.count(key)) fail(f, at, section + "." + key, "is also fixed in 'set:'");
    swept.insert(key);
  }
};

YAML::Node read_sweep_yaml(const fs::path& file) {
  const std::string f = file.string();
  std::error_code ec;
  if (!fs::exists(file, ec)) throw ScenarioError(f + ": no such sweep file");
  if (fs::is_directory(file, ec)) throw ScenarioError(f + ": is a folder, not a sweep file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(f);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(f + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
  if (!root || root.IsNull()) throw ScenarioError(f + ": the sweep file is empty");
  reject_duplicate_keys(root, f);
  if (!root.IsMap()) fail(f, root, "", "a sweep file must be a mapping of keys");
  static const std::set<std::string> kKeys = {"name", "scenario", "seed", "set", "grid", "random", "draws", "seeds", "timeout"};
  for (const auto& kv : root)
    if (!kKeys.count(kv.first.as<std::string>()))
      fail(f, kv.first, "", "unknown key '" + kv.first.as<std::string>() +
                                "' (expected name, scenario, seed, set, grid, random, draws, seeds, timeout)");
  return root;
}

// name, seed, timeout, set.
void read_header(SweepFile& in, const fs::path& file, Sweep& sw) {
  const std::string& f = in.f;
  const YAML::Node& root = in.root;
  sw.name = file.stem().string();
  if (const YAML::Node n = root["name"]) {
    if (!n.IsScalar() || n.Scalar().empty()) fail(f, n, "name", "expected a non-empty string, got " + describe(n));
    sw.name = n.Scalar();
  }
  if (!std::all_of(sw.name.begin(), sw.name.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'; }))
    fail(f, root["name"], "name", "'" + sw.name + "' may contain only letters, digits, '_', '-' and '.'");
  if (const YAML::Node n = root["seed"]) {
    long long v;
    if (!n.IsScalar() || !YAML::convert<long long>::decode(n, v) || v < 0)
      fail(f, n, "seed", "expected a non-negative integer, got " + describe(n));
    sw.seed = static_cast<std::uint64_t>(v);
  }
  if (const YAML::Node n = root["timeout"]) {
    const auto v = as_number(n);
    if (!v || *v <= 0) fail(f, n, "timeout", "expected a positive number of seconds, got " + describe(n));
    sw.timeout_s = *v;
  }

  // set: fixed settings
  if (const YAML::Node n = root["set"]) {
    if (!n.IsMap()) fail(f, n, "set", "expected a mapping of scenario keys to values, got " + describe(n));
    // Each entry is one --set: a dotted key path and a YAML value that replaces the scenario's.
    for (const auto& kv : n) {
      const std::string key = kv.first.as<std::string>();
      if (!is_key_path(key)) fail(f, kv.first, "set", "'" + key + "' is not a key path (letters, digits, '_' and '-' joined by '.')");
      sw.fixed.push_back(key + "=" + yaml_text(kv.second));
    }
  }
  for (const auto& s : sw.fixed) in.fixed_keys.insert(s.substr(0, s.find('=')));
}

void read_grid(SweepFile& in, Sweep& sw) {
  const std::string& f = in.f;
  const YAML::Node& root = in.root;
  if (const YAML::Node g = root["grid"]) {
    if (!g.IsMap()) fail(f, g, "grid", "expected a mapping of scenario keys to lists of values, got " + describe(g));
    if (g.size() == 0) fail(f, g, "grid", "empty grid: give at least one key with a list of values (or leave grid out)");
    for (const auto& kv : g) {
      const std::string key = kv.first.as<std::string>();
      in.check_key(kv.first, "grid", key);
      SweepParameter p;
      p.key = key;
      p.kind = SweepParameter::Kind::kGrid;
      p.line = kv.first.Mark().line + 1;
      if (!kv.second.IsSequence()) fail(f, kv.second, "grid." + key, "expected a list of values, got " + describe(kv.second));
      if (kv.second.size() == 0) fail(f, kv.second, "grid." + key, "empty list of values: the sweep would have no runs");
      std::set<std::string> seen;
      for (const auto& v : kv.second) {
        const std::string text = yaml_text(v);
        if (key == "scenario" && (!v.IsScalar() || text.empty())) fail(f, v, "grid.scenario", "expected scenario file names");
        if (!seen.insert(text).second) fail(f, v, "grid." + key, "value '" + text + "' is listed twice");
        p.values.push_back(text);
      }
      sw.parameters.push_back(p);
    }
  }
}

// random keys and draws.
void read_random(SweepFile& in, Sweep& sw) {
  const std::string& f = in.f;
  const YAML::Node& root = in.root;
  const YAML::Node draws = root["draws"];
  if (const YAML::Node r = root["random"]) {
    if (!r.IsMap()) fail(f, r, "random", "expected a mapping of scenario keys to {uniform: [lo, hi]}, {int: [lo, hi]} or {choice: [...]}");
    if (r.size() == 0) fail(f, r, "random", "no keys: give at least one key (or leave random out)");
    for (const auto& kv : r) {
      const std::string key = kv.first.as<std::string>();
      const std::string where = "random." + key;
      in.check_key(kv.first, "random", key);
      if (key == "scenario") fail(f, kv.first, where, "the base scenario is swept in grid:, not drawn");
      const YAML::Node spec = kv.second;
      if (!spec.IsMap() || spec.size() != 1)
        fail(f, spec, where, "expected exactly one of {uniform: [lo, hi]}, {int: [lo, hi]}, {choice: [values]}");
      const std::string kind = spec.begin()->first.as<std::string>();
      const YAML::Node arg = spec.begin()->second;
      SweepParameter p;
      p.key = key;
      p.line = kv.first.Mark().line + 1;
      if (kind == "uniform" || kind == "int") {
        p.kind = kind == "uniform" ? SweepParameter::Kind::kUniform : SweepParameter::Kind::kInt;
        if (!arg.IsSequence() || arg.size() != 2) fail(f, arg, where + "." + kind, "expected [lo, hi]");
        const auto lo = as_number(arg[0]), hi = as_number(arg[1]);
        if (!lo) fail(f, arg, where + "." + kind, "lower end " + describe(arg[0]) + " is not a number");
        if (!hi) fail(f, arg, where + "." + kind, "upper end " + describe(arg[1]) + " is not a number");
        if (kind == "uniform" && !(*lo < *hi))
          fail(f, arg, where + ".uniform", "bad range: lower end " + arg[0].Scalar() + " must be below upper end " + arg[1].Scalar());
        if (kind == "int") {
          if (std::floor(*lo) != *lo || std::floor(*hi) != *hi || std::abs(*lo) > 1e15 || std::abs(*hi) > 1e15)
            fail(f, arg, where + ".int", "the ends must be integers, got [" + arg[0].Scalar() + ", " + arg[1].Scalar() + "]");
          if (*lo > *hi)
            fail(f, arg, where + ".int", "bad range: lower end " + arg[0].Scalar() + " is above upper end " + arg[1].Scalar());
        }
        if (!std::isfinite(*hi - *lo)) fail(f, arg, where + "." + kind, "the range is too wide");
        p.lo = *lo;
        p.hi = *hi;
      } else if (kind == "choice") {
        p.kind = SweepParameter::Kind::kChoice;
        if (!arg.IsSequence() || arg.size() == 0) fail(f, arg, where + ".choice", "expected a non-empty list of values");
        for (const auto& v : arg) p.values.push_back(yaml_text(v));
      } else {
        fail(f, spec, where, "'" + kind + "' is not one of: uniform, int, choice");
      }
      sw.parameters.push_back(p);
    }
    if (!draws) fail(f, r, "draws", "missing: random keys need 'draws: N' (random points per grid point)");
  }
  if (draws) {
    long long v;
    if (!root["random"]) fail(f, draws, "draws", "given without random: keys to draw");
    if (!draws.IsScalar() || !YAML::convert<long long>::decode(draws, v) || v < 1 || v > static_cast<long long>(kMaxRuns))
      fail(f, draws, "draws", "expected an integer 1.." + std::to_string(kMaxRuns) + ", got " + describe(draws));
    sw.draws = static_cast<std::size_t>(v);
  }

}

void read_seeds(const SweepFile& in, Sweep& sw) {
  const std::string& f = in.f;
  const YAML::Node& root = in.root;
  // seeds: a count (seed, seed + 1, ...) or a list; none: the scenario's own seed
  if (const YAML::Node n = root["seeds"]) {
    long long v;
    if (n.IsScalar()) {
      if (!YAML::convert<long long>::decode(n, v) || v < 1 || v > static_cast<long long>(kMaxRuns))
        fail(f, n, "seeds", "expected a count >= 1 or a list of seeds, got " + describe(n));
      for (long long i = 0; i < v; ++i) sw.seeds.push_back(sw.seed + static_cast<std::uint64_t>(i));
    } else if (n.IsSequence()) {
      if (n.size() == 0) fail(f, n, "seeds", "empty list: the sweep would have no runs");
      std::set<std::uint64_t> seen;
      for (const auto& e : n) {
        if (!e.IsScalar() || !YAML::convert<long long>::decode(e, v) || v < 0)
          fail(f, e, "seeds", "expected non-negative integers, got " + describe(e));
        if (!seen.insert(static_cast<std::uint64_t>(v)).second) fail(f, e, "seeds", "seed " + e.Scalar() + " is listed twice");
        sw.seeds.push_back(static_cast<std::uint64_t>(v));
      }
    } else {
      fail(f, n, "seeds", "expected a count >= 1 or a list of seeds, got " + describe(n));
    }
  }

}

// The base scenarios (as written -> loaded with the fixed settings) and their names in order.
std::map<std::string, Scenario> load_bases(const SweepFile& in, const Sweep& sw, std::vector<std::string>& base_names) {
  const std::string& f = in.f;
  const YAML::Node& root = in.root;
  // The base scenarios: the file's `scenario`, or each value of grid.scenario.
  const SweepParameter* scenario_param = nullptr;
  for (const auto& p : sw.parameters)
    if (p.key == "scenario") scenario_param = &p;
  const YAML::Node base_node = root["scenario"];
  if (scenario_param && base_node) fail(f, base_node, "scenario", "given both here and in grid.scenario");
  if (!scenario_param && !base_node) fail(f, root, "scenario", "missing: the base scenario file (relative to the sweep file)");
  if (base_node && (!base_node.IsScalar() || base_node.Scalar().empty()))
    fail(f, base_node, "scenario", "expected a scenario file name, got " + describe(base_node));
  std::map<std::string, Scenario> bases;  // as written -> loaded with the fixed settings
  base_names = scenario_param ? scenario_param->values : std::vector<std::string>{base_node.Scalar()};
  for (const auto& b : base_names) {
    const YAML::Node at = scenario_param ? root["grid"]["scenario"] : base_node;
    const std::string key = scenario_param ? "grid.scenario" : "scenario";
    try {
      bases.emplace(b, load_scenario(in.resolve(b), {{}, sw.fixed}));
    } catch (const ScenarioError& e) {
      fail(f, at, sw.fixed.empty() ? key : key + " with set", e.what());
    }
  }
  return bases;
}

void validate_swept_values(const SweepFile& in, const Sweep& sw, const std::map<std::string, Scenario>& bases) {
  const std::string& f = in.f;
  // Each swept value on its own, with the fixed settings, on every base scenario.
  for (const auto& p : sw.parameters) {
    if (p.key == "scenario") continue;
    const std::string section = p.kind == SweepParameter::Kind::kGrid ? "grid." : "random.";
    for (const auto& v : probe_values(p))
      for (const auto& [name, base] : bases) {
        std::vector<std::string> settings = sw.fixed;
        settings.push_back(p.key + "=" + v);
        try {
          load_scenario(in.resolve(name), {{}, settings});
        } catch (const ScenarioError& e) {
          throw ScenarioError(f + ":" + std::to_string(p.line) + ": " + section + p.key + ": value '" + v + "': " + e.what());
        }
      }
  }
}

// The runs: seed-major, then grid points, then random draws; each with its id.
void expand_runs(const SweepFile& in, Sweep& sw, const std::map<std::string, Scenario>& bases, const std::vector<std::string>& base_names) {
  const std::string& f = in.f;
  // Seed-major (an interrupted or partial sweep has covered every point evenly), then grid
  // points (first key outermost), then random draws.
  std::size_t grid_points = 1;
  for (const auto& p : sw.parameters)
    if (p.kind == SweepParameter::Kind::kGrid) {
      if (grid_points > kMaxRuns / p.values.size()) throw ScenarioError(f + ": the grid has more than " + std::to_string(kMaxRuns) + " points");
      grid_points *= p.values.size();
    }
  const std::size_t per_grid = std::max<std::size_t>(1, sw.draws);
  const std::size_t points = grid_points * per_grid;
  const std::size_t seed_count = sw.seeds.empty() ? 1 : sw.seeds.size();
  if (points > kMaxRuns / seed_count) throw ScenarioError(f + ": the sweep has more than " + std::to_string(kMaxRuns) + " runs");
  // Ids as their 48-bit values, sorted once at the end: a set of strings was most of a million-run
  // expansion's time.
  std::vector<std::uint64_t> ids;
  ids.reserve(points * seed_count);
  sw.runs.reserve(points * seed_count);
  std::map<std::string, std::filesystem::path> resolved;
  for (const auto& b : base_names) resolved.emplace(b, in.resolve(b));
  std::vector<std::size_t> digit(sw.parameters.size(), 0);
  std::string identity;
  for (std::size_t s = 0; s < seed_count; ++s)
    for (std::size_t point = 0; point < points; ++point) {
      SweepRun run;
      run.index = sw.runs.size();
      run.point = point;
      std::size_t g = point / per_grid;
      if (sw.draws > 0) run.draw = point % per_grid;
      // Grid digits, last key fastest.
      std::fill(digit.begin(), digit.end(), 0);
      for (std::size_t k = sw.parameters.size(); k-- > 0;)
        if (sw.parameters[k].kind == SweepParameter::Kind::kGrid) {
          digit[k] = g % sw.parameters[k].values.size();
          g /= sw.parameters[k].values.size();
        }
      std::string base_name = base_names.front();
      run.settings = sw.fixed;
      for (std::size_t k = 0; k < sw.parameters.size(); ++k) {
        const SweepParameter& p = sw.parameters[k];
        const std::string v = p.kind == SweepParameter::Kind::kGrid ? p.values[digit[k]] : draw_value(p, sw.seed, *run.draw);
        run.parameters.emplace_back(p.key, v);
        if (p.key == "scenario")
          base_name = v;
        else
          run.settings.push_back(p.key + "=" + v);
      }
      run.scenario = resolved.at(base_name);
      run.seed = sw.seeds.empty() ? bases.at(base_name).seed : sw.seeds[s];
      // The id: a hash of everything that makes the run what it is.
      identity = "scenario=" + base_name + "\n";
      for (const auto& st : run.settings) identity += st + "\n";
      if (run.draw) identity += "draw=" + std::to_string(*run.draw) + "\n";
      identity += "seed=" + std::to_string(run.seed);
      const std::uint64_t id_value = splitmix64(fnv1a(identity)) >> 16;
      char id[32];
      std::snprintf(id, sizeof id, "%012llx", static_cast<unsigned long long>(id_value));
      run.id = id;
      ids.push_back(id_value);
      sw.runs.push_back(std::move(run));
    }
  std::sort(ids.begin(), ids.end());
  if (const auto twin = std::adjacent_find(ids.begin(), ids.end()); twin != ids.end()) {
    char id[32];
    std::snprintf(id, sizeof id, "%012llx", static_cast<unsigned long long>(*twin));
    throw ScenarioError(f + ": two runs have the id " + id + " (duplicate runs?)");
  }
}

void validate_runs(const std::string& f, const Sweep& sw) {
  // Runs that differ only in their seed load the same scenario file with the same settings, and the
  // expansion is seed-major: the first seed's runs (up to the next point 0) are every (file, settings)
  // pair once. The loader reads nothing else, so the other seeds' runs would give the same answer.
  for (const SweepRun& run : sw.runs) {
    if (run.index > 0 && run.point == 0) break;
    try {
      load_scenario(run.scenario, run.overrides());
    } catch (const ScenarioError& e) {
      std::string what;
      for (const auto& [k, v] : run.parameters) what += (what.empty() ? "" : ", ") + k + "=" + v;
      throw ScenarioError(f + ": run " + run.id + " (" + what + (what.empty() ? "" : ", ") + "seed " + std::to_string(run.seed) + "): " + e.what());
    }
  }
}

}  // namespace

Sweep load_sweep(const fs::path& file, bool validate) {
  SweepFile in{file.string(), file.parent_path(), read_sweep_yaml(file), {}, {}};
  Sweep sw;
  sw.file = file;
  read_header(in, file, sw);
  read_grid(in, sw);
  read_random(in, sw);
  read_seeds(in, sw);
  std::vector<std::string> base_names;
  const std::map<std::string, Scenario> bases = load_bases(in, sw, base_names);
  // Each swept value on its own, then every run fully resolved, before any starts.
  if (validate) validate_swept_values(in, sw, bases);
  expand_runs(in, sw, bases, base_names);
  if (validate) validate_runs(in.f, sw);
  return sw;
}

Shard parse_shard(const std::string& text) {
  const std::string option = "--shard '" + text + "'";
  const auto slash = text.find('/');
  if (slash == std::string::npos) throw std::invalid_argument(option + ": expected i/N, e.g. 0/4");
  Shard s;
  try {
    std::size_t a = 0, b = 0;
    s.index = std::stoi(text.substr(0, slash), &a);
    s.count = std::stoi(text.substr(slash + 1), &b);
    if (a != slash || b != text.size() - slash - 1) throw std::invalid_argument("trailing text");
  } catch (const std::exception&) {
    throw std::invalid_argument(option + ": expected i/N with integers, e.g. 0/4");
  }
  if (s.count < 1) throw std::invalid_argument(option + ": N must be >= 1");
  if (s.index < 0 || s.index >= s.count) throw std::invalid_argument(option + ": i must be in 0.." + std::to_string(s.count - 1));
  return s;
}

std::vector<const SweepRun*> shard_runs(const Sweep& sweep, Shard shard) {
  std::vector<const SweepRun*> out;
  for (const SweepRun& r : sweep.runs)
    if (r.index % static_cast<std::size_t>(shard.count) == static_cast<std::size_t>(shard.index)) out.push_back(&r);
  return out;
}

}  // namespace twinrig::scenarios
