#include "tuning/tune.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <exception>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <nlopt.hpp>
#include <semaphore>
#include <sstream>
#include <thread>

#include "batch/child_process.hpp"
#include "tuning/ensemble.hpp"
#include "core/number_text.hpp"
#include "core/yaml_paths.hpp"
#include "twinrig/scenarios/runner.hpp"
#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/scenarios/scenario.hpp"
#include "twinrig/perception/random.hpp"

namespace twinrig::scenarios {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

// The search (docs/tuning.md). All of it is fixed by the budget, the number of keys and the seed, never
// by --jobs or by timing, so the same inputs give the same trials on any machine.
constexpr nlopt::algorithm kLocalAlgorithm = nlopt::LN_SBPLX;  // Subplex: robust to failed (penalised) points
constexpr const char* kLocalAlgorithmName = "LN_SBPLX";
constexpr int kScreeningDivisor = 4;         // a quarter of the trials after the baseline screen
constexpr int kMinScreeningBudget = 8;       // below this budget every trial goes to the local searches
constexpr int kEvalsPerSearchPerKey = 2;     // a local search gets at least 2 (d + 1) trials
constexpr int kMaxSearches = 8;
constexpr double kInitialStep = 0.15;        // normalised: 15 % of each key's interval
constexpr double kXtolAbs = 1e-3;            // normalised: a search has converged at 0.1 % of the interval
constexpr double kMinStartDistance = 0.1;    // normalised max-norm distance between two search starts
constexpr double kFailurePenalty = 1e9;      // what the optimiser sees for a failed or timed-out trial
constexpr long long kMaxBudget = 100000;
constexpr long long kMaxJobs = 1024;
constexpr int kMaxCachedCallsInARow = 1000;  // a search that only revisits points has stalled

// Trial timeout: the first trial (the baseline) gets kFirstTrialTimeout_s; every later trial
// max(kMinTrialTimeout_s, kTimeoutFactor x the baseline's wall time).
constexpr double kFirstTrialTimeout_s = 300.0;
constexpr double kMinTrialTimeout_s = 30.0;
constexpr double kTimeoutFactor = 20.0;

// ---------------------------------------------------------------------------------------------
// Numbers as text

// A whole-string finite number, or nothing.
std::optional<double> parse_number(const std::string& s) {
  double v = 0.0;
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, v);
  if (s.empty() || r.ec != std::errc() || r.ptr != end || !std::isfinite(v)) return std::nullopt;
  return v;
}

// ---------------------------------------------------------------------------------------------
// Deterministic well-spread points: the Halton sequence shifted per key by a seeded offset
// (Cranley-Patterson rotation). Point i (i >= 1) in [0, 1)^d.

class ShiftedHalton {
 public:
  ShiftedHalton(std::size_t dims, std::uint64_t seed) {
    perception::SplitMix64 rng(seed ^ 0x7475'6E65'5F68'616Cull);  // "tune_hal"
    for (std::uint64_t candidate = 2; primes_.size() < dims; ++candidate) {
      bool prime = true;
      for (std::uint64_t p : primes_) prime = prime && candidate % p != 0;
      if (prime) primes_.push_back(candidate);
    }
    for (std::size_t k = 0; k < dims; ++k) shifts_.push_back(rng.uniform());
  }
  std::vector<double> point(std::uint64_t i) const {
    std::vector<double> u(primes_.size());
    for (std::size_t k = 0; k < primes_.size(); ++k) {
      double f = 1.0, r = 0.0;
      for (std::uint64_t n = i; n > 0; n /= primes_[k]) {
        f /= static_cast<double>(primes_[k]);
        r += f * static_cast<double>(n % primes_[k]);
      }
      u[k] = r + shifts_[k];
      if (u[k] >= 1.0) u[k] -= 1.0;
    }
    return u;
  }

 private:
  std::vector<std::uint64_t> primes_;
  std::vector<double> shifts_;
};

double max_norm_distance(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) d = std::max(d, std::abs(a[k] - b[k]));
  return d;
}

// ---------------------------------------------------------------------------------------------
// The validated plan

struct TunedKey {
  TuneParam param;
  std::optional<double> baseline;  ///< the scenario file's value; nothing when the key is left at its default
};

struct ObjectiveTerm {
  std::string metric;
  double bound = 1.0;  ///< the criterion's max
};

struct Plan {
  fs::path scenario_file;            ///< absolute, as handed to every trial
  std::vector<fs::path> overlays;    ///< absolute, handed to every trial
  Scenario scenario;
  std::vector<TunedKey> keys;
  std::string objective_metric;      ///< empty: the sum of `terms`
  std::vector<ObjectiveTerm> terms;
  long long budget = 1;
  int jobs = 1;
  std::uint64_t seed = 0;
  bool seed_overridden = false;      ///< trials get --seed, and the overlay a seed key
  fs::path out_dir;
  fs::path executable;
  double trial_timeout_s = 0.0;      ///< 0: automatic
  bool quiet = false;
  std::optional<Ensemble> ensemble;  ///< robust tuning: every trial scored on its tuning plants
  std::string label;                 ///< "nominal" or "robust" in the progress lines of a robust tuning
  // The search design.
  int screening = 0;                 ///< trials 1 .. screening: shifted Halton points
  std::vector<int> shares;           ///< trials per local search
};

