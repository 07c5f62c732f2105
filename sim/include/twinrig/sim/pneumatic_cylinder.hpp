#pragma once
// Pneumatic servo axis of the parallel manipulator (seed 001 sec. 2): one Festo DGC-25-500 rod-less
// cylinder driven by a Festo MPYE-M5 proportional directional valve (0..10 V, 5 V = centre, closed).
// Chamber and orifice model after Richer & Hurmuzlu, ASME JDSMC 122(3):416, 2000 (FACTS.md sec. 3).
//
// This unit owns only the air: the valve spool and the two chamber pressures. The rigid-body simulator
// owns the carriage: every step it passes the carriage position and velocity in, and applies
// pneumatic_force() and friction_force() (and the viscous damping beta) to the prismatic joint.
//
// Frame: x is the piston (carriage) position along the cylinder axis in metres, measured from
// mid-stroke, x in [-S/2, S/2]. Chamber 1 lies on the -x side (its volume grows with x), chamber 2 on
// the +x side. A command above 5 V pressurises chamber 1 and vents chamber 2, so it pushes the
// carriage towards +x; below 5 V the reverse.

namespace twinrig::sim {

/// Richer & Hurmuzlu 2000, orifice law for air (k = 1.4, R = 287 J/(kg K)):
/// C1 = sqrt(k/R (2/(k+1))^((k+1)/(k-1))), units sqrt(K) s / m.
inline constexpr double kOrificeC1 = 0.040418;
/// Richer & Hurmuzlu 2000: C2 = sqrt(2k / (R (k-1))), units sqrt(K) s / m.
inline constexpr double kOrificeC2 = 0.156174;
/// Richer & Hurmuzlu 2000: flow is choked when P_down / P_up <= 0.528 (exact value for k = 1.4:
/// (2/(k+1))^(k/(k-1)) = 0.52828).
inline constexpr double kCriticalPressureRatio = 0.528;
/// Ratio of specific heats of air that the constants above assume, dimensionless.
inline constexpr double kAirHeatRatio = 1.4;
/// Specific gas constant of air that the constants above assume, J/(kg K).
inline constexpr double kAirGasConstant = 287.0;

/// Physical and numerical parameters of one cylinder + valve axis, SI units. Defaults describe a
/// DGC-25-500 with an MPYE-M5 at 6 bar gauge supply; every figure that is an assumption says so.
struct PneumaticCylinderParams {
  // --- cylinder ---
  /// A, m^2: piston area of the 25 mm bore, pi 0.025^2 / 4 (FACTS.md sec. 3). A rod-less cylinder has
  /// no rod, so both chambers see the same area.
  double piston_area = 4.909e-4;
  /// S, m: DGC-25-500 stroke (FACTS.md sec. 3). x runs over [-S/2, S/2].
  double stroke = 0.5;
  /// V01, m^3: chamber 1 volume at x = -S/2. Assumption: ~2 cm^3 of end-cap/cushioning space in the
  /// cylinder, ~2.1 cm^3 of 0.4 m of 4 mm tubing (2.6 mm bore, pi/4 2.6e-3^2 0.4 = 2.1e-6 m^3) between
  /// the M5 valve port and the cylinder, ~0.9 cm^3 of valve port and fittings; total 5 cm^3, i.e.
  /// about 10 mm of extra bore length.
  double dead_volume_1 = 5.0e-6;
  /// V02, m^3: chamber 2 volume at x = +S/2; same make-up as chamber 1.
  double dead_volume_2 = 5.0e-6;

  // --- air ---
  /// Ps, Pa absolute: 6 bar gauge supply (seed 001's rig) plus 1.013 bar atmosphere.
  double supply_pressure = 7.013e5;
  /// Pa, Pa absolute: exhaust = atmosphere.
  double exhaust_pressure = 1.013e5;
  /// T, K: supply air temperature; Richer & Hurmuzlu take every orifice's upstream temperature and the
  /// R T of the chamber law at this value (the polytropic alphas carry the heat transfer).
  double supply_temperature = 293.0;
  /// R, J/(kg K): air. Must equal kAirGasConstant: the tabulated C1, C2 and 0.528 assume it.
  double gas_constant = 287.0;
  /// k, dimensionless: ratio of specific heats of air. Must equal kAirHeatRatio (same reason).
  double heat_ratio = 1.4;
  /// alpha_in: polytropic exponent for air entering a chamber (Richer & Hurmuzlu: k, adiabatic).
  double alpha_in = 1.4;
  /// alpha_out: polytropic exponent for air leaving a chamber (Richer & Hurmuzlu: 1, isothermal).
  double alpha_out = 1.0;
  /// alpha: polytropic exponent of the volume-change term (Richer & Hurmuzlu: 1.2, between the two).
  double alpha = 1.2;

