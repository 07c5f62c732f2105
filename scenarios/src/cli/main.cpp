// The twinrig command line. Errors become one clear line on stderr and a non-zero exit status:
// 0 every pass criterion held, 1 a criterion failed or the run failed, 2 bad input or usage.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <unistd.h>

#include "rig_commands.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/perception/tum_dataset.hpp"
#include "twinrig/scenarios/runner.hpp"
#include "twinrig/scenarios/sweep.hpp"
#include "twinrig/version.hpp"
#include "batch/bench_material.hpp"
#include "twinrig/apps/material_characterisation.hpp"
#include "tuning/tune.hpp"

namespace fs = std::filesystem;
using namespace twinrig;

namespace {

int run_command(const fs::path& file, const scenarios::ScenarioOverrides& overrides, std::optional<std::uint64_t> seed,
                fs::path out, bool record, const std::string& record_format) {
  scenarios::Scenario sc = scenarios::load_scenario(file, overrides);
  scenarios::RunOptions opt;
  opt.seed = seed;
  // --record-format implies --record; fakenect needs a Kinect-like camera (checked before the run).
  opt.record = record || !record_format.empty();
  opt.footage = record_format == "fakenect" ? scenarios::FootageFormat::kFakenect
                : record_format == "both"   ? scenarios::FootageFormat::kBoth
                                            : scenarios::FootageFormat::kTum;
  if (opt.footage != scenarios::FootageFormat::kTum)
    if (const std::string why = scenarios::fakenect_unsupported(sc); !why.empty())
      throw std::runtime_error(file.string() + ": --record-format " + record_format + ": " + why);
  opt.progress = ::isatty(STDERR_FILENO);
  opt.out_dir = out.empty() ? scenarios::default_run_folder(sc, seed.value_or(sc.seed)) : out;
  const scenarios::Report r = scenarios::run_scenario(sc, opt);
  for (const auto& c : r.criteria) {
    std::cout << (c.passed ? "  pass  " : "  FAIL  ") << std::left << std::setw(44) << c.criterion.metric
              << std::right << std::setw(12) << std::setprecision(5) << c.value;
    if (c.criterion.min) std::cout << "  >= " << *c.criterion.min;
    if (c.criterion.max) std::cout << "  <= " << *c.criterion.max;
    std::cout << "\n";
  }
  for (const auto& [key, text] : r.labels) std::cout << "  " << std::left << std::setw(50) << key << text << "\n";
  if (!r.error.empty()) std::cerr << "twinrig: run failed: " << r.error << "\n";
  std::cout << sc.name << " (seed " << r.seed << "): " << (r.passed() ? "PASSED" : "FAILED") << " -> "
            << (opt.out_dir / "report.json").string() << "\n";
  return r.passed() ? 0 : 1;
}

// One frame of a scenario's camera at t = 0: colour.png, depth.png (TUM 16-bit) and truth images.
int render_command(const fs::path& file, fs::path out) {
  scenarios::Scenario sc = scenarios::load_scenario(file);
  if (!sc.has_camera) throw std::runtime_error(file.string() + ": the scenario has no camera section to render");
  if (out.empty()) out = fs::path("renders") / sc.name / "render";
  sim::MujocoWorld world(*sim::cached_model(sc.model), sc.model, sc.timestep_s);  // compiled by the load
  sim::SimulatedRgbdCamera camera(world, sc.camera);
  camera.capture(true);
  auto frame = camera.next();
  if (!frame) {
    std::cerr << "twinrig: the frame was dropped (sensor.frame_drop_probability); nothing rendered\n";
    return 1;
  }
  perception::write_colour_png(out / "colour.png", frame->colour);
  perception::write_depth_png(out / "depth.png", perception::metric_depth(*frame));
  perception::write_depth_png(out / "depth_ideal.png", camera.last_truth().depth);
  std::cout << "wrote " << (out / "colour.png").string() << ", depth.png, depth_ideal.png (16-bit, 1 m = "
            << perception::kTumDepthScale << ")\n";
  return 0;
}

// The twin's per-class outcome from a gesture_counting or card_recognition run's metrics: the
// confusion of the finger counts, or per rank the cards recognised (the others as not found).
apps::ClassificationReport twin_report(const scenarios::Report& run, const std::string& task, const fs::path& folder) {
  apps::ClassificationReport r;
  r.task = task;
  r.source = (folder / "report.json").string();
  const auto metric = [&](const std::string& key) {
    const auto it = run.metrics.find(key);
    if (it == run.metrics.end()) throw std::runtime_error(r.source + ": the twin run reported no " + key);
    return it->second;
  };
  if (task == "gestures") {
    for (int k = 0; k <= 5; ++k)
      for (int c = 0; c <= 6; ++c) {
        const int n = static_cast<int>(metric("gesture.confusion.k" + std::to_string(k) + "_as_" + std::to_string(c)));
        for (int i = 0; i < n; ++i) r.cases.push_back({"render", std::to_string(k), c == 6 ? "6+" : std::to_string(c), {}});
      }
    return r;
  }
  for (const char* rank : {"K", "Q", "J"}) {
    const int n = static_cast<int>(std::lround(metric(std::string("recognition.cards_") + rank)));
    const int ok = static_cast<int>(std::lround(metric(std::string("recognition.rate_") + rank) * n));
    for (int i = 0; i < n; ++i) r.cases.push_back({"card", apps::rank_name(rank), i < ok ? apps::rank_name(rank) : apps::kNoAnswer, {}});
  }
  return r;
}

// What the rig subcommands take from twin scenarios in this build.
cli::ScenarioHooks scenario_hooks() {
  const auto load = [](const cli::ScenarioRef& ref) {
    scenarios::ScenarioOverrides o;
    o.overlays = ref.overlays;
    o.settings = ref.settings;
    return scenarios::load_scenario(ref.file, o);
  };
  const auto expect_task = [](const scenarios::Scenario& sc, const std::string& task) {
    const std::string want = task == "gestures" ? "gesture_counting" : "card_recognition";
    if (sc.task_type != want)
      throw std::runtime_error(sc.file.string() + ": task: expected a " + want + " scenario for --task " + task + ", got " + sc.task_type);
  };
  cli::ScenarioHooks h;
  h.characterise_params = [load](const cli::ScenarioRef& ref) -> apps::MaterialCharacterisationParams {
    const scenarios::Scenario sc = load(ref);
    if (sc.task_type != "squeeze" || !sc.squeeze.characterise.enabled)
      throw std::runtime_error(ref.file.string() + ": task: expected a squeeze scenario with a 'characterise' section");
    return sc.squeeze.characterise;
  };
  h.validation_params = [load, expect_task](const cli::ScenarioRef& ref, const std::string& task) {
    const scenarios::Scenario sc = load(ref);
    expect_task(sc, task);
    return cli::ValidationParams{sc.gesture_counting.perception, sc.card_recognition.database, sc.card_recognition.recognition};
  };
  h.twin_run = [load, expect_task](const cli::ScenarioRef& ref, const std::string& task, const fs::path& out) {
    const scenarios::Scenario sc = load(ref);
    expect_task(sc, task);
    scenarios::RunOptions opt;
    opt.out_dir = out;
    opt.progress = ::isatty(STDERR_FILENO);
    const scenarios::Report run = scenarios::run_scenario(sc, opt);
    if (!run.error.empty()) throw std::runtime_error("the twin run failed: " + run.error);
    return twin_report(run, task, out);
  };
  return h;
}

struct SweepCommand {
  fs::path file;
  scenarios::SweepOptions options;
  std::string shard;
  bool list = false;
  bool check = false;
  bool slurm = false;
  scenarios::SlurmOptions slurm_options;
};

// `twinrig sweep`: --list prints the expansion; --slurm submits a job array; else runs locally.
int sweep_command(SweepCommand c) {
  if (!c.shard.empty()) c.options.shard = scenarios::parse_shard(c.shard);
  const scenarios::Sweep sw = scenarios::load_sweep(c.file);
  if (c.list) {
    const auto runs = scenarios::shard_runs(sw, c.options.shard);
    std::size_t points = 0;
    for (const auto& r : sw.runs) points = std::max(points, r.point + 1);
    std::cout << "sweep " << sw.name << ": " << sw.runs.size() << " runs (" << points << (points == 1 ? " point" : " points") << " x "
              << sw.runs.size() / points << (sw.runs.size() / points == 1 ? " seed" : " seeds") << ")";
    if (c.options.shard.count > 1) std::cout << ", shard " << c.options.shard.index << "/" << c.options.shard.count << ": " << runs.size() << " runs";
    std::cout << "\n";
    for (const auto& s : sw.fixed) std::cout << "  set " << s << "\n";
    for (const auto* r : runs) {
      std::cout << "  " << std::setw(5) << r->index << "  " << r->id << "  seed " << std::left << std::setw(6) << r->seed << std::right;
      for (const auto& [k, v] : r->parameters) std::cout << "  " << k << "=" << v;
      std::cout << "\n";
    }
    return 0;
  }
  if (c.slurm) {
    c.slurm_options.jobs_per_task = c.options.jobs > 0 ? c.options.jobs : 1;
    return scenarios::submit_sweep_to_slurm(sw, c.options, c.slurm_options);
  }
  const scenarios::SweepTally t = scenarios::run_sweep(sw, c.options);
  const fs::path out = scenarios::sweep_out_dir(sw, c.options);
  std::cout << "sweep " << sw.name << ": " << t.runs << " runs (" << t.executed << " run now, " << t.resumed << " already done): " << t.passed
            << " passed, " << t.not_passed << " not passed -> "
            << (c.options.shard.count == 1 ? (out / "report.html").string() : out.string() + " (merge with: twinrig merge " + out.string() + ")")
            << "\n";
  return c.check && t.not_passed > 0 ? 1 : 0;
}

int merge_command(const fs::path& dir) {
  const scenarios::MergeTally m = scenarios::merge_sweep(dir);
  std::cout << "merged " << m.runs << " runs: " << m.passed << " passed, " << m.not_passed << " not passed, " << m.missing << " missing -> "
            << (dir / "summary.json").string() << ", junit.xml, report.html\n";
  return m.missing == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"twinrig: a digital twin of two robot rigs with the real perception and control in the loop"};
  app.set_version_flag("--version", std::string(kVersion) + " (" + kGitDescribe + ")");
  app.require_subcommand(1);

