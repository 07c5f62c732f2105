#include "twinrig/apps/material_characterisation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <atomic>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/perception/file_writer.hpp"
#include "twinrig/perception/mjpeg_avi.hpp"
#include "twinrig/perception/opencv_image.hpp"

namespace twinrig::apps {
namespace fs = std::filesystem;
using perception::Material;

namespace {

const char* const kStageNames[3] = {"initial (bw0)", "most deformed (bw1)", "released (bw2)"};

using perception::to_bgr;

// Contour points in `colour`; points left out of the comparison (occluding edges, blocked rays, jumps) in cyan.
// `dots`: 3 x 3 px dots, which survive the video's JPEG compression; else single pixels.
void draw_contour(cv::Mat& img, const perception::Contour& c, const std::vector<std::uint8_t>& occluded,
                  const cv::Scalar& colour, bool dots = false) {
  for (std::size_t i = 0; i < c.size(); ++i) {
    const cv::Point q(static_cast<int>(std::lround(c[i].x())), static_cast<int>(std::lround(c[i].y())));
    const cv::Scalar& k = i < occluded.size() && occluded[i] ? cv::Scalar(255, 255, 0) : colour;
    if (dots) {
      cv::rectangle(img, q - cv::Point(1, 1), q + cv::Point(1, 1), k, cv::FILLED);
    } else if (q.x >= 0 && q.y >= 0 && q.x < img.cols && q.y < img.rows) {
      img.at<cv::Vec3b>(q) = {static_cast<unsigned char>(k[0]), static_cast<unsigned char>(k[1]), static_cast<unsigned char>(k[2])};
    }
  }
}

// Dark text with a light halo: readable on bright and dark footage alike.
void put_label(cv::Mat& img, const std::string& text, cv::Point at, double scale) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(245, 245, 245), 3, cv::LINE_AA);
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
}

void write_png(const fs::path& path, const cv::Mat& img) {
  perception::atomic_write_file(path, perception::png_of(img));
}

// The DTW matrix of two contours (Hui et al., Fig. 5b): accumulated cost in grey, cells outside the
// band black, the warping path red; rows are the first contour's samples, columns the second's.
cv::Mat dtw_image(const perception::DtwResult& r) {
  const int m = static_cast<int>(r.accumulated.rows()), n = static_cast<int>(r.accumulated.cols());
  double hi = 0;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j)
      if (std::isfinite(r.accumulated(i, j))) hi = std::max(hi, r.accumulated(i, j));
  cv::Mat img(m, n, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j)
      if (std::isfinite(r.accumulated(i, j))) {
        const auto g = static_cast<unsigned char>(std::lround(90 + 165 * (1.0 - std::sqrt(r.accumulated(i, j) / std::max(hi, 1e-9)))));
        img.at<cv::Vec3b>(i, j) = {g, g, g};
      }
  for (const auto& [i, j] : r.path) img.at<cv::Vec3b>(i, j) = {0, 0, 230};
  cv::Mat big;
  const int scale = std::max(1, 600 / std::max(m, n));
  cv::resize(img, big, cv::Size(n * scale, m * scale), 0, 0, cv::INTER_NEAREST);
  return big;
}

}  // namespace

// Footage with the tracked contour drawn over the colour frames (MJPEG; written to a partial file and
// renamed on close, so a killed run leaves no half-written video under the final name).
class ContourVideo {
 public:
  explicit ContourVideo(fs::path path) : path_(std::move(path)) {}
  ~ContourVideo() {
    try {
      close();
    } catch (...) {
    }
  }
  /// Encodes and appends `bgr` (not changed after) off this thread.
  void add(const cv::Mat& bgr, double rate) {
    if (!writer_) {
      partial_ = path_;
      partial_.replace_extension(".partial.avi");
      writer_ = std::make_unique<perception::MjpegAviWriter>(partial_, bgr.cols, bgr.rows, rate);
    }
    encoder_.give(
        [this, bgr] {
          cv::Mat rgb;
          cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
          writer_->add_frame(rgb.data, rgb.step);
        },
        bgr.total() * bgr.elemSize());
  }
  void close() {
    if (!writer_) return;
    encoder_.drain();
    writer_->finish();
    writer_.reset();
    fs::rename(partial_, path_);
  }

