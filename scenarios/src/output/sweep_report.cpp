// Merging a sweep's output folder: summary.json, junit.xml with one case per run, and a self-contained
// HTML report (inline SVG, no external assets).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/scenarios/report.hpp"
#include "twinrig/scenarios/sweep.hpp"

namespace twinrig::scenarios {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr std::size_t kWorstRuns = 10;
constexpr std::size_t kMaxMetricPlots = 40;
constexpr std::size_t kMaxRunRows = 2000;
constexpr int kUniformBins = 5;
constexpr int kMaxIntGroups = 12;

std::optional<json> read_json(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return std::nullopt;
  try {
    return json::parse(in);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

double num(const json& v) { return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN(); }
json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string esc(const std::string& s) { return xml_escape(s); }

std::string fmt(double v, int digits = 4) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

int severity(const std::string& status) {
  if (status == "crashed" || status == "timeout" || status == "error") return 3;
  if (status == "failed") return 2;
  if (status == "passed") return 1;
  return 0;  // missing
}

// How far the run is from passing: the largest violation of a criterion relative to its bound
// (negative: the smallest margin); +inf when a criterion's value is missing.
double badness(const json& run) {
  double worst = -std::numeric_limits<double>::infinity();
  for (const auto& c : run["criteria"]) {
    const double v = num(c["value"]);
    if (!std::isfinite(v)) return std::numeric_limits<double>::infinity();
    if (c.contains("max")) worst = std::max(worst, (v - c["max"].get<double>()) / std::max(std::abs(c["max"].get<double>()), 1e-12));
    if (c.contains("min")) worst = std::max(worst, (c["min"].get<double>() - v) / std::max(std::abs(c["min"].get<double>()), 1e-12));
  }
  return worst;
}

// The groups of one parameter for the pass-rate plot: labels and a run's group.
struct Groups {
  std::vector<std::string> labels;
  std::function<int(const std::string&)> of;
};

Groups groups_of(const json& p) {
  Groups g;
  const std::string kind = p["kind"];
  if (kind == "grid" || kind == "choice") {
    for (const auto& v : p["values"]) g.labels.push_back(v.get<std::string>());
    const auto labels = g.labels;
    g.of = [labels](const std::string& v) {
      const auto it = std::find(labels.begin(), labels.end(), v);
      return it == labels.end() ? -1 : static_cast<int>(it - labels.begin());
    };
    return g;
  }
  const double lo = p["range"][0], hi = p["range"][1];
  if (kind == "int" && hi - lo + 1 <= kMaxIntGroups) {
    for (double v = lo; v <= hi; v += 1.0) g.labels.push_back(fmt(v, 17));
    g.of = [lo, hi](const std::string& v) {
      const double x = std::atof(v.c_str());
      return x < lo || x > hi ? -1 : static_cast<int>(std::lround(x - lo));
    };
    return g;
  }
  constexpr int bins = kUniformBins;
  const double top = kind == "int" ? hi + 1 : hi;
  for (int b = 0; b < bins; ++b)
    g.labels.push_back("[" + fmt(lo + (top - lo) * b / bins) + ", " + fmt(lo + (top - lo) * (b + 1) / bins) + (b + 1 == bins && kind == "uniform" ? "]" : ")"));
  g.of = [lo, top](const std::string& v) {
    const double x = std::atof(v.c_str());
    return std::clamp(static_cast<int>(std::floor((x - lo) / (top - lo) * bins)), 0, bins - 1);
  };
  return g;
}

// ---------------------------------------------------------------------------------------------
// Inline SVG

// Horizontal bars: one row per group, the pass rate and k/n.
std::string svg_pass_rate(const std::vector<std::string>& labels, const std::vector<int>& runs, const std::vector<int>& passed) {
  const int row = 22, label_w = 220, bar_w = 320, w = label_w + bar_w + 90;
  const int h = row * static_cast<int>(labels.size()) + 26;
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h << "\" font-size=\"12\" font-family=\"sans-serif\">";
  for (int x : {0, 25, 50, 75, 100}) {
    const int px = label_w + bar_w * x / 100;
    s << "<line x1=\"" << px << "\" y1=\"0\" x2=\"" << px << "\" y2=\"" << h - 18 << "\" stroke=\"#ddd\"/>"
      << "<text x=\"" << px << "\" y=\"" << h - 4 << "\" text-anchor=\"middle\" fill=\"#666\">" << x << " %</text>";
  }
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const int y = static_cast<int>(i) * row;
    const double rate = runs[i] > 0 ? static_cast<double>(passed[i]) / runs[i] : 0.0;
    // Long values (scenario paths) keep their end, which tells them apart.
    const std::string shown = labels[i].size() > 34 ? "..." + labels[i].substr(labels[i].size() - 31) : labels[i];
    s << "<text x=\"" << label_w - 6 << "\" y=\"" << y + 15 << "\" text-anchor=\"end\"><title>" << esc(labels[i]) << "</title>"
      << esc(shown) << "</text>";
    s << "<rect x=\"" << label_w << "\" y=\"" << y + 3 << "\" width=\"" << bar_w << "\" height=\"" << row - 6 << "\" fill=\"#f3f3f3\"/>";
    if (runs[i] > 0)
      s << "<rect x=\"" << label_w << "\" y=\"" << y + 3 << "\" width=\"" << std::lround(bar_w * rate) << "\" height=\"" << row - 6
        << "\" fill=\"" << (rate >= 0.999 ? "#2ca02c" : rate >= 0.5 ? "#e6a100" : "#d62728") << "\"/>";
    s << "<text x=\"" << label_w + bar_w + 6 << "\" y=\"" << y + 15 << "\">" << passed[i] << "/" << runs[i] << "</text>";
  }
  s << "</svg>";
  return s.str();
}

// A strip plot of one metric over the runs: a dot per run (green passed, red not), the criterion's
// bounds as dashed lines.
std::string svg_strip(const std::vector<std::pair<double, bool>>& points, std::optional<double> min, std::optional<double> max) {
  const int w = 640, h = 86, left = 10, right = 10, top = 16, band = 36;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& [v, ok] : points) lo = std::min(lo, v), hi = std::max(hi, v);
  if (min) lo = std::min(lo, *min), hi = std::max(hi, *min);
  if (max) lo = std::min(lo, *max), hi = std::max(hi, *max);
  if (!(hi > lo)) {
    const double pad = std::max(std::abs(lo) * 0.05, 1e-9);
    lo -= pad, hi += pad;
  }
  const double pad = 0.03 * (hi - lo);
  lo -= pad, hi += pad;
  const auto x = [&](double v) { return left + (w - left - right) * (v - lo) / (hi - lo); };
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h << "\" font-size=\"11\" font-family=\"sans-serif\">";
  s << "<line x1=\"" << left << "\" y1=\"" << top + band + 4 << "\" x2=\"" << w - right << "\" y2=\"" << top + band + 4 << "\" stroke=\"#999\"/>";
  for (int t = 0; t <= 4; ++t) {
    const double v = lo + (hi - lo) * t / 4;
    s << "<text x=\"" << x(v) << "\" y=\"" << h - 8 << "\" text-anchor=\"" << (t == 0 ? "start" : t == 4 ? "end" : "middle")
      << "\" fill=\"#666\">" << fmt(v) << "</text>";
  }
  const auto bound = [&](double v, const char* name) {
    s << "<line x1=\"" << x(v) << "\" y1=\"" << top - 4 << "\" x2=\"" << x(v) << "\" y2=\"" << top + band + 8
      << "\" stroke=\"#ff7f0e\" stroke-dasharray=\"4 3\"/>";
    // The label on the side of the line with room for it.
    const bool right_half = x(v) > w / 2.0;
    s << "<text x=\"" << x(v) + (right_half ? -3 : 3) << "\" y=\"" << top - 4 << "\" text-anchor=\"" << (right_half ? "end" : "start")
      << "\" fill=\"#ff7f0e\">" << name << " " << fmt(v) << "</text>";
  };
  if (min) bound(*min, "min");
  if (max) bound(*max, "max");
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double jitter = static_cast<double>((i * 7919) % 97) / 96.0;  // deterministic spread
    s << "<circle cx=\"" << x(points[i].first) << "\" cy=\"" << top + 4 + jitter * (band - 8) << "\" r=\"3\" fill=\""
      << (points[i].second ? "#2ca02c" : "#d62728") << "\" fill-opacity=\"0.7\"/>";
  }
  s << "</svg>";
  return s.str();
}

