// The parallel-manipulator paper's experiment (sec. 6) as one run: hand-eye calibration with the red
// marker (sec. 5.3), the cards recognised by SURF and RANSAC (sec. 3) and numbered as in its Fig. 18,
// the operator's finger count choosing each card (sec. 4), the card's position from the Xtion's raw
// depth (sec. 5.2) mapped by the calibration, quintic moves (eq. 19) under the pneumatic servo, the
// suction cup, and placement at the targets. Scored from the simulator's ground truth.
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <random>

#include "task.hpp"
#include "twinrig/control/manipulator_controller.hpp"
#include "twinrig/perception/card_recognition.hpp"
#include "twinrig/perception/gesture.hpp"
#include "twinrig/perception/hand_eye.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/sim/card_layout.hpp"
#include "twinrig/sim/operator_hand.hpp"
#include "twinrig/sim/rgbd_renderer.hpp"
#include "twinrig/sim/simulated_manipulator.hpp"
#include "twinrig/sim/simulated_suction_cup.hpp"

namespace twinrig::scenarios {
namespace {

Eigen::Vector3d vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

// Skin tones of the operator, light to dark (linear RGB 0..1), one drawn per gesture.
constexpr std::array<std::array<double, 3>, 5> kSkinTones{{{0.93, 0.76, 0.65}, {0.85, 0.64, 0.50}, {0.72, 0.52, 0.38},
                                                           {0.55, 0.37, 0.25}, {0.36, 0.23, 0.15}}};

cv::Mat to_bgr(const perception::ColourImage& rgb) {
  cv::Mat m(rgb.height, rgb.width, CV_8UC3);
  for (int v = 0; v < rgb.height; ++v)
    for (int u = 0; u < rgb.width; ++u) m.at<cv::Vec3b>(v, u) = {rgb.at(u, v, 2), rgb.at(u, v, 1), rgb.at(u, v, 0)};
  return m;
}

perception::ColourImage from_bgr(const cv::Mat& m) {
  perception::ColourImage out(m.cols, m.rows, 3);
  for (int v = 0; v < m.rows; ++v)
    for (int u = 0; u < m.cols; ++u) {
      const cv::Vec3b p = m.at<cv::Vec3b>(v, u);
      out.at(u, v, 0) = p[2], out.at(u, v, 1) = p[1], out.at(u, v, 2) = p[0];
    }
  return out;
}

cv::Point pixel(const Eigen::Vector2d& p) { return {static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))}; }

// The gesture webcam renders the booth's soft shadows, as gesture_counting does (models/gesture_booth.xml).
sim::RenderSettings webcam_settings() {
  sim::RenderSettings s;
  s.shadows = true;
  return s;
}

class PickAndPlace : public Task {
 public:
  PickAndPlace(const Scenario& sc, sim::MujocoWorld& world)
      : sc_(sc), task_(sc.pick_and_place), world_(world), geometry_(control::load_parallel_manipulator(task_.rig.urdf)),
        device_(world, manipulator_device_config(sc.pick_and_place.rig, sc.seed)), suction_(world, suction_config()),
        controller_(geometry_, task_.rig.gains, task_.rig.cylinder.piston_area, 1.0 / task_.rig.control_rate_hz),
        path_(vec(task_.park), 0.0), hand_(world),
        webcam_(world, task_.webcam, perception::CameraIntrinsics{640, 480, 554.0, 554.0, 319.5, 239.5, 0.0, 0.0}, webcam_settings()),
        database_(perception::CardDatabase::load_folder(task_.card_database)), rng_(sc.seed) {
    auto reachable = [&](const Eigen::Vector3d& p, const std::string& key) {
      if (!control::inverse_kinematics(geometry_, p))
        throw ScenarioError(sc.file.string() + ": task." + key + ": point (" + std::to_string(p.x()) + ", " + std::to_string(p.y()) +
                            ", " + std::to_string(p.z()) + ") m is outside the manipulator's workspace");
    };
    const int table = world_.id(mjOBJ_GEOM, "table_top");
    table_z_ = world_.data()->geom_xpos[3 * table + 2] + world_.model()->geom_size[3 * table + 2];
    reachable(vec(task_.park), "park");
    for (std::size_t i = 0; i < task_.calibration.poses.size(); ++i)
      reachable(vec(task_.calibration.poses[i]), "calibration.poses[" + std::to_string(i) + "]");
    for (std::size_t i = 0; i < task_.picks.size(); ++i) {
      const auto& xy = task_.picks[i].place;
      reachable({xy[0], xy[1], table_z_}, "picks[" + std::to_string(i) + "].place");
      reachable({xy[0], xy[1], table_z_ + task_.approach_height_m}, "picks[" + std::to_string(i) + "].place (approach)");
    }
    control_every_ = std::max(1LL, std::llround(1.0 / (task_.rig.control_rate_hz * world.timestep())));
    // Calibration first, with every card on the shelf (the red marker must be the only red thing in
    // view: hearts and diamonds are red too); the cards are laid out after it.
    layout_cards_ = sim::random_card_layout(task_.cards_on_table, layout_, sc.seed);
    sim::place_cards(world_, {});
    device_.place_at(geometry_, vec(task_.park));
    hand_.hide();
    plan_calibration();
  }