  // --- valve (MPYE-M5) ---
  /// C_f, dimensionless: discharge coefficient of each valve metering edge. Assumption (a typical
  /// sharp-edged spool orifice); only the product C_f A_v is identified below, so 0.7 just splits it.
  double discharge_coefficient = 0.7;
  /// A_v max, m^2: one metering path's orifice area with the spool at 0 V or 10 V. Derived from Festo's
  /// standard nominal flow of the MPYE-M5, 100 l/min (ANR, ISO 8778: 100 kPa, 293.15 K,
  /// rho = 1.1886 kg/m^3, so 1.981e-3 kg/s) at 6 -> 5 bar gauge (7.013e5 -> 6.013e5 Pa abs, unchoked):
  /// C_f A_v = 1.981e-3 / (C2 Ps/sqrt(T) r^(1/k) sqrt(1 - r^((k-1)/k))) = 1.666e-6 m^2; with
  /// C_f = 0.7, A_v = 2.38e-6 m^2 (a 1.74 mm diameter hole). Checked by a test.
  double max_orifice_area = 2.38e-6;
  /// m^2: orifice area of each of the four metering paths (supply->1, 1->exhaust, supply->2,
  /// 2->exhaust) that stays open at every spool position (spool clearance leakage). 0 = ideal
  /// zero-lapped valve that holds pressures perfectly when centred.
  double leakage_area = 0.0;
  /// tau, s: first-order lag of the spool, s' = (u - s) / tau. Chosen: first order with a 100 Hz corner,
  /// tau = 1 / (2 pi 100) = 1.59 ms (FACTS.md: "bandwidth of order 100 Hz"; Festo quotes a critical
  /// frequency of roughly 100-125 Hz for the MPYE family - not verified here). A second-order model
  /// adds a parameter nobody on this project has measured.
  double spool_time_constant = 1.0 / (2.0 * 3.14159265358979323846 * 100.0);
  /// V: lowest command the valve electronics accept; commands below are clamped (saturation).
  double command_min_volts = 0.0;
  /// V: highest command the valve electronics accept; commands above are clamped (saturation).
  double command_max_volts = 10.0;
  /// V: spool centre, all metering paths closed (MPYE: 5 V).
  double centre_volts = 5.0;
  /// V: half-width of a dead band about the centre in which no path opens; outside it the area grows
  /// linearly from 0 to max_orifice_area at the rail. 0 = none (zero-lapped spool).
  double dead_band_volts = 0.0;

  // --- carriage (used by the rigid-body simulator and the tests, not by step()) ---
  /// m, kg: moving mass of the DGC-25 slide plus the manipulator's slider bracket and leg end.
  /// Assumption: ~0.3 kg slide with its guide carriage (order of Festo's moving-mass figures for the
  /// 25 size) plus ~0.2 kg of bracket; the platform and payload are the rigid-body simulator's.
  double moving_mass = 0.5;
  /// beta, N s/m: lumped viscous damping of the guide and load, kept apart from the seal friction so the
  /// rigid-body simulator can apply it as joint damping. Assumption.
  double viscous_damping = 10.0;

