#include "twinrig/apps/card_pick_and_place.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "twinrig/perception/image_io.hpp"
#include "twinrig/perception/opencv_image.hpp"

namespace twinrig::apps {
namespace {

using perception::from_bgr;
using perception::to_bgr;

Eigen::Vector3d vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

cv::Point pixel(const Eigen::Vector2d& p) { return {static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))}; }

void require_reachable(const control::ParallelManipulatorGeometry& g, const Eigen::Vector3d& p, const std::string& key) {
  if (!control::inverse_kinematics(g, p))
    throw std::invalid_argument(key + ": point (" + std::to_string(p.x()) + ", " + std::to_string(p.y()) + ", " + std::to_string(p.z()) +
                                ") m is outside the manipulator's workspace");
}

// The manipulator of `params`, every point of `params` checked against its workspace.
control::ParallelManipulatorGeometry checked_geometry(const CardPickAndPlaceParams& params) {
  control::ParallelManipulatorGeometry g = control::load_parallel_manipulator(params.urdf);
  require_reachable(g, vec(params.park), "park");
  for (std::size_t i = 0; i < params.calibration.poses.size(); ++i)
    require_reachable(g, vec(params.calibration.poses[i]), "calibration.poses[" + std::to_string(i) + "]");
  for (std::size_t i = 0; i < params.places.size(); ++i) {
    const auto& xy = params.places[i];
    require_reachable(g, {xy[0], xy[1], params.table_z_m}, "picks[" + std::to_string(i) + "].place");
    require_reachable(g, {xy[0], xy[1], params.table_z_m + params.approach_height_m}, "picks[" + std::to_string(i) + "].place (approach)");
  }
  return g;
}

}  // namespace

// ---- hand-eye calibration (paper sec. 5.3) ---------------------------------------------------------

HandEyeCalibrationRun::HandEyeCalibrationRun(const HandEyeCalibrationParams& params, control::CartesianPath& path) : params_(params) {
  if (params.poses.size() < 4) throw std::invalid_argument("calibration.poses: the hand-eye fit needs at least 4 poses");
  for (const auto& pose : params.poses) {
    path.move_to(vec(pose), params.move_time_s);
    capture_after_.push_back(path.hold(params.settle_s));
    path.hold(0.15);  // the frame arrives within one camera period at >= 10 Hz
  }
}

bool HandEyeCalibrationRun::on_frame(const perception::RgbdFrame& frame, const Eigen::Vector3d& end_effector_m) {
  if (done()) return true;
  if (frame.timestamp < capture_after_[next_pose_]) return false;
  ++next_pose_;
  // The marker in the colour image, its position from the depth (eq. 14, 15); the end effector's from
  // forward kinematics of the encoders.
  if (const auto marker = perception::find_red_marker(frame.colour))
    if (const auto p = perception::marker_position_camera(frame, *marker, {params_.marker_radius_m, 0.3, 0.7})) {
      cam_points_.push_back(*p);
      ee_points_.push_back(end_effector_m + vec(params_.marker_offset));
    }
  if (!done()) return false;
  if (cam_points_.size() >= 4) {
    try {
      fit_ = perception::fit_hand_eye(cam_points_, ee_points_, params_.method);
      rigid_fit_ = perception::fit_hand_eye(cam_points_, ee_points_, perception::HandEyeMethod::kRigid);
    } catch (const std::invalid_argument&) {
      fit_.reset(), rigid_fit_.reset();  // a failed calibration: nothing can be localised
    }
  }
  return true;
}

// ---- the cards (paper sec. 3 and 6) ----------------------------------------------------------------

std::vector<perception::CardDetection> number_cards(std::vector<perception::CardDetection> cards) {
  std::sort(cards.begin(), cards.end(), [](const auto& a, const auto& b) { return a.centre_px.x() < b.centre_px.x(); });
  return cards;
}

perception::ColourImage draw_card_labels(const perception::ColourImage& colour, const std::vector<perception::CardDetection>& numbered) {
  cv::Mat img = to_bgr(colour);
  for (std::size_t i = 0; i < numbered.size(); ++i) {
    const auto& d = numbered[i];
    for (int c = 0; c < 4; ++c) cv::line(img, pixel(d.corners_px[c]), pixel(d.corners_px[(c + 1) % 4]), {0, 255, 0}, 2, cv::LINE_AA);
    // The label number and the face, white on a dark outline so they read over any card.
    const std::string text = std::to_string(i + 1) + " " + d.label;
    const cv::Point at = pixel(d.centre_px) + cv::Point(-24, 7);
    cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.7, {0, 0, 0}, 5, cv::LINE_AA);
    cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.7, {255, 255, 255}, 2, cv::LINE_AA);
  }
  return from_bgr(img);
}

