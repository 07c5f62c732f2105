// Physical sanity tests of the pneumatic axis model (FACTS.md sec. 3, Richer & Hurmuzlu 2000).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <stdexcept>

#include "twinrig/sim/pneumatic_cylinder.hpp"

using twinrig::sim::orifice_mass_flow;
using twinrig::sim::orifice_mass_flow_signed;
using twinrig::sim::PneumaticCylinder;
using twinrig::sim::PneumaticCylinderParams;

namespace {

constexpr double kT = 293.0;
constexpr double kDt = 1e-3;  // seed 001: 1 kHz control

double mid_pressure(const PneumaticCylinderParams& p) { return 0.5 * (p.supply_pressure + p.exhaust_pressure); }

// The free carriage that the rigid-body simulator would otherwise integrate.
struct Carriage {
  double x = 0.0;  // m from mid-stroke
  double v = 0.0;  // m/s
};

// One 1 kHz co-simulation step: the cylinder integrates its air over dt for the carriage state at the
// start of the interval; then the carriage integrates m x'' = F_pneu - F_fric(v) - beta v with that new
// pneumatic force held, in 10 us semi-implicit Euler sub-steps (the tanh friction's slope Fs/v_eps
// needs h < 2 m v_eps / Fs = 29 us), with inelastic end stops.
void co_step(PneumaticCylinder& cyl, Carriage& c, double dt = kDt) {
  cyl.step(dt, c.x, c.v);
  const PneumaticCylinderParams& p = cyl.params();
  const double f = cyl.pneumatic_force();
  const double half = 0.5 * p.stroke;
  constexpr int kSub = 100;
  const double h = dt / kSub;
  for (int i = 0; i < kSub; ++i) {
    const double a = (f - cyl.friction_force(c.v) - p.viscous_damping * c.v) / p.moving_mass;
    c.v += h * a;
    c.x += h * c.v;
    if (c.x > half) {
      c.x = half;
      c.v = std::min(c.v, 0.0);
    } else if (c.x < -half) {
      c.x = -half;
      c.v = std::max(c.v, 0.0);
    }
  }
}

// Time (s) from a command step at t = 0 until the carriage has moved 1 mm, starting at rest at x0 with
// both chambers at mid pressure; -1 if it never does within t_max.
double time_to_first_mm(double volts, double x0 = 0.0, double t_max = 0.5) {
  PneumaticCylinderParams p;
  PneumaticCylinder cyl(p);
  cyl.reset(x0, mid_pressure(p), mid_pressure(p));
  cyl.set_command(volts);
  Carriage c{x0, 0.0};
  for (int k = 1; k * kDt <= t_max; ++k) {
    co_step(cyl, c);
    if (std::abs(c.x - x0) >= 1e-3) return k * kDt;
  }
  return -1.0;
}

}  // namespace

// ---------------------------------------------------------------- orifice law

TEST(OrificeFlow, PublishedConstantsMatchClosedForm) {
  const double k = twinrig::sim::kAirHeatRatio;
  const double r = twinrig::sim::kAirGasConstant;
  const double c1 = std::sqrt(k / r * std::pow(2.0 / (k + 1.0), (k + 1.0) / (k - 1.0)));
  const double c2 = std::sqrt(2.0 * k / (r * (k - 1.0)));
  const double critical = std::pow(2.0 / (k + 1.0), k / (k - 1.0));
  EXPECT_NEAR(twinrig::sim::kOrificeC1 / c1, 1.0, 2e-5);
  EXPECT_NEAR(twinrig::sim::kOrificeC2 / c2, 1.0, 2e-5);
  EXPECT_NEAR(twinrig::sim::kCriticalPressureRatio / critical, 1.0, 1e-3);
}

TEST(OrificeFlow, ChokedFlowIndependentOfDownstreamPressure) {
  const double a = 1.0e-6;
  const double pu = 7.013e5;
  const double choked = orifice_mass_flow(a, pu, 0.0, kT);
  EXPECT_GT(choked, 0.0);
  for (double ratio : {0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.527, 0.528}) {
    EXPECT_DOUBLE_EQ(orifice_mass_flow(a, pu, ratio * pu, kT), choked) << "ratio " << ratio;
  }
  // Choked flow is linear in area and upstream pressure.
  EXPECT_NEAR(orifice_mass_flow(2 * a, pu, 0.1 * pu, kT), 2 * choked, 1e-15);
  EXPECT_NEAR(orifice_mass_flow(a, 2 * pu, 0.1 * pu, kT), 2 * choked, 1e-15);
  // A negative downstream pressure counts as choked.
  EXPECT_DOUBLE_EQ(orifice_mass_flow(a, pu, -1.0, kT), choked);
}

