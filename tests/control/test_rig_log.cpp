// The rigs' logs: what the writer writes the reader reads back exactly; a log a user hands in with a
// column missing, time going back or a field that is no number is refused naming the file, line and column.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "twinrig/control/rig_log.hpp"

using namespace twinrig::control;
namespace fs = std::filesystem;

namespace {

fs::path temp_file(const std::string& name) { return fs::temp_directory_path() / ("twinrig_rig_log_" + name + "_" + std::to_string(::getpid()) + ".csv"); }

std::string error_of(const fs::path& file, const std::vector<std::string>& required) {
  try {
    read_rig_log(file, required);
  } catch (const RigLogError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(RigLog, TheManipulatorLogReadsBackExactly) {
  const fs::path file = temp_file("manipulator");
  std::vector<std::vector<double>> rows;
  {
    RigLogWriter w(file, manipulator_log_columns(), "a test\nof two lines");
    for (int i = 0; i < 50; ++i) {
      ManipulatorReading r;
      r.time = 1e-3 * i + 1.0 / 3.0;
      r.encoder = {i * 7 - 100, -i, 123456789012LL};
      r.chamber1_pa = {1.013e5 + i * 0.1, 6.5e5 / 3.0, 2e5};
      r.chamber2_pa = {3e5, 4e5 + 1e-9 * i, 5e5};
      ManipulatorCommand c;
      c.valve_volts = {5.0 + 0.01 * i, 0.0, 10.0};
      rows.push_back(manipulator_log_row(r, c, {0.1 / 7, 0.2, -0.3}, {1e-17, 0.05, 0.95}));
      w.row(rows.back());
    }
    w.close();
  }
  const RigLogTable t = read_rig_log(file, manipulator_log_columns());
  ASSERT_EQ(t.rows(), 50u);
  EXPECT_EQ(t.columns, manipulator_log_columns());
  EXPECT_EQ(t.lines.front(), 4);  // two comment lines, the header
  for (std::size_t c = 0; c < t.columns.size(); ++c)
    for (std::size_t i = 0; i < rows.size(); ++i) ASSERT_EQ(t.column(t.columns[c])[i], rows[i][c]) << t.columns[c] << " row " << i;
  EXPECT_EQ(manipulator_log_columns().size(), 1u + 3 * 6);
  EXPECT_EQ(hand_log_columns().size(), 1u + 4 + 3 + 3 + 3 + 4);
  EXPECT_THROW(t.column("valve_d_v"), RigLogError);
  fs::remove(file);
}

TEST(RigLog, BadLogsAreRefusedNamingFileLineAndColumn) {
  const fs::path file = temp_file("bad");
  const auto write = [&](const std::string& text) { std::ofstream(file) << text; };
  write("time_s,valve_a_v\n0,5\n0.001,5\n");
  EXPECT_EQ(error_of(file, {"time_s", "valve_a_v", "p1_a_pa"}), file.string() + ":1: no column 'p1_a_pa' (the header has 2 columns)");
  write("# comment\ntime_s,valve_a_v\n0,5\n0.002,5\n0.001,5\n");
  EXPECT_EQ(error_of(file, {"time_s"}), file.string() + ":5: column 'time_s': 0.001 s does not follow 0.002 s (time must increase)");
  write("time_s,valve_a_v\n0,5\n0.001,five\n");
  EXPECT_EQ(error_of(file, {"time_s"}), file.string() + ":3: column 'valve_a_v' (2): 'five' is not a finite number");
  write("time_s,valve_a_v\n0,nan\n");
  EXPECT_EQ(error_of(file, {"time_s"}), file.string() + ":2: column 'valve_a_v' (2): 'nan' is not a finite number");
  write("time_s,valve_a_v\n0,5,6\n");
  EXPECT_EQ(error_of(file, {"time_s"}), file.string() + ":2: 3 fields, the header has 2");
  write("time_s,valve_a_v\n0,\n");
  EXPECT_EQ(error_of(file, {"time_s"}), file.string() + ":2: column 'valve_a_v' (2): '' is not a finite number");
  write("time_s,time_s\n");
  EXPECT_EQ(error_of(file, {"time_s"}), file.string() + ":1: column 'time_s' twice in the header");
  write("# only a comment\n");
  EXPECT_EQ(error_of(file, {"time_s"}), file.string() + ": an empty log (no header line)");
  fs::remove(file);
  EXPECT_EQ(error_of(file, {"time_s"}), file.string() + ": cannot open the log");
  EXPECT_THROW(RigLogWriter(temp_file("no_such_dir") / "x.csv", {"a"}, ""), std::runtime_error);
  RigLogWriter w(file, {"a", "b"}, "");
  EXPECT_THROW(w.row({1.0}), std::runtime_error);
  fs::remove(file);
}