// ---- the program -----------------------------------------------------------------------------------

CardPickAndPlace::CardPickAndPlace(const CardPickAndPlaceParams& params, control::ManipulatorIO& manipulator, control::SuctionIO& suction,
                                   perception::ColourCamera& webcam, control::CardOperatorIO& person)
    : params_(params), manipulator_(manipulator), suction_(suction), webcam_(webcam), person_(person),
      geometry_(checked_geometry(params)),
      controller_(geometry_, params.gains, params.piston_area_m2, 1.0 / params.control_rate_hz), path_(vec(params.park), 0.0),
      calibration_(params.calibration, path_),
      database_(perception::CardDatabase::load_folder(params.card_database, {}, params.database_params)) {}

CardPickAndPlace::~CardPickAndPlace() = default;

void CardPickAndPlace::set_output(const std::filesystem::path& out_dir) { out_dir_ = out_dir; }

void CardPickAndPlace::log_manipulator(const std::filesystem::path& file) {
  log_ = std::make_unique<control::RigLogWriter>(file, control::manipulator_log_columns(),
                                                 "twinrig manipulator log (docs/rig_logs.md): the DAQ sample the controller used, the valve "
                                                 "command it wrote, its set-points");
}

void CardPickAndPlace::control_step() {
  const control::ManipulatorReading reading = manipulator_.read();
  const control::ManipulatorControlSample c = controller_.update(reading, path_);
  manipulator_.write(c.command);
  if (log_) log_->row(control::manipulator_log_row(reading, c.command, {c.q_desired[0], c.q_desired[1], c.q_desired[2]},
                                                   {c.p_desired[0], c.p_desired[1], c.p_desired[2]}));
  if (c.p_measured) measured_ = *c.p_measured;
  now_ = c.time;
  advance();
}

void CardPickAndPlace::on_frame(const perception::RgbdFrame& frame) {
  if (phase_ == Phase::kCalibrating) calibration_frame(frame);
  if (phase_ == Phase::kSurvey && frame.timestamp >= survey_after_) survey(frame);
}

void CardPickAndPlace::calibration_frame(const perception::RgbdFrame& frame) {
  if (!calibration_.on_frame(frame, measured_)) return;
  // The operator lays the cards out while the end effector goes to its park point: before, the red
  // marker had to be the only red thing in view (hearts and diamonds are red too).
  person_.lay_out_cards();
  survey_after_ = path_.move_to(vec(params_.park), params_.move_time_s) + 0.3;
  phase_ = calibration_.fit() ? Phase::kSurvey : Phase::kFinished;
}

// The end effector parked: recognise the cards and number them left to right in the image (Fig. 18).
void CardPickAndPlace::survey(const perception::RgbdFrame& frame) {
  survey_frame_ = frame;
  surveyed_ = true;
  cards_ = number_cards(perception::recognise_cards(frame.colour, database_, params_.recognition));
  save_image("cards_labelled", draw_card_labels(frame.colour, cards_));
  next_pick();
}

// The operator shows the label number of the wanted card; the webcam's finger count chooses the card;
// its position comes from the survey frame's raw depth and H. Then above the card, down to just above
// its face, and the guarded descent follows (advance()).
void CardPickAndPlace::next_pick() {
  if (picks_.size() == params_.places.size()) {
    path_.move_to(vec(params_.park), params_.move_time_s);
    phase_ = Phase::kFinished;
    return;
  }
  PickRecord a;
  const auto& place = params_.places[picks_.size()];
  a.target = {place[0], place[1]};
  a.fingers_counted = read_gesture(picks_.size());
  if (pickable(a.fingers_counted)) {
    const auto& d = cards_[a.fingers_counted - 1];
    a.card = d.label;
    if (const auto p_cam = perception::point_from_depth(*survey_frame_, d.centre_px, 4))
      a.estimate = perception::camera_to_manipulator(*calibration_.fit(), *p_cam);
  }
  picks_.push_back(a);
  if (!a.estimate) return next_pick();  // nothing to pick: the next one
  const Eigen::Vector3d up(0, 0, 1);
  path_.move_to(*a.estimate + params_.approach_height_m * up, params_.move_time_s);
  path_.move_to(*a.estimate + 0.003 * up, params_.descend_time_s);
  search_from_ = path_.hold(params_.settle_s);  // the pneumatic servo settles before the guarded descent
  phase_ = Phase::kApproach;
}

