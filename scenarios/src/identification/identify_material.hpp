#pragma once
// `twinrig identify material <hand log>` (docs/tuning.md): the squeezed object's task.material fitted to
// what the hand did. The logged velocity commands are replayed open loop on the twin's squeeze rig (the
// hand, the object's slices with their elasto-plastic springs, placed as the scenario's seed places them);
// stiffness, damping, yield force, hardening and recovery time are fitted (LogSpaceFit) to the logged drive
// torques, fingertip strain and encoders, each residual in units of its channel's scale.
#include <filesystem>
#include <string>
#include <vector>

#include "identification/log_space_fit.hpp"
#include "twinrig/control/rig_log.hpp"
#include "twinrig/scenarios/scenario.hpp"

namespace twinrig::scenarios {

struct MaterialIdentification {
  std::vector<IdentifiedParameter> parameters;               ///< under task.material
  double rms_torque_nm = 0, rms_encoder_counts = 0;          ///< residuals at the fit (torque: drive and strain)
  double nominal_rms_torque_nm = 0, nominal_rms_encoder_counts = 0;  ///< with the scenario's values
  int evaluations = 0;
  std::size_t samples = 0;
};

struct IdentifyMaterialOptions {
  int max_evaluations = 400;       ///< replays of the staged local fits and their scans; the last pass may add 60 and its scans 50
  double torque_noise_nm = 0.002;   ///< the drive torque's and the strain gauge's resolution, N m
  double encoder_noise_counts = 1;  ///< the encoders' quantisation
};

/// The hand log's columns identify_material needs.
std::vector<std::string> identify_material_columns();

/// Fits the object of `sc` (a squeeze scenario, not rigid; its model, hand and placement by `sc.seed`) to `log`.
/// @throws control::RigLogError naming the file and line for a log whose sample period is not the physics
/// step or whose commands the model cannot reproduce; ScenarioError for a scenario without a deformable object.
MaterialIdentification identify_material(const Scenario& sc, const control::RigLogTable& log, const IdentifyMaterialOptions& options = {});

/// The overlay `run --overlay` takes: task.material with the identified values (the others kept), a comment
/// per key with its interval.
std::string identified_material_overlay(const MaterialIdentification& id, const std::string& source);

}  // namespace twinrig::scenarios