  fs::path run_file, run_out;
  std::optional<std::uint64_t> run_seed;
  bool record = false;
  std::string record_format;
  auto* run = app.add_subcommand("run", "Run one scenario headless; writes report.json and junit.xml");
  run->add_option("scenario", run_file, "scenario YAML file")->required();
  run->add_option("--seed", run_seed, "override the scenario's seed");
  run->add_option("--out", run_out, "run folder (default renders/<scenario>/<date-time>-seed<N>)");
  run->add_flag("--record", record, "write footage: TUM RGB-D layout, camera.yaml, preview.avi");
  run->add_option("--record-format", record_format,
                  "footage layout (implies --record): tum (default), fakenect (libfreenect's dump layout in fakenect/, "
                  "a 640 x 480 raw11 camera) or both")
      ->check(CLI::IsMember({"tum", "fakenect", "both"}));
  scenarios::ScenarioOverrides overrides;
  run->add_option("--overlay", overrides.overlays, "YAML file merged over the scenario (repeatable)");
  run->add_option("--set", overrides.settings, "override one key: key.path=value (repeatable), e.g. task.gains.kp=300");

  fs::path render_file, render_out;
  auto* render = app.add_subcommand("render", "Render the scenario's camera once at t = 0 to PNG files");
  render->add_option("scenario", render_file, "scenario YAML file")->required();
  render->add_option("--out", render_out, "output folder (default renders/<scenario>/render)");