TEST(OrificeFlow, UnchokedFlowFallsToZeroAsDownstreamReachesUpstream) {
  const double a = 1.0e-6;
  const double pu = 7.013e5;
  double previous = orifice_mass_flow(a, pu, 0.529 * pu, kT);
  for (double ratio = 0.53; ratio < 1.0; ratio += 0.005) {
    const double m = orifice_mass_flow(a, pu, ratio * pu, kT);
    EXPECT_LT(m, previous) << "ratio " << ratio;
    EXPECT_GT(m, 0.0);
    previous = m;
  }
  EXPECT_LT(orifice_mass_flow(a, pu, (1.0 - 1e-9) * pu, kT), 1e-3 * orifice_mass_flow(a, pu, 0.0, kT));
  EXPECT_EQ(orifice_mass_flow(a, pu, pu, kT), 0.0);
  EXPECT_EQ(orifice_mass_flow(a, pu, 1.1 * pu, kT), 0.0);  // never reverse
  EXPECT_EQ(orifice_mass_flow(0.0, pu, 0.5 * pu, kT), 0.0);
  // The signed form reverses instead.
  EXPECT_DOUBLE_EQ(orifice_mass_flow_signed(a, 3e5, 5e5, kT), -orifice_mass_flow(a, 5e5, 3e5, kT));
  EXPECT_DOUBLE_EQ(orifice_mass_flow_signed(a, 5e5, 3e5, kT), orifice_mass_flow(a, 5e5, 3e5, kT));
}

TEST(OrificeFlow, BranchesMeetAtCriticalRatio) {
  const double a = 1.0e-6;
  const double pu = 7.013e5;
  const double rc = twinrig::sim::kCriticalPressureRatio;
  const double choked = orifice_mass_flow(a, pu, rc * pu, kT);
  const double subsonic = orifice_mass_flow(a, pu, rc * (1.0 + 1e-12) * pu, kT);
  const double mismatch = std::abs(subsonic - choked) / choked;
  std::cout << "[ figures  ] orifice branches at r = 0.528: choked " << choked << " kg/s, subsonic " << subsonic
            << " kg/s, relative mismatch " << mismatch << "\n";
  EXPECT_LT(mismatch, 0.01);
  EXPECT_LT(mismatch, 2e-4);  // the constants are rounded to 5-6 digits; 0.528 vs 0.52828
}

TEST(OrificeFlow, DefaultValveReproducesMpyeM5NominalFlow) {
  // Festo standard nominal flow: 6 -> 5 bar gauge, fully open, in standard litres (ISO 8778).
  const PneumaticCylinderParams p;
  const auto open = twinrig::sim::valve_areas(p, p.command_max_volts);
  const double m = orifice_mass_flow(p.discharge_coefficient * open.supply_to_1, p.supply_pressure,
                                     p.supply_pressure - 1.0e5, p.supply_temperature);
  const double rho_anr = 1.0e5 / (287.0 * 293.15);
  const double l_per_min = m / rho_anr * 1000.0 * 60.0;
  std::cout << "[ figures  ] valve flow at 10 V, 6 -> 5 bar gauge: " << l_per_min << " l/min (ANR)\n";
  EXPECT_NEAR(l_per_min, 100.0, 1.0);
}

// ---------------------------------------------------------------- valve and friction

