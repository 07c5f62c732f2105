#include "twinrig/sim/pneumatic_cylinder.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

namespace twinrig::sim {

namespace {

[[noreturn]] void bad_param(const char* field, double value, const char* expected) {
  std::ostringstream msg;
  msg << "PneumaticCylinderParams." << field << " = " << value << ": expected " << expected;
  throw std::invalid_argument(msg.str());
}

void require_positive(const char* field, double value) {
  if (!std::isfinite(value) || !(value > 0.0)) bad_param(field, value, "a finite value > 0");
}

void require_non_negative(const char* field, double value) {
  if (!std::isfinite(value) || value < 0.0) bad_param(field, value, "a finite value >= 0");
}

void require_finite(const char* field, double value) {
  if (!std::isfinite(value)) bad_param(field, value, "a finite value");
}

void validate(const PneumaticCylinderParams& p) {
  // Geometry and gas.
  require_positive("piston_area", p.piston_area);
  require_positive("stroke", p.stroke);
  require_positive("dead_volume_1", p.dead_volume_1);
  require_positive("dead_volume_2", p.dead_volume_2);
  require_positive("exhaust_pressure", p.exhaust_pressure);
  require_positive("supply_pressure", p.supply_pressure);
  if (!(p.supply_pressure > p.exhaust_pressure))
    bad_param("supply_pressure", p.supply_pressure, "a value above exhaust_pressure");
  require_positive("supply_temperature", p.supply_temperature);
  if (std::abs(p.gas_constant - kAirGasConstant) > 1e-9 * kAirGasConstant)
    bad_param("gas_constant", p.gas_constant, "287 (the orifice constants C1, C2, 0.528 are for air)");
  if (std::abs(p.heat_ratio - kAirHeatRatio) > 1e-9 * kAirHeatRatio)
    bad_param("heat_ratio", p.heat_ratio, "1.4 (the orifice constants C1, C2, 0.528 are for air)");
  require_positive("alpha_in", p.alpha_in);
  require_positive("alpha_out", p.alpha_out);
  require_positive("alpha", p.alpha);

  // Valve.
  require_positive("discharge_coefficient", p.discharge_coefficient);
  require_non_negative("max_orifice_area", p.max_orifice_area);
  require_non_negative("leakage_area", p.leakage_area);
  require_positive("spool_time_constant", p.spool_time_constant);
  require_finite("command_min_volts", p.command_min_volts);
  require_finite("command_max_volts", p.command_max_volts);
  require_finite("centre_volts", p.centre_volts);
  if (!(p.centre_volts > p.command_min_volts && p.centre_volts < p.command_max_volts))
    bad_param("centre_volts", p.centre_volts, "a value strictly between command_min_volts and command_max_volts");
  require_non_negative("dead_band_volts", p.dead_band_volts);
  const double travel = std::min(p.command_max_volts - p.centre_volts, p.centre_volts - p.command_min_volts);
  if (!(p.dead_band_volts < travel))
    bad_param("dead_band_volts", p.dead_band_volts, "a value below the spool travel either side of the centre");

  // Carriage and friction.
  require_positive("moving_mass", p.moving_mass);
  require_non_negative("viscous_damping", p.viscous_damping);
  require_non_negative("coulomb_friction", p.coulomb_friction);
  require_non_negative("static_friction", p.static_friction);
  if (p.static_friction < p.coulomb_friction)
    bad_param("static_friction", p.static_friction, "a value >= coulomb_friction");
  require_positive("stribeck_velocity", p.stribeck_velocity);
  require_non_negative("viscous_friction", p.viscous_friction);
  require_positive("friction_velocity_epsilon", p.friction_velocity_epsilon);

  // Numerics.
  require_positive("max_substep", p.max_substep);
}

[[noreturn]] void bad_input(const char* function, const char* name, double value, const char* expected) {
  std::ostringstream msg;
  msg << "PneumaticCylinder::" << function << ": " << name << " = " << value << ", expected " << expected;
  throw std::invalid_argument(msg.str());
}

double positive_part(double v) { return v > 0.0 ? v : 0.0; }

}  // namespace

double orifice_mass_flow(double effective_area, double p_up, double p_down, double t_up) {
  // No flow through a closed orifice, from a non-positive upstream, or against the pressure drop.
  if (!(effective_area > 0.0) || !(p_up > 0.0) || !(t_up > 0.0) || !(p_down < p_up)) return 0.0;
  const double r = p_down / p_up;
  const double upstream = p_up / std::sqrt(t_up);

  // Choked (sonic) branch: independent of the downstream pressure.
  if (r <= kCriticalPressureRatio) return effective_area * kOrificeC1 * upstream;

  // Subsonic branch; r^((k-1)/k) = r / r^(1/k) saves a second pow.
  const double r_inv_k = std::pow(r, 1.0 / kAirHeatRatio);
  const double r_km1_k = r / r_inv_k;
  return effective_area * kOrificeC2 * upstream * r_inv_k * std::sqrt(std::max(0.0, 1.0 - r_km1_k));
}

double orifice_mass_flow_signed(double effective_area, double p_a, double p_b, double t) {
  if (p_a >= p_b) return orifice_mass_flow(effective_area, p_a, p_b, t);
  return -orifice_mass_flow(effective_area, p_b, p_a, t);
}

ValveAreas valve_areas(const PneumaticCylinderParams& params, double spool_volts) {
  ValveAreas a;
  const double open = spool_volts - params.centre_volts;

  // Opened fraction of the active side, linear past the dead band, saturating at the rail.
  if (open > 0.0) {
    const double range = params.command_max_volts - params.centre_volts - params.dead_band_volts;
    const double f = std::clamp((open - params.dead_band_volts) / range, 0.0, 1.0);
    a.supply_to_1 = f * params.max_orifice_area;
    a.chamber2_to_exhaust = a.supply_to_1;
  } else if (open < 0.0) {
    const double range = params.centre_volts - params.command_min_volts - params.dead_band_volts;
    const double f = std::clamp((-open - params.dead_band_volts) / range, 0.0, 1.0);
    a.supply_to_2 = f * params.max_orifice_area;
    a.chamber1_to_exhaust = a.supply_to_2;
  }

  // Spool clearance leakage on every path.
  a.supply_to_1 += params.leakage_area;
  a.chamber1_to_exhaust += params.leakage_area;
  a.supply_to_2 += params.leakage_area;
  a.chamber2_to_exhaust += params.leakage_area;
  return a;
}

double stribeck_friction(const PneumaticCylinderParams& params, double v) {
  const double q = v / params.stribeck_velocity;
  const double level = params.coulomb_friction + (params.static_friction - params.coulomb_friction) * std::exp(-q * q);
  return std::tanh(v / params.friction_velocity_epsilon) * level + params.viscous_friction * v;
}

PneumaticCylinder::PneumaticCylinder(PneumaticCylinderParams params) : params_(params) {
  validate(params_);
  p1_ = p2_ = 0.5 * (params_.supply_pressure + params_.exhaust_pressure);
  spool_ = command_ = params_.centre_volts;
  x_ = 0.0;
}

void PneumaticCylinder::reset(double x, double p1, double p2) {
  if (!std::isfinite(x)) bad_input("reset", "x", x, "a finite position in metres");
  const double lo = params_.exhaust_pressure;
  const double hi = params_.supply_pressure;
  if (!std::isfinite(p1) || p1 < lo || p1 > hi) bad_input("reset", "p1", p1, "a pressure within [exhaust, supply] Pa");
  if (!std::isfinite(p2) || p2 < lo || p2 > hi) bad_input("reset", "p2", p2, "a pressure within [exhaust, supply] Pa");
  const double half = 0.5 * params_.stroke;
  x_ = std::clamp(x, -half, half);
  p1_ = p1;
  p2_ = p2;
  spool_ = command_ = params_.centre_volts;
}

void PneumaticCylinder::reset(double x, double p1, double p2, double spool_volts) {
  reset(x, p1, p2);
  set_command(spool_volts);
  spool_ = command_;
}

void PneumaticCylinder::set_command(double volts) {
  if (!std::isfinite(volts)) bad_input("set_command", "volts", volts, "a finite voltage");
  command_ = std::clamp(volts, params_.command_min_volts, params_.command_max_volts);
}

double PneumaticCylinder::volume_1() const {
  return params_.dead_volume_1 + params_.piston_area * (0.5 * params_.stroke + x_);
}

double PneumaticCylinder::volume_2() const {
  return params_.dead_volume_2 + params_.piston_area * (0.5 * params_.stroke - x_);
}

PneumaticCylinder::Rates PneumaticCylinder::pressure_rates(double p1, double p2, double s, double x,
                                                           double v) const {
  const PneumaticCylinderParams& p = params_;
  const double half = 0.5 * p.stroke;

  // Chamber volumes and their rates.
  const double v1 = p.dead_volume_1 + p.piston_area * (half + x);
  const double v2 = p.dead_volume_2 + p.piston_area * (half - x);
  const double dv1 = p.piston_area * v;
  const double dv2 = -dv1;

  // Mass flows through the four metering paths (signed: reverse flow when a chamber is above supply
  // or below exhaust, e.g. in an RK4 stage).
  const ValveAreas a = valve_areas(p, s);
  const double cf = p.discharge_coefficient;
  const double t = p.supply_temperature;
  const double ps = p.supply_pressure;
  const double pa = p.exhaust_pressure;
  const double into_1 = orifice_mass_flow_signed(cf * a.supply_to_1, ps, p1, t);
  const double out_of_1 = orifice_mass_flow_signed(cf * a.chamber1_to_exhaust, p1, pa, t);
  const double into_2 = orifice_mass_flow_signed(cf * a.supply_to_2, ps, p2, t);
  const double out_of_2 = orifice_mass_flow_signed(cf * a.chamber2_to_exhaust, p2, pa, t);
  const double in1 = positive_part(into_1) + positive_part(-out_of_1);
  const double ex1 = positive_part(-into_1) + positive_part(out_of_1);
  const double in2 = positive_part(into_2) + positive_part(-out_of_2);
  const double ex2 = positive_part(-into_2) + positive_part(out_of_2);

  // Richer & Hurmuzlu chamber law: P' = (R T / V)(alpha_in m_in - alpha_out m_out) - alpha (P / V) V'.
  const double rt = p.gas_constant * t;
  Rates r;
  r.dp1 = rt / v1 * (p.alpha_in * in1 - p.alpha_out * ex1) - p.alpha * p1 * dv1 / v1;
  r.dp2 = rt / v2 * (p.alpha_in * in2 - p.alpha_out * ex2) - p.alpha * p2 * dv2 / v2;
  return r;
}

void PneumaticCylinder::step(double dt, double x, double v) {
  if (!std::isfinite(dt) || dt < 0.0) bad_input("step", "dt", dt, "a finite time step >= 0 s");
  if (!std::isfinite(x)) bad_input("step", "x", x, "a finite position in metres");
  if (!std::isfinite(v)) bad_input("step", "v", v, "a finite velocity in m/s");

  const double half = 0.5 * params_.stroke;
  const double x0 = std::clamp(x, -half, half);
  if (dt == 0.0) {
    x_ = x0;
    return;
  }

  // Carriage motion over the interval: constant v, stopped (no volume change) at the stroke ends.
  auto position = [&](double t) { return std::clamp(x0 + v * t, -half, half); };
  auto velocity = [&](double t) {
    const double xt = x0 + v * t;
    return (xt < -half || xt > half) ? 0.0 : v;
  };

  const double count = std::ceil(dt / params_.max_substep - 1e-9);
  if (!(count <= 1e9)) bad_input("step", "dt", dt, "at most 1e9 sub-steps (max_substep) long");
  const std::int64_t n = std::max<std::int64_t>(1, static_cast<std::int64_t>(count));
  const double h = dt / static_cast<double>(n);
  const double u = command_;
  const double decay_half = std::exp(-0.5 * h / params_.spool_time_constant);
  const double lo = params_.exhaust_pressure;
  const double hi = params_.supply_pressure;

  double p1 = p1_;
  double p2 = p2_;
  double s = spool_;
  for (std::int64_t i = 0; i < n; ++i) {
    const double t0 = static_cast<double>(i) * h;
    const double tm = t0 + 0.5 * h;
    const double t1 = t0 + h;

    // Spool follows its first-order lag exactly (the command is constant over dt).
    const double s_mid = u + (s - u) * decay_half;
    const double s_end = u + (s_mid - u) * decay_half;

    // Classic RK4 on (p1, p2).
    const double xm = position(tm);
    const double vm = velocity(tm);
    const Rates k1 = pressure_rates(p1, p2, s, position(t0), velocity(t0));
    const Rates k2 = pressure_rates(p1 + 0.5 * h * k1.dp1, p2 + 0.5 * h * k1.dp2, s_mid, xm, vm);
    const Rates k3 = pressure_rates(p1 + 0.5 * h * k2.dp1, p2 + 0.5 * h * k2.dp2, s_mid, xm, vm);
    const Rates k4 = pressure_rates(p1 + h * k3.dp1, p2 + h * k3.dp2, s_end, position(t1), velocity(t1));
    const double n1 = p1 + h / 6.0 * (k1.dp1 + 2.0 * k2.dp1 + 2.0 * k3.dp1 + k4.dp1);
    const double n2 = p2 + h / 6.0 * (k1.dp2 + 2.0 * k2.dp2 + 2.0 * k3.dp2 + k4.dp2);

    // A non-finite pressure means broken parameters or inputs: stop before it spreads.
    if (!std::isfinite(n1) || !std::isfinite(n2)) {
      std::ostringstream msg;
      msg << "PneumaticCylinder::step: chamber pressure became non-finite (p1 = " << n1 << " Pa, p2 = " << n2
          << " Pa) at sub-step " << i << " of " << n << " (x = " << x << " m, v = " << v << " m/s, command = " << u
          << " V); state left unchanged";
      throw std::runtime_error(msg.str());
    }

    // Safeguard: keep the pressures in the physical range of this circuit.
    p1 = std::clamp(n1, lo, hi);
    p2 = std::clamp(n2, lo, hi);
    s = s_end;
  }

  p1_ = p1;
  p2_ = p2;
  spool_ = s;
  x_ = position(dt);
}

}  // namespace twinrig::sim
