// Identification checked on the twin: the test move recorded with known, non-default pneumatic
// parameters (5 sets drawn from what a real rig could have), its log identified back starting from the
// scenario's values; the same for the squeezed object's material from the hand's log; and logs the
// model cannot use refused naming the file, line and column.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <atomic>
#include <random>
#include <thread>

#include "identification/identify_manipulator.hpp"
#include "identification/identify_material.hpp"
#include "tasks/squeeze/squeeze_plant.hpp"
#include "twinrig/apps/material_characterisation.hpp"
#include "run_test_support.hpp"
#include "sanitizer_budget.hpp"
#include "twinrig/scenarios/runner.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace identify_test {

using namespace twinrig;
namespace fs = std::filesystem;
using test::kSource;

namespace {

fs::path temp(const std::string& name) { return test::temp("identify", name); }

// A log's lines, to spoil and write back.
std::vector<std::string> read_lines(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}
void write_lines(const fs::path& file, const std::vector<std::string>& lines) {
  std::ofstream out(file);
  for (const auto& l : lines) out << l << "\n";
}

struct Truth {
  double supply, coulomb, stick, spool, dead;
};

// A twin's log of the test move with `t` as its pneumatics.
fs::path twin_log(const Truth& t, const std::string& name) {
  scenarios::ScenarioOverrides o;
  char buf[64];
  const auto set = [&](const char* key, double v) {
    std::snprintf(buf, sizeof buf, "%.9g", v);
    o.settings.push_back(std::string("task.pneumatics.") + key + "=" + buf);
  };
  set("supply_pressure", t.supply), set("coulomb_friction", t.coulomb), set("static_friction", t.stick);
  set("spool_time_constant", t.spool), set("dead_volume", t.dead);
  const fs::path out = temp(name);
  const auto r = scenarios::run_scenario(scenarios::load_scenario(kSource / "scenarios/manipulator_tracking.yaml", o), {out, true});
  EXPECT_TRUE(r.error.empty()) << r.error;
  return out / "manipulator_log.csv";
}

}  // namespace

TEST(IdentifyManipulator, RecoversKnownPneumaticsFromTheTwinsLogs) {
  const auto nominal = scenarios::load_scenario(kSource / "scenarios/manipulator_tracking.yaml");
  std::mt19937 rng(2026);
  const auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  int identified = 0;
  const int sets = test::repetitions(5);
  for (int set = 0; set < sets; ++set) {
    Truth t;
    t.supply = uniform(5.0e5, 8.0e5);      // Pa absolute: a 4-7 bar gauge supply
    t.coulomb = uniform(12.0, 40.0);       // N
    t.stick = t.coulomb * uniform(1.15, 1.6);
    t.spool = uniform(1.0e-3, 4.0e-3);     // s: 40-160 Hz valves
    t.dead = uniform(2.0e-6, 1.2e-5);      // m^3
    SCOPED_TRACE("set " + std::to_string(set));
    const fs::path log = twin_log(t, "set" + std::to_string(set));
    const auto table = control::read_rig_log(log, scenarios::identify_manipulator_columns());
    const scenarios::ManipulatorIdentification id = scenarios::identify_manipulator(nominal, table);
    const double truth[] = {t.supply, t.coulomb, t.stick, t.spool, t.dead};
    ASSERT_EQ(id.parameters.size(), 5u);
    for (std::size_t j = 0; j < 5; ++j) {
      const auto& p = id.parameters[j];
      if (!p.identifiable) {
        std::printf("set %d  %-20s truth %-12.6g kept: %s\n", set, p.key.c_str(), truth[j], p.why.c_str());
        EXPECT_FALSE(p.why.empty());
        EXPECT_DOUBLE_EQ(p.value, j == 2 ? std::max(p.nominal, id.parameters[1].value) : p.nominal) << p.key;
        continue;
      }
      ++identified;
      std::printf("set %d  %-20s truth %-12.6g identified %-12.6g (%+.2f %%) +- %.3g\n", set, p.key.c_str(), truth[j], p.value,
                  100 * (p.value / truth[j] - 1), p.half_width_95);
      EXPECT_NEAR(p.value, truth[j], 0.05 * truth[j]) << p.key << " +- " << p.half_width_95;
      EXPECT_GT(p.half_width_95, 0) << p.key;
    }
    // The fit explains the log to its sensors: pressures to their noise, travel far better than the start.
    std::printf("set %d  residual rms %.3g um, %.4g Pa (from %.3g um, %.4g Pa); %d replays\n", set, 1e6 * id.rms_travel_m, id.rms_pressure_pa,
                1e6 * id.nominal_rms_travel_m, id.nominal_rms_pressure_pa, id.evaluations);
    EXPECT_LT(id.rms_pressure_pa, 1.2 * nominal.manipulator_tracking.rig.pressure_noise_pa);
    EXPECT_LT(id.rms_travel_m, 0.1 * id.nominal_rms_travel_m);
    fs::remove_all(log.parent_path());
  }
  EXPECT_GE(identified, 4 * sets);  // of 5 a set: the supply, the frictions and the dead volume in every set
}

