#pragma once
// `twinrig identify manipulator <log>` (docs/tuning.md, "From the rig's log to the twin"): the twin's
// pneumatic model fitted to what the rig did. The logged valve commands are replayed open loop on the
// twin's manipulator (MuJoCo, the pneumatic cylinders, the model's friction) from the log's first
// sample; task.pneumatics' parameters are fitted (Levenberg-Marquardt) to the logged encoder travel and chamber
// pressures, each residual in units of its sensor's noise; the confidence intervals come from the
// residuals' Jacobian at the fit.
#include <filesystem>
#include <string>
#include <vector>

#include "identification/log_space_fit.hpp"
#include "twinrig/control/rig_log.hpp"
#include "twinrig/scenarios/scenario.hpp"

namespace twinrig::scenarios {

struct ManipulatorIdentification {
  std::vector<IdentifiedParameter> parameters;
  double rms_travel_m = 0, rms_pressure_pa = 0;          ///< residuals at the fit
  double nominal_rms_travel_m = 0, nominal_rms_pressure_pa = 0;  ///< with the scenario's values
  int evaluations = 0;
  std::size_t samples = 0;
};

struct IdentifyManipulatorOptions {
  int max_evaluations = 400;
  double travel_noise_m = 1e-6 / 3.4641016151377544;  ///< the encoder's quantisation (1 um / sqrt 12)
  double pressure_noise_pa = 0;                       ///< 0: the scenario's pressure_noise
};

/// The log's columns identify_manipulator needs.
std::vector<std::string> identify_manipulator_columns();

/// Fits `sc`'s manipulator (a manipulator_tracking scenario: its model, rig and pneumatics) to `log`.
/// @throws control::RigLogError naming the file and line for a log whose sample period is not the
/// rig's control period, or whose commands the model cannot reproduce (the replay diverges, or the fit's
/// travel residual stays above 1 mm: naming the sample and axis); ScenarioError for a scenario
/// without a manipulator rig.
ManipulatorIdentification identify_manipulator(const Scenario& sc, const control::RigLogTable& log,
                                               const IdentifyManipulatorOptions& options = {});

/// The overlay `run --overlay` takes: task.pneumatics with the identified values (the others kept at the
/// scenario's), a comment per key with its interval.
std::string identified_overlay(const ManipulatorIdentification& id, const std::string& source);

}  // namespace twinrig::scenarios
