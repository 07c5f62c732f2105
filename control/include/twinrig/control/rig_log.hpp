#pragma once
// The rigs' logs (docs/rig_logs.md): CSV with a header of column names that carry their units, one row
// per control sample, written by the rig programs on devices and in the twin's recordings alike, read
// by `twinrig identify`. The manipulator's: time, valve commands, encoder counts, chamber pressures and
// the desired path; the hand's: time, motor encoders, torques, breakaway flags and velocity commands.
#include <array>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "twinrig/control/hand_io.hpp"
#include "twinrig/control/manipulator_io.hpp"

namespace twinrig::control {

/// A log that cannot be read: the message names the file, and the line and column where it applies.
class RigLogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A log's columns by name, each a value per row (the rows in file order).
struct RigLogTable {
  std::filesystem::path file;
  std::vector<std::string> columns;              ///< as in the header
  std::map<std::string, std::vector<double>> values;
  std::vector<int> lines;                        ///< the file line of each row (1-based)
  std::size_t rows() const { return lines.size(); }
  const std::vector<double>& column(const std::string& name) const;  ///< @throws RigLogError if absent
};

/// Reads a rig log: a header line of column names, then rows of numbers (a `#` line is a comment).
/// Every column in `required` must be there; `time_s` must increase from row to row.
/// @throws RigLogError "file:line: column 'name': ..." for a missing file or column, a row with too few
/// or too many fields, a field that is not a finite number, or time that does not increase.
RigLogTable read_rig_log(const std::filesystem::path& file, const std::vector<std::string>& required);

/// Writes a rig log row by row, buffered (a row is a few hundred bytes at 1 kHz); close() flushes.
class RigLogWriter {
 public:
  /// @throws std::runtime_error naming the file when it cannot be created.
  RigLogWriter(std::filesystem::path file, const std::vector<std::string>& columns, const std::string& comment);
  ~RigLogWriter();
  RigLogWriter(const RigLogWriter&) = delete;
  RigLogWriter& operator=(const RigLogWriter&) = delete;
  /// One row: as many values as columns (17 significant digits: read back exactly).
  /// @throws std::runtime_error on a write failure or a row of the wrong length.
  void row(const std::vector<double>& values);
  /// @throws std::runtime_error naming the file on a write failure.
  void close();
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
  std::size_t columns_;
  std::ofstream out_;
  std::vector<char> buffer_;
};

/// The manipulator log's columns: time_s, valve_{a,b,c}_v, encoder_{a,b,c}_counts,
/// p1_{a,b,c}_pa, p2_{a,b,c}_pa (absolute), q_desired_{a,b,c}_m (slider set-points),
/// p_desired_{x,y,z}_m (the end effector's path, manipulator frame).
const std::vector<std::string>& manipulator_log_columns();
/// A manipulator log row: the reading the controller used, the command it wrote, the set-points.
std::vector<double> manipulator_log_row(const ManipulatorReading& reading, const ManipulatorCommand& command,
                                        const std::array<double, 3>& q_desired_m, const std::array<double, 3>& p_desired_m);

/// The hand log's columns: time_s, encoder_{f1,f2,f3,spread}_counts, finger_torque_{f1,f2,f3}_nm,
/// strain_{f1,f2,f3}_nm, breakaway_{f1,f2,f3} (0 / 1), velocity_{f1,f2,f3,spread}_counts_per_s (the command).
const std::vector<std::string>& hand_log_columns();
std::vector<double> hand_log_row(const HandReading& reading, const HandCommand& command);

}  // namespace twinrig::control