TEST(Valve, AreasFollowSpoolPosition) {
  PneumaticCylinderParams p;
  const double amax = p.max_orifice_area;
  const auto closed = twinrig::sim::valve_areas(p, 5.0);
  EXPECT_EQ(closed.supply_to_1 + closed.supply_to_2 + closed.chamber1_to_exhaust + closed.chamber2_to_exhaust, 0.0);
  const auto up = twinrig::sim::valve_areas(p, 7.5);
  EXPECT_DOUBLE_EQ(up.supply_to_1, 0.5 * amax);
  EXPECT_DOUBLE_EQ(up.chamber2_to_exhaust, 0.5 * amax);
  EXPECT_EQ(up.supply_to_2, 0.0);
  EXPECT_EQ(up.chamber1_to_exhaust, 0.0);
  const auto down = twinrig::sim::valve_areas(p, 0.0);
  EXPECT_DOUBLE_EQ(down.supply_to_2, amax);
  EXPECT_DOUBLE_EQ(down.chamber1_to_exhaust, amax);
  EXPECT_EQ(down.supply_to_1, 0.0);
  // Dead band and leakage.
  p.dead_band_volts = 0.5;
  p.leakage_area = 1e-9;
  const auto in_band = twinrig::sim::valve_areas(p, 5.4);
  EXPECT_DOUBLE_EQ(in_band.supply_to_1, 1e-9);
  EXPECT_DOUBLE_EQ(in_band.chamber1_to_exhaust, 1e-9);
  const auto rail = twinrig::sim::valve_areas(p, 10.0);
  EXPECT_DOUBLE_EQ(rail.supply_to_1, amax + 1e-9);
}

TEST(Valve, CommandSaturatesAndSpoolLags) {
  PneumaticCylinderParams p;
  PneumaticCylinder cyl(p);
  cyl.set_command(12.0);
  EXPECT_EQ(cyl.command(), 10.0);
  cyl.set_command(-3.0);
  EXPECT_EQ(cyl.command(), 0.0);
  cyl.set_command(10.0);
  cyl.step(p.spool_time_constant, 0.0, 0.0);
  EXPECT_NEAR(cyl.spool(), 5.0 + 5.0 * (1.0 - std::exp(-1.0)), 1e-9);
}

TEST(Friction, StribeckCurveShape) {
  const PneumaticCylinderParams p;
  PneumaticCylinder cyl(p);
  EXPECT_EQ(cyl.friction_force(0.0), 0.0);
  for (double v : {1e-4, 1e-3, 0.01, 0.1, 1.0}) EXPECT_DOUBLE_EQ(cyl.friction_force(-v), -cyl.friction_force(v));
  // Near breakaway (a few v_eps, far below vs) it is close to Fs; at 10 vs it is Fc + sigma v.
  EXPECT_NEAR(cyl.friction_force(5e-3), p.static_friction, 0.05 * p.static_friction);
  EXPECT_NEAR(cyl.friction_force(0.2), p.coulomb_friction + p.viscous_friction * 0.2, 1e-6);
  // The Stribeck dip: friction at 2 vs is below friction near breakaway.
  EXPECT_LT(cyl.friction_force(0.04), cyl.friction_force(5e-3));
}

// ---------------------------------------------------------------- chambers

TEST(Chambers, ClosedValveHoldsPressuresAtFixedPiston) {
  PneumaticCylinderParams p;
  PneumaticCylinder cyl(p);
  const double p1 = 4.5e5;
  const double p2 = 2.5e5;
  cyl.reset(0.1, p1, p2);
  cyl.set_command(5.0);
  for (int k = 0; k < 1000; ++k) cyl.step(kDt, 0.1, 0.0);
  EXPECT_LT(std::abs(cyl.p1() - p1) / p1, 1e-3);
  EXPECT_LT(std::abs(cyl.p2() - p2) / p2, 1e-3);

  // Inside a dead band the valve is closed too.
  p.dead_band_volts = 0.2;
  PneumaticCylinder banded(p);
  banded.reset(-0.2, p1, p2);
  banded.set_command(5.15);
  for (int k = 0; k < 1000; ++k) banded.step(kDt, -0.2, 0.0);
  EXPECT_LT(std::abs(banded.p1() - p1) / p1, 1e-3);
  EXPECT_LT(std::abs(banded.p2() - p2) / p2, 1e-3);
}

