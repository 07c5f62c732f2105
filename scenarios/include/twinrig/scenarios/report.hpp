#pragma once
// The outcome of one scenario run and its files: report.json and junit.xml.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "twinrig/scenarios/scenario.hpp"

namespace twinrig::scenarios {

struct CriterionResult {
  Criterion criterion;
  double value = 0.0;
  bool passed = false;
};

struct Report {
  std::string scenario;
  std::string scenario_file;
  std::uint64_t seed = 0;
  std::map<std::string, double> metrics;       ///< sorted by name, so reports compare byte for byte
  std::vector<CriterionResult> criteria;
  std::string error;                           ///< non-empty when the run failed before scoring
  double sim_time_s = 0.0;
  std::map<std::string, double> timing;        ///< wall-clock figures; excluded from comparisons
  std::map<std::string, std::string> outputs;  ///< footage and image paths, relative to the run folder
  std::map<std::string, std::string> labels;   ///< text results, e.g. material.class: "plastic"

  bool passed() const;
  /// Evaluates every criterion of the scenario on `metrics`.
  void evaluate(const Scenario& scenario);
};

/// Versions written into every report.
std::map<std::string, std::string> versions();

/// JSON text of the report (metrics, criteria with thresholds and results, seed, versions, timing).
std::string report_json(const Report& report);
/// JUnit XML: one test suite per scenario, one test case per criterion (or one error case).
std::string junit_xml(const Report& report);

/// Text escaped for XML and HTML attribute values and content (& < > " ').
std::string xml_escape(const std::string& text);
/// Writes report.json and junit.xml into `folder` atomically.
void write_report(const Report& report, const std::filesystem::path& folder);

}  // namespace twinrig::scenarios