std::string run_label(const json& run) {
  std::string s;
  for (const auto& [k, v] : run["parameters"].items()) s += (s.empty() ? "" : " ") + k + "=" + v.get<std::string>();
  return s + (s.empty() ? "" : " ") + "seed=" + std::to_string(run["seed"].get<std::uint64_t>());
}

// The run's text results (e.g. material.class: elastic), short.
std::string labels_text(const json& run) {
  std::string s;
  for (const auto& [k, v] : run["labels"].items())
    if (v.is_string()) s += (s.empty() ? "" : ", ") + k + ": " + v.get<std::string>();
  return s.size() > 160 ? s.substr(0, 157) + "..." : s;
}

std::string links(const json& run) {
  std::string s;
  for (const auto& [name, path] : run["outputs"].items())
    s += "<a href=\"" + esc(path.get<std::string>()) + "\">" + esc(name) + "</a> ";
  return s;
}

std::string html_report(const json& summary) {
  std::ostringstream h;
  const std::string name = summary["name"];
  const json& counts = summary["counts"];
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>sweep " << esc(name) << "</title>\n<style>"
    << "body{font-family:sans-serif;margin:24px;max-width:1100px}table{border-collapse:collapse;font-size:13px}"
    << "td,th{border:1px solid #ccc;padding:3px 6px;text-align:left;vertical-align:top}th{background:#f3f3f3}"
    << ".passed{color:#2ca02c}.failed,.error,.crashed,.timeout{color:#d62728}.missing{color:#888}"
    << "h3{margin:14px 0 2px 0;font-size:14px}.note{color:#666;font-size:12px}</style></head><body>\n";
  h << "<h1>Sweep " << esc(name) << "</h1>\n<p>" << summary["runs_total"].get<int>() << " runs: ";
  for (const char* k : {"passed", "failed", "error", "crashed", "timeout", "missing"})
    if (counts[k].get<int>() > 0) h << "<span class=\"" << k << "\">" << counts[k].get<int>() << " " << k << "</span>, ";
  h << "pass rate " << fmt(100.0 * summary["pass_rate"].get<double>(), 3) << " %. Sweep file <code>" << esc(summary["sweep_file"])
    << "</code>.</p>\n";

  h << "<h2>Pass rate per parameter value</h2>\n";
  if (summary["parameters"].empty()) h << "<p class=\"note\">No swept keys: only seeds.</p>\n";
  for (const auto& p : summary["parameters"]) {
    std::vector<std::string> labels;
    std::vector<int> runs, passed;
    for (const auto& g : p["groups"]) {
      labels.push_back(g["value"]);
      runs.push_back(g["runs"]);
      passed.push_back(g["passed"]);
    }
    h << "<h3>" << esc(p["key"]) << " <span class=\"note\">(" << esc(p["kind"]) << ")</span></h3>\n" << svg_pass_rate(labels, runs, passed) << "\n";
  }

  h << "<h2>Metric distributions</h2>\n<p class=\"note\">One dot per run (green: the run passed; red: it did not); "
       "dashed: the criterion's bounds. Runs without the metric are left out.</p>\n";
  // Criterion metrics first, then the rest, by name.
  std::map<std::string, std::pair<std::optional<double>, std::optional<double>>> bounds;
  for (const auto& run : summary["runs"])
    for (const auto& c : run["criteria"]) {
      auto& b = bounds[c["metric"]];
      if (c.contains("min")) b.first = c["min"].get<double>();
      if (c.contains("max")) b.second = c["max"].get<double>();
    }
  std::vector<std::string> metrics;
  for (const auto& [m, b] : bounds) metrics.push_back(m);
  for (const auto& [m, st] : summary["metrics"].items())
    if (!bounds.count(m)) metrics.push_back(m);
  std::size_t plotted = 0;
  for (const auto& m : metrics) {
    if (!summary["metrics"].contains(m)) continue;
    if (plotted++ == kMaxMetricPlots) {
      h << "<p class=\"note\">" << metrics.size() - kMaxMetricPlots << " more metrics in summary.json.</p>\n";
      break;
    }
    std::vector<std::pair<double, bool>> pts;
    for (const auto& run : summary["runs"])
      if (run["metrics"].contains(m) && run["metrics"][m].is_number()) pts.emplace_back(run["metrics"][m].get<double>(), run["status"] == "passed");
    const json& st = summary["metrics"][m];
    h << "<h3>" << esc(m) << " <span class=\"note\">n " << st["n"].get<int>() << ", mean " << fmt(num(st["mean"])) << ", median "
      << fmt(num(st["median"])) << ", min " << fmt(num(st["min"])) << ", max " << fmt(num(st["max"])) << "</span></h3>\n";
    const auto b = bounds.count(m) ? bounds[m] : std::pair<std::optional<double>, std::optional<double>>{};
    h << svg_strip(pts, b.first, b.second) << "\n";
  }

  h << "<h2>Worst runs</h2>\n";
  std::vector<const json*> order;
  for (const auto& run : summary["runs"])
    if (run["status"] != "missing") order.push_back(&run);
  std::stable_sort(order.begin(), order.end(), [](const json* a, const json* b) {
    const int sa = severity((*a)["status"]), sb = severity((*b)["status"]);
    if (sa != sb) return sa > sb;
    return badness(*a) > badness(*b);
  });
  h << "<table><tr><th>run</th><th>settings</th><th>status</th><th>why</th><th>files</th></tr>\n";
  for (std::size_t i = 0; i < std::min(kWorstRuns, order.size()); ++i) {
    const json& r = *order[i];
    h << "<tr><td>" << esc(r["id"]) << "</td><td>" << esc(run_label(r)) << "</td><td class=\"" << esc(r["status"]) << "\">"
      << esc(r["status"]) << "</td><td>" << esc(r["reason"]) << "</td><td>" << links(r) << "</td></tr>\n";
  }
  h << "</table>\n";

  h << "<h2>All runs</h2>\n<table><tr><th>#</th><th>run</th><th>settings</th><th>status</th><th>results</th><th>wall s</th><th>files</th></tr>\n";
  std::size_t rows = 0;
  for (const auto& r : summary["runs"]) {
    if (rows++ == kMaxRunRows) break;
    h << "<tr><td>" << r["index"].get<std::size_t>() << "</td><td>" << esc(r["id"]) << "</td><td>" << esc(run_label(r))
      << "</td><td class=\"" << esc(r["status"]) << "\">" << esc(r["status"]) << "</td><td>" << esc(labels_text(r)) << "</td><td>"
      << fmt(num(r["wall_s"]), 3) << "</td><td>"
      << links(r) << "</td></tr>\n";
  }
  h << "</table>\n";
  if (summary["runs"].size() > kMaxRunRows) h << "<p class=\"note\">First " << kMaxRunRows << " runs; all of them in summary.json.</p>\n";
  h << "</body></html>\n";
  return h.str();
}

