#include "twinrig/scenarios/runner.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <iostream>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/task.hpp"
#include "output/footage_labels.hpp"
#include "twinrig/devices/fakenect.hpp"
#include "twinrig/perception/file_writer.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/perception/tum_dataset.hpp"
#include "twinrig/sim/simulated_camera.hpp"

namespace twinrig::scenarios {
namespace fs = std::filesystem;

std::string utc_stamp() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &utc);
  return stamp;
}

fs::path default_run_folder(const Scenario& sc, std::uint64_t seed) {
  return fs::path("renders") / sc.name / (utc_stamp() + "-seed" + std::to_string(seed));
}

namespace {

// Snapshot images of one frame for a quick look: colour, and depth colour-mapped over its range.
void write_snapshot(const perception::RgbdFrame& frame, const fs::path& folder, Report& report) {
  perception::write_colour_png(folder / "snapshot_colour.png", frame.colour);
  const perception::DepthImage depth = perception::metric_depth(frame);
  double lo, hi;
  perception::depth_preview_range(depth, lo, hi);
  perception::write_colour_png(folder / "snapshot_depth.png", perception::depth_preview(depth, lo, hi));
  report.outputs["snapshot_colour"] = "snapshot_colour.png";
  report.outputs["snapshot_depth"] = "snapshot_depth.png";
}

}  // namespace

std::string fakenect_unsupported(const Scenario& sc) {
  if (!sc.has_camera) return "the scenario has no camera";
  if (sc.camera.depth_format != perception::DepthFormat::kRaw11)
    return "camera '" + sc.camera.camera + "' delivers metric depth; the fakenect layout holds a Kinect's raw 11-bit codes (--set camera.depth_format=raw11)";
  if (sc.camera.intrinsics.width != devices::kFakenectWidth || sc.camera.intrinsics.height != devices::kFakenectHeight)
    return "camera '" + sc.camera.camera + "' is " + std::to_string(sc.camera.intrinsics.width) + " x " +
           std::to_string(sc.camera.intrinsics.height) + "; fakenect plays 640 x 480 only";
  return {};
}

