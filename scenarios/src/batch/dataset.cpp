#include "twinrig/scenarios/dataset.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "output/footage_labels.hpp"
#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/perception/image_codec.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/perception/opencv_image.hpp"
#include "twinrig/perception/random.hpp"

namespace twinrig::scenarios {
namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace {

constexpr int kMosaicScenes = 16, kMosaicColumns = 4, kTileWidth = 480, kTileHeight = 180;

// Frames a run's camera delivers at most: one at t = 0 and one per period over the duration.
long long frames_of(const Scenario& sc) { return static_cast<long long>(std::floor(sc.duration_s * sc.camera.rate_hz + 1e-9)) + 1; }

// The split of a seed: val for the share `val_fraction` of seeds (by a hash of the seed, so that adding
// seeds never moves a seed from one split to the other).
bool is_val(std::uint64_t seed, double val_fraction) {
  return static_cast<double>(perception::splitmix64(seed ^ 0x6461746173657473ULL) >> 11) * 0x1.0p-53 < val_fraction;
}

// A relative symbolic link `link` -> `target` (replacing one there).
void relative_link(const fs::path& target, const fs::path& link) {
  std::error_code ec;
  fs::remove_all(link, ec);
  fs::create_directories(link.parent_path());
  fs::create_directory_symlink(fs::relative(target, link.parent_path()), link, ec);
  if (ec) throw std::runtime_error(link.string() + ": cannot link to " + target.string() + ": " + ec.message());
}

}  // namespace

Sweep dataset_runs(const Sweep& sweep, long long frames) {
  const std::string f = sweep.file.string();
  if (frames < 1) throw ScenarioError(f + ": --frames must be >= 1, got " + std::to_string(frames));
  Sweep out = sweep;
  out.runs.clear();
  long long total = 0;
  for (const SweepRun& run : sweep.runs) {
    if (total >= frames) break;
    const Scenario sc = load_scenario(run.scenario, run.overrides());
    if (!sc.has_camera)
      throw ScenarioError(f + ": run " + run.id + ": its scenario (" + run.scenario.string() + ") has no camera section: nothing to label");
    total += frames_of(sc);
    out.runs.push_back(run);
  }
  if (total < frames)
    throw ScenarioError(f + ": its " + std::to_string(sweep.runs.size()) + " runs give at most " + std::to_string(total) + " frames, not " +
                        std::to_string(frames) + ": add seeds, draws or duration");
  return out;
}

DatasetTally make_dataset(const Sweep& sweep, const DatasetOptions& options) {
  if (!(options.val_fraction >= 0 && options.val_fraction <= 1))
    throw ScenarioError("--val-fraction must be in [0, 1], got " + std::to_string(options.val_fraction));
  if (options.sweep.out_dir.empty()) throw ScenarioError("a dataset needs --out");
  const Sweep runs = dataset_runs(sweep, options.frames);
  SweepOptions so = options.sweep;
  so.record = true;
  DatasetTally tally;
  tally.runs = runs.runs.size();
  tally.sweep = run_sweep(runs, so);
  const fs::path out = so.out_dir;

  // Every run of every shard must be there before the dataset is assembled.
  std::vector<const SweepRun*> missing;
  for (const SweepRun& r : runs.runs)
    if (!fs::exists(out / "runs" / r.id / "labels.jsonl") || !fs::exists(out / "runs" / r.id / "bop" / "train" / "000000" / "scene_gt.json"))
      missing.push_back(&r);
  if (!missing.empty()) {
    if (so.shard.count > 1) return tally;  // another shard's runs: assemble when all are done
    // Each named run with what its outcome says (the run's status and reason), so that the message alone
    // tells a timeout from a crash or a run that never started.
    std::string names;
    for (std::size_t i = 0; i < missing.size() && i < 3; ++i) {
      const fs::path run_dir = out / "runs" / missing[i]->id;
      std::string what = fs::exists(run_dir / "labels.jsonl") ? "no bop/train/000000/scene_gt.json" : "no labels.jsonl";
      try {
        std::ifstream in(run_dir / "outcome.json");
        const nlohmann::json o = nlohmann::json::parse(in);
        what += ", " + o.value("status", std::string("?")) + ": " + o.value("reason", std::string("?"));
      } catch (const std::exception&) {
        what += ", no readable outcome.json";
      }
      names += (i ? "; " : "") + missing[i]->id + " (" + what + ")";
    }
    throw std::runtime_error(out.string() + ": " + std::to_string(missing.size()) + " of " + std::to_string(runs.runs.size()) +
                             " runs left no labels: " + names + "; see runs/<id>/outcome.json and run.log");
  }

  // BOP: one scene per run (a link to the run's scene), train or val by the run's seed; COCO per split.
  ordered_json manifest_runs = ordered_json::array();
  ordered_json coco[2];
  for (ordered_json& c : coco) c = {{"info", {{"description", "twinrig dataset " + sweep.name}}}, {"images", ordered_json::array()}, {"annotations", ordered_json::array()}};
  ordered_json categories;
  int scene_index[2] = {0, 0};
  std::vector<std::pair<fs::path, fs::path>> previews;  // colour frame and mask of a run's middle frame
  for (const SweepRun& r : runs.runs) {
    const fs::path run = out / "runs" / r.id;
    const bool val = is_val(r.seed, options.val_fraction);
    const std::string split = val ? "val" : "train";
    char scene[16];
    std::snprintf(scene, sizeof scene, "%06d", scene_index[val]++);
    relative_link(run / "bop" / "train" / "000000", out / "bop" / split / scene);
    if (!fs::exists(out / "bop" / "models" / "models_info.json")) {
      fs::create_directories(out / "bop" / "models");
      // The object models (models_info.json last: its presence marks the folder complete).
      for (const fs::directory_entry& f : fs::directory_iterator(run / "bop" / "models"))
        if (f.path().extension() == ".ply")
          fs::copy_file(f.path(), out / "bop" / "models" / f.path().filename(), fs::copy_options::overwrite_existing);
      fs::copy_file(run / "bop" / "models" / "models_info.json", out / "bop" / "models" / "models_info.json", fs::copy_options::overwrite_existing);
      fs::copy_file(run / "bop" / "camera.json", out / "bop" / "camera.json", fs::copy_options::overwrite_existing);
    }
    const ordered_json c = ordered_json::parse(perception::read_file(run / "coco_instances.json"));
    if (categories.is_null()) categories = c["categories"];
    else if (categories != c["categories"])
      throw std::runtime_error(run.string() + ": its instances differ from the first run's (a sweep over models): one dataset needs one model");
    ordered_json& d = coco[val];
    const long long image_base = static_cast<long long>(d["images"].size()), annotation_base = static_cast<long long>(d["annotations"].size());
    for (ordered_json im : c["images"]) {
      im["id"] = im["id"].get<long long>() + image_base;
      im["file_name"] = "runs/" + r.id + "/" + im["file_name"].get<std::string>();
      im["run"] = r.id;
      d["images"].push_back(std::move(im));
    }
    for (ordered_json a : c["annotations"]) {
      a["id"] = a["id"].get<long long>() + annotation_base;
      a["image_id"] = a["image_id"].get<long long>() + image_base;
      d["annotations"].push_back(std::move(a));
    }
    const std::size_t frames = c["images"].size();
    (val ? tally.val_frames : tally.train_frames) += frames;
    ordered_json params = ordered_json::object();
    for (const auto& [k, v] : r.parameters) params[k] = v;
    manifest_runs.push_back({{"id", r.id}, {"seed", r.seed}, {"split", split}, {"bop_scene", "bop/" + split + "/" + scene},
                             {"frames", frames}, {"parameters", params}, {"labels", "runs/" + r.id + "/labels.jsonl"}});
    if (previews.size() < kMosaicScenes && frames > 0) {
      std::istringstream lines(perception::read_file(run / "labels.jsonl"));
      std::string line;
      for (std::size_t i = 0; i <= frames / 2 && std::getline(lines, line); ++i) {
      }
      const ordered_json middle = ordered_json::parse(line);
      previews.emplace_back(run / middle["rgb"].get<std::string>(), run / middle["mask"].get<std::string>());
    }
  }
  tally.frames = tally.train_frames + tally.val_frames;
  for (int s = 0; s < 2; ++s) {
    coco[s]["categories"] = categories;
    perception::atomic_write_file(out / (s ? "coco_val.json" : "coco_train.json"), coco[s].dump() + "\n");
  }
  const ordered_json manifest = {{"sweep", sweep.file.string()},
                                 {"name", sweep.name},
                                 {"frames_asked", options.frames},
                                 {"frames", tally.frames},
                                 {"train_frames", tally.train_frames},
                                 {"val_frames", tally.val_frames},
                                 {"val_fraction", options.val_fraction},
                                 {"runs", manifest_runs}};
  perception::atomic_write_file(out / "manifest.json", manifest.dump(2) + "\n");

  // The preview: the middle frame of up to 16 runs, colour beside its colourised mask.
  if (!previews.empty()) {
    const int cols = std::min<int>(kMosaicColumns, static_cast<int>(previews.size()));
    const int rows = (static_cast<int>(previews.size()) + cols - 1) / cols;
    perception::ColourImage mosaic(cols * kTileWidth, rows * kTileHeight, 3, 0);
    cv::Mat view = perception::mat_view(mosaic);
    for (std::size_t i = 0; i < previews.size(); ++i) {
      const cv::Mat colour = perception::read_mat(previews[i].first, perception::ImreadMode::colour);
      const perception::DecodedImage mask = perception::read_image_file(previews[i].second);
      cv::Mat tile(colour.rows, 2 * colour.cols, CV_8UC3);
      colour.copyTo(tile(cv::Rect(0, 0, colour.cols, colour.rows)));
      for (int v = 0; v < colour.rows && v < mask.height; ++v)
        for (int u = 0; u < colour.cols && u < mask.width; ++u) {
          std::uint8_t rgb[3];
          instance_colour(mask.samples16[static_cast<std::size_t>(v) * mask.width + u], rgb);
          tile.at<cv::Vec3b>(v, colour.cols + u) = cv::Vec3b(rgb[2], rgb[1], rgb[0]);  // BGR, as the colour half
        }
      cv::Mat small;
      cv::resize(tile, small, cv::Size(kTileWidth, kTileHeight), 0, 0, cv::INTER_AREA);
      cv::cvtColor(small, small, cv::COLOR_BGR2RGB);
      small.copyTo(view(cv::Rect(static_cast<int>(i % cols) * kTileWidth, static_cast<int>(i / cols) * kTileHeight, kTileWidth, kTileHeight)));
    }
    perception::write_colour_png(out / "preview.png", mosaic);
  }
  tally.assembled = true;
  return tally;
}

}  // namespace twinrig::scenarios
