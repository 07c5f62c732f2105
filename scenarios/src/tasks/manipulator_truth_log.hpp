#pragma once
// The twin's truth beside a manipulator log (docs/rig_logs.md), scorer side: what the rig does not
// measure (each valve's spool, each rail's true travel and velocity, the chambers' pressures before the
// sensors), a row per control sample, in manipulator_truth.csv.
#include <cstdio>
#include <filesystem>
#include <vector>

#include "twinrig/control/rig_log.hpp"
#include "twinrig/sim/simulated_manipulator.hpp"

namespace twinrig::scenarios {

inline const std::vector<std::string>& manipulator_truth_columns() {
  static const std::vector<std::string> columns = [] {
    std::vector<std::string> c = {"time_s"};
    for (const char* what : {"spool_%s_v", "travel_%s_m", "velocity_%s_m_s", "p1_%s_pa", "p2_%s_pa"})
      for (const char* axis : {"a", "b", "c"}) {
        char name[32];
        std::snprintf(name, sizeof name, what, axis);
        c.push_back(name);
      }
    return c;
  }();
  return columns;
}

class ManipulatorTruthLog {
 public:
  explicit ManipulatorTruthLog(const std::filesystem::path& file)
      : log_(file, manipulator_truth_columns(),
             "twinrig: the simulator's truth at each control sample of manipulator_log.csv (spool in volts of command)") {}
  void row(double t, const sim::SimulatedManipulator& m) {
    std::vector<double> r = {t};
    for (int i = 0; i < 3; ++i) r.push_back(m.cylinder(i).spool());
    for (int i = 0; i < 3; ++i) r.push_back(m.travel(i));
    for (int i = 0; i < 3; ++i) r.push_back(m.velocity(i));
    for (int i = 0; i < 3; ++i) r.push_back(m.cylinder(i).p1());
    for (int i = 0; i < 3; ++i) r.push_back(m.cylinder(i).p2());
    log_.row(r);
  }
  void close() { log_.close(); }

 private:
  control::RigLogWriter log_;
};

}  // namespace twinrig::scenarios