std::string junit(const json& summary) {
  const std::string name = summary["name"];
  const json& c = summary["counts"];
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites>\n  <testsuite name=\"sweep " << esc(name) << "\" tests=\""
    << summary["runs_total"].get<int>() << "\" failures=\"" << c["failed"].get<int>() << "\" errors=\""
    << c["error"].get<int>() + c["crashed"].get<int>() + c["timeout"].get<int>() << "\" skipped=\"" << c["missing"].get<int>()
    << "\" time=\"" << num(summary["timing"]["run_wall_s_total"]) << "\">\n";
  for (const auto& r : summary["runs"]) {
    const std::string status = r["status"];
    x << "    <testcase classname=\"sweep." << esc(name) << "\" name=\"" << esc(r["id"].get<std::string>() + " " + run_label(r))
      << "\" time=\"" << (r["wall_s"].is_number() ? r["wall_s"].get<double>() : 0.0) << "\"";
    if (status == "passed") {
      x << "/>\n";
      continue;
    }
    x << ">\n      ";
    if (status == "failed")
      x << "<failure message=\"" << esc(r["reason"]) << "\"/>";
    else if (status == "missing")
      x << "<skipped message=\"not run yet\"/>";
    else
      x << "<error type=\"" << esc(status) << "\" message=\"" << esc(r["reason"]) << "\"/>";
    x << "\n    </testcase>\n";
  }
  x << "  </testsuite>\n</testsuites>\n";
  return x.str();
}

}  // namespace