TEST(Chambers, ClosedValveCompressionIsPolytropic) {
  // With no flow, P' = -alpha P V'/V, i.e. P V^alpha stays constant.
  PneumaticCylinderParams p;
  PneumaticCylinder cyl(p);
  cyl.reset(0.0, 3e5, 3e5);
  const double c1 = cyl.p1() * std::pow(cyl.volume_1(), p.alpha);
  const double c2 = cyl.p2() * std::pow(cyl.volume_2(), p.alpha);
  const double v = 0.1;  // m/s towards +x: chamber 1 expands, chamber 2 compresses
  for (int k = 0; k < 1000; ++k) cyl.step(kDt, k * kDt * v, v);
  EXPECT_NEAR(cyl.position(), 0.1, 1e-12);
  EXPECT_NEAR(cyl.p1() * std::pow(cyl.volume_1(), p.alpha) / c1, 1.0, 1e-6);
  EXPECT_NEAR(cyl.p2() * std::pow(cyl.volume_2(), p.alpha) / c2, 1.0, 1e-6);
  EXPECT_LT(cyl.p1(), 3e5);
  EXPECT_GT(cyl.p2(), 3e5);
}

TEST(Chambers, LeakageEqualisesTowardsOneIntermediatePressure) {
  // With the valve centred and equal leakage on all four paths, both chambers settle where
  // alpha_in m_in = alpha_out m_out: the inflowing (adiabatic) air heats the chamber, so the pressure
  // stands still while mass still flows through, at about 0.89 Ps for these alphas.
  PneumaticCylinderParams p;
  p.leakage_area = 0.25 * p.max_orifice_area;
  const double a = p.discharge_coefficient * p.leakage_area;
  auto pressure_rate_sign = [&](double pc) {
    return p.alpha_in * orifice_mass_flow(a, p.supply_pressure, pc, kT) -
           p.alpha_out * orifice_mass_flow(a, pc, p.exhaust_pressure, kT);
  };
  double lo = p.exhaust_pressure;
  double hi = p.supply_pressure;
  for (int i = 0; i < 100; ++i) (pressure_rate_sign(0.5 * (lo + hi)) > 0 ? lo : hi) = 0.5 * (lo + hi);
  const double equilibrium = 0.5 * (lo + hi);

  PneumaticCylinder cyl(p);
  cyl.reset(0.0, p.supply_pressure, p.exhaust_pressure);
  for (int k = 0; k < 3000; ++k) cyl.step(kDt, 0.0, 0.0);
  std::cout << "[ figures  ] centred valve, leakage 0.25 A_max: equilibrium " << equilibrium / p.supply_pressure
            << " Ps; after 3 s p1 = " << cyl.p1() << " Pa, p2 = " << cyl.p2() << " Pa\n";
  EXPECT_NEAR(cyl.p1(), equilibrium, 1e-3 * p.supply_pressure);
  EXPECT_NEAR(cyl.p2(), equilibrium, 1e-3 * p.supply_pressure);
  EXPECT_GT(equilibrium, p.exhaust_pressure);
  EXPECT_LT(equilibrium, p.supply_pressure);
}

TEST(Chambers, OpeningValveFillsChamber1AndVentsChamber2Monotonically) {
  PneumaticCylinderParams p;
  PneumaticCylinder cyl(p);
  cyl.reset(0.0, mid_pressure(p), mid_pressure(p));
  cyl.set_command(7.0);
  double last1 = cyl.p1();
  double last2 = cyl.p2();
  double t98 = -1.0;
  for (int k = 1; k <= 3000; ++k) {
    cyl.step(kDt, 0.0, 0.0);
    // Monotonic up to 0.01 Pa: RK4 meets the sqrt(1 - r^((k-1)/k)) singularity at r -> 1 with a
    // sub-milli-pascal wobble (measured 0.24 mPa once, at Pa + 0.7 mPa).
    ASSERT_GE(cyl.p1(), last1 - 1e-2) << "step " << k;
    ASSERT_LE(cyl.p2(), last2 + 1e-2) << "step " << k;
    last1 = cyl.p1();
    last2 = cyl.p2();
    if (t98 < 0 && cyl.pneumatic_force() >= 0.98 * p.piston_area * (p.supply_pressure - p.exhaust_pressure))
      t98 = k * kDt;
  }
  std::cout << "[ figures  ] 7 V, piston blocked at mid-stroke, from mid pressures: 98 % of full force after "
            << t98 * 1e3 << " ms\n";
  EXPECT_NEAR(cyl.p1(), p.supply_pressure, 1e-3 * p.supply_pressure);
  EXPECT_NEAR(cyl.p2(), p.exhaust_pressure, 1e-3 * p.supply_pressure);
}