  // --- seal + sealing-band friction, Stribeck curve (FACTS.md sec. 3) ---
  // F(v) = sgn_eps(v) (Fc + (Fs - Fc) exp(-(v/vs)^2)) + sigma v. Assumptions, of the order that friction
  // studies report for 20-32 mm bore cylinders (e.g. Tran & Yanada 2013) and raised for the DGC's
  // slot sealing band: Fs = 35 N is a breakaway pressure difference of 0.71 bar, well under the
  // 1.5-2 bar minimum operating pressure Festo quotes for this family.
  /// Fc, N: Coulomb (sliding) friction level.
  double coulomb_friction = 25.0;
  /// Fs, N: static (breakaway) friction level, Fs >= Fc.
  double static_friction = 35.0;
  /// vs, m/s: Stribeck velocity, where the breakaway peak has decayed to 1/e.
  double stribeck_velocity = 0.02;
  /// sigma, N s/m: viscous seal friction slope.
  double viscous_friction = 20.0;
  /// v_eps, m/s: sgn(v) is replaced by tanh(v / v_eps) so that friction is smooth through v = 0 and an
  /// explicit integrator does not chatter. Below ~v_eps friction acts like a damper of slope Fs/v_eps
  /// (here 3.5e4 N s/m): the integrator must be stable for it (m / (Fs/v_eps) = 14 us for 0.5 kg), and
  /// a load below Fs creeps at about v_eps F / Fs instead of sticking.
  double friction_velocity_epsilon = 1.0e-3;

  // --- numerics ---
  /// s: largest internal RK4 sub-step of step(); dt is split into ceil(dt / max_substep) equal parts.
  double max_substep = 1.0e-4;
};

/// Mass flow through one orifice, kg/s, from the upstream side (p_up, Pa abs, temperature t_up, K) to
/// the downstream side (p_down, Pa abs), for air, exactly per Richer & Hurmuzlu 2000 (FACTS.md sec. 3):
/// choked when p_down/p_up <= 0.528: m' = C_f A_v C1 p_up / sqrt(T); else
/// m' = C_f A_v C2 (p_up / sqrt(T)) (p_down/p_up)^(1/k) sqrt(1 - (p_down/p_up)^((k-1)/k)).
/// `effective_area` is C_f A_v in m^2. Returns 0 when p_down >= p_up (this function never gives
/// reverse flow; see orifice_mass_flow_signed), when the area or p_up is not positive, or when t_up is
/// not positive. A negative p_down counts as choked. Does not throw.
double orifice_mass_flow(double effective_area, double p_up, double p_down, double t_up);

/// Mass flow, kg/s, from side a to side b (negative when it runs from b to a) through an orifice of
/// effective area C_f A_v (m^2); both sides at temperature t (K), pressures in Pa abs. Does not throw.
double orifice_mass_flow_signed(double effective_area, double p_a, double p_b, double t);

/// Geometric orifice areas (m^2, before the discharge coefficient) of the valve's four metering paths
/// for one spool position, leakage included.
struct ValveAreas {
  double supply_to_1 = 0.0;   ///< supply port -> chamber 1 port
  double chamber1_to_exhaust = 0.0;  ///< chamber 1 port -> exhaust
  double supply_to_2 = 0.0;   ///< supply port -> chamber 2 port
  double chamber2_to_exhaust = 0.0;  ///< chamber 2 port -> exhaust
};

/// Valve orifice areas for spool position `spool_volts` (V, the lagged command): above the centre
/// supply->1 and 2->exhaust open in proportion to (s - centre - dead band), reaching max_orifice_area
/// at command_max_volts; below the centre supply->2 and 1->exhaust open likewise towards
/// command_min_volts. leakage_area is added to all four paths. Does not throw.
ValveAreas valve_areas(const PneumaticCylinderParams& params, double spool_volts);

/// Stribeck friction force, N, that opposes a carriage velocity v (m/s): positive for v > 0, to be
/// subtracted from the pneumatic force. F = tanh(v/v_eps) (Fc + (Fs - Fc) exp(-(v/vs)^2)) + sigma v.
/// Does not include the viscous damping beta. Does not throw.
double stribeck_friction(const PneumaticCylinderParams& params, double v);

/// Air side of one pneumatic axis: valve spool (first-order lag) and the two chamber pressures
/// (Richer & Hurmuzlu chamber law), driven by a valve command in volts and by the carriage motion
/// the rigid-body simulator reports. Deterministic; step() does not allocate.
class PneumaticCylinder {
 public:
  /// Checks `params` and starts at mid-stroke, spool and command at the centre, both chambers at
  /// (Ps + Pa) / 2.
  /// @throws std::invalid_argument naming the first field that is non-finite or out of range
  ///         (non-positive area, stroke, volumes, temperatures, time constants or sub-step; Ps <= Pa;
  ///         Fs < Fc; a dead band that leaves no travel; R or k not those of air).
  explicit PneumaticCylinder(PneumaticCylinderParams params);