 private:
  fs::path path_, partial_;
  std::unique_ptr<perception::MjpegAviWriter> writer_;
  perception::FileWriter encoder_{true, std::size_t(64) << 20};  // last: its jobs go before the writer
};

MaterialTrials::MaterialTrials(const MaterialCharacterisationParams& params, int trials, const fs::path& video, double rate_hz)
    : params_(params), tracker_(params.tracker), trials_(static_cast<std::size_t>(trials)), rate_hz_(rate_hz) {
  if (!video.empty()) video_ = std::make_unique<ContourVideo>(video);
}

MaterialTrials::~MaterialTrials() = default;

void MaterialTrials::on_frame(const perception::RgbdFrame& frame, const Eigen::Vector2d& fixation_px) {
  const auto t0 = std::chrono::steady_clock::now();
  const perception::DepthImage depth = perception::metric_depth(frame);
  latest_t_ = frame.timestamp;
  if (!tracker_.started()) {
    // The user's click on the first frame; a failed selection is retried on the next frame.
    const auto& s = tracker_.start(frame.colour, depth, frame.intrinsics, fixation_px);
    if (!s.selection.ok()) {
      selection_error_ = s.selection.message;
      return;
    }
    selection_error_.clear();
  } else {
    tracker_.track(frame.colour);
  }
  latest_.colour = frame.colour;
  fixation_ = fixation_px;
  // Occluding edges, blocked rays and jumps across a finger are marked: they place the sequence's start
  // and break runs, but stay out of DIST_l (docs/material_rig.md).
  perception::FlaggedContour c = tracker_.outline(depth, params_.outline);
  latest_.contour = std::move(c.points);
  latest_.occluded = std::move(c.left_out);
  have_latest_ = !latest_.contour.empty();
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ++frames_tracked_;
  track_ms_sum_ += ms;
  track_ms_max_ = std::max(track_ms_max_, ms);
  min_points_ = frames_tracked_ == 1 ? latest_.contour.size() : std::min(min_points_, latest_.contour.size());
  if (video_) {
    cv::Mat img = to_bgr(frame.colour);
    const perception::PixelRect& w = tracker_.start_result().window;
    cv::rectangle(img, cv::Rect(w.x, w.y, w.width, w.height), cv::Scalar(255, 160, 0), 1);
    draw_contour(img, latest_.contour, latest_.occluded, cv::Scalar(255, 0, 255), true);
    cv::circle(img, cv::Point(static_cast<int>(std::lround(fixation_px.x())), static_cast<int>(std::lround(fixation_px.y()))),
               2, cv::Scalar(0, 200, 0), cv::FILLED);
    video_->add(img, rate_hz_);
  }
}

void MaterialTrials::capture(int trial, Stage stage) {
  if (trial < 0 || trial >= static_cast<int>(trials_.size())) return;
  Trial& t = trials_[trial];
  if (!have_latest_) {
    if (t.failed.empty()) {
      char at[64];
      std::snprintf(at, sizeof at, " at t = %.3f s", latest_t_);
      t.failed = std::string("no contour for ") + kStageNames[static_cast<int>(stage)] + (frames_tracked_ ? at : "") + ": " +
                 (tracker_.started() ? "the tracker lost the object"
                                     : "no object selected at the click" + (selection_error_.empty() ? std::string() : " (" + selection_error_ + ")"));
    }
    return;
  }
  Snapshot snap = latest_;
  snap.sequence = perception::order_contour(snap.contour, snap.occluded, perception::kOrderedTraversal);
  t.stage[static_cast<int>(stage)] = std::move(snap);
  t.time[static_cast<int>(stage)] = latest_t_;
  if (t.stage[0] && t.stage[1] && t.stage[2] && !t.decision)
    t.decision = perception::classify_material(t.stage[0]->sequence, t.stage[1]->sequence, t.stage[2]->sequence,
                                               params_.classifier);
}

std::optional<Material> MaterialTrials::trial_class(int trial) const {
  if (trial < 0 || trial >= static_cast<int>(trials_.size()) || !trials_[trial].decision) return std::nullopt;
  return trials_[trial].decision->material;
}

