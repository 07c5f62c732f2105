#include "twinrig/scenarios/report.hpp"

#include <nlohmann/json.hpp>
#include <sstream>

#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/sim/mujoco_world.hpp"
#include "twinrig/version.hpp"

namespace twinrig::scenarios {

bool Report::passed() const {
  if (!error.empty() || criteria.empty()) return false;
  for (const auto& c : criteria)
    if (!c.passed) return false;
  return true;
}

void Report::evaluate(const Scenario& sc) {
  criteria.clear();
  for (const Criterion& c : sc.criteria) {
    CriterionResult r{c, 0.0, false};
    const auto it = metrics.find(c.metric);
    if (it != metrics.end()) {
      r.value = it->second;
      r.passed = std::isfinite(r.value) && (!c.min || r.value >= *c.min) && (!c.max || r.value <= *c.max);
    } else {
      r.value = std::nan("");
    }
    criteria.push_back(r);
  }
}

std::map<std::string, std::string> versions() {
  return {{"twinrig", kVersion}, {"git", kGitDescribe}, {"mujoco", sim::mujoco_version()},
          {"opencv", perception::opencv_version()}};
}

namespace {
// JSON has no NaN or infinity: such metrics are written as null.
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::string bounds(const Criterion& c) {
  std::ostringstream s;
  if (c.min) s << *c.min << " <= ";
  s << c.metric;
  if (c.max) s << " <= " << *c.max;
  return s.str();
}
}  // namespace

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string report_json(const Report& r) {
  nlohmann::json j;
  j["scenario"] = r.scenario;
  j["scenario_file"] = r.scenario_file;
  j["seed"] = r.seed;
  j["passed"] = r.passed();
  if (!r.error.empty()) j["error"] = r.error;
  j["versions"] = versions();
  j["sim_time_s"] = number(r.sim_time_s);
  nlohmann::json metrics = nlohmann::json::object();
  for (const auto& [k, v] : r.metrics) metrics[k] = number(v);
  j["metrics"] = metrics;
  nlohmann::json criteria = nlohmann::json::array();
  for (const auto& c : r.criteria) {
    nlohmann::json e;
    e["metric"] = c.criterion.metric;
    e["value"] = number(c.value);
    if (c.criterion.min) e["min"] = *c.criterion.min;
    if (c.criterion.max) e["max"] = *c.criterion.max;
    e["passed"] = c.passed;
    criteria.push_back(e);
  }
  j["criteria"] = criteria;
  j["outputs"] = r.outputs;
  if (!r.labels.empty()) j["labels"] = r.labels;
  nlohmann::json timing = nlohmann::json::object();
  for (const auto& [k, v] : r.timing) timing[k] = number(v);
  j["timing"] = timing;
  return j.dump(2) + "\n";
}

std::string junit_xml(const Report& r) {
  std::ostringstream x;
  int failures = 0;
  for (const auto& c : r.criteria) failures += !c.passed;
  const int errors = r.error.empty() ? 0 : 1;
  const double wall = r.timing.count("wall_s") ? r.timing.at("wall_s") : 0.0;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<testsuites>\n  <testsuite name=\"" << xml_escape(r.scenario) << "\" tests=\""
    << r.criteria.size() + errors << "\" failures=\"" << failures << "\" errors=\"" << errors
    << "\" time=\"" << wall << "\">\n";
  if (errors)
    x << "    <testcase classname=\"" << xml_escape(r.scenario) << "\" name=\"run\">\n      <error message=\""
      << xml_escape(r.error) << "\"/>\n    </testcase>\n";
  for (const auto& c : r.criteria) {
    x << "    <testcase classname=\"" << xml_escape(r.scenario) << "\" name=\"" << xml_escape(c.criterion.metric)
      << "\"";
    if (c.passed) {
      x << "/>\n";
    } else {
      std::ostringstream m;
      m << "value " << c.value << " violates " << bounds(c.criterion);
      x << ">\n      <failure message=\"" << xml_escape(m.str()) << "\"/>\n    </testcase>\n";
    }
  }
  x << "  </testsuite>\n</testsuites>\n";
  return x.str();
}

void write_report(const Report& report, const std::filesystem::path& folder) {
  perception::atomic_write_file(folder / "report.json", report_json(report));
  perception::atomic_write_file(folder / "junit.xml", junit_xml(report));
}

}  // namespace twinrig::scenarios
