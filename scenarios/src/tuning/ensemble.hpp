#pragma once
// A tuning ensemble: the plants a robust `twinrig tune` scores every trial on, drawn from an identified
// plant's intervals or from given ranges, and the plants, drawn the same way, on which the nominal- and
// robust-tuned gains are compared afterwards. Format: docs/tuning.md "Robust tuning".
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace twinrig::scenarios {

/// Significant digits of the values a tuning trial gets, and an ensemble's plants with them.
constexpr int kTrialValueDigits = 6;

/// How one scenario key is drawn for each plant.
struct EnsembleKey {
  std::string key;     ///< dotted scenario key, as for --set
  double lo = 0.0;     ///< uniform in [lo, hi) ...
  double hi = 0.0;
  std::string times;   ///< ... times this key's value in the same plant (empty: the value itself)
  std::string source;  ///< where the range comes from: "ranges" or the identify report's file name
};

/// One plant: the drawn values (handed to the runs as --set) and its own scenario seed (its sensor noise).
struct EnsemblePlant {
  int index = 0;                              ///< 0-based within its list (tuning or validation)
  bool validation = false;                    ///< one of the validation plants
  std::vector<std::pair<std::string, std::string>> values;  ///< key and value text, in the file's order
  std::uint64_t seed = 0;
  int redraws = 0;                            ///< draws the scenario refused before this one

  std::vector<std::string> settings() const;  ///< "key=value" for each drawn key
};

/// What the robust tuning minimises over the plants' objectives.
enum class EnsembleAggregate { kWorst, kMeanPlusKSd };

struct Ensemble {
  std::filesystem::path file;
  int plants = 16;                  ///< plants every trial is scored on
  int validation_plants = 20;       ///< other plants for the comparison after the tuning (0: none)
  std::uint64_t seed = 0;           ///< of the draws and the plants' scenario seeds
  EnsembleAggregate aggregate = EnsembleAggregate::kWorst;
  double k = 1.0;                   ///< mean + k sd
  std::filesystem::path identified; ///< identify report the intervals came from (empty: none)
  std::vector<EnsembleKey> keys;    ///< drawn keys, the identified ones first, then the file's ranges
  std::vector<std::string> kept;    ///< "key: why": identified parameters not drawn (not identifiable, no range)
  std::vector<EnsemblePlant> tuning, validation;

  /// The aggregate of the plants' objectives: their maximum, or mean + k (sample) sd.
  double objective(const std::vector<double>& per_plant) const;
  /// "worst case" or "mean + 1.5 sd".
  std::string objective_name() const;
};

/// Reads an ensemble file and draws its plants. Every plant is checked by loading `scenario` (with
/// `overlays`) with its values; a draw the scenario refuses (values that break a rule together) is redrawn,
/// at most 100 times. `default_seed` is the tuning's seed, used when the file gives none.
/// @throws ScenarioError "file:line: key: problem", or "file: plant N: ..." when no draw loads.
Ensemble load_ensemble(const std::filesystem::path& file, const std::filesystem::path& scenario,
                       const std::vector<std::filesystem::path>& overlays, std::uint64_t default_seed);

}  // namespace twinrig::scenarios