TEST(Chambers, BlockedPistonForceAtRailTendsToFullForce) {
  PneumaticCylinderParams p;
  const double full = p.piston_area * (p.supply_pressure - p.exhaust_pressure);
  for (double volts : {10.0, 0.0}) {
    PneumaticCylinder cyl(p);
    cyl.reset(0.0, mid_pressure(p), mid_pressure(p));
    cyl.set_command(volts);
    double t98 = -1.0;
    for (int k = 1; k <= 2000; ++k) {
      cyl.step(kDt, 0.0, 0.0);
      if (t98 < 0 && std::abs(cyl.pneumatic_force()) >= 0.98 * full) t98 = k * kDt;
    }
    const double expected = volts > 5.0 ? full : -full;
    std::cout << "[ figures  ] blocked at mid-stroke, " << volts << " V: force " << cyl.pneumatic_force()
              << " N after 2 s (A (Ps - Pa) = " << expected << " N), 98 % after " << t98 * 1e3 << " ms\n";
    EXPECT_NEAR(cyl.pneumatic_force(), expected, 0.02 * full);
  }
}

// ---------------------------------------------------------------- free carriage

TEST(FreeCarriage, StepAboveCentreMovesPlusXAfterPlausibleDelay) {
  // Full step: the breakaway needs (p1 - p2) A > Fs, i.e. 0.71 bar from equal pressures.
  const double t10 = time_to_first_mm(10.0);
  const double t7 = time_to_first_mm(7.0);
  std::cout << "[ figures  ] step from rest at mid-stroke, mid pressures: first 1 mm after " << t10 * 1e3
            << " ms at 10 V, " << t7 * 1e3 << " ms at 7 V\n";
  EXPECT_GE(t10, 0.005);
  EXPECT_LE(t10, 0.050);
  // A smaller opening fills slower (flow ~ area), so it starts later, but not by more than the area ratio.
  EXPECT_GT(t7, t10);
  EXPECT_LT(t7, 0.100);
  // Direction: above 5 V towards +x, below towards -x.
  PneumaticCylinderParams p;
  for (double volts : {8.0, 2.0}) {
    PneumaticCylinder cyl(p);
    cyl.reset(0.0, mid_pressure(p), mid_pressure(p));
    cyl.set_command(volts);
    Carriage c;
    for (int k = 0; k < 100; ++k) co_step(cyl, c);
    if (volts > 5.0) {
      EXPECT_GT(c.x, 1e-3);
    } else {
      EXPECT_LT(c.x, -1e-3);
    }
  }
}

TEST(FreeCarriage, TopSpeedOverFullStrokeIsPlausible) {
  PneumaticCylinderParams p;
  PneumaticCylinder cyl(p);
  const double half = 0.5 * p.stroke;
  cyl.reset(-half, mid_pressure(p), mid_pressure(p));
  cyl.set_command(10.0);
  Carriage c{-half, 0.0};
  double v_max = 0.0;
  double t_end = -1.0;
  double t_start = -1.0;
  for (int k = 1; k <= 2000 && t_end < 0; ++k) {
    co_step(cyl, c);
    v_max = std::max(v_max, c.v);
    if (t_start < 0 && c.x > -half + 1e-3) t_start = k * kDt;
    if (c.x >= half) t_end = k * kDt;
  }
  std::cout << "[ figures  ] 10 V over the full 0.5 m stroke, unloaded (" << p.moving_mass << " kg): top speed "
            << v_max << " m/s, first mm after " << t_start * 1e3 << " ms, end reached after " << t_end * 1e3
            << " ms (mean " << p.stroke / (t_end - t_start) << " m/s)\n";
  EXPECT_GT(t_end, 0.0);
  EXPECT_GE(v_max, 0.5);
  EXPECT_LE(v_max, 2.0);
}

TEST(FreeCarriage, MirroredCommandsGiveMirroredMotion) {
  PneumaticCylinderParams p;
  for (double d : {0.5, 2.0, 5.0}) {
    PneumaticCylinder up(p);
    PneumaticCylinder down(p);
    up.reset(0.0, mid_pressure(p), mid_pressure(p));
    down.reset(0.0, mid_pressure(p), mid_pressure(p));
    up.set_command(5.0 + d);
    down.set_command(5.0 - d);
    Carriage cu;
    Carriage cd;
    double max_dx = 0.0;
    double max_dp = 0.0;
    for (int k = 0; k < 600; ++k) {
      co_step(up, cu);
      co_step(down, cd);
      max_dx = std::max(max_dx, std::abs(cu.x + cd.x));
      max_dp = std::max({max_dp, std::abs(up.p1() - down.p2()), std::abs(up.p2() - down.p1())});
    }
    EXPECT_GT(std::abs(cu.x), 1e-3) << "d = " << d;
    EXPECT_LT(max_dx, 1e-9) << "d = " << d;
    EXPECT_LT(max_dp, 1e-3) << "d = " << d;
  }
}

