// The card-recognition task: random card layouts on the manipulator's table seen by the Xtion,
// recognised by perception::recognise_cards and scored against the simulator's true card poses.
#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "core/task.hpp"
#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/perception/card_recognition.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/perception/opencv_image.hpp"
#include "twinrig/sim/card_layout.hpp"
#include "twinrig/sim/simulated_manipulator.hpp"
#include "twinrig/perception/random.hpp"

namespace twinrig::scenarios {
namespace {

// A layout whose card centre is off by more than this (px) gets a failure image too (the shipped
// scenario's criterion on centre_error_px.max).
constexpr double kCentreErrorShownPx = 3.0;
// A detection whose centre lies this close (px) to a card's true centre is on that card (a wrong label).
constexpr double kOnCardPx = 25.0;

class CardRecognition : public Task {
 public:
  CardRecognition(const Scenario& sc, sim::MujocoWorld& world)
      : sc_(sc), task_(sc.card_recognition), world_(world), rng_(sc.seed ^ 0x5EEDCA4DULL), arm_(world) {
    task_.recognition.ransac.seed = sc.seed;  // here, not in the loader: `run --seed` changes sc.seed after it
    if (!task_.printed_faces.empty()) sim::set_card_faces(world, task_.printed_faces);
    db_ = perception::CardDatabase::load_folder(task_.faces, task_.labels, task_.database);
    for (const auto& l : task_.labels) world.id(mjOBJ_BODY, "card_" + l);  // every label must be a card of the model
    period_ = 1.0 / sc.camera.rate_hz;
    sim::place_cards(world_, {});  // the model's own layout is not scored: every card starts parked
  }

  void before_step(long long step) override {
    arm_.before_step();  // the manipulator stays at home, out of the camera's view of the cards
    // Layout n is put down half a frame period before frame n (n = 1 .. layouts) and settles meanwhile.
    const double t = static_cast<double>(step) * world_.timestep();
    if (next_ <= task_.layouts && t + 1e-9 >= (next_ - 0.5) * period_) {
      const int count = task_.cards_min + static_cast<int>(rng_.below(static_cast<std::uint64_t>(task_.cards_max - task_.cards_min + 1)));
      std::vector<std::string> pool = task_.labels, chosen;
      for (int k = 0; k < count; ++k) {
        const std::size_t i = rng_.below(pool.size());
        chosen.push_back(pool[i]);
        pool.erase(pool.begin() + static_cast<std::ptrdiff_t>(i));
      }
      layout_ = sim::random_card_layout(chosen, task_.area, sc_.seed * 100003ULL + static_cast<std::uint64_t>(next_));
      sim::place_cards(world_, layout_);
      layout_index_ = next_++;
    }
  }

  void on_frame(const perception::RgbdFrame& frame, const sim::SimulatedRgbdCamera& camera) override {
    if (layout_index_ <= scored_index_) return;  // frame 0 (no layout yet) or a layout already scored
    scored_index_ = layout_index_;
    ++layouts_scored_;
    // The colour the camera delivers plus sensor noise (the renderer's colour is noise-free).
    perception::ColourImage img = frame.colour;
    if (task_.colour_noise > 0) {
      for (auto& c : img.data) {
        c = static_cast<std::uint8_t>(std::clamp(std::lround(c + rng_.normal(0.0, task_.colour_noise)), 0L, 255L));
      }
    }
    const auto detections = perception::recognise_cards(img, db_, task_.recognition);

    // Truth: the cards' corners and centres projected with the true camera.
    double rc[9], pc[3];
    camera.renderer().camera_pose(rc, pc);
    const Eigen::Matrix3d r_wc = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rc);
    const Eigen::Vector3d p_wc(pc[0], pc[1], pc[2]);
    const auto& k = frame.intrinsics;
    const auto project = [&](const Eigen::Vector3d& x) {
      const Eigen::Vector3d c = r_wc.transpose() * (x - p_wc);
      return Eigen::Vector2d(k.fx * c.x() / c.z() + k.cx, k.fy * c.y() / c.z() + k.cy);
    };
    std::vector<bool> used(detections.size(), false);
    std::vector<bool> found_card(layout_.size(), false);
    bool failure = false;
    for (std::size_t n = 0; n < layout_.size(); ++n) {
      const sim::CardPose& card = layout_[n];
      const sim::CardFaceTruth truth = sim::card_face_truth(world_, card.label);
      std::array<Eigen::Vector2d, 4> q;
      for (std::size_t i = 0; i < 4; ++i) q[i] = project(truth.corners[i]);
      const Eigen::Vector2d centre = project(truth.centre);
      for (std::size_t i = 0; i < 4; ++i) short_side_ = std::min(short_side_, std::min((q[(i + 1) % 4] - q[i]).norm(), 1e9));
      const char rank = card.label[0];
      ++cards_[rank];
      bool found = false;
      for (std::size_t i = 0; i < detections.size(); ++i) {
        if (used[i] || detections[i].label != card.label) continue;
        const double err = (detections[i].centre_px - centre).norm();
        if (err > 10.0) continue;  // the same label elsewhere is a wrong detection
        used[i] = found = true;
        ++recognised_[rank];
        centre_errors_.push_back(err);
        if (err > kCentreErrorShownPx) failure = true;  // shown among the failure images
        // Corner error up to the face's 180-degree symmetry.
        double e0 = 0, e1 = 0;
        for (std::size_t c = 0; c < 4; ++c) {
          e0 = std::max(e0, (detections[i].corners_px[c] - q[c]).norm());
          e1 = std::max(e1, (detections[i].corners_px[c] - q[(c + 2) % 4]).norm());
        }
        corner_error_max_ = std::max(corner_error_max_, std::min(e0, e1));
        break;
      }
      found_card[n] = found;
      if (!found) ++missed_, failure = true;
    }
    // Each card's answer by rank, as `validate` reads a real photo: its own label's rank, else the rank of
    // a wrong label on it, else none.
    std::vector<char> answer(layout_.size(), 0);
    for (std::size_t n = 0; n < layout_.size(); ++n)
      if (found_card[n]) answer[n] = layout_[n].label[0];
    // Detections not matched to a true card: a wrong label on a card, or a detection on no card.
    for (std::size_t i = 0; i < detections.size(); ++i) {
      if (used[i]) continue;
      failure = true;
      bool on_card = false;
      for (std::size_t n = 0; n < layout_.size(); ++n) {
        const sim::CardFaceTruth truth = sim::card_face_truth(world_, layout_[n].label);
        if ((detections[i].centre_px - project(truth.centre)).norm() >= kOnCardPx) continue;
        on_card = true;
        if (!answer[n]) answer[n] = detections[i].label[0];
      }
      ++(on_card ? wrong_labels_ : false_detections_);
    }
    for (std::size_t n = 0; n < layout_.size(); ++n) ++answers_[{layout_[n].label[0], answer[n]}];
    if (layouts_scored_ == 1 || (failure && failure_images_ < 3)) {
      const std::string name = layouts_scored_ == 1 ? "cards_detected.png" : "cards_failure_" + std::to_string(++failure_images_) + ".png";
      write_overlay(img, detections, name);
    }
  }

