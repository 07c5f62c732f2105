// The parallel-manipulator paper's finger counting (sec. 4) as a scenario: the operator's hand shows
// k = 0..5 fingers before a webcam, many times over, each render with its own pose, distance, roll, skin
// tone, backdrop colour and texture, lighting and skin-coloured distractors drawn from the scenario's
// seed. Each render goes through the perception code (count_fingers) and is scored against the true k.
//
// Timing: render i is posed at physics step i * settle_steps and rendered settle_steps steps later, so
// every render also checks that the hand's pose holds while physics runs. The task owns its renderer
// (a colour webcam, not the runner's RGB-D device).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/task.hpp"
#include "output/footage_labels.hpp"
#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/perception/gesture.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/perception/opencv_image.hpp"
#include "twinrig/sim/gesture_booth.hpp"
#include "twinrig/sim/operator_hand.hpp"
#include "twinrig/sim/photometric_camera.hpp"
#include "twinrig/sim/rgbd_renderer.hpp"
#include "twinrig/perception/random.hpp"

namespace twinrig::scenarios {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kDistractorMarginPx = 8.0;   // clearance between a distractor and the hand in the image
constexpr int kTileWidth = 320, kTileHeight = 240;
constexpr std::size_t kNoiseTable = 1 << 16;   // Gaussian samples for the webcam noise

struct Render {
  int truth = 0, counted = 0;
  bool hand_found = false;
  int tone = 0, distractors = 0, rejected = 0;
  double distance_m = 0, roll_deg = 0, palm_radius_px = 0;
  double pose_error_rad = 0;   // hand joints against their commanded angles at the render
  bool back = false;           // the back of the hand faces the webcam
  bool wall = false;           // the backdrop is a painted wall
  double spread = 1.0, thumb_swing_deg = 0.0;
  bool bare_arm = false;       // no sleeve: the forearm's skin to the image border
  bool cut = false;            // placed anywhere in the image, so that a border may cut the hand
  bool thumb_over_fingers = false;
};

sim::RenderSettings render_settings(const Scenario& sc) {
  sim::RenderSettings s;
  s.shadows = sc.gesture_counting.shadows;
  s.backend = sc.renderer;
  return s;
}

constexpr double kLabelPreviewRate = 2.0;      // renders per second in gesture_renders/mask_preview.avi
constexpr int kSettleFrames = 10;             // auto-exposure frames watched per render
constexpr double kCutLow = 0.9;               // a cut hand's palm centre down to this share of the half-image below the centre
constexpr double kFingertipReachM = 0.17;     // palm centre to the middle fingertip (0.127 m), pitched towards the webcam, a margin

class GestureCounting : public Task {
 public:
  GestureCounting(const Scenario& sc, sim::MujocoWorld& world)
      : task_(sc.gesture_counting), world_(world), hand_(world),
        renderer_(world, task_.camera, task_.intrinsics, render_settings(sc)), booth_(world, task_.camera, task_.intrinsics),
        photometric_(task_.photometric, sc.seed), rng_(sc.seed),
        style_rng_(sc.seed ^ 0x7e1d5a3bu),
        sleeve_rng_(sc.seed ^ 0x5133e7e5u),
        variation_rng_(sc.seed ^ 0x2c9277b5u) {
    if (task_.randomise.wall_probability > 0 && !booth_.has_wall_texture())
      throw ScenarioError(sc.file.string() + ": task.randomise.wall_probability: the model has no texture 'gesture_wall'");
    if (booth_.distractors() < task_.randomise.distractors_max)
      throw ScenarioError(sc.file.string() + ": task.randomise.distractors_max: " + std::to_string(task_.randomise.distractors_max) +
                          " distractors asked for but the model has " + std::to_string(booth_.distractors()) +
                          " (geoms gesture_distractor_<i>)");
    // k in shuffled blocks of 0..5 (balanced), skin tones likewise.
    for (int i = 0; i < task_.renders; i += 6) {
      std::array<int, 6> block{0, 1, 2, 3, 4, 5};
      perception::shuffle(block.begin(), block.end(), rng_);
      for (int k : block) truths_.push_back(k);
    }
    truths_.resize(task_.renders);
    const int tones = static_cast<int>(task_.skin_tones.size());
    for (int i = 0; i < task_.renders; i += tones) {
      std::vector<int> block(tones);
      std::iota(block.begin(), block.end(), 0);
      perception::shuffle(block.begin(), block.end(), rng_);
      tones_.insert(tones_.end(), block.begin(), block.end());
    }
    tones_.resize(task_.renders);
    noise_table_.resize(kNoiseTable);
    for (double& v : noise_table_) v = rng_.normal(0.0, task_.colour_noise);
  }