// Checks that `key` is a real-valued scenario key taking every value of [lo, hi]; returns the file's
// value of it. The scenario parser is the judge: it rejects unknown keys, wrong types and values out
// of range, so the key is loaded set to lo, to hi and to an inner non-round value.
std::optional<double> check_key(const fs::path& file, const std::vector<fs::path>& overlays, const std::vector<YAML::Node>& sources,
                                const TuneParam& p, const std::string& option) {
  const auto loads = [&](const std::string& value) -> std::optional<std::string> {
    try {
      load_scenario(file, ScenarioOverrides{overlays, {p.key + "=" + value}});
      return std::nullopt;
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
  };
  std::optional<double> baseline;
  for (const YAML::Node& root : sources) {  // the last overlay that sets the key, else the scenario file
    const auto node = find_key(root, p.key);
    if (!node) continue;
    double v = 0.0;
    if (!node->IsScalar() || !YAML::convert<double>::decode(*node, v) || !std::isfinite(v))
      throw TuneError(option + ": " + p.key + " is not a number: the scenario has " + describe(*node));
    baseline = v;
    break;
  }
  for (const double v : {p.lo, p.hi})
    if (auto error = loads(shortest_text(v))) throw TuneError(option + ": " + *error);
  const double inner = p.lo + (p.hi - p.lo) * 0.3819660112501051;  // golden section: not a round number
  if (auto error = loads(shortest_text(inner))) {
    const bool integer = error->find("expected an integer") != std::string::npos;
    throw TuneError(option + ": value " + shortest_text(inner) + " inside the range is rejected: " + *error +
                    (integer ? " (tune searches real values: integer keys cannot be tuned)" : ""));
  }
  if (!loads("twinrig-tune-probe"))
    throw TuneError(option + ": " + p.key + " is not a number: the scenario takes text for it");
  return baseline;
}


Plan make_plan(const TuneOptions& o) {
  Plan plan;
  plan.scenario = load_scenario(o.scenario, ScenarioOverrides{o.overlays, {}});
  plan.scenario_file = fs::absolute(o.scenario).lexically_normal();
  for (const fs::path& overlay : o.overlays) plan.overlays.push_back(fs::absolute(overlay).lexically_normal());

  if (o.budget < 1 || o.budget > kMaxBudget)
    throw TuneError("--budget " + std::to_string(o.budget) + ": expected 1.." + std::to_string(kMaxBudget) + " trials");
  plan.budget = o.budget;
  if (o.jobs < 0 || o.jobs > kMaxJobs)
    throw TuneError("--jobs " + std::to_string(o.jobs) + ": expected 1.." + std::to_string(kMaxJobs) +
                    " (or 0: one per hardware thread)");
  plan.jobs = o.jobs > 0 ? static_cast<int>(o.jobs) : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (o.params.empty()) throw TuneError("--param: give at least one key=lo:hi to tune");

  // Every key: well formed, once, a number in the scenario's schema over the whole interval.
  std::vector<YAML::Node> sources;
  for (auto it = o.overlays.rbegin(); it != o.overlays.rend(); ++it) sources.push_back(YAML::LoadFile(it->string()));
  sources.push_back(YAML::LoadFile(o.scenario.string()));
  for (const std::string& text : o.params) {
    const TuneParam p = parse_tune_param(text);
    for (const auto& k : plan.keys)
      if (k.param.key == p.key) throw TuneError("--param '" + text + "': " + p.key + " is given twice");
    plan.keys.push_back({p, check_key(o.scenario, o.overlays, sources, p, "--param '" + text + "'")});
  }

  // The objective.
  const std::vector<std::string> known = plan.scenario.metric_names();
  if (!o.objective.empty()) {
    if (std::find(known.begin(), known.end(), o.objective) == known.end()) {
      std::string list;
      for (const auto& m : known) list += (list.empty() ? "" : ", ") + m;
      throw TuneError("--objective '" + o.objective + "': unknown metric for task " + plan.scenario.task_type +
                      "; known: " + list);
    }
    plan.objective_metric = o.objective;
  } else {
    for (const Criterion& c : plan.scenario.criteria)
      if (c.max && *c.max > 0.0) plan.terms.push_back({c.metric, *c.max});
    if (plan.terms.empty())
      throw TuneError(o.scenario.string() + ": no criterion has a positive max bound to build the default "
                      "objective from; give --objective METRIC");
  }

  plan.seed = o.seed.value_or(plan.scenario.seed);
  plan.seed_overridden = o.seed && *o.seed != plan.scenario.seed;
  plan.out_dir = fs::absolute(o.out_dir.empty() ? fs::path("renders") / plan.scenario.name / ("tune-" + utc_stamp())
                                                : o.out_dir).lexically_normal();
  if (o.executable.empty()) {
    std::error_code ec;
    plan.executable = fs::read_symlink("/proc/self/exe", ec);
    if (ec) throw std::runtime_error("/proc/self/exe: cannot find the twinrig executable: " + ec.message());
  } else {
    plan.executable = fs::absolute(o.executable);
  }
  plan.trial_timeout_s = o.trial_timeout_s;
  plan.quiet = o.quiet;
  if (!o.ensemble.empty()) {
    plan.ensemble = load_ensemble(o.ensemble, o.scenario, o.overlays, plan.seed);
    for (const EnsembleKey& k : plan.ensemble->keys)
      for (const TunedKey& t : plan.keys)
        if (t.param.key == k.key)
          throw TuneError("--ensemble " + o.ensemble.string() + ": " + k.key + " is both tuned (--param) and drawn for the plants");
  }

  // The search design: baseline, screening, then local searches of near-equal shares.
  const long long rest = plan.budget - 1;
  const long long d = static_cast<long long>(plan.keys.size());
  plan.screening = plan.budget >= kMinScreeningBudget ? static_cast<int>(rest / kScreeningDivisor) : 0;
  const long long local = rest - plan.screening;
  if (local > 0) {
    const long long searches = std::clamp(local / (kEvalsPerSearchPerKey * (d + 1)), 1LL, static_cast<long long>(kMaxSearches));
    for (long long s = 0; s < searches; ++s)
      plan.shares.push_back(static_cast<int>(local / searches + (s < local % searches ? 1 : 0)));
  }
  return plan;
}

// ---------------------------------------------------------------------------------------------
// One trial: a child `twinrig run`

enum class TrialStatus { kOk, kFailed, kTimeout };

const char* status_name(TrialStatus s) {
  switch (s) {
    case TrialStatus::kOk: return "ok";
    case TrialStatus::kFailed: return "failed";
    case TrialStatus::kTimeout: return "timeout";
  }
  return "failed";
}

// One child `twinrig run` of a trial's values, on the scenario's plant or on one plant of an ensemble.
struct PlantRun {
  int plant = -1;                           ///< ensemble plant index; -1: the scenario's own
  std::uint64_t seed = 0;
  TrialStatus status = TrialStatus::kFailed;
  double objective = std::numeric_limits<double>::quiet_NaN();
  std::map<std::string, double> metrics;
  std::string message;
  double wall_s = 0.0;
};

struct Trial {
  int index = 0;
  std::string phase;                        ///< baseline, screening or search
  int search = -1;                          ///< local search number (phase search)
  std::vector<double> point;                ///< normalised [0, 1] per key
  std::vector<std::string> texts;           ///< values as handed to --set; empty text: scenario's own value
  TrialStatus status = TrialStatus::kFailed;
  double objective = std::numeric_limits<double>::quiet_NaN();  ///< minimised; NaN unless ok
  std::map<std::string, double> metrics;    ///< from the trial's report.json (NaN for null)
  std::string message;                      ///< why a trial failed
  double wall_s = 0.0;                      ///< wall-clock time of the trial (its plants' runs overlap), s
  double longest_run_s = 0.0;               ///< its slowest child process, s (sets the timeout)
  std::vector<PlantRun> plants;             ///< robust tuning: each tuning plant's run
  int worst_plant = -1;                     ///< robust tuning: the plant of the highest objective (its metrics are the trial's)
  bool done = false;

  double optimiser_value() const { return status == TrialStatus::kOk ? objective : kFailurePenalty; }
};

// ---------------------------------------------------------------------------------------------
// Child runs of a trial's values

using Slots = std::counting_semaphore<kMaxJobs>;

// The objective of one run's metrics (NaN with `undefined` set when a metric it needs is missing).
double objective_of(const Plan& plan, const std::map<std::string, double>& metrics, std::string& undefined) {
  const auto metric = [&](const std::string& name) {
    const auto it = metrics.find(name);
    return it == metrics.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
  };
  if (!plan.objective_metric.empty()) {
    const double v = metric(plan.objective_metric);
    if (!std::isfinite(v)) undefined = plan.objective_metric;
    return v;
  }
  double sum = 0.0;
  for (const auto& term : plan.terms) {
    const double v = metric(term.metric);
    if (!std::isfinite(v) && undefined.empty()) undefined = term.metric;
    sum += v / term.bound;
  }
  return sum;
}

// Runs the tuned keys' values `texts` (empty text: the scenario's own value) on one plant (none: the
// scenario's) in `folder`, in a child process once a job slot is free, and scores it.
PlantRun run_on_plant(const Plan& plan, Slots& slots, const std::vector<std::string>& texts, const EnsemblePlant* plant,
                      const fs::path& folder, double timeout_s) {
  ChildRun run;
  run.scenario = plan.scenario_file;
  run.overlays = plan.overlays;
  if (plant)
    run.seed = plant->seed;
  else if (plan.seed_overridden)
    run.seed = plan.seed;
  for (std::size_t k = 0; k < plan.keys.size(); ++k)
    if (!texts[k].empty()) run.settings.push_back(plan.keys[k].param.key + "=" + texts[k]);
  if (plant)
    for (const std::string& setting : plant->settings()) run.settings.push_back(setting);
  run.folder = folder;

  PlantRun r;
  r.plant = plant ? plant->index : -1;
  r.seed = run.seed.value_or(plan.scenario.seed);
  // The same child-run code as every sweep: a crash, an error or a hang is this run's result.
  slots.acquire();
  const ChildRunResult child = run_scenario_child(plan.executable, run, timeout_s);
  slots.release();
  r.wall_s = child.wall_s;
  r.metrics = child.metrics;
  if (child.status == ChildStatus::kTimeout) {
    r.status = TrialStatus::kTimeout;
    r.message = child.reason;
    return r;
  }
  if (child.status != ChildStatus::kPassed && child.status != ChildStatus::kFailed) {
    r.message = child.reason;
    return r;
  }
  std::string undefined;
  const double objective = objective_of(plan, r.metrics, undefined);
  if (!undefined.empty()) {
    r.message = "objective undefined: metric " + undefined + " is missing or not finite";
    return r;
  }
  r.status = TrialStatus::kOk;
  r.objective = objective;
  return r;
}

std::string plant_folder(int plant) {
  std::ostringstream name;
  name << "plant_" << std::setw(2) << std::setfill('0') << plant;
  return name.str();
}

// Runs `texts` on every plant of `plants`, in folder/plant_NN/, as many at once as there are job slots.
std::vector<PlantRun> run_on_plants(const Plan& plan, Slots& slots, const std::vector<std::string>& texts,
                                    const std::vector<EnsemblePlant>& plants, const fs::path& folder, double timeout_s) {
  std::vector<PlantRun> runs(plants.size());
  for (const EnsemblePlant& p : plants) fs::create_directories(folder / plant_folder(p.index));
  std::atomic<std::size_t> next{0};
  {
    std::vector<std::jthread> workers;
    for (int w = 0; w < std::min<int>(plan.jobs, static_cast<int>(plants.size())); ++w)
      workers.emplace_back([&] {
        for (std::size_t i = next++; i < plants.size(); i = next++)
          runs[i] = run_on_plant(plan, slots, texts, &plants[i], folder / plant_folder(plants[i].index), timeout_s);
      });
  }
  return runs;
}

// A trial's result from its plants' runs: failed (or timed out) when any run did, else the ensemble's
// aggregate of their objectives, with the worst plant's metrics.
void combine(const Ensemble& ensemble, Trial& t) {
  t.longest_run_s = 0.0;
  for (const PlantRun& r : t.plants) t.longest_run_s = std::max(t.longest_run_s, r.wall_s);
  for (const PlantRun& r : t.plants)
    if (r.status != TrialStatus::kOk) {
      t.status = r.status;
      t.message = "plant " + std::to_string(r.plant) + ": " + r.message;
      t.metrics = r.metrics;
      t.worst_plant = r.plant;
      return;
    }
  std::vector<double> objectives;
  std::size_t worst = 0;
  for (std::size_t i = 0; i < t.plants.size(); ++i) {
    objectives.push_back(t.plants[i].objective);
    if (t.plants[i].objective > t.plants[worst].objective) worst = i;
  }
  t.status = TrialStatus::kOk;
  t.objective = ensemble.objective(objectives);
  t.metrics = t.plants[worst].metrics;
  t.worst_plant = t.plants[worst].plant;
}

nlohmann::json json_number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json plants_json(const std::vector<PlantRun>& runs) {
  nlohmann::json a = nlohmann::json::array();
  for (const PlantRun& r : runs) {
    nlohmann::json e = {{"plant", r.plant}, {"seed", r.seed}, {"status", status_name(r.status)}, {"objective", json_number(r.objective)},
                        {"wall_s", r.wall_s}};
    if (!r.message.empty()) e["message"] = r.message;
    a.push_back(e);
  }
  return a;
}

nlohmann::json ensemble_json(const Ensemble& e) {
  using nlohmann::json;
  json keys = json::array();
  for (const EnsembleKey& k : e.keys) {
    json j = {{"key", k.key}, {"uniform", {k.lo, k.hi}}, {"source", k.source}};
    if (!k.times.empty()) j["times"] = k.times;
    keys.push_back(j);
  }
  const auto plants = [](const std::vector<EnsemblePlant>& ps) {
    json a = json::array();
    for (const EnsemblePlant& p : ps) {
      json values = json::object();
      for (const auto& [key, value] : p.values) values[key] = *parse_number(value);
      a.push_back({{"plant", p.index}, {"seed", p.seed}, {"values", values}, {"redraws", p.redraws}});
    }
    return a;
  };
  return {{"file", e.file.string()},
          {"objective", e.objective_name()},
          {"seed", e.seed},
          {"identified", e.identified.empty() ? json(nullptr) : json(e.identified.string())},
          {"keys", keys},
          {"kept", e.kept},
          {"tuning_plants", plants(e.tuning)},
          {"validation_plants", plants(e.validation)}};
}

// ---------------------------------------------------------------------------------------------
// The tuner

class Tuner {
 public:
  explicit Tuner(Plan plan)
      : plan_(std::move(plan)),
        halton_(plan_.keys.size(), plan_.seed),
        trials_(static_cast<std::size_t>(plan_.budget)),
        slots_(plan_.jobs),
        tty_(::isatty(STDERR_FILENO) == 1) {
    int digits = 1;
    for (long long n = plan_.budget - 1; n >= 10; n /= 10) ++digits;
    index_digits_ = std::max(4, digits);
  }

  int run();

  const Trial* best() const { return best_trial(); }
  const Trial& baseline() const { return trials_[0]; }
  double trial_timeout() const { return timeout_s(); }
  std::string overlay_text() const { return best_trial() ? overlay_yaml(*best_trial()) : ""; }
  nlohmann::json report() const { return nlohmann::json::parse(report_json(true, wall_s_)); }

 private:
  // The scenario's name, and for a robust tuning which of its tunings this is.
  std::string title() const {
    if (plan_.label.empty()) return plan_.scenario.name;
    std::string t = plan_.scenario.name + " (" + plan_.label;
    if (plan_.ensemble)
      t += ": " + std::to_string(plan_.ensemble->tuning.size()) + " plants, " + plan_.ensemble->objective_name();
    return t + ")";
  }

  // Scenario values for a normalised point, to kTrialValueDigits significant digits, within [lo, hi].
  std::vector<std::string> texts_of(const std::vector<double>& u) const {
    std::vector<std::string> texts;
    for (std::size_t k = 0; k < plan_.keys.size(); ++k) {
      const TuneParam& p = plan_.keys[k].param;
      const double x = std::clamp(u[k], 0.0, 1.0);
      std::string t = rounded_text(p.lo + x * (p.hi - p.lo), kTrialValueDigits);
      const double v = *parse_number(t);
      if (v > p.hi) t = shortest_text(p.hi);
      if (v < p.lo) t = shortest_text(p.lo);
      texts.push_back(t);
    }
    return texts;
  }

  // The baseline's point: the scenario's values normalised and clamped; the middle for a default.
  std::vector<double> baseline_point() const {
    std::vector<double> u;
    for (const auto& k : plan_.keys)
      u.push_back(k.baseline ? std::clamp((*k.baseline - k.param.lo) / (k.param.hi - k.param.lo), 0.0, 1.0) : 0.5);
    return u;
  }

  fs::path trial_folder(int index) const {
    std::ostringstream name;
    name << std::setw(index_digits_) << std::setfill('0') << index;
    return plan_.out_dir / "trials" / name.str();
  }

  double timeout_s() const {
    if (plan_.trial_timeout_s > 0) return plan_.trial_timeout_s;
    std::lock_guard lock(mutex_);
    if (!trials_[0].done) return kFirstTrialTimeout_s;
    return std::max(kMinTrialTimeout_s, kTimeoutFactor * trials_[0].longest_run_s);
  }

  Trial evaluate(Trial t);
  void record(const Trial& t);
  void progress_line(bool final);
  void run_search(int search, std::vector<double> start);
  std::vector<std::vector<double>> search_starts() const;
  std::string report_json(bool complete, double wall_s) const;
  std::string overlay_yaml(const Trial& best) const;
  const Trial* best_trial() const;
  // 100 (baseline - best) / |baseline|; NaN when the baseline failed or is 0.
  double improvement_percent(const Trial* best) const {
    const Trial& base = trials_[0];
    if (!best || base.status != TrialStatus::kOk || base.objective == 0.0) return std::numeric_limits<double>::quiet_NaN();
    return 100.0 * (base.objective - best->objective) / std::abs(base.objective);
  }

  Plan plan_;
  ShiftedHalton halton_;
  mutable std::mutex mutex_;
  std::vector<Trial> trials_;  // by index; guarded by mutex_
  Slots slots_;
  bool tty_ = false;
  int index_digits_ = 4;
  Clock::time_point start_ = Clock::now();
  int finished_ = 0;           // guarded by mutex_
  int last_decile_ = 0;        // guarded by mutex_
  std::atomic<bool> abort_{false};
  std::exception_ptr error_;   // guarded by mutex_: the first tuner (not trial) failure
  double wall_s_ = 0.0;        // of the whole tuning, once it ran
};

// Runs one trial (a child process, or one per ensemble plant) and scores it. Waits for free job slots.
Trial Tuner::evaluate(Trial t) {
  const fs::path folder = trial_folder(t.index);
  fs::create_directories(folder);
  const double timeout = timeout_s();
  if (!plan_.ensemble) {
    const PlantRun r = run_on_plant(plan_, slots_, t.texts, nullptr, folder, timeout);
    t.status = r.status;
    t.objective = r.objective;
    t.metrics = r.metrics;
    t.message = r.message;
    t.wall_s = t.longest_run_s = r.wall_s;
  } else {
    const auto t0 = Clock::now();
    t.plants = run_on_plants(plan_, slots_, t.texts, plan_.ensemble->tuning, folder, timeout);
    combine(*plan_.ensemble, t);
    t.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  }
  t.done = true;
  return t;
}

const Trial* Tuner::best_trial() const {
  const Trial* best = nullptr;
  for (const Trial& t : trials_)
    if (t.done && t.status == TrialStatus::kOk && (!best || t.objective < best->objective)) best = &t;
  return best;
}

// Stores a finished trial, updates the progress line and, every tenth of the budget, the report.
void Tuner::record(const Trial& t) {
  std::lock_guard lock(mutex_);
  trials_[static_cast<std::size_t>(t.index)] = t;
  ++finished_;
  const int decile = static_cast<int>(10 * finished_ / plan_.budget);
  const bool step = decile > last_decile_;
  last_decile_ = std::max(last_decile_, decile);
  if (!plan_.quiet && (tty_ || step)) progress_line(false);
  if (step && finished_ < plan_.budget) {
    try {
      perception::atomic_write_file(plan_.out_dir / "tune_report.json",
                                    report_json(false, std::chrono::duration<double>(Clock::now() - start_).count()));
    } catch (const std::exception&) {
      if (!error_) error_ = std::current_exception();
      abort_ = true;
    }
  }
}

// "trial k/N, best so far, trials per second, time left"; called with mutex_ held.
void Tuner::progress_line(bool final) {
  const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
  const double rate = elapsed > 0 ? finished_ / elapsed : 0.0;
  std::ostringstream line;
  line << "tune " << title() << ": trial " << finished_ << "/" << plan_.budget;
  if (const Trial* best = best_trial())
    line << ", best " << std::setprecision(6) << best->objective << " (trial " << best->index << ")";
  else
    line << ", no successful trial yet";
  line << std::fixed << std::setprecision(2) << ", " << rate << " trials/s";
  if (!final && rate > 0) line << std::setprecision(0) << ", " << (plan_.budget - finished_) / rate << " s left";
  if (final) line << std::setprecision(1) << ", " << elapsed << " s";
  if (tty_)
    std::cerr << "\r" << line.str() << "\033[K" << (final ? "\n" : "") << std::flush;
  else
    std::cerr << line.str() << "\n" << std::flush;
}

// Search starts: search 0 from the scenario's own values; the others from the best screening points at
// least kMinStartDistance from every start chosen before, then from fresh Halton points.
std::vector<std::vector<double>> Tuner::search_starts() const {
  std::vector<std::vector<double>> starts{baseline_point()};
  const std::size_t searches = plan_.shares.size();
  std::vector<const Trial*> screened;
  for (int i = 1; i <= plan_.screening; ++i)
    if (trials_[static_cast<std::size_t>(i)].status == TrialStatus::kOk) screened.push_back(&trials_[static_cast<std::size_t>(i)]);
  std::stable_sort(screened.begin(), screened.end(), [](const Trial* a, const Trial* b) { return a->objective < b->objective; });
  for (const Trial* t : screened) {
    if (starts.size() >= searches) break;
    bool far = true;
    for (const auto& s : starts) far = far && max_norm_distance(s, t->point) >= kMinStartDistance;
    if (far) starts.push_back(t->point);
  }
  while (starts.size() < searches)
    starts.push_back(halton_.point(static_cast<std::uint64_t>(plan_.screening) + 1 + starts.size()));
  starts.resize(searches);
  return starts;
}

// Context of one NLopt run inside a local search.
struct SearchContext {
  std::function<double(const std::vector<double>&)> objective;
};

double nlopt_objective(const std::vector<double>& x, std::vector<double>& /*grad*/, void* data) {
  return static_cast<SearchContext*>(data)->objective(x);
}

// One local search: NLopt from `start`, restarting from fresh Halton points when it converges, until
// its share of the budget is spent. Its j-th trial has a fixed index, so the trials do not depend on
// which search runs faster.
void Tuner::run_search(int search, std::vector<double> start) {
  const int searches = static_cast<int>(plan_.shares.size());
  const int share = plan_.shares[static_cast<std::size_t>(search)];
  const int min_share = plan_.shares.back();
  const auto index_of = [&](int j) {
    const int first = 1 + plan_.screening;
    return j < min_share ? first + j * searches + search : first + min_share * searches + search;
  };
  // Points this search has scored, by their values: a revisit costs no trial.
  std::map<std::vector<std::string>, double> seen;
  if (search == 0) {
    std::lock_guard lock(mutex_);
    const Trial& base = trials_[0];
    const std::vector<std::string> texts = texts_of(start);
    bool same = true;
    for (std::size_t k = 0; k < plan_.keys.size(); ++k)
      same = same && plan_.keys[k].baseline && *parse_number(texts[k]) == *plan_.keys[k].baseline;
    if (same) seen[texts] = base.optimiser_value();
  }
  int used = 0, cached_in_a_row = 0;
  bool stalled = false;
  std::exception_ptr failure;  // a tuner failure inside the callback, rethrown after NLopt returns
  SearchContext context;
  context.objective = [&](const std::vector<double>& x) {
    if (abort_) throw nlopt::forced_stop();
    const std::vector<std::string> texts = texts_of(x);
    if (const auto it = seen.find(texts); it != seen.end()) {
      if (++cached_in_a_row > kMaxCachedCallsInARow) {
        stalled = true;
        throw nlopt::forced_stop();
      }
      return it->second;
    }
    if (used >= share) throw nlopt::forced_stop();
    cached_in_a_row = 0;
    Trial t;
    t.index = index_of(used++);
    t.phase = "search";
    t.search = search;
    t.point = x;
    t.texts = texts;
    try {
      t = evaluate(std::move(t));
      record(t);
    } catch (...) {
      failure = std::current_exception();
      throw nlopt::forced_stop();
    }
    return seen[texts] = t.optimiser_value();
  };
  const std::size_t d = plan_.keys.size();
  for (int restart = 0; used < share && !stalled && !abort_; ++restart) {
    nlopt::opt opt(kLocalAlgorithm, static_cast<unsigned>(d));
    opt.set_lower_bounds(std::vector<double>(d, 0.0));
    opt.set_upper_bounds(std::vector<double>(d, 1.0));
    opt.set_xtol_abs(kXtolAbs);
    opt.set_initial_step(kInitialStep);
    opt.set_min_objective(nlopt_objective, &context);
    std::vector<double> x =
        restart == 0 ? start
                     : halton_.point(static_cast<std::uint64_t>(plan_.screening) + 1 +
                                     static_cast<std::uint64_t>(restart * searches + search));
    double f = 0.0;
    try {
      opt.optimize(x, f);
    } catch (const nlopt::forced_stop&) {
    } catch (const std::exception&) {
      // NLopt gave up on this start (round-off, a degenerate simplex): restart elsewhere.
    }
    if (failure) std::rethrow_exception(failure);
  }
}

std::string Tuner::report_json(bool complete, double wall_s) const {
  using nlohmann::json;
  const auto number = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json j;
  j["scenario"] = plan_.scenario.name;
  j["scenario_file"] = plan_.scenario_file.string();
  j["complete"] = complete;
  int major = 0, minor = 0, bugfix = 0;
  nlopt::version(major, minor, bugfix);
  j["algorithm"] = {
      {"name", "screened multi-start local search"},
      {"local", kLocalAlgorithmName},
      {"nlopt_version", std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(bugfix)},
      {"screening", "Halton sequence with a seeded Cranley-Patterson shift"},
      {"screening_trials", plan_.screening},
      {"searches", plan_.shares.size()},
      {"search_budgets", plan_.shares},
      {"initial_step", kInitialStep},
      {"xtol_abs", kXtolAbs},
      {"value_digits", kTrialValueDigits},
      {"space", "each key normalised to [0, 1] over its interval"}};
  j["budget"] = plan_.budget;
  j["jobs"] = plan_.jobs;
  j["seed"] = plan_.seed;
  j["trial_timeout_s"] = number(plan_.trial_timeout_s > 0 ? plan_.trial_timeout_s
                                : trials_[0].done ? std::max(kMinTrialTimeout_s, kTimeoutFactor * trials_[0].longest_run_s)
                                                  : kFirstTrialTimeout_s);
  if (!plan_.objective_metric.empty()) {
    j["objective"] = {{"metric", plan_.objective_metric}, {"description", "the metric's value, minimised"}};
  } else {
    json terms = json::array();
    for (const auto& t : plan_.terms) terms.push_back({{"metric", t.metric}, {"max", t.bound}});
    j["objective"] = {{"sum_of", terms}, {"description", "sum over the criteria with a max bound of value / max, minimised"}};
  }
  json params = json::array();
  for (const auto& k : plan_.keys)
    params.push_back({{"key", k.param.key}, {"lo", k.param.lo}, {"hi", k.param.hi},
                      {"baseline", k.baseline ? json(*k.baseline) : json(nullptr)}});
  j["parameters"] = params;
  if (plan_.ensemble) j["ensemble"] = ensemble_json(*plan_.ensemble);
  if (!plan_.overlays.empty()) {
    j["overlays"] = json::array();
    for (const fs::path& o : plan_.overlays) j["overlays"].push_back(o.string());
  }

  const auto values_of = [&](const Trial& t) {
    json values = json::object();
    for (std::size_t k = 0; k < plan_.keys.size(); ++k) {
      const auto& key = plan_.keys[k];
      values[key.param.key] = k < t.texts.size() && !t.texts[k].empty() ? json(*parse_number(t.texts[k]))
                              : key.baseline      ? json(*key.baseline)
                                                  : json(nullptr);
    }
    return values;
  };
  json trials = json::array();
  int ok = 0, failed = 0, timeout = 0;
  for (const Trial& t : trials_) {
    if (!t.done) continue;
    ok += t.status == TrialStatus::kOk;
    failed += t.status == TrialStatus::kFailed;
    timeout += t.status == TrialStatus::kTimeout;
    json e;
    e["index"] = t.index;
    e["phase"] = t.phase;
    if (t.search >= 0) e["search"] = t.search;
    e["values"] = values_of(t);
    e["objective"] = number(t.objective);
    e["status"] = status_name(t.status);
    if (!t.message.empty()) e["message"] = t.message;
    json metrics = json::object();
    for (const auto& [name, v] : t.metrics) metrics[name] = number(v);
    e["metrics"] = metrics;
    e["folder"] = fs::relative(trial_folder(t.index), plan_.out_dir).string();
    e["wall_s"] = t.wall_s;
    if (!t.plants.empty()) {
      e["worst_plant"] = t.worst_plant;
      e["plants"] = plants_json(t.plants);
    }
    trials.push_back(e);
  }
  j["trials"] = trials;
  j["counts"] = {{"ok", ok}, {"failed", failed}, {"timeout", timeout}};

  const Trial& base = trials_[0];
  j["baseline"] = {{"trial", 0}, {"status", base.done ? status_name(base.status) : "not run"},
                   {"objective", number(base.objective)}, {"values", values_of(base)}};
  const Trial* best = best_trial();
  if (best) {
    j["best"] = {{"trial", best->index}, {"objective", best->objective}, {"values", values_of(*best)},
                 {"folder", fs::relative(trial_folder(best->index), plan_.out_dir).string()}};
  } else {
    j["best"] = nullptr;
  }
  j["improvement_percent"] = number(improvement_percent(best));
  j["outputs"] = {{"best_overlay", "best_overlay.yaml"}, {"trials", "trials"}};
  j["timing"] = {{"wall_s", wall_s}, {"trials_per_s", wall_s > 0 ? (ok + failed + timeout) / wall_s : 0.0}};
  return j.dump(2) + "\n";
}

// The best trial's values as a YAML overlay with the keys nested (and the seed when --seed changed it).
std::string Tuner::overlay_yaml(const Trial& best) const {
  YAML::Node root(YAML::NodeType::Map);
  if (plan_.seed_overridden) root["seed"] = plan_.seed;
  for (std::size_t k = 0; k < plan_.keys.size(); ++k) {
    const auto& key = plan_.keys[k];
    // The baseline leaves a key the scenario does not set at its default: so does the overlay.
    const std::string value = !best.texts[k].empty() ? best.texts[k] : key.baseline ? shortest_text(*key.baseline) : "";
    if (!value.empty()) set_key(root, key.param.key, YAML::Node(value));
  }
  std::ostringstream y;
  y << "# twinrig tune: best of " << finished_ << " trials of " << plan_.scenario.name << " (trial " << best.index
    << "), objective " << std::setprecision(6) << best.objective;
  if (trials_[0].status == TrialStatus::kOk) y << " (baseline " << trials_[0].objective << ")";
  y << "\n# use: twinrig run " << plan_.scenario_file.string();
  for (const fs::path& o : plan_.overlays) y << " --overlay " << o.string();
  y << " --overlay best_overlay.yaml\n";
  YAML::Emitter out;
  out << root;
  y << out.c_str() << "\n";
  return y.str();
}

int Tuner::run() {
  std::error_code ec;
  fs::create_directories(plan_.out_dir / "trials", ec);
  if (ec) throw std::runtime_error(plan_.out_dir.string() + ": cannot create the tuning folder: " + ec.message());
  if (!plan_.quiet) {
    std::cerr << "tune " << title() << ": " << plan_.keys.size() << (plan_.keys.size() == 1 ? " key, " : " keys, ") << plan_.budget
              << " trials (baseline, " << plan_.screening << " screening, " << plan_.shares.size() << " "
              << kLocalAlgorithmName << " searches), " << plan_.jobs << (plan_.jobs == 1 ? " job" : " jobs") << ", seed " << plan_.seed << " -> "
              << plan_.out_dir.string() << "\n";
  }
  start_ = Clock::now();

  // 1. The baseline, alone: the scenario's own values; its wall time sets the trial timeout.
  {
    Trial t;
    t.index = 0;
    t.phase = "baseline";
    t.point = baseline_point();
    t.texts.assign(plan_.keys.size(), "");
    record(evaluate(std::move(t)));
  }

  // 2. Screening: shifted Halton points, all at once on the job slots.
  {
    std::atomic<int> next{1};
    std::vector<std::jthread> workers;
    for (int w = 0; w < std::min(plan_.jobs, std::max(plan_.screening, 0)); ++w)
      workers.emplace_back([&] {
        try {
          for (int i = next++; i <= plan_.screening && !abort_; i = next++) {
            Trial t;
            t.index = i;
            t.phase = "screening";
            t.point = halton_.point(static_cast<std::uint64_t>(i));
            t.texts = texts_of(t.point);
            record(evaluate(std::move(t)));
          }
        } catch (...) {
          std::lock_guard lock(mutex_);
          if (!error_) error_ = std::current_exception();
          abort_ = true;
        }
      });
  }
  if (error_) std::rethrow_exception(error_);

  // 3. Local searches, concurrently; each blocks on its own trials, the job slots bound the processes.
  {
    const std::vector<std::vector<double>> starts = search_starts();
    std::vector<std::jthread> searches;
    for (std::size_t s = 0; s < starts.size(); ++s)
      searches.emplace_back([this, s, start = starts[s]] {
        try {
          run_search(static_cast<int>(s), start);
        } catch (...) {
          std::lock_guard lock(mutex_);
          if (!error_) error_ = std::current_exception();
          abort_ = true;
        }
      });
  }
  if (error_) std::rethrow_exception(error_);

  // 4. Outputs and the summary.
  const double wall = std::chrono::duration<double>(Clock::now() - start_).count();
  wall_s_ = wall;
  if (!plan_.quiet) progress_line(true);
  perception::atomic_write_file(plan_.out_dir / "tune_report.json", report_json(true, wall));
  const Trial* best = best_trial();
  const Trial& base = trials_[0];
  int ok = 0, failed = 0, timeout = 0;
  for (const Trial& t : trials_) {
    ok += t.done && t.status == TrialStatus::kOk;
    failed += t.done && t.status == TrialStatus::kFailed;
    timeout += t.done && t.status == TrialStatus::kTimeout;
  }
  std::cout << title() << ": " << finished_ << " trials in " << std::fixed << std::setprecision(1) << wall
            << " s (" << std::setprecision(2) << (wall > 0 ? finished_ / wall : 0.0) << " trials/s, " << plan_.jobs
            << (plan_.jobs == 1 ? " job): " : " jobs): ") << ok << " ok, " << failed << " failed, " << timeout << " timed out\n"
            << std::defaultfloat << std::setprecision(6);
  std::cout << "  baseline objective  ";
  if (base.status == TrialStatus::kOk)
    std::cout << base.objective << "\n";
  else
    std::cout << status_name(base.status) << ": " << base.message << "\n";
  if (!best) {
    std::cout << "  no trial succeeded; nothing to recommend -> " << (plan_.out_dir / "tune_report.json").string() << "\n";
    return 1;
  }
  perception::atomic_write_file(plan_.out_dir / "best_overlay.yaml", overlay_yaml(*best));
  std::cout << "  best objective      " << best->objective << "  (trial " << best->index << ")";
  if (const double p = improvement_percent(best); std::isfinite(p))
    std::cout << ", " << std::fixed << std::setprecision(1) << p << " % better" << std::defaultfloat << std::setprecision(6);
  std::cout << "\n";
  std::size_t width = 0;
  for (const auto& k : plan_.keys) width = std::max(width, k.param.key.size());
  for (std::size_t k = 0; k < plan_.keys.size(); ++k) {
    const auto& key = plan_.keys[k];
    std::cout << "    " << std::left << std::setw(static_cast<int>(width)) << key.param.key << std::right << " = "
              << (!best->texts[k].empty() ? best->texts[k] : key.baseline ? shortest_text(*key.baseline) : "(default)");
    if (key.baseline) std::cout << "   (was " << shortest_text(*key.baseline) << ")";
    std::cout << "\n";
  }
  std::cout << "  overlay -> " << (plan_.out_dir / "best_overlay.yaml").string() << "\n"
            << "  report  -> " << (plan_.out_dir / "tune_report.json").string() << "\n";
  return 0;
}

// ---------------------------------------------------------------------------------------------
// Robust tuning: nominal and robust tunings, then both (and the scenario's values) on unseen plants

struct ValidationSet {
  std::string name;                // scenario, nominal, robust
  std::string description;
  std::vector<std::string> texts;  // empty text: the scenario's value
  bool available = false;          // the tuning it comes from found a best trial
  Trial result;                    // the validation plants' runs, combined
};

// Worst (largest) and mean of `metric` over the runs that succeeded.
std::pair<double, double> worst_and_mean(const std::vector<PlantRun>& runs, const std::string& metric) {
  double worst = -std::numeric_limits<double>::infinity(), sum = 0.0;
  int n = 0;
  for (const PlantRun& r : runs) {
    if (r.status != TrialStatus::kOk) continue;
    const auto it = r.metrics.find(metric);
    const double v = metric.empty() ? r.objective : it == r.metrics.end() ? std::nan("") : it->second;
    if (!std::isfinite(v)) continue;
    worst = std::max(worst, v), sum += v, ++n;
  }
  return n ? std::pair{worst, sum / n} : std::pair{std::nan(""), std::nan("")};
}

int robust_tune(const Plan& plan) {
  using nlohmann::json;
  const Ensemble& ensemble = *plan.ensemble;
  const fs::path out = plan.out_dir;
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw std::runtime_error(out.string() + ": cannot create the tuning folder: " + ec.message());
  const auto t0 = Clock::now();

  Plan nominal_plan = plan, robust_plan = plan;
  nominal_plan.ensemble.reset();
  nominal_plan.out_dir = out / "nominal";
  nominal_plan.label = "nominal";
  robust_plan.out_dir = out / "robust";
  robust_plan.label = "robust";
  Tuner nominal(nominal_plan);
  nominal.run();
  Tuner robust(robust_plan);
  const int status = robust.run();

  // The three value sets on the validation plants.
  std::vector<ValidationSet> sets(3);
  sets[0] = {"scenario", "the scenario's values", std::vector<std::string>(plan.keys.size()), true, {}};
  sets[1] = {"nominal", "nominal-tuned", {}, nominal.best() != nullptr, {}};
  sets[2] = {"robust", "robust-tuned", {}, robust.best() != nullptr, {}};
  if (nominal.best()) sets[1].texts = nominal.best()->texts;
  if (robust.best()) sets[2].texts = robust.best()->texts;
  Slots slots(plan.jobs);
  const double timeout = robust.trial_timeout();
  if (!ensemble.validation.empty() && !plan.quiet)
    std::cerr << "tune " << plan.scenario.name << ": the scenario's, nominal-tuned and robust-tuned values on "
              << ensemble.validation.size() << " validation plants -> " << (out / "validation").string() << "\n";
  for (ValidationSet& set : sets) {
    if (!set.available || ensemble.validation.empty()) continue;
    set.result.plants = run_on_plants(plan, slots, set.texts, ensemble.validation, out / "validation" / set.name, timeout);
    combine(ensemble, set.result);
    set.result.done = true;
  }

  // What is compared: the objective, and each metric it is built from.
  std::vector<std::string> metrics;
  if (!plan.objective_metric.empty())
    metrics.push_back(plan.objective_metric);
  else
    for (const ObjectiveTerm& t : plan.terms) metrics.push_back(t.metric);

  json report;
  report["scenario"] = plan.scenario.name;
  report["scenario_file"] = plan.scenario_file.string();
  report["overlays"] = json::array();
  for (const fs::path& o : plan.overlays) report["overlays"].push_back(o.string());
  report["ensemble"] = ensemble_json(ensemble);
  report["parameters"] = json::array();
  for (const TunedKey& k : plan.keys)
    report["parameters"].push_back({{"key", k.param.key}, {"lo", k.param.lo}, {"hi", k.param.hi},
                                    {"baseline", k.baseline ? json(*k.baseline) : json(nullptr)}});
  const auto values_json = [&](const std::vector<std::string>& texts) {
    json v = json::object();
    for (std::size_t k = 0; k < plan.keys.size(); ++k)
      v[plan.keys[k].param.key] = k < texts.size() && !texts[k].empty() ? json(*parse_number(texts[k]))
                                  : plan.keys[k].baseline              ? json(*plan.keys[k].baseline)
                                                                      : json(nullptr);
    return v;
  };
  for (const auto& [name, tuner] : {std::pair<const char*, const Tuner*>{"nominal", &nominal}, {"robust", &robust}}) {
    const Trial* best = tuner->best();
    report[name] = {{"report", std::string(name) + "/tune_report.json"},
                    {"best_trial", best ? json(best->index) : json(nullptr)},
                    {"objective", best ? json(best->objective) : json(nullptr)},
                    {"objective_kind", std::string(name) == "robust" ? ensemble.objective_name() : "the scenario's plant"},
                    {"values", best ? values_json(best->texts) : json(nullptr)}};
  }
  json validation = {{"plants", ensemble.validation.size()}, {"metrics", metrics}, {"sets", json::array()}};
  for (const ValidationSet& set : sets) {
    json j = {{"name", set.name}, {"description", set.description}, {"available", set.available}};
    if (set.available) j["values"] = values_json(set.texts);
    if (set.result.done) {
      j["status"] = status_name(set.result.status);
      if (!set.result.message.empty()) j["message"] = set.result.message;
      json plants = plants_json(set.result.plants);
      for (std::size_t i = 0; i < plants.size(); ++i) {
        json m = json::object();
        for (const auto& [name, v] : set.result.plants[i].metrics) m[name] = json_number(v);
        plants[i]["metrics"] = m;
      }
      j["plants"] = plants;
      const auto [worst, mean] = worst_and_mean(set.result.plants, "");
      j["objective"] = {{"worst", json_number(worst)}, {"mean", json_number(mean)},
                        {"ensemble", json_number(set.result.status == TrialStatus::kOk ? set.result.objective : std::nan(""))}};
      json per_metric = json::object();
      for (const std::string& m : metrics) {
        const auto [w, a] = worst_and_mean(set.result.plants, m);
        per_metric[m] = {{"worst", json_number(w)}, {"mean", json_number(a)}};
      }
      j["metrics"] = per_metric;
    }
    validation["sets"].push_back(j);
  }
  // Robust-tuned against nominal-tuned: the worst case over the validation plants, lower by this many percent.
  const auto lower_by = [&](const std::string& metric) {
    if (!sets[1].result.done || !sets[2].result.done) return std::nan("");
    const double n = worst_and_mean(sets[1].result.plants, metric).first, r = worst_and_mean(sets[2].result.plants, metric).first;
    return n > 0 ? 100.0 * (n - r) / n : std::nan("");
  };
  json gain = {{"objective", json_number(lower_by(""))}};
  for (const std::string& m : metrics) gain[m] = json_number(lower_by(m));
  validation["robust_worst_case_lower_than_nominal_percent"] = gain;
  report["validation"] = validation;
  report["outputs"] = {{"best_overlay", "best_overlay.yaml"}, {"nominal", "nominal"}, {"robust", "robust"}, {"validation", "validation"}};
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  report["timing"] = {{"wall_s", wall}};
  perception::atomic_write_file(out / "tune_report.json", report.dump(2) + "\n");
  if (robust.best()) perception::atomic_write_file(out / "best_overlay.yaml", robust.overlay_text());

  // The comparison on stdout.
  if (!ensemble.validation.empty()) {
    std::size_t width = std::string("objective").size();
    for (const std::string& m : metrics) width = std::max(width, m.size());
    std::cout << "validation on " << ensemble.validation.size() << " plants not used in the tuning, worst / mean:\n";
    std::cout << "  " << std::left << std::setw(static_cast<int>(width)) << "" << std::right;
    for (const ValidationSet& set : sets) std::cout << std::setw(24) << set.description;
    std::cout << "\n";
    std::vector<std::string> rows{""};
    rows.insert(rows.end(), metrics.begin(), metrics.end());
    for (const std::string& m : rows) {
      std::cout << "  " << std::left << std::setw(static_cast<int>(width)) << (m.empty() ? "objective" : m) << std::right;
      for (const ValidationSet& set : sets) {
        std::ostringstream cell;
        if (!set.result.done) {
          cell << "-";
        } else {
          const auto [w, a] = worst_and_mean(set.result.plants, m);
          cell << std::setprecision(4) << w << " / " << a;
          if (set.result.status != TrialStatus::kOk) cell << " (" << status_name(set.result.status) << ")";
        }
        std::cout << std::setw(24) << cell.str();
      }
      std::cout << "\n";
    }
    std::cout << "  robust-tuned worst case against nominal-tuned:";
    for (const std::string& m : rows) {
      const double g = lower_by(m);
      std::cout << " " << (m.empty() ? "objective" : m) << " ";
      if (std::isfinite(g))
        std::cout << std::fixed << std::setprecision(1) << -g << " %" << std::defaultfloat;
      else
        std::cout << "-";
      if (&m != &rows.back()) std::cout << ",";
    }
    std::cout << "\n";
  }
  if (robust.best()) std::cout << "  overlay -> " << (out / "best_overlay.yaml").string() << " (robust-tuned)\n";
  std::cout << "  report  -> " << (out / "tune_report.json").string() << " (" << std::fixed << std::setprecision(1) << wall << " s in all)\n"
            << std::defaultfloat;
  return status;
}

}  // namespace