Report run_scenario(Scenario sc, const RunOptions& opt) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  if (opt.seed) {
    sc.seed = *opt.seed;
    sc.camera.seed = *opt.seed;
  }
  Report report;
  report.scenario = sc.name;
  report.scenario_file = sc.file.string();
  report.seed = sc.seed;

  // Set-up before anything is written: a model that does not fit the scenario is bad input (a
  // ScenarioError naming the model), not a run; other set-up failures (e.g. no OpenGL) are the run's.
  std::unique_ptr<sim::MujocoWorld> world;
  std::unique_ptr<Task> task;
  std::unique_ptr<sim::SimulatedRgbdCamera> camera;
  std::string setup_error;
  try {
    world = std::make_unique<sim::MujocoWorld>(*sim::cached_model(sc.model), sc.model, sc.timestep_s);
    // The task first: its model edits (e.g. card faces, textures) must be in the model when the camera's
    // renderer uploads it.
    task = make_task(sc, *world);
    if (sc.has_camera) camera = std::make_unique<sim::SimulatedRgbdCamera>(*world, sc.camera);
  } catch (const sim::ModelError& e) {
    throw ScenarioError(sc.file.string() + ": model: " + e.what());
  } catch (const ScenarioError&) {
    throw;
  } catch (const std::exception& e) {
    setup_error = e.what();
  }
  std::error_code ec;
  fs::create_directories(opt.out_dir, ec);
  if (ec) throw std::runtime_error(opt.out_dir.string() + ": cannot create run folder: " + ec.message());

  // The recording's files are encoded and written off this thread, in the order given.
  std::unique_ptr<perception::FileWriter> writer;
  std::unique_ptr<perception::TumRecorder> recorder;
  std::unique_ptr<FootageLabels> labels;
  std::unique_ptr<devices::FakenectRecorder> fakenect;
  // Each recorder closes (what was written stays readable) even when one before it throws; the first
  // error is thrown, and a shared writer's failure only once.
  const auto close_footage = [&](const std::string& error_so_far) {
    std::string first;
    const auto close = [&](auto& footage) {
      if (!footage) return;
      try {
        footage->close();
      } catch (const std::exception& e) {
        if (first.empty() && e.what() != error_so_far) first = e.what();
      }
    };
    close(recorder);
    close(labels);
    close(fakenect);
    if (!first.empty()) throw std::runtime_error(first);
  };
  double render_s = 0, score_s = 0;
  long long steps = 0;
  try {
    if (!setup_error.empty()) throw std::runtime_error(setup_error);
    task->set_output(opt.out_dir, opt.record);
    if (opt.record && camera) writer = std::make_unique<perception::FileWriter>();
    const RecordLabels& sets = opt.labels;
    if (opt.record && camera && opt.footage != FootageFormat::kFakenect) {
      if (sets.tum) {
        recorder = std::make_unique<perception::TumRecorder>(opt.out_dir, sc.camera.intrinsics, sc.camera.depth_format,
                                                             sc.camera.rate_hz, sets.previews, writer.get());
        report.outputs["footage"] = ".";
        if (sets.previews) report.outputs["preview_video"] = "preview.avi";
      }
      if (sets.ground_truth()) {
        labels = std::make_unique<FootageLabels>(opt.out_dir, *world, sc.camera.camera, sc.camera.rate_hz, writer.get(), sets);
        report.outputs["labels"] = "labels.jsonl";
        report.outputs["ground_truth_trajectory"] = "groundtruth.txt";
        if (sets.masks) report.outputs["instance_masks"] = "mask/";
        if (sets.full_masks) report.outputs["full_masks"] = "mask_full/";
        if (sets.previews) report.outputs["mask_preview_video"] = "mask_preview.avi";
        if (sets.coco) report.outputs["coco_instances"] = "coco_instances.json";
        if (sets.bop) report.outputs["bop_dataset"] = "bop/";
      }
    }
    if (opt.record && camera && opt.footage != FootageFormat::kTum) {
      if (const std::string why = fakenect_unsupported(sc); !why.empty()) throw std::runtime_error("--record-format fakenect: " + why);
      fakenect = std::make_unique<devices::FakenectRecorder>(opt.out_dir / "fakenect");
      report.outputs["fakenect_dump"] = "fakenect/";
    }
    bool snapshot = false;
    auto last_progress = clock::now();
    const auto progress = [&](bool final) {
      std::cerr << "\r" << sc.name << ": t = " << world->time() << " / " << sc.duration_s << " s";
      if (camera) std::cerr << ", " << camera->frames_captured() << " frames";
      std::cerr << (final ? "\n" : "") << std::flush;
    };
    const long long total_steps = std::llround(sc.duration_s / sc.timestep_s);
    // The runner's clock: one physics step at a time; the task and the camera at their own rates.
    for (; steps <= total_steps; ++steps) {
      if (steps > 0) world->step();
      if (camera) {
        const auto r0 = clock::now();
        if (camera->capture_if_due(true)) render_s += std::chrono::duration<double>(clock::now() - r0).count();
        while (auto frame = camera->next()) {
          const auto s0 = clock::now();
          task->on_frame(*frame, *camera);
          if (recorder) recorder->write(*frame);
          if (labels) {
            nlohmann::ordered_json task_labels = nlohmann::ordered_json::object();
            task->frame_labels(task_labels);
            labels->write(*frame, *world, *camera, task_labels);
          }
          if (fakenect) fakenect->write(*frame);
          if (!snapshot) write_snapshot(*frame, opt.out_dir, report), snapshot = true;
          score_s += std::chrono::duration<double>(clock::now() - s0).count();
        }
      }
      if (steps < total_steps) task->before_step(steps);
      if (opt.progress && clock::now() - last_progress > std::chrono::milliseconds(500)) {
        last_progress = clock::now();
        progress(false);
      }
    }
    if (opt.progress) progress(true);
    report.sim_time_s = world->time();
    task->finish(report.metrics, opt.out_dir, report.outputs);
    task->annotate(report.labels, report.timing);
    if (camera) {
      report.metrics["frames.captured"] = static_cast<double>(camera->frames_captured());
      report.metrics["frames.dropped"] = static_cast<double>(camera->frames_dropped());
    }
    close_footage("");
  } catch (const std::exception& e) {
    report.error = e.what();
    try {
      close_footage(report.error);
    } catch (const std::exception& e2) {
      report.error += std::string("; also: ") + e2.what();
    }
  }
  report.evaluate(sc);
  const double wall = std::chrono::duration<double>(clock::now() - t0).count();
  report.timing["wall_s"] = wall;
  report.timing["render_s"] = render_s;
  report.timing["score_and_record_s"] = score_s;
  report.timing["physics_steps"] = static_cast<double>(steps);
  report.timing["real_time_factor"] = wall > 0 ? report.sim_time_s / wall : 0.0;
  write_report(report, opt.out_dir);
  return report;
}

}  // namespace twinrig::scenarios