TEST(IdentifyManipulator, LogsTheModelCannotUseAreRefusedNamingFileLineAndColumn) {
  const auto nominal = scenarios::load_scenario(kSource / "scenarios/manipulator_tracking.yaml");
  const fs::path log = twin_log({7.013e5, 25, 35, 1.0 / (2 * M_PI * 100), 5e-6}, "bad");
  const std::vector<std::string> lines = read_lines(log);
  const fs::path bad = log.parent_path() / "bad.csv";
  const auto write = [&](const std::vector<std::string>& ls) { write_lines(bad, ls); };
  const auto error = [&] {
    try {
      const auto table = control::read_rig_log(bad, scenarios::identify_manipulator_columns());
      scenarios::IdentifyManipulatorOptions few;
      few.max_evaluations = 40;
      scenarios::identify_manipulator(nominal, table, few);
    } catch (const control::RigLogError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // A sample missing: a step of two control periods.
  auto gap = lines;
  gap.erase(gap.begin() + 500);
  write(gap);
  EXPECT_EQ(error(), bad.string() + ":501: column 'time_s': a step of 0.002000 s; the rig's control period is 0.001000 s");
  // A column missing (named in other units).
  auto renamed = lines;
  renamed[1].replace(renamed[1].find("p1_a_pa"), 7, "p1_a_kpa");
  write(renamed);
  EXPECT_EQ(error(), bad.string() + ":2: no column 'p1_a_pa' (the header has 19 columns)");
  // Commands the model cannot reproduce: one valve's command swapped to its mirror for the move.
  auto mirrored = lines;
  for (std::size_t i = 1500; i < mirrored.size(); ++i) {
    const auto a = mirrored[i].find(','), b = mirrored[i].find(',', a + 1);
    const double v = std::stod(mirrored[i].substr(a + 1, b - a - 1));
    mirrored[i] = mirrored[i].substr(0, a + 1) + std::to_string(10.0 - v) + mirrored[i].substr(b);
  }
  write(mirrored);
  const std::string why = error();
  EXPECT_NE(why.find("the model cannot reproduce the log"), std::string::npos) << why;
  EXPECT_NE(why.find("column 'encoder_"), std::string::npos) << why;
  fs::remove_all(log.parent_path());
}

namespace {

struct MaterialTruth {
  double stiffness, damping, yield, hardening, recovery;
};

// The squeeze for these tests: the shipped elasto-plastic scenario squeezing twice with shorter holds
// and rests (a shorter log to replay), with `t`'s material when given.
scenarios::Scenario short_squeeze(const MaterialTruth* t) {
  scenarios::ScenarioOverrides o;
  o.settings = {"task.controller.cycles=2", "task.controller.hold=0.3", "task.controller.rest=0.4"};
  if (t) {
    char buf[64];
    const auto set = [&](const char* key, double v) {
      std::snprintf(buf, sizeof buf, "%.9g", v);
      o.settings.push_back(std::string("task.material.") + key + "=" + buf);
    };
    set("stiffness", t->stiffness), set("damping", t->damping), set("yield_force", t->yield);
    set("hardening", t->hardening), set("recovery_time", t->recovery);
  }
  return scenarios::load_scenario(kSource / "scenarios/squeeze_elasto_plastic.yaml", o);
}

// The material program's squeezes on the twin (no camera: the hand log is all this needs), logged.
fs::path twin_hand_log(const scenarios::Scenario& sc, const std::string& name) {
  const fs::path out = temp(name);
  fs::create_directories(out);
  sim::MujocoWorld world(*sim::cached_model(sc.model), sc.model, sc.timestep_s);
  scenarios::SqueezePlant plant(sc.squeeze, sc.seed, world);
  apps::MaterialCharacterisation program(sc.squeeze.characterise, sc.squeeze.controller, plant.hand(), false, {}, 30.0);
  program.log_hand(out / "hand_log.csv");
  for (long long step = 0; !program.done() && step < 60000; ++step) {
    if (step > 0) plant.after_step();
    program.control_step();
    plant.hand().before_step();
    world.step();
  }
  EXPECT_TRUE(program.done()) << "the squeezes did not finish";
  std::map<std::string, double> metrics, timing;
  std::map<std::string, std::string> labels, outputs;
  program.finish(metrics, labels, timing, out, outputs);
  return out / "hand_log.csv";
}

}  // namespace

TEST(IdentifyMaterial, RecoversKnownMaterialsFromTheHandsLogs) {
  const scenarios::Scenario nominal = short_squeeze(nullptr);
  std::mt19937 rng(2027);
  const auto log_uniform = [&](double lo, double hi) { return lo * std::pow(hi / lo, std::uniform_real_distribution<double>(0, 1)(rng)); };
  const int sets = test::repetitions(5);
  // The logs first, then their identifications two at a time (each on its own: the same numbers in any order).
  std::vector<MaterialTruth> truths;
  std::vector<fs::path> logs;
  for (int set = 0; set < sets; ++set) {
    // Foams and sponges the hand can squeeze and that keep part of it: the shipped object's neighbourhood.
    MaterialTruth t;
    t.stiffness = log_uniform(2000, 6000);  // N/m between slices
    t.damping = log_uniform(8, 40);         // N s/m
    t.yield = log_uniform(3, 8);            // N
    t.hardening = log_uniform(1000, 4000);  // N/m
    t.recovery = log_uniform(0.15, 1.5);    // s
    truths.push_back(t);
    logs.push_back(twin_hand_log(short_squeeze(&t), "material" + std::to_string(set)));
  }
  std::vector<scenarios::MaterialIdentification> ids(static_cast<std::size_t>(sets));
  std::vector<std::string> errors(static_cast<std::size_t>(sets));
  {
    std::atomic<int> next{0};
    std::vector<std::thread> pool;
    for (int w = 0; w < 2; ++w)
      pool.emplace_back([&] {
        for (int i; (i = next++) < sets;) {
          try {
            const auto table = control::read_rig_log(logs[static_cast<std::size_t>(i)], scenarios::identify_material_columns());
            ids[static_cast<std::size_t>(i)] = scenarios::identify_material(nominal, table);
          } catch (const std::exception& e) {
            errors[static_cast<std::size_t>(i)] = e.what();
          }
        }
      });
    for (auto& t : pool) t.join();
  }
  for (int set = 0; set < sets; ++set) {
    SCOPED_TRACE("set " + std::to_string(set));
    const auto& t = truths[static_cast<std::size_t>(set)];
    const auto& id = ids[static_cast<std::size_t>(set)];
    ASSERT_EQ(errors[static_cast<std::size_t>(set)], "");
    const double truth[] = {t.stiffness, t.damping, t.yield, t.hardening, t.recovery};
    ASSERT_EQ(id.parameters.size(), 5u);
    for (std::size_t j = 0; j < 5; ++j) {
      const auto& p = id.parameters[j];
      std::printf("set %d  %-14s truth %-10.5g %s %-10.5g (%+.2f %%) +- %.3g\n", set, p.key.c_str(), truth[j],
                  p.identifiable ? "identified" : "kept      ", p.value, 100 * (p.value / truth[j] - 1), p.half_width_95);
      EXPECT_TRUE(p.identifiable) << p.key << ": " << p.why << " (two squeezes past the yield excite every parameter)";
      EXPECT_NEAR(p.value, truth[j], 0.10 * truth[j]) << p.key;
    }
    std::printf("set %d  residual rms %.3g N m (from %.3g N m); %d replays\n", set, id.rms_torque_nm, id.nominal_rms_torque_nm, id.evaluations);
    EXPECT_LT(id.rms_torque_nm, 0.1 * id.nominal_rms_torque_nm);
    fs::remove_all(logs[static_cast<std::size_t>(set)].parent_path());
  }
}

TEST(IdentifyMaterial, AnElasticObjectsYieldIsReportedAsNotIdentifiable) {
  // The shipped elastic sponge never yields: the log cannot tell its yield force, hardening or recovery.
  scenarios::ScenarioOverrides o;
  o.settings = {"task.controller.cycles=2", "task.controller.hold=0.3", "task.controller.rest=0.4", "task.material.stiffness=3000",
                "task.material.damping=12"};
  const auto elastic = scenarios::load_scenario(kSource / "scenarios/squeeze_elastic.yaml", o);
  const fs::path log = twin_hand_log(elastic, "elastic");
  const auto table = control::read_rig_log(log, scenarios::identify_material_columns());
  const scenarios::MaterialIdentification id = scenarios::identify_material(scenarios::load_scenario(kSource / "scenarios/squeeze_elastic.yaml",
                                                                                                      {{}, {"task.controller.cycles=2"}}), table);
  for (const auto& p : id.parameters) std::printf("%-14s %s %.6g %s\n", p.key.c_str(), p.identifiable ? "identified" : "kept", p.value, p.why.c_str());
  EXPECT_TRUE(id.parameters[0].identifiable);
  EXPECT_NEAR(id.parameters[0].value, 3000, 300);
  EXPECT_NEAR(id.parameters[1].value, 12, 1.2);
  for (std::size_t j : {2u, 3u, 4u}) {
    EXPECT_FALSE(id.parameters[j].identifiable) << id.parameters[j].key;
    EXPECT_FALSE(id.parameters[j].why.empty());
    EXPECT_EQ(id.parameters[j].value, id.parameters[j].nominal) << "kept at the scenario's value";
  }
  fs::remove_all(log.parent_path());
}

TEST(IdentifyMaterial, LogsTheModelCannotUseAreRefusedNamingFileLineAndColumn) {
  const scenarios::Scenario nominal = short_squeeze(nullptr);
  const fs::path log = twin_hand_log(nominal, "material_bad");
  const std::vector<std::string> lines = read_lines(log);
  const fs::path bad = log.parent_path() / "bad.csv";
  const auto write = [&](const std::vector<std::string>& ls) { write_lines(bad, ls); };
  const auto error = [&](const scenarios::Scenario& sc) {
    try {
      const auto table = control::read_rig_log(bad, scenarios::identify_material_columns());
      scenarios::IdentifyMaterialOptions few;
      few.max_evaluations = 30;
      scenarios::identify_material(sc, table, few);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  auto gap = lines;
  gap.erase(gap.begin() + 500);
  write(gap);
  EXPECT_EQ(error(nominal), bad.string() + ":501: column 'time_s': a step of 0.002000 s; the hand is logged every physics step of 0.001000 s");
  auto late = lines;
  late.erase(late.begin() + 2, late.begin() + 12);
  write(late);
  EXPECT_EQ(error(nominal), bad.string() + ":3: column 'time_s': the log starts at 0.010000 s; the replay starts the rig at rest at 0 s");
  auto renamed = lines;
  renamed[1].replace(renamed[1].find("strain_f2_nm"), 12, "strain_f2_mnm");
  write(renamed);
  EXPECT_EQ(error(nominal), bad.string() + ":2: no column 'strain_f2_nm' (the header has 18 columns)");
  // Torques the model cannot produce: finger 1's drive torque doubled from the first squeeze on.
  auto doubled = lines;
  for (std::size_t i = 1000; i < doubled.size(); ++i) {
    std::vector<std::string> f;
    std::stringstream ss(doubled[i]);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    f[5] = std::to_string(2 * std::stod(f[5]) + 0.2);
    std::string row;
    for (std::size_t k = 0; k < f.size(); ++k) row += (k ? "," : "") + f[k];
    doubled[i] = row;
  }
  write(doubled);
  const std::string why = error(nominal);
  EXPECT_NE(why.find("the model cannot reproduce the log"), std::string::npos) << why;
  EXPECT_NE(why.find("column 'finger_torque_f"), std::string::npos) << why;
  // A rigid object has nothing to identify.
  write(lines);
  EXPECT_NE(error(scenarios::load_scenario(kSource / "scenarios/squeeze_rigid.yaml")).find("a rigid object has no material parameters"),
            std::string::npos);
  fs::remove_all(log.parent_path());
}

}  // namespace identify_test