std::string MaterialTrials::unclassified_reason(int trial) const {
  if (trial < 0 || trial >= static_cast<int>(trials_.size())) return "no such trial";
  const Trial& t = trials_[trial];
  if (t.decision) return {};
  if (!t.failed.empty()) return t.failed;
  std::string missing;
  for (int s = 0; s < 3; ++s)
    if (!t.stage[s]) missing += (missing.empty() ? "" : ", ") + std::string(kStageNames[s]);
  return missing + " never captured";
}

void MaterialTrials::finish(std::map<std::string, double>& metrics, std::map<std::string, std::string>& labels,
                            std::map<std::string, double>& timing, const fs::path& out, std::map<std::string, std::string>& outputs) {
  if (video_) {
    video_->close();
    outputs["contour_video"] = "contours.avi";
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<Material> votes;
  for (std::size_t i = 0; i < trials_.size(); ++i) {
    const std::string p = "trial_" + std::to_string(i + 1) + ".";
    const Trial& t = trials_[i];
    if (!t.decision) {
      metrics[p + "class"] = nan;
      continue;
    }
    const perception::MaterialDecision& d = *t.decision;
    votes.push_back(d.material);
    metrics[p + "class"] = static_cast<double>(d.material);
    metrics[p + "initial_t"] = t.time[0];
    metrics[p + "deformed_t"] = t.time[1];
    metrics[p + "released_t"] = t.time[2];
    labels[p + "class"] = std::string(perception::to_string(d.material));
    const std::pair<const char*, const perception::ContourComparison*> comparisons[] = {
        {"initial_vs_deformed", &d.initial_vs_deformed},
        {"initial_vs_released", &d.initial_vs_released},
        {"deformed_vs_released", &d.deformed_vs_released}};
    for (const auto& [name, c] : comparisons) {
      metrics[p + name + ".score"] = c->score;
      metrics[p + name + ".longest_run"] = c->longest_run;
    }
    // The three contours over their frames, side by side (window crops), and the DTW matrix of the
    // initial against the most deformed contour.
    const perception::PixelRect& w = tracker_.start_result().window;
    std::vector<cv::Mat> panels;
    for (int s = 0; s < 3; ++s) {
      cv::Mat img = to_bgr(t.stage[s]->colour);
      if (s > 0) draw_contour(img, t.stage[0]->contour, {}, cv::Scalar(0, 255, 255));
      draw_contour(img, t.stage[s]->contour, t.stage[s]->occluded, cv::Scalar(255, 0, 255));
      cv::Mat crop = img(cv::Rect(w.x, w.y, w.width, w.height)).clone();
      cv::resize(crop, crop, cv::Size(), 2.0, 2.0, cv::INTER_NEAREST);
      put_label(crop, kStageNames[s], {6, 18}, 0.5);
      panels.push_back(crop);
    }
    cv::Mat row;
    cv::hconcat(panels, row);
    put_label(row, "trial " + std::to_string(i + 1) + ": " + std::string(perception::to_string(d.material)), {6, row.rows - 26}, 0.55);
    put_label(row, "magenta: contour, cyan: left out (occluding edges, jumps), yellow: bw0", {6, row.rows - 8}, 0.45);
    write_png(out / ("trial_" + std::to_string(i + 1) + "_contours.png"), row);
    outputs[p + "contours"] = "trial_" + std::to_string(i + 1) + "_contours.png";
    const perception::DtwResult r = perception::dtw_contours(t.stage[0]->sequence, t.stage[1]->sequence);
    write_png(out / ("trial_" + std::to_string(i + 1) + "_dtw.png"), dtw_image(r));
    outputs[p + "dtw"] = "trial_" + std::to_string(i + 1) + "_dtw.png";
  }
  metrics["perception.selection_ok"] = tracker_.started() ? 1.0 : 0.0;
  metrics["perception.fixation_u"] = fixation_.x();
  metrics["perception.fixation_v"] = fixation_.y();
  if (!selection_error_.empty()) labels["perception.selection_error"] = selection_error_;
  metrics["perception.frames_tracked"] = frames_tracked_;
  metrics["perception.contour_points.min"] = frames_tracked_ ? static_cast<double>(min_points_) : nan;
  timing["perception_ms.mean"] = frames_tracked_ ? track_ms_sum_ / frames_tracked_ : nan;
  timing["perception_ms.max"] = frames_tracked_ ? track_ms_max_ : nan;
  metrics["material.trials_classified"] = static_cast<double>(votes.size());
  if (votes.empty()) {
    metrics["material.class"] = nan;
    return;
  }
  const Material voted = perception::vote_material(votes);
  metrics["material.class"] = static_cast<double>(voted);
  labels["material.class"] = std::string(perception::to_string(voted));
}

std::optional<Material> MaterialTrials::voted() const {
  std::vector<Material> votes;
  for (const Trial& t : trials_)
    if (t.decision) votes.push_back(t.decision->material);
  if (votes.empty()) return std::nullopt;
  return perception::vote_material(votes);
}

namespace {

nlohmann::ordered_json report_head(const std::string& source, const Eigen::Vector2d& fixation_px, const FootageCharacterisation& r) {
  nlohmann::ordered_json report;
  report["source"] = source;
  report["click_px"] = {fixation_px.x(), fixation_px.y()};
  report["frames"] = r.frames;
  report["footage_s"] = {r.first_t, r.last_t};
  return report;
}

// Per trial: the asked times (footage), the class with its frame times, comparisons and images, or why none.
nlohmann::ordered_json trial_entries(const FootageCharacterisation& r, std::map<std::string, double>& metrics,
                                     std::map<std::string, std::string>& outputs, const std::vector<std::array<double, 3>>* asked) {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (std::size_t t = 0; t < r.trials.size(); ++t) {
    nlohmann::ordered_json one;
    const std::string p = "trial_" + std::to_string(t + 1) + ".";
    if (asked) one["times_s"] = (*asked)[t];
    if (r.trials[t]) {
      one["class"] = std::string(perception::to_string(*r.trials[t]));
      one["frame_times_s"] = {metrics[p + "initial_t"], metrics[p + "deformed_t"], metrics[p + "released_t"]};
      for (const char* c : {"initial_vs_deformed", "initial_vs_released", "deformed_vs_released"})
        one["comparisons"][c] = {{"score", metrics[p + c + ".score"]}, {"longest_run", metrics[p + c + ".longest_run"]}};
      one["images"] = {outputs[p + "contours"], outputs[p + "dtw"]};
    } else {
      one["class"] = nullptr;
      one["reason"] = r.reasons[t];
    }
    list.push_back(one);
  }
  return list;
}

void write_report(const fs::path& out_dir, nlohmann::ordered_json& report, const FootageCharacterisation& r,
                  std::map<std::string, std::string>& outputs) {
  report["voted"] = r.voted ? nlohmann::ordered_json(std::string(perception::to_string(*r.voted))) : nlohmann::ordered_json(nullptr);
  if (outputs.count("contour_video")) report["contour_video"] = outputs["contour_video"];
  perception::atomic_write_file(out_dir / "report.json", report.dump(2) + "\n");
}

}  // namespace

FootageCharacterisation characterise_footage(perception::RgbdSource& source, const MaterialCharacterisationParams& params,
                                             const Eigen::Vector2d& fixation_px,
                                             const std::vector<std::array<double, 3>>& capture_times, const FootageOutput& output) {
  const int trials = static_cast<int>(capture_times.size());
  const bool show = !output.out_dir.empty();
  if (show) fs::create_directories(output.out_dir);
  MaterialTrials perception(params, trials, show ? output.out_dir / "contours.avi" : fs::path(), 30.0);
  constexpr double kSameFrame_s = 5e-6;  // footage timestamps carry 6 decimals
  using Stage = MaterialTrials::Stage;
  std::vector<std::array<bool, 3>> taken(capture_times.size(), {false, false, false}), before(capture_times.size(), {false, false, false});
  FootageCharacterisation out;
  while (auto frame = source.next()) {
    if (out.frames++ == 0) out.first_t = frame->timestamp;
    out.last_t = frame->timestamp;
    perception.on_frame(*frame, fixation_px);
    // Within one frame, as in the live run: the release of a trial before the next one's start.
    for (const Stage stage : {Stage::kReleased, Stage::kInitial, Stage::kDeformed})
      for (int t = 0; t < trials; ++t) {
        const int s = static_cast<int>(stage);
        if (taken[t][s] || capture_times[t][s] > frame->timestamp + kSameFrame_s) continue;
        taken[t][s] = true;
        // A time before the first frame is outside the footage, not the first frame.
        if (out.frames == 1 && capture_times[t][s] < frame->timestamp - kSameFrame_s) before[t][s] = true;
        else perception.capture(t, stage);
      }
  }
  static const char* const kStage[3] = {"bw0", "bw1", "bw2"};
  std::vector<Material> votes;
  for (int t = 0; t < trials; ++t) {
    out.trials.push_back(perception.trial_class(t));
    if (out.trials.back()) votes.push_back(*out.trials.back());
    std::string why = perception.unclassified_reason(t);
    for (int s = 0; s < 3 && !out.trials.back(); ++s)
      if (!taken[t][s] || before[t][s]) {
        char text[200];
        std::snprintf(text, sizeof text, "the %s time %.3f s is outside the footage (its frames span %.3f - %.3f s)", kStage[s],
                      capture_times[t][s], out.first_t, out.last_t);
        why = out.frames ? text : "the footage has no frames";
        break;
      }
    out.reasons.push_back(out.trials.back() ? std::string() : why);
  }
  if (!votes.empty()) out.voted = perception::vote_material(votes);
  if (!show) return out;

  std::map<std::string, double> metrics, timing;
  std::map<std::string, std::string> labels, outputs;
  perception.finish(metrics, labels, timing, output.out_dir, outputs);
  nlohmann::ordered_json report = report_head(output.source_name, fixation_px, out);
  report["trials"] = trial_entries(out, metrics, outputs, &capture_times);
  write_report(output.out_dir, report, out, outputs);
  return out;
}

MaterialCharacterisation::MaterialCharacterisation(const MaterialCharacterisationParams& params, const control::SqueezeParams& squeeze,
                                                   control::HandIO& hand, bool perceive, const fs::path& video, double rate_hz)
    : params_(params), hand_(hand), controller_(squeeze) {
  if (perceive) trials_ = std::make_unique<MaterialTrials>(params, squeeze.cycles, video, rate_hz);
}

void MaterialCharacterisation::log_hand(const fs::path& file) {
  hand_log_ = std::make_unique<control::RigLogWriter>(file, control::hand_log_columns(),
                                                      "twinrig hand log (docs/rig_logs.md): the Barrett hand's reading and the velocity command written");
}

void MaterialCharacterisation::control_step() {
  if (controller_.phase() != last_phase_) {
    if (trials_) capture_at_phase_change();
    last_phase_ = controller_.phase();
  }
  const control::HandReading reading = hand_.read();
  const control::HandCommand command = controller_.step(reading);
  hand_.write(command);
  if (hand_log_) hand_log_->row(control::hand_log_row(reading, command));
}

void MaterialCharacterisation::on_frame(const perception::RgbdFrame& frame, const Eigen::Vector2d& fixation_px) {
  if (trials_) trials_->on_frame(frame, fixation_px);
}

void MaterialCharacterisation::capture_at_phase_change() {
  using control::SqueezePhase;
  using Stage = MaterialTrials::Stage;
  const int cycle = controller_.cycle();
  if (last_phase_ == SqueezePhase::kTouching) {
    if (cycle > 0) {
      trials_->capture(cycle - 1, Stage::kReleased);
      adapt_grasp(cycle - 1);
    }
    if (cycle < trials_->trials()) trials_->capture(cycle, Stage::kInitial);
  }
  if (last_phase_ == SqueezePhase::kHolding) trials_->capture(cycle, Stage::kDeformed);
}

void MaterialCharacterisation::adapt_grasp(int trial) {
  if (adapted_after_ > 0) return;
  const auto cls = trials_->trial_class(trial);
  if (!cls) return;
  const auto it = params_.adapt_torque_nm.find(*cls);
  if (it == params_.adapt_torque_nm.end()) return;
  controller_.set_squeeze_torque(it->second);
  adapted_after_ = trial + 1;
}

void MaterialCharacterisation::finish(std::map<std::string, double>& metrics, std::map<std::string, std::string>& labels,
                                      std::map<std::string, double>& timing, const fs::path& out_dir,
                                      std::map<std::string, std::string>& outputs) {
  if (hand_log_) {
    hand_log_->close();
    outputs["hand_log"] = fs::relative(hand_log_->file(), out_dir).string();
  }
  if (!trials_) return;
  trials_->finish(metrics, labels, timing, out_dir, outputs);
  metrics["grasp.adapted_after_trial"] = adapted_after_;
  metrics["grasp.squeeze_torque_final"] = controller_.squeeze_torque();
}

LiveRunResult run_live(MaterialCharacterisation& program, perception::RgbdSource& camera, const Eigen::Vector2d& fixation_px,
                       const LiveRunParams& params) {
  if (!(params.control_rate_hz > 0) || !(params.max_duration_s > 0))
    throw std::invalid_argument("run_live: control_rate_hz and max_duration_s must be positive");
  using Clock = std::chrono::steady_clock;
  LiveRunResult result;
  std::mutex turn;
  std::atomic<bool> stop{false};
  const auto start = Clock::now();
  std::thread frames([&] {
    try {
      while (!stop) {
        std::optional<perception::RgbdFrame> f = camera.next();
        if (!f) {
          result.camera_error = "the camera delivered no further frame";
          return;
        }
        const std::lock_guard<std::mutex> lock(turn);
        program.on_frame(*f, fixation_px);
        ++result.frames;
      }
    } catch (const std::exception& e) {
      result.camera_error = e.what();
    }
  });
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / params.control_rate_hz));
  const auto deadline = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(params.max_duration_s));
  auto tick = start;
  try {
    while (Clock::now() < deadline) {
      {
        const std::lock_guard<std::mutex> lock(turn);
        if (program.done()) break;
        program.control_step();
      }
      tick += period;
      // Behind by more than ten samples (a stalled machine): the clock restarts from now, no burst.
      if (Clock::now() - tick > 10 * period) tick = Clock::now();
      std::this_thread::sleep_until(tick);
    }
  } catch (...) {
    stop = true;
    frames.join();
    throw;
  }
  stop = true;
  frames.join();
  result.done = program.done();
  result.duration_s = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