TuneParam parse_tune_param(const std::string& text) {
  const std::string option = "--param '" + text + "'";
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) throw TuneError(option + ": expected key=lo:hi, e.g. task.gains.kp=100:600");
  TuneParam p;
  p.key = text.substr(0, eq);
  bool key_ok = p.key.front() != '.' && p.key.back() != '.' && p.key.find("..") == std::string::npos;
  for (char c : p.key) key_ok = key_ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.');
  if (!key_ok) throw TuneError(option + ": '" + p.key + "' is not a key path (letters, digits and '_' joined by '.')");
  const std::string range = text.substr(eq + 1);
  const auto colon = range.find(':');
  if (colon == std::string::npos)
    throw TuneError(option + ": expected " + p.key + "=lo:hi, e.g. " + p.key + "=1:2");
  const std::string lo = range.substr(0, colon), hi = range.substr(colon + 1);
  const auto lo_v = parse_number(lo), hi_v = parse_number(hi);
  if (!lo_v) throw TuneError(option + ": " + p.key + ": lower end '" + lo + "' is not a number");
  if (!hi_v) throw TuneError(option + ": " + p.key + ": upper end '" + hi + "' is not a number");
  if (!(*lo_v < *hi_v)) throw TuneError(option + ": " + p.key + ": lower end " + lo + " must be below upper end " + hi);
  if (!std::isfinite(*hi_v - *lo_v)) throw TuneError(option + ": " + p.key + ": the interval is too wide for a double");
  p.lo = *lo_v;
  p.hi = *hi_v;
  return p;
}

void check_tune_options(const TuneOptions& options) { make_plan(options); }

int tune_command(const TuneOptions& options) {
  const Plan plan = make_plan(options);
  if (plan.ensemble) return robust_tune(plan);
  Tuner tuner(plan);
  return tuner.run();
}

}  // namespace twinrig::scenarios