  void set_output(const std::filesystem::path& out_dir, bool) override { out_dir_ = out_dir; }

  void before_step(long long step) override {
    if (step % control_every_ == 0) {
      const control::ManipulatorControlSample c = controller_.update(device_.read(), path_);
      device_.write(c.command);
      if (c.p_measured) measured_ = *c.p_measured;
      now_ = c.time;
      advance();
    }
    device_.before_step();
    suction_.before_step();
  }

  void on_frame(const perception::RgbdFrame& frame, const sim::SimulatedRgbdCamera& camera) override {
    if (!truth_camera_) truth_camera_ = camera_pose(camera.renderer());
    if (phase_ == Phase::kCalibrating) calibration_frame(frame);
    if (phase_ == Phase::kSurvey && frame.timestamp >= survey_after_) survey(frame);
  }

  void finish(std::map<std::string, double>& metrics, const std::filesystem::path&, std::map<std::string, std::string>& outputs) override {
    const double nan = std::nan("");
    metrics["hand_eye.poses_used"] = static_cast<double>(cam_points_.size());
    for (const char* m : {"hand_eye.rms_residual_mm", "hand_eye.max_residual_mm", "hand_eye.rotation_error_deg",
                          "hand_eye.translation_error_mm", "hand_eye.mapping_error_mm.max", "hand_eye.rms_residual_rigid_mm"})
      metrics[m] = nan;
    if (fit_) {
      metrics["hand_eye.rms_residual_mm"] = 1e3 * fit_->rms_residual_m;
      metrics["hand_eye.max_residual_mm"] = 1e3 * fit_->max_residual_m;
      metrics["hand_eye.rms_residual_rigid_mm"] = 1e3 * rigid_fit_->rms_residual_m;
      if (truth_camera_) score_hand_eye(metrics);
    }
    metrics["cards.on_table"] = static_cast<double>(task_.cards_on_table.size());
    metrics["cards.recognised"] = recognised_;
    metrics["cards.wrong_label"] = wrong_label_;
    metrics["cards.missed"] = static_cast<double>(task_.cards_on_table.size()) - recognised_;
    metrics["cards.centre_error_px.max"] = surveyed_ ? worst_centre_px_ : nan;
    metrics["gesture.shown"] = gestures_shown_;
    metrics["gesture.correct"] = gestures_correct_;
    metrics["selection.correct"] = selections_correct_;
    metrics["picks.attempted"] = static_cast<double>(attempts_.size());
    double held = 0, loc_sum = 0, loc_max = 0, place_sum = 0, place_max = 0, placed = 0;
    int located = 0, scored = 0;
    for (std::size_t i = 0; i < task_.picks.size(); ++i) {
      const std::string p = "pick_" + std::to_string(i + 1) + ".";
      metrics[p + "localisation_error_mm"] = metrics[p + "placement_error_mm"] = nan;
      metrics[p + "fingers_counted"] = i < attempts_.size() ? attempts_[i].fingers_counted : nan;
    }
    for (std::size_t i = 0; i < attempts_.size(); ++i) {
      const Attempt& a = attempts_[i];
      const std::string prefix = "pick_" + std::to_string(i + 1) + ".";
      if (a.localisation_error_m) metrics[prefix + "localisation_error_mm"] = 1e3 * *a.localisation_error_m;
      if (a.localisation_error_m) {
        ++located;
        loc_sum += *a.localisation_error_m, loc_max = std::max(loc_max, *a.localisation_error_m);
      }
      if (a.held_part < 0) continue;
      ++held;
      // The card picked, where it lies now, against the pick's target.
      const int body = world_.id(mjOBJ_BODY, suction_.config().parts[a.held_part]);
      const double* x = world_.data()->xpos + 3 * body;
      const double e = std::hypot(x[0] - a.target.x(), x[1] - a.target.y());
      metrics[prefix + "placement_error_mm"] = 1e3 * e;
      ++scored;
      place_sum += e, place_max = std::max(place_max, e);
      placed += e < 0.003 && std::abs(x[2] - table_z_) < 0.005 && a.released;
    }
    metrics["picks.held"] = held;
    metrics["localisation.error_mm.max"] = located ? 1e3 * loc_max : nan;
    metrics["localisation.error_mm.mean"] = located ? 1e3 * loc_sum / located : nan;
    metrics["placement.error_mm.max"] = scored ? 1e3 * place_max : nan;
    metrics["placement.error_mm.mean"] = scored ? 1e3 * place_sum / scored : nan;
    metrics["placement.placed"] = placed;
    for (const auto& [k, v] : images_) outputs[k] = v;
  }