  void finish(std::map<std::string, double>& metrics, const std::filesystem::path& out_dir,
              std::map<std::string, std::string>& outputs) override {
    int total = 0, ok = 0;
    for (char r : {'K', 'Q', 'J'}) {
      const std::string s(1, r);
      metrics["recognition.cards_" + s] = cards_[r];
      metrics["recognition.rate_" + s] = cards_[r] ? static_cast<double>(recognised_[r]) / cards_[r] : 0.0;
      total += cards_[r];
      ok += recognised_[r];
    }
    for (char r : {'K', 'Q', 'J'})
      for (char a : {'K', 'Q', 'J', '\0'})
        metrics[std::string("recognition.answer.") + r + "_as_" + (a ? std::string(1, a) : std::string("none"))] = answers_[{r, a}];
    metrics["recognition.cards"] = total;
    metrics["recognition.rate"] = total ? static_cast<double>(ok) / total : 0.0;
    metrics["recognition.missed"] = missed_;
    metrics["recognition.wrong_labels"] = wrong_labels_;
    metrics["recognition.false_detections"] = false_detections_;
    double sum = 0, mx = 0;
    for (double e : centre_errors_) sum += e, mx = std::max(mx, e);
    metrics["centre_error_px.mean"] = centre_errors_.empty() ? 0.0 : sum / centre_errors_.size();
    metrics["centre_error_px.max"] = mx;
    metrics["corner_error_px.max"] = corner_error_max_;
    metrics["card_short_side_px.min"] = short_side_ < 1e8 ? short_side_ : 0.0;
    metrics["layouts.scored"] = layouts_scored_;
    for (const auto& [name, image] : overlays_) {
      perception::write_colour_png(out_dir / name, image);
      outputs[name.substr(0, name.size() - 4)] = name;
    }
  }

 private:
  void write_overlay(const perception::ColourImage& img, const std::vector<perception::CardDetection>& dets,
                     const std::string& name) {
    cv::Mat m = perception::mat_view(img).clone();
    for (const auto& d : dets) {
      std::vector<cv::Point> poly;
      for (const auto& c : d.corners_px) poly.emplace_back(static_cast<int>(std::lround(c.x())), static_cast<int>(std::lround(c.y())));
      cv::polylines(m, std::vector<std::vector<cv::Point>>{poly}, true, cv::Scalar(0, 255, 0), 2, cv::LINE_AA);
      const cv::Point c(static_cast<int>(std::lround(d.centre_px.x())), static_cast<int>(std::lround(d.centre_px.y())));
      cv::drawMarker(m, c, cv::Scalar(255, 0, 0), cv::MARKER_CROSS, 12, 2);
      cv::putText(m, d.label + " (" + std::to_string(d.inliers) + ")", c + cv::Point(8, -8), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                  cv::Scalar(255, 255, 0), 2, cv::LINE_AA);
    }
    perception::ColourImage out(img.width, img.height, 3);
    std::copy(m.data, m.data + out.data.size(), out.data.begin());
    overlays_.emplace_back(name, std::move(out));
  }

  const Scenario& sc_;
  CardRecognitionTask task_;  // a copy: the RANSAC seed is set from the run's seed
  sim::MujocoWorld& world_;
  perception::SplitMix64 rng_;
  perception::CardDatabase db_;
  sim::ManipulatorHold arm_;
  double period_ = 0.2;
  int next_ = 1, layout_index_ = 0, scored_index_ = 0, layouts_scored_ = 0, failure_images_ = 0;
  std::vector<sim::CardPose> layout_;
  std::map<char, int> cards_, recognised_;
  std::map<std::pair<char, char>, int> answers_;  // (true rank, answered rank or 0 for none) -> cards
  int missed_ = 0, wrong_labels_ = 0, false_detections_ = 0;
  std::vector<double> centre_errors_;
  double corner_error_max_ = 0.0, short_side_ = 1e9;
  std::vector<std::pair<std::string, perception::ColourImage>> overlays_;
};

}  // namespace

std::unique_ptr<Task> make_card_recognition(const Scenario& sc, sim::MujocoWorld& world) {
  return std::make_unique<CardRecognition>(sc, world);
}

}  // namespace twinrig::scenarios