  void set_output(const std::filesystem::path& out_dir, bool record) override {
    out_dir_ = out_dir;
    record_ = record;
    if (record_) {
      std::filesystem::create_directories(out_dir_ / "gesture_renders");
      // Ground truth of every render beside it (docs/footage.md); a render is a scene of its own.
      labels_ = std::make_unique<FootageLabels>(out_dir_ / "gesture_renders", world_, task_.camera, kLabelPreviewRate);
    }
  }

  void before_step(long long step) override {
    if (step % task_.settle_steps != 0) return;
    const long long i = step / task_.settle_steps;
    if (i > 0 && i <= task_.renders) score(static_cast<int>(i - 1));
    if (i < task_.renders) pose(static_cast<int>(i));
  }

  void finish(std::map<std::string, double>& metrics, const std::filesystem::path& out,
              std::map<std::string, std::string>& outputs) override {
    // The last render, when the run ended right after its settle steps.
    if (posed_ >= 0 && static_cast<int>(results_.size()) == posed_) score(posed_);
    if (labels_) {
      labels_->close();
      outputs["gesture_render_labels"] = "gesture_renders/labels.jsonl";
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const int n = static_cast<int>(results_.size());
    int correct = 0, found = 0, shown = 0, rejected = 0;
    double r_min = 1e9, r_max = 0, pose_error = 0;
    std::array<std::array<int, 7>, 6> confusion{};
    std::array<int, 6> per_k{}, per_k_ok{};
    std::vector<int> per_tone(task_.skin_tones.size()), per_tone_ok(task_.skin_tones.size());
    for (const Render& r : results_) {
      const bool ok = r.counted == r.truth;
      correct += ok;
      found += r.hand_found;
      shown += r.distractors;
      rejected += r.rejected;
      pose_error = std::max(pose_error, r.pose_error_rad);
      ++confusion[r.truth][std::min(r.counted, 6)];
      ++per_k[r.truth], per_k_ok[r.truth] += ok;
      ++per_tone[r.tone], per_tone_ok[r.tone] += ok;
      if (r.hand_found) r_min = std::min(r_min, r.palm_radius_px), r_max = std::max(r_max, r.palm_radius_px);
    }
    metrics["gesture.renders"] = n;
    metrics["gesture.correct"] = correct;
    metrics["gesture.accuracy"] = n ? static_cast<double>(correct) / n : nan;
    metrics["gesture.hand_found_fraction"] = n ? static_cast<double>(found) / n : nan;
    metrics["gesture.palm_radius_px.min"] = found ? r_min : nan;
    metrics["gesture.palm_radius_px.max"] = found ? r_max : nan;
    metrics["gesture.distractors_shown"] = shown;
    metrics["gesture.components_rejected"] = rejected;
    metrics["gesture.pose_error_rad.max"] = pose_error;
    std::ostringstream table;
    table << "true\\counted 0 1 2 3 4 5 6+;";
    for (int k = 0; k <= 5; ++k) {
      metrics["gesture.accuracy_k" + std::to_string(k)] = per_k[k] ? static_cast<double>(per_k_ok[k]) / per_k[k] : nan;
      table << " k" << k << ":";
      for (int c = 0; c <= 6; ++c) {
        metrics["gesture.confusion.k" + std::to_string(k) + "_as_" + std::to_string(c)] = confusion[k][c];
        table << " " << confusion[k][c];
      }
      table << ";";
    }
    confusion_text_ = table.str();
    for (std::size_t t = 0; t < per_tone.size(); ++t)
      metrics["gesture.accuracy_tone" + std::to_string(t)] = per_tone[t] ? static_cast<double>(per_tone_ok[t]) / per_tone[t] : nan;

    // Every render as a CSV row, and the mosaic.
    std::ostringstream csv;
    csv << "render,true_k,counted,hand_found,tone,distance_m,roll_deg,palm_radius_px,distractors,rejected_components,back,spread,"
           "thumb_swing_deg,wall,bare_arm,cut,thumb_over_fingers\n";
    for (int i = 0; i < n; ++i) {
      const Render& r = results_[i];
      csv << i << "," << r.truth << "," << r.counted << "," << r.hand_found << "," << r.tone << "," << r.distance_m << ","
          << r.roll_deg << "," << r.palm_radius_px << "," << r.distractors << "," << r.rejected << "," << r.back << "," << r.spread
          << "," << r.thumb_swing_deg << "," << r.wall << "," << r.bare_arm << "," << r.cut << "," << r.thumb_over_fingers << "\n";
    }
    perception::atomic_write_file(out / "gesture_renders.csv", csv.str());
    outputs["gesture_renders"] = "gesture_renders.csv";
    if (!tiles_.empty()) {
      const int cols = std::min<int>(task_.mosaic_columns, static_cast<int>(tiles_.size()));
      const int rows = (static_cast<int>(tiles_.size()) + cols - 1) / cols;
      perception::ColourImage mosaic(cols * kTileWidth, rows * kTileHeight, 3, 255);
      cv::Mat view = perception::mat_view(mosaic);
      for (std::size_t t = 0; t < tiles_.size(); ++t)
        tiles_[t].copyTo(view(cv::Rect(static_cast<int>(t % cols) * kTileWidth, static_cast<int>(t / cols) * kTileHeight,
                                       kTileWidth, kTileHeight)));
      perception::write_colour_png(out / "gesture_mosaic.png", mosaic);
      outputs["gesture_mosaic"] = "gesture_mosaic.png";
    }
    if (record_) outputs["gesture_render_frames"] = "gesture_renders/";
  }

  void annotate(std::map<std::string, std::string>& labels, std::map<std::string, double>& timing) override {
    labels["gesture.confusion"] = confusion_text_;
    timing["gesture.count_ms_mean"] = results_.empty() ? 0.0 : 1e3 * count_s_ / static_cast<double>(results_.size());
    timing["gesture.render_ms_mean"] = results_.empty() ? 0.0 : 1e3 * render_s_ / static_cast<double>(results_.size());
  }

 private:
  double uniform(double lo, double hi) { return rng_.uniform(lo, hi); }

  // Sets up render i: the hand's pose and skin, the backdrop, the lights and the distractors.
  void pose(int i) {
    const GestureRandomisation& g = task_.randomise;
    Render r;
    r.truth = truths_[i];
    r.tone = tones_[i];
    r.distance_m = uniform(g.distance_min_m, g.distance_max_m);
    r.roll_deg = uniform(-g.roll_deg, g.roll_deg);
    // The palm a quarter of the half-image below the centre, so that the fingers stay in the image.
    const double half_height = r.distance_m * 0.5 * task_.intrinsics.height / task_.intrinsics.fy;
    const double right = uniform(-g.offset_m, g.offset_m);
    // Near the webcam the operator keeps the fingertips in view (as in the real photos): the palm no higher
    // than kFingertipReachM (palm centre to fingertips, with a margin) below the image's top edge.
    const double up = std::min(g.palm_height * half_height + uniform(-g.offset_m, g.offset_m),
                               half_height - kFingertipReachM * std::cos(r.roll_deg * kDeg));
    const double pitch = uniform(-g.pitch_deg, g.pitch_deg), yaw = uniform(-g.yaw_deg, g.yaw_deg);
    // Conditions the real sets differ in (a stream of its own, every draw made at every render): a bare
    // forearm, a hand anywhere in the image (a border may cut it), a thumb over the curled fingers.
    r.bare_arm = variation_rng_.uniform(0.0, 1.0) < g.bare_arm_probability;
    r.cut = variation_rng_.uniform(0.0, 1.0) < g.cut_probability;
    r.thumb_over_fingers = variation_rng_.uniform(0.0, 1.0) < g.thumb_over_fingers_probability;
    // A cut hand: low in the image (the wrist and palm into the bottom border), the fingertips still in
    // view as the operator keeps them.
    const double cut_up = variation_rng_.uniform(-kCutLow, 0.0);
    // The hand's own variation (spread, thumb, which side faces the webcam): a stream of its own.
    sim::OperatorHandStyle style;
    style.spread = style_rng_.uniform(g.spread_min, g.spread_max);
    style.thumb_swing_rad = style_rng_.uniform(g.thumb_swing_min_deg, g.thumb_swing_max_deg) * kDeg;
    r.back = style_rng_.uniform(0.0, 1.0) < g.back_probability;
    style.thumb_over_fingers = r.thumb_over_fingers;
    r.spread = style.spread, r.thumb_swing_deg = style.thumb_swing_rad / kDeg;
    // The back of the hand: turned half a turn about the fingers (the last turn of hand_facing_camera).
    const sim::OperatorHandPose hp = sim::hand_facing_camera(world_, task_.camera, r.distance_m, right,
                                                             r.cut ? std::min(cut_up * half_height, up) : up, r.roll_deg * kDeg,
                                                             pitch * kDeg, (yaw + (r.back ? 180.0 : 0.0)) * kDeg);
    hand_.show(r.truth, hp, task_.skin_tones[r.tone], style);
    if (!task_.sleeve_colours.empty()) {
      const auto& sleeve = task_.sleeve_colours[sleeve_rng_.below(task_.sleeve_colours.size())];
      hand_.set_sleeve_colour(r.bare_arm ? task_.skin_tones[r.tone] : sleeve);
    }

    // Backdrop colour and texture; lights.
    const auto& bg = task_.backgrounds[rng_.below(task_.backgrounds.size())];
    std::array<double, 3> backdrop{};
    for (std::size_t c = 0; c < 3; ++c) backdrop[c] = std::clamp(bg[c] + uniform(-g.background_jitter, g.background_jitter), 0.0, 1.0);
    const bool checker = uniform(0, 1) < g.texture_probability;
    booth_.set_backdrop(backdrop, checker ? sim::BackdropTexture::kChecker : sim::BackdropTexture::kPlain);
    // A painted wall (its own stream): one of the wall colours over the wall texture, stretched once across;
    // its jitter is relative (twice background_jitter of each channel), so a dark wall keeps its hue.
    r.wall = style_rng_.uniform(0.0, 1.0) < g.wall_probability && !task_.wall_colours.empty();
    if (r.wall) {
      const auto& wc = task_.wall_colours[style_rng_.below(task_.wall_colours.size())];
      for (std::size_t c = 0; c < 3; ++c)
        backdrop[c] = std::clamp(wc[c] * (1.0 + 2.0 * style_rng_.uniform(-g.background_jitter, g.background_jitter)), 0.0, 1.0);
      booth_.set_backdrop(backdrop, sim::BackdropTexture::kWall);
    }
    booth_.set_light(uniform(1.0 - g.light, 1.0));

    // Distractors: skin-coloured discs on the backdrop, clear of the hand in the image.
    r.distractors = static_cast<int>(rng_.below(static_cast<std::uint64_t>(g.distractors_max) + 1));
    booth_.place_distractors(r.distractors, g.distractor_radius_min_m, g.distractor_radius_max_m, task_.skin_tones,
                             kDistractorMarginPx, rng_);
    results_pending_ = r;
    posed_ = i;
  }

  // Renders the posed scene, applies the webcam model and noise, counts the fingers and records the result.
  void score(int i) {
    using clock = std::chrono::steady_clock;
    Render r = results_pending_;
    r.pose_error_rad = hand_.max_joint_error();
    const auto t0 = clock::now();
    sim::IdealFrame frame;
    renderer_.render(frame, /*with_geom_ids=*/record_);  // the ids only for the labels: the colour is the same
    // Every render is a new scene: the webcam's auto exposure has watched it for a third of a second
    // (10 frames at 30 Hz) before the frame that is counted, as when the operator holds the gesture.
    photometric_.settle_exposure(frame.colour, kSettleFrames);
    photometric_.apply(frame.colour, i, task_.intrinsics.fx);
    if (task_.colour_noise > 0) {
      // Webcam noise: Gaussian samples from a table, picked by a xorshift generator seeded per render.
      std::uint64_t x = rng_.next() | 1u;
      for (auto& c : frame.colour.data) {
        x ^= x << 13, x ^= x >> 7, x ^= x << 17;
        c = static_cast<std::uint8_t>(std::clamp(static_cast<int>(std::lround(c + noise_table_[x & (kNoiseTable - 1)])), 0, 255));
      }
    }
    const auto t1 = clock::now();
    perception::GestureParams p = task_.perception;
    p.keep_debug = static_cast<int>(tiles_.size()) < task_.mosaic_tiles;
    const perception::GestureResult res = perception::count_fingers(frame.colour, p);
    const auto t2 = clock::now();
    render_s_ += std::chrono::duration<double>(t1 - t0).count();
    count_s_ += std::chrono::duration<double>(t2 - t1).count();
    r.counted = res.fingers;
    r.hand_found = res.hand_found;
    r.rejected = res.rejected_components;
    r.palm_radius_px = res.palm_radius_px;
    results_.push_back(r);
    if (p.keep_debug) tiles_.push_back(tile(frame.colour, res, r));
    if (record_) {
      char name[32];
      std::snprintf(name, sizeof name, "render_%04d.png", i);
      perception::write_colour_png(out_dir_ / "gesture_renders" / name, frame.colour);
      nlohmann::ordered_json truth = {{"fingers_shown", r.truth},
                                      {"skin_tone", r.tone},
                                      {"palm_distance_m", r.distance_m},
                                      {"roll_deg", r.roll_deg},
                                      {"back_of_hand", r.back},
                                      {"painted_wall", r.wall},
                                      {"distractors", r.distractors},
                                      {"spread", r.spread},
                                      {"thumb_swing_deg", r.thumb_swing_deg},
                                      {"bare_arm", r.bare_arm},
                                      {"cut_by_border_allowed", r.cut},
                                      {"thumb_over_fingers", r.thumb_over_fingers},
                                      {"pose_error_rad", r.pose_error_rad}};
      const std::string stem = std::string(name).substr(0, std::strlen(name) - 4);
      labels_->write({frame.colour, frame, task_.intrinsics, i, world_.time(), stem, name, ""}, world_, renderer_, truth);
    }
  }

  // One mosaic tile: the render with the hand mask's outline (green), the counted fingers of F_R
  // (magenta), the rest of F_R (grey), the palm circle (yellow) and "true -> counted".
  static cv::Mat tile(const perception::ColourImage& rgb, const perception::GestureResult& res, const Render& r) {
    cv::Mat img = perception::mat_view(rgb).clone();
    if (res.hand_found) {
      const cv::Mat hand = perception::mat_view(res.hand_mask);
      const cv::Mat fingers = perception::mat_view(res.finger_mask);
      cv::Mat labels;
      cv::connectedComponents(fingers, labels, 8, CV_32S);
      for (int v = 0; v < img.rows; ++v)
        for (int u = 0; u < img.cols; ++u) {
          const int l = labels.at<int>(v, u);
          if (l == 0) continue;
          const bool counted = res.candidates[l - 1].counted;
          cv::Vec3b& px = img.at<cv::Vec3b>(v, u);
          const cv::Vec3b tint = counted ? cv::Vec3b(255, 0, 255) : cv::Vec3b(160, 160, 160);
          for (int c = 0; c < 3; ++c) px[c] = static_cast<std::uint8_t>((px[c] + 2 * tint[c]) / 3);
        }
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(hand.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
      cv::drawContours(img, contours, -1, cv::Scalar(0, 255, 0), 2);
      cv::circle(img, cv::Point(static_cast<int>(std::lround(res.palm_centre_px.x())), static_cast<int>(std::lround(res.palm_centre_px.y()))),
                 static_cast<int>(std::lround(res.palm_radius_px)), cv::Scalar(255, 255, 0), 2);
      cv::circle(img, cv::Point(static_cast<int>(std::lround(res.palm_centre_px.x())), static_cast<int>(std::lround(res.palm_centre_px.y()))),
                 4, cv::Scalar(255, 255, 0), cv::FILLED);
    }
    const bool ok = r.counted == r.truth;
    const std::string text = "k=" + std::to_string(r.truth) + " counted " + std::to_string(r.counted);
    cv::putText(img, text, cv::Point(12, 40), cv::FONT_HERSHEY_SIMPLEX, 1.2, cv::Scalar(0, 0, 0), 6);
    cv::putText(img, text, cv::Point(12, 40), cv::FONT_HERSHEY_SIMPLEX, 1.2, ok ? cv::Scalar(255, 255, 255) : cv::Scalar(255, 40, 40), 2);
    cv::Mat small;
    cv::resize(img, small, cv::Size(kTileWidth, kTileHeight), 0, 0, cv::INTER_AREA);
    return small;
  }

  const GestureCountingTask& task_;
  sim::MujocoWorld& world_;
  sim::OperatorHand hand_;
  sim::RgbdRenderer renderer_;
  sim::GestureBooth booth_;             // the backdrop, lights and distractors (model edits)
  sim::PhotometricCamera photometric_;  // the webcam's colour model (off unless task.webcam.photometric)
  perception::SplitMix64 rng_;
  perception::SplitMix64 style_rng_;    // the hand's spread, thumb swing and side: likewise
  perception::SplitMix64 sleeve_rng_;   // the sleeve's colour: a stream of its own, so the other draws stay as they were
  perception::SplitMix64 variation_rng_;  // bare arm, cut hand, thumb over the fingers: likewise
  std::vector<int> truths_, tones_;
  std::vector<double> noise_table_;
  Render results_pending_;
  int posed_ = -1;
  std::vector<Render> results_;
  std::vector<cv::Mat> tiles_;
  std::string confusion_text_;
  std::filesystem::path out_dir_;
  bool record_ = false;
  std::unique_ptr<FootageLabels> labels_;
  double render_s_ = 0, count_s_ = 0;
};

}  // namespace

std::unique_ptr<Task> make_gesture_counting(const Scenario& sc, sim::MujocoWorld& world) {
  return std::make_unique<GestureCounting>(sc, world);
}

}  // namespace twinrig::scenarios