  void annotate(std::map<std::string, std::string>& labels, std::map<std::string, double>&) override {
    std::string seen;
    for (std::size_t i = 0; i < seen_.size(); ++i) seen += (i ? " " : "") + std::to_string(i + 1) + ":" + seen_[i].label;
    labels["cards.labelled"] = seen.empty() ? "none" : seen;
    std::string chosen;
    for (const Attempt& a : attempts_) chosen += (chosen.empty() ? "" : " ") + std::to_string(a.fingers_counted) + "->" + a.card;
    labels["picks.chosen"] = chosen.empty() ? "none" : chosen;
  }

 private:
  enum class Phase { kCalibrating, kSurvey, kGesture, kApproach, kSearch, kPlace, kRelease, kFinished };

  // One pick: what the operator showed, what was counted and chosen, how it went.
  struct Attempt {
    std::string wanted, card;          // requested card; card chosen by the count ("" = none)
    int fingers_shown = 0, fingers_counted = 0;
    Eigen::Vector3d estimate = Eigen::Vector3d::Zero();  // card face centre from depth + hand-eye, m
    std::optional<double> localisation_error_m;
    Eigen::Vector2d target = Eigen::Vector2d::Zero();
    int held_part = -1;                // index into the suction cup's parts, -1 = never held
    double pick_z = 0.0;               // end-effector height when the vacuum switch closed
    bool released = false;
  };

  sim::SuctionCupConfig suction_config() const {
    sim::SuctionCupConfig c;
    for (const auto& label : sim::model_card_labels(world_)) c.parts.push_back("card_" + label);
    return c;
  }