MergeTally merge_sweep(const fs::path& out) {
  const auto sw = read_json(out / "sweep.json");
  if (!sw) throw std::runtime_error((out / "sweep.json").string() + ": missing or unreadable: not a sweep output folder");
  if (sw->value("format", "") != "twinrig-sweep-1") throw std::runtime_error((out / "sweep.json").string() + ": unknown format");
  MergeTally tally;
  std::map<std::string, int> counts = {{"passed", 0}, {"failed", 0}, {"error", 0}, {"crashed", 0}, {"timeout", 0}, {"missing", 0}};
  json runs = json::array();
  double wall_total = 0.0;
  std::map<std::string, std::vector<double>> values;
  for (const auto& r : (*sw)["runs"]) {
    const std::string id = r["id"];
    const fs::path folder = out / "runs" / id;
    const std::string rel = "runs/" + id + "/";
    json e = {{"index", r["index"]}, {"id", id}, {"scenario", r["scenario"]}, {"settings", r["settings"]}, {"seed", r["seed"]}};
    json params = json::object();
    for (const auto& p : r["parameters"]) params[p["key"].get<std::string>()] = p["value"];
    e["parameters"] = params;
    e["status"] = "missing";
    e["reason"] = "not run yet";
    e["wall_s"] = nullptr;
    e["metrics"] = json::object();
    e["criteria"] = json::array();
    e["labels"] = json::object();
    e["outputs"] = json::object();
    const auto oc = read_json(folder / "outcome.json");
    if (oc && oc->contains("status")) {
      e["status"] = (*oc)["status"];
      e["reason"] = oc->value("reason", "");
      e["wall_s"] = (*oc)["wall_s"];
      wall_total += num((*oc)["wall_s"]);
      e["outputs"]["log"] = rel + "run.log";
      if (oc->value("has_report", false)) {
        if (const auto rep = read_json(folder / "report.json")) {
          e["metrics"] = rep->value("metrics", json::object());
          for (const auto& c : rep->value("criteria", json::array())) e["criteria"].push_back(c);
          e["labels"] = rep->value("labels", json::object());
          e["outputs"]["report"] = rel + "report.json";
          const json outputs = rep->value("outputs", json::object());
          for (const auto& [k, v] : outputs.items())
            e["outputs"][k] = v.get<std::string>() == "." ? rel : rel + v.get<std::string>();
        } else {
          e["status"] = "missing";
          e["reason"] = "report.json is gone: run it again";
        }
      }
    }
    const std::string status = e["status"];
    ++counts[status];
    ++tally.runs;
    if (status == "passed") ++tally.passed;
    else if (status == "missing") ++tally.missing;
    else ++tally.not_passed;
    for (const auto& [k, v] : e["metrics"].items())
      if (v.is_number() && std::isfinite(v.get<double>())) values[k].push_back(v.get<double>());
    runs.push_back(e);
  }

  // Aggregates: metric statistics and the pass rate per parameter value.
  json metrics = json::object();
  for (auto& [k, v] : values) {
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    double mean = 0.0;
    for (double x : s) mean += x;
    mean /= static_cast<double>(s.size());
    double var = 0.0;
    for (double x : s) var += (x - mean) * (x - mean);
    const std::size_t n = s.size();
    const double median = n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
    metrics[k] = {{"n", n}, {"mean", finite_or_null(mean)}, {"std", finite_or_null(n > 1 ? std::sqrt(var / static_cast<double>(n - 1)) : 0.0)},
                  {"min", s.front()}, {"median", median}, {"max", s.back()}};
  }
  json params = json::array();
  for (const auto& p : (*sw)["parameters"]) {
    const Groups g = groups_of(p);
    std::vector<int> n(g.labels.size(), 0), ok(g.labels.size(), 0);
    for (const auto& r : runs) {
      if (r["status"] == "missing") continue;
      const int i = g.of(r["parameters"][p["key"].get<std::string>()].get<std::string>());
      if (i < 0) continue;
      ++n[static_cast<std::size_t>(i)];
      ok[static_cast<std::size_t>(i)] += r["status"] == "passed";
    }
    json groups = json::array();
    for (std::size_t i = 0; i < g.labels.size(); ++i)
      groups.push_back({{"value", g.labels[i]}, {"runs", n[i]}, {"passed", ok[i]},
                        {"pass_rate", n[i] > 0 ? json(static_cast<double>(ok[i]) / n[i]) : json(nullptr)}});
    params.push_back({{"key", p["key"]}, {"kind", p["kind"]}, {"groups", groups}});
  }

  // Timing: the shards and, for a Slurm array, the overhead per task.
  json shards = json::array();
  if (fs::is_directory(out / "shards"))
    for (const auto& f : fs::directory_iterator(out / "shards"))
      if (f.path().extension() == ".json")
        if (const auto s = read_json(f.path())) shards.push_back(*s);
  std::sort(shards.begin(), shards.end(), [](const json& a, const json& b) {
    return std::make_pair(a.value("count", 0), a.value("shard", 0)) < std::make_pair(b.value("count", 0), b.value("shard", 0));
  });
  json timing = {{"run_wall_s_total", wall_total}, {"shards", shards}};
  if (const auto sub = read_json(out / "slurm" / "submit.json")) {
    json tasks = json::array();
    const double submitted = num((*sub)["submitted_unix"]);
    for (const auto& s : shards)
      if (!s["slurm_array_task_id"].is_null())
        tasks.push_back({{"task", s["slurm_array_task_id"]},
                         {"host", s["host"]},
                         {"start_after_submit_s", num(s["started_unix"]) - submitted},
                         {"task_wall_s", s["wall_s"]},
                         {"run_wall_s", s["run_wall_s"]},
                         {"overhead_s", num(s["wall_s"]) - num(s["run_wall_s"])}});
    timing["slurm"] = {{"job_id", (*sub)["job_id"]}, {"submitted_unix", submitted}, {"tasks", tasks}};
  }

  const int total = static_cast<int>(tally.runs);
  json summary = {{"format", "twinrig-sweep-summary-1"},
                  {"name", (*sw)["name"]},
                  {"sweep_file", (*sw)["sweep_file"]},
                  {"runs_total", total},
                  {"counts", counts},
                  {"pass_rate", total > 0 ? static_cast<double>(tally.passed) / total : 0.0},
                  {"parameters", params},
                  {"metrics", metrics},
                  {"runs", runs},
                  {"timing", timing}};
  perception::atomic_write_file(out / "summary.json", summary.dump(1) + "\n");
  perception::atomic_write_file(out / "junit.xml", junit(summary));
  perception::atomic_write_file(out / "report.html", html_report(summary));
  return tally;
}

}  // namespace twinrig::scenarios