  /// Sets the carriage position x (m from mid-stroke, clamped to [-S/2, S/2]) and the chamber pressures
  /// p1, p2 (Pa abs); the spool and the command go to the centre (valve closed).
  /// @throws std::invalid_argument if x, p1 or p2 is non-finite or a pressure lies outside
  ///         [exhaust_pressure, supply_pressure].
  void reset(double x, double p1, double p2);
  /// The same with the spool and the command at `spool_volts` (clamped to the command range).
  void reset(double x, double p1, double p2, double spool_volts);

  /// Sets the valve command, V; it is held until the next call and clamped to
  /// [command_min_volts, command_max_volts] (the valve's saturation).
  /// @throws std::invalid_argument if `volts` is non-finite.
  void set_command(double volts);

  /// Advances spool and pressures by dt (s) for a carriage at x (m, from mid-stroke) moving at v (m/s)
  /// at the start of the interval; the carriage is taken to move at constant v over the interval
  /// (position clamped to the stroke, where the volume stops changing). The spool lag is integrated
  /// exactly; the pressures with classic RK4 on ceil(dt / max_substep) equal sub-steps (chosen over a
  /// semi-implicit scheme: the chamber law is only mildly stiff - the smallest time constant, a full
  /// open path into a dead volume, is ~5 ms - except for the sqrt(1 - r^((k-1)/k)) singularity at
  /// r -> 1: there RK4 stalls a little short of the end pressure, measured ~2 Pa short of supply in the
  /// 5 cm^3 dead volume with the default 100 us sub-step, ~200 Pa with one 1 ms sub-step, with
  /// sub-milli-pascal wobble). After each sub-step the pressures are clamped to [exhaust, supply] as a
  /// safeguard; compression above supply (or expansion below exhaust) by a fast carriage is therefore
  /// not represented. dt = 0 only records x. Any dt is stable: it is always cut into sub-steps of at
  /// most max_substep, and sub-steps up to 1 ms were measured stable.
  /// @throws std::invalid_argument if dt is negative or needs more than 1e9 sub-steps, or any argument
  ///         is non-finite.
  /// @throws std::runtime_error if a chamber pressure becomes non-finite (state left unchanged).
  void step(double dt, double x, double v);

  /// Net pneumatic force on the carriage along +x, N: p1 A - p2 A.
  double pneumatic_force() const { return (p1_ - p2_) * params_.piston_area; }
  /// Stribeck seal friction (see stribeck_friction) for carriage velocity v (m/s), N, opposing v.
  double friction_force(double v) const { return stribeck_friction(params_, v); }
  /// Chamber 1 pressure, Pa abs.
  double p1() const { return p1_; }
  /// Chamber 2 pressure, Pa abs.
  double p2() const { return p2_; }
  /// Spool position expressed as the command voltage it follows, V.
  double spool() const { return spool_; }
  /// Current (clamped) valve command, V.
  double command() const { return command_; }
  /// Carriage position used for the volumes, m from mid-stroke: the last x given, advanced by v dt.
  double position() const { return x_; }
  /// Chamber 1 volume at position(), m^3: V01 + A (S/2 + x).
  double volume_1() const;
  /// Chamber 2 volume at position(), m^3: V02 + A (S/2 - x).
  double volume_2() const;
  /// The parameters in use.
  const PneumaticCylinderParams& params() const { return params_; }

 private:
  struct Rates {
    double dp1;
    double dp2;
  };
  // Pressure derivatives (Pa/s) at spool s (V), position x (m, in the stroke), velocity v (m/s).
  Rates pressure_rates(double p1, double p2, double s, double x, double v) const;

  PneumaticCylinderParams params_;
  double p1_;
  double p2_;
  double spool_;
  double command_;
  double x_;
};

}  // namespace twinrig::sim