FootageCharacterisation characterise_live(MaterialCharacterisation& program, perception::RgbdSource& camera,
                                          const Eigen::Vector2d& fixation_px, const LiveRunParams& params, const FootageOutput& output) {
  if (!program.trials()) throw std::invalid_argument("characterise_live: the program was made without the camera");
  if (!output.out_dir.empty()) fs::create_directories(output.out_dir);
  const LiveRunResult run = run_live(program, camera, fixation_px, params);
  const MaterialTrials& trials = *program.trials();
  FootageCharacterisation out;
  out.frames = run.frames;
  for (int t = 0; t < trials.trials(); ++t) {
    out.trials.push_back(trials.trial_class(t));
    out.reasons.push_back(out.trials.back() ? std::string() : trials.unclassified_reason(t));
  }
  out.voted = trials.voted();
  if (output.out_dir.empty()) return out;
  std::map<std::string, double> metrics, timing;
  std::map<std::string, std::string> labels, outputs;
  program.finish(metrics, labels, timing, output.out_dir, outputs);
  nlohmann::ordered_json report = report_head(output.source_name, fixation_px, out);
  report.erase("footage_s");  // live: the frames' clock is the device's; the run's wall time is below
  report["live"] = {{"done", run.done}, {"duration_s", run.duration_s}, {"camera_error", run.camera_error},
                    {"grasp_adapted_after_trial", program.adapted_after()}, {"squeeze_torque_final_nm", program.controller().squeeze_torque()}};
  report["trials"] = trial_entries(out, metrics, outputs, nullptr);
  write_report(output.out_dir, report, out, outputs);
  if (!run.done)
    throw std::runtime_error("the hand did not finish its squeezes within " + std::to_string(params.max_duration_s) +
                             " s (what was seen is in " + (output.out_dir / "report.json").string() + ")");
  return out;
}

}  // namespace twinrig::apps