  scenarios::TuneOptions tune_opt;
  auto* tune = app.add_subcommand("tune", "Tune numeric scenario keys (e.g. controller gains) with NLopt, one child run per trial");
  tune->add_option("scenario", tune_opt.scenario, "scenario YAML file")->required();
  tune->add_option("--param", tune_opt.params, "key=lo:hi: a numeric key and its interval (repeatable), e.g. task.gains.kp=100:600")
      ->required()
      ->allow_extra_args(false);
  tune->add_option("--budget", tune_opt.budget, "trials in all, the baseline included (default 60)");
  tune->add_option("--jobs", tune_opt.jobs, "trials run at once (default: one per hardware thread)");
  tune->add_option("--objective", tune_opt.objective, "metric to minimise (default: sum over the criteria of value / max)");
  tune->add_option("--out", tune_opt.out_dir, "output folder (default renders/<scenario>/tune-<date-time>)");
  tune->add_option("--seed", tune_opt.seed, "scenario seed of every trial and of the tuner (default: the scenario's)");

  auto* bench = app.add_subcommand("bench", "Experiments over many runs");
  bench->require_subcommand(1);
  scenarios::BenchMaterialOptions bench_opt;
  auto* bench_material = bench->add_subcommand(
      "material", "The material paper's recognition-rate experiment: repetitions x 4 materials x 3 trials, voted");
  bench_material->add_option("--reps", bench_opt.repetitions, "repetitions per material (default 20, as the paper)");
  bench_material->add_option("--jobs", bench_opt.jobs, "runs at once (default: one per hardware thread)");
  bench_material->add_option("--seed", bench_opt.seed, "seed of the first repetition (repetition r uses seed + r; default 1)");
  bench_material->add_option("--scenarios", bench_opt.scenarios_dir, "folder of squeeze_<material>.yaml (default scenarios)");
  bench_material->add_option("--out", bench_opt.out_dir, "output folder (default renders/bench_material/<date-time>)");

