#include "twinrig/control/rig_log.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace twinrig::control {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) {
    const auto b = field.find_first_not_of(" \t\r"), e = field.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? "" : field.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

std::vector<std::string> with_axes(const std::string& prefix, const std::vector<std::string>& axes, const std::string& unit) {
  std::vector<std::string> out;
  for (const auto& a : axes) out.push_back(prefix + "_" + a + (unit.empty() ? "" : "_" + unit));
  return out;
}

void append(std::vector<std::string>& to, const std::vector<std::string>& more) { to.insert(to.end(), more.begin(), more.end()); }

}  // namespace

const std::vector<double>& RigLogTable::column(const std::string& name) const {
  const auto it = values.find(name);
  if (it == values.end()) throw RigLogError(file.string() + ":1: no column '" + name + "'");
  return it->second;
}

RigLogTable read_rig_log(const std::filesystem::path& file, const std::vector<std::string>& required) {
  std::ifstream in(file);
  if (!in) throw RigLogError(file.string() + ": cannot open the log");
  RigLogTable t;
  t.file = file;
  std::string line;
  int number = 0;
  bool header = false;
  double last_time = -INFINITY;
  std::string last_time_text;
  std::size_t time_index = 0;
  std::vector<double>* time = nullptr;
  std::vector<std::vector<double>*> by_index;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> fields = split(line);
    const std::string where = file.string() + ":" + std::to_string(number) + ": ";
    if (!header) {
      header = true;
      t.columns = fields;
      for (const auto& name : fields) {
        if (name.empty()) throw RigLogError(where + "an empty column name in the header");
        if (t.values.count(name)) throw RigLogError(where + "column '" + name + "' twice in the header");
        t.values[name];
      }
      for (const auto& name : required)
        if (!t.values.count(name)) throw RigLogError(where + "no column '" + name + "' (the header has " + std::to_string(fields.size()) + " columns)");
      for (const auto& name : fields) by_index.push_back(&t.values[name]);
      if (t.values.count("time_s")) {
        time = &t.values["time_s"];
        time_index = static_cast<std::size_t>(std::find(fields.begin(), fields.end(), "time_s") - fields.begin());
      }
      continue;
    }
    if (fields.size() != t.columns.size())
      throw RigLogError(where + std::to_string(fields.size()) + " fields, the header has " + std::to_string(t.columns.size()));
    for (std::size_t c = 0; c < fields.size(); ++c) {
      double v = 0;
      const char* b = fields[c].data();
      const char* e = b + fields[c].size();
      const auto r = std::from_chars(b, e, v);
      if (fields[c].empty() || r.ec != std::errc() || r.ptr != e || !std::isfinite(v))
        throw RigLogError(where + "column '" + t.columns[c] + "' (" + std::to_string(c + 1) + "): '" + fields[c] + "' is not a finite number");
      by_index[c]->push_back(v);
    }
    if (time) {
      const std::string& now = fields[time_index];
      if (!(time->back() > last_time))
        throw RigLogError(where + "column 'time_s': " + now + " s does not follow " + last_time_text + " s (time must increase)");
      last_time = time->back(), last_time_text = now;
    }
    t.lines.push_back(number);
  }
  if (!header) throw RigLogError(file.string() + ": an empty log (no header line)");
  return t;
}

RigLogWriter::RigLogWriter(std::filesystem::path file, const std::vector<std::string>& columns, const std::string& comment)
    : file_(std::move(file)), columns_(columns.size()), buffer_(1 << 16) {
  out_.rdbuf()->pubsetbuf(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  out_.open(file_, std::ios::trunc);
  if (!out_) throw std::runtime_error(file_.string() + ": cannot create the log");
  std::istringstream lines(comment);
  for (std::string l; std::getline(lines, l);) out_ << "# " << l << '\n';
  for (std::size_t i = 0; i < columns.size(); ++i) out_ << (i ? "," : "") << columns[i];
  out_ << '\n';
}

RigLogWriter::~RigLogWriter() {
  try {
    close();
  } catch (const std::exception&) {  // close() explicitly to see a write error
  }
}

void RigLogWriter::row(const std::vector<double>& values) {
  if (values.size() != columns_)
    throw std::runtime_error(file_.string() + ": a row of " + std::to_string(values.size()) + " values for " + std::to_string(columns_) + " columns");
  char buf[32];
  for (std::size_t i = 0; i < values.size(); ++i) {
    const auto r = std::to_chars(buf, buf + sizeof buf, values[i]);  // shortest form that reads back exactly
    if (i) out_.put(',');
    out_.write(buf, r.ptr - buf);
  }
  out_.put('\n');
  if (!out_) throw std::runtime_error(file_.string() + ": cannot write the log");
}

void RigLogWriter::close() {
  if (!out_.is_open()) return;
  out_.close();
  if (!out_) throw std::runtime_error(file_.string() + ": cannot write the log");
}

const std::vector<std::string>& manipulator_log_columns() {
  static const std::vector<std::string> columns = [] {
    const std::vector<std::string> abc = {"a", "b", "c"};
    std::vector<std::string> c = {"time_s"};
    append(c, with_axes("valve", abc, "v"));
    append(c, with_axes("encoder", abc, "counts"));
    append(c, with_axes("p1", abc, "pa"));
    append(c, with_axes("p2", abc, "pa"));
    append(c, with_axes("q_desired", abc, "m"));
    append(c, with_axes("p_desired", {"x", "y", "z"}, "m"));
    return c;
  }();
  return columns;
}

std::vector<double> manipulator_log_row(const ManipulatorReading& r, const ManipulatorCommand& c, const std::array<double, 3>& q,
                                        const std::array<double, 3>& p) {
  std::vector<double> row = {r.time};
  for (double v : c.valve_volts) row.push_back(v);
  for (auto e : r.encoder) row.push_back(static_cast<double>(e));
  for (double v : r.chamber1_pa) row.push_back(v);
  for (double v : r.chamber2_pa) row.push_back(v);
  for (double v : q) row.push_back(v);
  for (double v : p) row.push_back(v);
  return row;
}

const std::vector<std::string>& hand_log_columns() {
  static const std::vector<std::string> columns = [] {
    const std::vector<std::string> fingers = {"f1", "f2", "f3"}, motors = {"f1", "f2", "f3", "spread"};
    std::vector<std::string> c = {"time_s"};
    append(c, with_axes("encoder", motors, "counts"));
    append(c, with_axes("finger_torque", fingers, "nm"));
    append(c, with_axes("strain", fingers, "nm"));
    append(c, with_axes("breakaway", fingers, ""));
    append(c, with_axes("velocity", motors, "counts_per_s"));
    return c;
  }();
  return columns;
}

std::vector<double> hand_log_row(const HandReading& r, const HandCommand& c) {
  std::vector<double> row = {r.time};
  for (auto e : r.encoder) row.push_back(static_cast<double>(e));
  for (double v : r.finger_torque_nm) row.push_back(v);
  for (double v : r.strain_nm) row.push_back(v);
  for (bool b : r.breakaway) row.push_back(b ? 1.0 : 0.0);
  for (double v : c.velocity_counts_per_s) row.push_back(v);
  return row;
}

}  // namespace twinrig::control