TEST(Numerics, SubStepConverges) {
  // The default sub-step against a 100x finer one, on a moving carriage at full valve opening.
  PneumaticCylinderParams coarse;
  PneumaticCylinderParams fine = coarse;
  fine.max_substep = 1e-6;
  PneumaticCylinder a(coarse);
  PneumaticCylinder b(fine);
  const double half = 0.5 * coarse.stroke;
  a.reset(-half, mid_pressure(coarse), mid_pressure(coarse));
  b.reset(-half, mid_pressure(coarse), mid_pressure(coarse));
  a.set_command(10.0);
  b.set_command(10.0);
  Carriage ca{-half, 0.0};
  Carriage cb{-half, 0.0};
  double max_dp = 0.0;
  for (int k = 0; k < 300; ++k) {
    co_step(a, ca);
    co_step(b, cb);
    max_dp = std::max({max_dp, std::abs(a.p1() - b.p1()), std::abs(a.p2() - b.p2())});
  }
  std::cout << "[ figures  ] sub-step 100 us vs 1 us over 300 ms of stroke: max pressure difference " << max_dp
            << " Pa, position difference " << std::abs(ca.x - cb.x) * 1e6 << " um\n";
  EXPECT_LT(max_dp, 1e-3 * coarse.supply_pressure);
  EXPECT_LT(std::abs(ca.x - cb.x), 1e-4);
}

// ---------------------------------------------------------------- errors

TEST(Errors, NonFiniteInputThrows) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  PneumaticCylinderParams p;
  PneumaticCylinder cyl(p);
  EXPECT_THROW(cyl.set_command(nan), std::invalid_argument);
  EXPECT_THROW(cyl.set_command(inf), std::invalid_argument);
  EXPECT_THROW(cyl.step(nan, 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(cyl.step(-1e-3, 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(cyl.step(kDt, nan, 0.0), std::invalid_argument);
  EXPECT_THROW(cyl.step(kDt, 0.0, inf), std::invalid_argument);
  EXPECT_THROW(cyl.reset(nan, 3e5, 3e5), std::invalid_argument);
  EXPECT_THROW(cyl.reset(0.0, nan, 3e5), std::invalid_argument);
  EXPECT_THROW(cyl.reset(0.0, 3e5, 9e5), std::invalid_argument);  // above supply
  // State unchanged by the rejected calls.
  EXPECT_EQ(cyl.command(), p.centre_volts);
  EXPECT_EQ(cyl.p1(), mid_pressure(p));
}

TEST(Errors, BadParametersThrowNamingTheField) {
  PneumaticCylinderParams p;
  p.piston_area = -1.0;
  try {
    PneumaticCylinder cyl(p);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("piston_area"), std::string::npos) << e.what();
  }
  PneumaticCylinderParams q;
  q.heat_ratio = 1.3;
  EXPECT_THROW(PneumaticCylinder{q}, std::invalid_argument);
  PneumaticCylinderParams r;
  r.supply_pressure = r.exhaust_pressure;
  EXPECT_THROW(PneumaticCylinder{r}, std::invalid_argument);
  PneumaticCylinderParams s;
  s.spool_time_constant = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(PneumaticCylinder{s}, std::invalid_argument);
}

TEST(Errors, NonFiniteStateThrowsRuntimeError) {
  // Finite but absurd parameters that overflow the flow: the step must refuse, not spread NaN.
  PneumaticCylinderParams p;
  p.max_orifice_area = 1e300;
  PneumaticCylinder cyl(p);
  const double p1 = cyl.p1();
  cyl.set_command(10.0);
  EXPECT_THROW(cyl.step(kDt, 0.0, 0.0), std::runtime_error);
  EXPECT_EQ(cyl.p1(), p1);
}