  static Eigen::Matrix4d camera_pose(const sim::RgbdRenderer& renderer) {
    double r[9], p[3];
    renderer.camera_pose(r, p);
    Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) t(i, j) = r[3 * i + j];
      t(i, 3) = p[i];
    }
    return t;  // camera -> world; the world frame is the manipulator frame
  }
  Eigen::Vector2d project_truth(const Eigen::Vector3d& p_world) const {
    const Eigen::Matrix4d w2c = truth_camera_->inverse();
    return sc_.camera.intrinsics.project(w2c.topLeftCorner<3, 3>() * p_world + w2c.topRightCorner<3, 1>());
  }
  // True centre of a card's printed face (m).
  Eigen::Vector3d card_face_centre(const std::string& label) const { return sim::card_face_truth(world_, label).centre; }

  // ---- hand-eye calibration (paper sec. 5.3) -------------------------------------------------------

  // The end effector visits each calibration pose and rests; a frame is taken after the rest.
  void plan_calibration() {
    const HandEyeCalibration& cal = task_.calibration;
    for (const auto& pose : cal.poses) {
      path_.move_to(vec(pose), cal.move_time_s);
      capture_after_.push_back(path_.hold(cal.settle_s));
      path_.hold(0.15);  // the frame arrives within one camera period at >= 10 Hz
    }
  }

  // A frame taken while the end effector rests at a calibration pose: the marker in the colour
  // image, its position from the depth (eq. 14, 15); the pose from forward kinematics of the encoders.
  void calibration_frame(const perception::RgbdFrame& frame) {
    const std::size_t i = next_pose_;
    if (i >= capture_after_.size() || frame.timestamp < capture_after_[i]) return;
    ++next_pose_;
    const HandEyeCalibration& cal = task_.calibration;
    const auto marker = perception::find_red_marker(frame.colour);
    if (marker)
      if (const auto p = perception::marker_position_camera(frame, *marker, {cal.marker_radius_m, 0.3, 0.7})) {
        cam_points_.push_back(*p);
        ee_points_.push_back(measured_ + vec(cal.marker_offset));
      }
    if (next_pose_ < capture_after_.size()) return;
    if (cam_points_.size() >= 4) {
      try {
        fit_ = perception::fit_hand_eye(cam_points_, ee_points_, cal.method);
        rigid_fit_ = perception::fit_hand_eye(cam_points_, ee_points_, perception::HandEyeMethod::kRigid);
      } catch (const std::invalid_argument&) {
        fit_.reset();  // scored as a failed calibration; nothing can be localised
      }
    }
    // The operator lays the cards out while the end effector goes to its park point.
    sim::place_cards(world_, layout_cards_);
    survey_after_ = path_.move_to(vec(task_.park), task_.move_time_s) + 0.3;
    phase_ = fit_ ? Phase::kSurvey : Phase::kFinished;
  }

  // The fit against the simulator's true camera pose: rotation (the fit's nearest rotation), translation,
  // and the mapping error over the table area where the cards lie.
  void score_hand_eye(std::map<std::string, double>& metrics) const {
    const Eigen::Matrix4d& h = fit_->camera_to_manipulator;
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h.topLeftCorner<3, 3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix3d nearest = svd.matrixU() * svd.matrixV().transpose();
    metrics["hand_eye.rotation_error_deg"] = Eigen::AngleAxisd(nearest.transpose() * truth_camera_->topLeftCorner<3, 3>()).angle() * 180.0 / M_PI;
    metrics["hand_eye.translation_error_mm"] = 1e3 * (h.topRightCorner<3, 1>() - truth_camera_->topRightCorner<3, 1>()).norm();
    const Eigen::Matrix4d w2c = truth_camera_->inverse();
    const sim::CardLayoutParams& area = layout_;
    double worst = 0;
    for (int i = 0; i <= 4; ++i)
      for (int j = 0; j <= 4; ++j) {
        const Eigen::Vector3d p(area.x_min + (area.x_max - area.x_min) * i / 4, area.y_min + (area.y_max - area.y_min) * j / 4, table_z_);
        worst = std::max(worst, (perception::camera_to_manipulator(*fit_, w2c.topLeftCorner<3, 3>() * p + w2c.topRightCorner<3, 1>()) - p).norm());
      }
    metrics["hand_eye.mapping_error_mm.max"] = 1e3 * worst;
  }

  // ---- cards (paper sec. 3 and 6) ------------------------------------------------------------------

  // The end effector parked: recognise the cards, number them left to right in the image (Fig. 18),
  // score against the true card centres.
  void survey(const perception::RgbdFrame& frame) {
    survey_frame_ = frame;
    surveyed_ = true;
    seen_ = perception::recognise_cards(frame.colour, database_);
    std::sort(seen_.begin(), seen_.end(), [](const auto& a, const auto& b) { return a.centre_px.x() < b.centre_px.x(); });
    std::vector<bool> matched(task_.cards_on_table.size(), false);
    for (const auto& d : seen_) {
      bool right = false;
      for (std::size_t k = 0; k < task_.cards_on_table.size(); ++k) {
        const double e = (project_truth(card_face_centre(task_.cards_on_table[k])) - d.centre_px).norm();
        if (task_.cards_on_table[k] == d.label && e < 10.0 && !matched[k]) {
          matched[k] = right = true;
          worst_centre_px_ = std::max(worst_centre_px_, e);
        }
      }
      recognised_ += right;
      wrong_label_ += !right;
    }
    cv::Mat img = to_bgr(frame.colour);
    for (std::size_t i = 0; i < seen_.size(); ++i) {
      const auto& d = seen_[i];
      for (int c = 0; c < 4; ++c) cv::line(img, pixel(d.corners_px[c]), pixel(d.corners_px[(c + 1) % 4]), {0, 255, 0}, 2, cv::LINE_AA);
      // The label number and the face, white on a dark outline so they read over any card.
      const std::string text = std::to_string(i + 1) + " " + d.label;
      const cv::Point at = pixel(d.centre_px) + cv::Point(-24, 7);
      cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.7, {0, 0, 0}, 5, cv::LINE_AA);
      cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.7, {255, 255, 255}, 2, cv::LINE_AA);
    }
    save_image("cards_labelled", img);
    next_pick();
  }

  // ---- one pick ------------------------------------------------------------------------------------

  // The operator shows the label number of the wanted card; perception counts the fingers on the
  // webcam and chooses the card; its position comes from the survey frame's raw depth and H.
  void next_pick() {
    if (attempts_.size() == task_.picks.size()) {
      path_.move_to(vec(task_.park), task_.move_time_s);
      phase_ = Phase::kFinished;
      return;
    }
    const PickAndPlaceTask::Pick& pick = task_.picks[attempts_.size()];
    Attempt a;
    a.wanted = pick.card;
    a.target = {pick.place[0], pick.place[1]};
    for (std::size_t i = 0; i < seen_.size(); ++i)
      if (seen_[i].label == pick.card) a.fingers_shown = static_cast<int>(i) + 1;
    if (a.fingers_shown >= 1 && a.fingers_shown <= 5) {
      a.fingers_counted = read_gesture(a.fingers_shown, attempts_.size());
      ++gestures_shown_;
      gestures_correct_ += a.fingers_counted == a.fingers_shown;
    }
    if (a.fingers_counted >= 1 && a.fingers_counted <= static_cast<int>(seen_.size())) {
      const auto& d = seen_[a.fingers_counted - 1];
      a.card = d.label;
      selections_correct_ += a.card == a.wanted;
      if (const auto p_cam = perception::point_from_depth(*survey_frame_, d.centre_px, 4)) {
        a.estimate = perception::camera_to_manipulator(*fit_, *p_cam);
        a.localisation_error_m = (a.estimate - card_face_centre(a.card)).norm();
      }
    }
    attempts_.push_back(a);
    if (!attempts_.back().localisation_error_m) return next_pick();  // nothing to pick: the next one
    // Above the card, then down to just above its face; the guarded descent follows.
    const Eigen::Vector3d up(0, 0, 1);
    path_.move_to(a.estimate + task_.approach_height_m * up, task_.move_time_s);
    path_.move_to(a.estimate + 0.003 * up, task_.descend_time_s);
    search_from_ = path_.hold(task_.settle_s);  // the pneumatic servo settles before the guarded descent
    phase_ = Phase::kApproach;
  }

  // Shows `fingers` to the webcam in a pose and skin tone from the seed, counts them, hides the hand.
  int read_gesture(int fingers, std::size_t index) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const sim::OperatorHandPose pose =
        sim::hand_facing_camera(world_, task_.webcam, 0.55 + 0.05 * u(rng_), 0.04 * u(rng_), -0.04 + 0.02 * u(rng_), 0.3 * u(rng_));
    const auto& skin = kSkinTones[std::uniform_int_distribution<std::size_t>(0, kSkinTones.size() - 1)(rng_)];
    hand_.show(fingers, pose, skin);
    sim::IdealFrame view;
    webcam_.render(view);
    hand_.hide();
    const perception::GestureResult g = perception::count_fingers(view.colour);
    cv::Mat img = to_bgr(view.colour);
    cv::putText(img, "shown " + std::to_string(fingers) + ", counted " + std::to_string(g.fingers), {12, 30}, cv::FONT_HERSHEY_SIMPLEX,
                0.8, {0, 0, 255}, 2, cv::LINE_AA);
    if (g.hand_found) cv::circle(img, pixel(g.palm_centre_px), static_cast<int>(g.palm_radius_px), {0, 255, 0}, 2, cv::LINE_AA);
    save_image("gesture_" + std::to_string(index + 1), img);
    return g.fingers;
  }

  // The pick's state machine, at the control rate.
  void advance() {
    if (attempts_.empty()) return;
    Attempt& a = attempts_.back();
    const Eigen::Vector3d up(0, 0, 1);
    switch (phase_) {
      case Phase::kApproach:
        if (now_ < search_from_) return;
        // Vacuum on and down slowly until the vacuum switch closes (a sealed cup) or the search depth.
        suction_.write(true);
        search_until_ = path_.move_to(a.estimate - task_.search_depth_m * up, (0.003 + task_.search_depth_m) / task_.search_speed_m_s) +
                        task_.vacuum_wait_s;
        phase_ = Phase::kSearch;
        return;
      case Phase::kSearch:
        if (suction_.read().part_held) {
          path_.stop_at(now_);
          a.held_part = suction_.held_part();
          a.pick_z = measured_.z();
          // Lift, carry, lower onto the table at the target (the face where it was picked).
          const Eigen::Vector3d lift = path_.end_point() + task_.approach_height_m * up;
          path_.move_to(lift, task_.descend_time_s);
          const Eigen::Vector3d over(a.target.x(), a.target.y(), lift.z());
          path_.move_to(over, task_.move_time_s);
          path_.move_to(over - (task_.approach_height_m - 0.001) * up, task_.descend_time_s);
          place_at_ = path_.hold(task_.settle_s);  // settled over the target before the release
          phase_ = Phase::kPlace;
        } else if (now_ >= search_until_) {
          suction_.write(false);  // no seal: give up this card
          path_.move_to(a.estimate + task_.approach_height_m * up, task_.descend_time_s);
          next_pick();
        }
        return;
      case Phase::kPlace:
        if (now_ < place_at_) return;
        suction_.write(false);
        release_until_ = now_ + task_.release_wait_s;
        phase_ = Phase::kRelease;
        return;
      case Phase::kRelease:
        if (suction_.held_part() >= 0 || now_ < release_until_) return;
        a.released = true;
        path_.move_to(path_.end_point() + task_.approach_height_m * up, task_.descend_time_s);
        next_pick();
        return;
      default:
        return;
    }
  }

  void save_image(const std::string& name, const cv::Mat& bgr) {
    if (out_dir_.empty()) return;
    perception::write_colour_png(out_dir_ / (name + ".png"), from_bgr(bgr));
    images_[name] = name + ".png";
  }

  const Scenario& sc_;
  const PickAndPlaceTask& task_;
  sim::MujocoWorld& world_;
  sim::CardLayoutParams layout_;  // the rig's card area
  std::vector<sim::CardPose> layout_cards_;
  control::ParallelManipulatorGeometry geometry_;
  sim::SimulatedManipulator device_;
  sim::SimulatedSuctionCup suction_;
  control::ManipulatorController controller_;
  control::CartesianPath path_;
  sim::OperatorHand hand_;
  sim::RgbdRenderer webcam_;
  perception::CardDatabase database_;
  std::mt19937_64 rng_;
  std::filesystem::path out_dir_;
  std::map<std::string, std::string> images_;
  long long control_every_ = 1;
  double now_ = 0.0, table_z_ = 0.0;
  Eigen::Vector3d measured_ = Eigen::Vector3d::Zero();
  Phase phase_ = Phase::kCalibrating;
  std::optional<Eigen::Matrix4d> truth_camera_;

  std::vector<double> capture_after_;
  std::size_t next_pose_ = 0;
  std::vector<Eigen::Vector3d> cam_points_, ee_points_;
  std::optional<perception::HandEyeFit> fit_, rigid_fit_;

  double survey_after_ = 0.0;
  bool surveyed_ = false;
  std::optional<perception::RgbdFrame> survey_frame_;
  std::vector<perception::CardDetection> seen_;
  double recognised_ = 0, wrong_label_ = 0, worst_centre_px_ = 0;

  std::vector<Attempt> attempts_;
  double gestures_shown_ = 0, gestures_correct_ = 0, selections_correct_ = 0;
  double search_from_ = 0, search_until_ = 0, place_at_ = 0, release_until_ = 0;
};

}  // namespace

std::unique_ptr<Task> make_pick_and_place(const Scenario& sc, sim::MujocoWorld& world) {
  return std::make_unique<PickAndPlace>(sc, world);
}

}  // namespace twinrig::scenarios