  cli::RigCommands rig;
  cli::add_rig_commands(app, rig, true);
  SweepCommand sweep_cmd;
  auto* sweep = app.add_subcommand("sweep", "Run a sweep file (grid, random draws, seeds over one scenario) locally or as a Slurm job array");
  sweep->add_option("sweep", sweep_cmd.file, "sweep YAML file (docs/sweeps.md)")->required();
  sweep->add_option("--jobs", sweep_cmd.options.jobs, "runs at once (default: one per hardware thread; with --slurm: per array task, default 1)");
  sweep->add_option("--shard", sweep_cmd.shard, "i/N: only the runs whose index % N == i (0 <= i < N)");
  sweep->add_option("--out", sweep_cmd.options.out_dir, "output folder (default renders/sweeps/<name>); finished runs there are not redone");
  sweep->add_option("--timeout", sweep_cmd.options.timeout_s, "s per run (default: the file's timeout, else 900)");
  sweep->add_flag("--record", sweep_cmd.options.record, "footage for every run");
  sweep->add_flag("--quiet", sweep_cmd.options.quiet, "no progress lines");
  sweep->add_flag("--list,--dry-run", sweep_cmd.list, "print the expansion (validated) and run nothing");
  sweep->add_flag("--check", sweep_cmd.check, "exit status 1 when a run did not pass");
  auto* slurm_flag = sweep->add_flag("--slurm", sweep_cmd.slurm, "submit a Slurm job array (sbatch) of --array-tasks shards");
  bool no_submit = false;
  for (CLI::Option* o : {
           sweep->add_option("--array-tasks", sweep_cmd.slurm_options.array_tasks, "with --slurm: tasks of the array (default 1)"),
           sweep->add_flag("--wait", sweep_cmd.slurm_options.wait, "with --slurm: wait for the array (squeue polls), then merge"),
           sweep->add_option("--wait-timeout", sweep_cmd.slurm_options.wait_timeout_s, "with --wait: give up waiting after this many s (default 30 days)"),
           sweep->add_option("--partition", sweep_cmd.slurm_options.partition, "with --slurm: sbatch --partition"),
           sweep->add_option("--time-limit", sweep_cmd.slurm_options.time_limit, "with --slurm: sbatch --time per task, e.g. 02:00:00"),
           sweep->add_option("--sbatch-arg", sweep_cmd.slurm_options.sbatch_args, "with --slurm: one more #SBATCH option (repeatable), e.g. --account=x"),
           sweep->add_flag("--no-submit", no_submit, "with --slurm: write the sbatch script and stop")})
    o->needs(slurm_flag);
  slurm_flag->excludes("--shard")->excludes("--list");

  fs::path merge_dir;
  auto* merge = app.add_subcommand("merge", "Merge a sweep's output folder (shards) into summary.json, junit.xml and report.html");
  merge->add_option("folder", merge_dir, "the sweep's --out folder")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (*run) return run_command(run_file, overrides, run_seed, run_out, record, record_format);
    if (*render) return render_command(render_file, render_out);
    if (*tune) return scenarios::tune_command(tune_opt);
    if (*bench_material) return scenarios::bench_material_command(bench_opt);
    if (*sweep) {
      sweep_cmd.slurm_options.submit = !no_submit;
      return sweep_command(sweep_cmd);
    }
    if (*merge) return merge_command(merge_dir);
    if (const auto status = cli::run_rig_command(rig, scenario_hooks())) return *status;
  } catch (const std::exception& e) {
    std::cerr << "twinrig: " << e.what() << "\n";
    return 2;
  }
  return 2;
}