perception::ColourImage draw_gesture(const perception::ColourImage& view, const perception::GestureResult& g) {
  cv::Mat img = to_bgr(view);
  cv::putText(img, "counted " + std::to_string(g.fingers), {12, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.8, {0, 0, 255}, 2, cv::LINE_AA);
  if (g.hand_found) cv::circle(img, pixel(g.palm_centre_px), static_cast<int>(g.palm_radius_px), {0, 255, 0}, 2, cv::LINE_AA);
  return from_bgr(img);
}

// A count names a card to pick: one of the first five numbered, not already placed.
bool CardPickAndPlace::pickable(int count) const {
  if (count < 1 || count > static_cast<int>(std::min<std::size_t>(cards_.size(), 5))) return false;
  const std::string& label = cards_[static_cast<std::size_t>(count - 1)].label;
  return std::none_of(picks_.begin(), picks_.end(), [&](const PickRecord& p) { return p.card == label && p.released; });
}

// Asks the operator and counts the fingers on the webcam's frame (0 without a frame); a count that names
// no card to pick (none numbered so, or one already placed) is asked again, up to gesture_attempts showings. Saves every view: gesture_<pick>.png,
// then gesture_<pick>_<showing>.png for the showings asked again.
int CardPickAndPlace::read_gesture(std::size_t index) {
  std::vector<std::string> labels;
  for (const auto& c : cards_) labels.push_back(c.label);
  int fingers = 0;
  for (int showing = 1; showing <= std::max(1, params_.gesture_attempts); ++showing) {
    if (showing == 1)
      person_.ask_for_card(labels);
    else
      person_.ask_again();
    const std::optional<perception::ColourImage> view = webcam_.capture();
    if (!view) break;
    const perception::GestureResult g = perception::count_fingers(*view, params_.gestures);
    fingers = g.fingers;
    save_image("gesture_" + std::to_string(index + 1) + (showing == 1 ? "" : "_" + std::to_string(showing)), draw_gesture(*view, g));
    if (pickable(fingers)) break;
  }
  person_.end_request();
  return fingers;
}

// The pick's state machine, at the control rate.
void CardPickAndPlace::advance() {
  if (picks_.empty()) return;
  PickRecord& a = picks_.back();
  const Eigen::Vector3d up(0, 0, 1);
  switch (phase_) {
    case Phase::kApproach:
      if (now_ < search_from_) return;
      // Vacuum on and down slowly until the vacuum switch closes (a sealed cup) or the search depth.
      suction_.write(true);
      search_until_ = path_.move_to(*a.estimate - params_.search_depth_m * up, (0.003 + params_.search_depth_m) / params_.search_speed_m_s) +
                      params_.vacuum_wait_s;
      phase_ = Phase::kSearch;
      return;
    case Phase::kSearch:
      if (suction_.read().part_held) {
        path_.stop_at(now_);
        a.held = true;
        a.pick_z = measured_.z();
        // Lift, carry, lower onto the table at the target (the face where it was picked).
        const Eigen::Vector3d lift = path_.end_point() + params_.approach_height_m * up;
        path_.move_to(lift, params_.descend_time_s);
        const Eigen::Vector3d over(a.target.x(), a.target.y(), lift.z());
        path_.move_to(over, params_.move_time_s);
        path_.move_to(over - (params_.approach_height_m - 0.001) * up, params_.descend_time_s);
        place_at_ = path_.hold(params_.settle_s);  // settled over the target before the release
        phase_ = Phase::kPlace;
      } else if (now_ >= search_until_) {
        suction_.write(false);  // no seal: give up this card
        path_.move_to(*a.estimate + params_.approach_height_m * up, params_.descend_time_s);
        next_pick();
      }
      return;
    case Phase::kPlace:
      if (now_ < place_at_) return;
      suction_.write(false);
      release_until_ = now_ + params_.release_wait_s;
      phase_ = Phase::kRelease;
      return;
    case Phase::kRelease:
      if (suction_.read().part_held || now_ < release_until_) return;
      a.released = true;
      path_.move_to(path_.end_point() + params_.approach_height_m * up, params_.descend_time_s);
      next_pick();
      return;
    default:
      return;
  }
}

void CardPickAndPlace::save_image(const std::string& name, const perception::ColourImage& rgb) {
  if (out_dir_.empty()) return;
  perception::write_colour_png(out_dir_ / (name + ".png"), rgb);
  images_[name] = name + ".png";
}

}  // namespace twinrig::apps
