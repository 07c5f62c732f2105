// The parallel-manipulator paper's experiment (sec. 6) as one run: the rig program apps::CardPickAndPlace
// on the simulated manipulator, suction cup, Xtion and webcam, with the simulated operator; the scorer
// compares what the program did with the simulator's ground truth.
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <nlohmann/json.hpp>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "core/task.hpp"
#include "tasks/manipulator_truth_log.hpp"
#include "twinrig/perception/random.hpp"
#include "twinrig/apps/card_pick_and_place.hpp"
#include "twinrig/sim/card_layout.hpp"
#include "twinrig/sim/rgbd_renderer.hpp"
#include "twinrig/sim/simulated_card_operator.hpp"
#include "twinrig/sim/simulated_manipulator.hpp"
#include "twinrig/sim/simulated_suction_cup.hpp"

namespace twinrig::scenarios {
namespace {

Eigen::Vector3d as_vector3d(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

// Height of the table's top face in the world (= manipulator) frame.
double table_height(const sim::MujocoWorld& world) {
  const int table = world.id(mjOBJ_GEOM, "table_top");
  return world.data()->geom_xpos[3 * table + 2] + world.model()->geom_size[3 * table + 2];
}

// The program's parameters for this rig: the controller's from the rig section, the table from the model.
apps::CardPickAndPlaceParams program_params(const PickAndPlaceTask& task, const sim::MujocoWorld& world) {
  apps::CardPickAndPlaceParams p = task.program;
  p.urdf = task.rig.urdf;
  p.control_rate_hz = task.rig.control_rate_hz;
  p.gains = task.rig.gains;
  p.piston_area_m2 = task.rig.cylinder.piston_area;
  p.table_z_m = table_height(world);
  return p;
}

sim::SuctionCupConfig suction_config(const sim::MujocoWorld& world) {
  sim::SuctionCupConfig c;
  for (const auto& label : sim::model_card_labels(world)) c.parts.push_back("card_" + label);
  return c;
}

// The webcam's noise stream, apart from the Xtion's (both derive from the scenario seed).
constexpr std::uint64_t kWebcamStream = 0x776562636d;  // "webcm"

// The gesture webcam renders the booth's soft shadows, as gesture_counting does (models/gesture_booth.xml).
sim::RenderSettings webcam_settings(sim::GlBackend backend) {
  sim::RenderSettings s;
  s.shadows = true;
  s.backend = backend;
  return s;
}

Eigen::Matrix4d camera_pose(const sim::RgbdRenderer& renderer) {
  double r[9], p[3];
  renderer.camera_pose(r, p);
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) t(i, j) = r[3 * i + j];
    t(i, 3) = p[i];
  }
  return t;  // camera -> world; the world frame is the manipulator frame
}

// What the scorer reads from the simulator as the run goes: the Xtion's true pose, the cards' true face
// centres when the survey frame was taken, and for every pick the chosen card's true face centre when
// the pick was planned and the card body the suction cup held.
struct PickAndPlaceTruth {
  std::optional<Eigen::Matrix4d> camera_to_world;
  std::map<std::string, Eigen::Vector3d> face_at_survey;
  std::vector<Eigen::Vector3d> face_at_pick;
  std::vector<int> held_part;  // index into the suction cup's parts, -1 = never held
};

// Scores the program's results against ground truth: the hand-eye fit against the true camera pose, the
// recognised cards against the true card centres, the operator's requests against the counts, the
// located and placed cards against where they truly are.
class PickAndPlaceScorer {
 public:
  PickAndPlaceScorer(const Scenario& sc, const sim::MujocoWorld& world, const sim::SimulatedSuctionCup& suction, double table_z)
      : sc_(sc), task_(sc.pick_and_place), world_(world), suction_(suction), table_z_(table_z) {}

  void score(const apps::CardPickAndPlace& program, const sim::SimulatedCardOperator& person, const PickAndPlaceTruth& truth,
             std::map<std::string, double>& metrics) const {
    score_hand_eye(program.calibration(), truth, metrics);
    score_cards(program, truth, metrics);
    score_picks(program, person, truth, metrics);
  }

 private:
  // The fit against the simulator's true camera pose: rotation (the fit's nearest rotation), translation,
  // and the mapping error over the table area where the cards lie.
  void score_hand_eye(const apps::HandEyeCalibrationRun& cal, const PickAndPlaceTruth& truth, std::map<std::string, double>& metrics) const {
    const double nan = std::nan("");
    metrics["hand_eye.poses_used"] = static_cast<double>(cal.points());
    for (const char* m : {"hand_eye.rms_residual_mm", "hand_eye.max_residual_mm", "hand_eye.rotation_error_deg",
                          "hand_eye.translation_error_mm", "hand_eye.mapping_error_mm.max", "hand_eye.rms_residual_rigid_mm"})
      metrics[m] = nan;
    if (!cal.fit()) return;
    metrics["hand_eye.rms_residual_mm"] = 1e3 * cal.fit()->rms_residual_m;
    metrics["hand_eye.max_residual_mm"] = 1e3 * cal.fit()->max_residual_m;
    metrics["hand_eye.rms_residual_rigid_mm"] = 1e3 * cal.rigid_fit()->rms_residual_m;
    if (!truth.camera_to_world) return;
    const Eigen::Matrix4d& h = cal.fit()->camera_to_manipulator;
    const Eigen::Matrix4d& c2w = *truth.camera_to_world;
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h.topLeftCorner<3, 3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix3d nearest = svd.matrixU() * svd.matrixV().transpose();
    metrics["hand_eye.rotation_error_deg"] = Eigen::AngleAxisd(nearest.transpose() * c2w.topLeftCorner<3, 3>()).angle() * 180.0 / M_PI;
    metrics["hand_eye.translation_error_mm"] = 1e3 * (h.topRightCorner<3, 1>() - c2w.topRightCorner<3, 1>()).norm();
    const Eigen::Matrix4d w2c = c2w.inverse();
    const sim::CardLayoutParams area;  // the rig's card area
    double worst = 0;
    for (int i = 0; i <= 4; ++i)
      for (int j = 0; j <= 4; ++j) {
        const Eigen::Vector3d p(area.x_min + (area.x_max - area.x_min) * i / 4, area.y_min + (area.y_max - area.y_min) * j / 4, table_z_);
        worst = std::max(worst, (perception::camera_to_manipulator(*cal.fit(), w2c.topLeftCorner<3, 3>() * p + w2c.topRightCorner<3, 1>()) - p).norm());
      }
    metrics["hand_eye.mapping_error_mm.max"] = 1e3 * worst;
  }

  // A recognised card is right when a card of its label lies on the table within 10 px of its centre.
  void score_cards(const apps::CardPickAndPlace& program, const PickAndPlaceTruth& truth, std::map<std::string, double>& metrics) const {
    const std::vector<std::string>& on_table = task_.cards_on_table;
    double recognised = 0, wrong = 0, worst_px = 0;
    std::vector<bool> matched(on_table.size(), false);
    for (const auto& d : program.cards()) {
      bool right = false;
      for (std::size_t k = 0; k < on_table.size() && truth.camera_to_world; ++k) {
        const Eigen::Matrix4d w2c = truth.camera_to_world->inverse();
        const Eigen::Vector3d& p = truth.face_at_survey.at(on_table[k]);
        const double e = (sc_.camera.intrinsics.project(w2c.topLeftCorner<3, 3>() * p + w2c.topRightCorner<3, 1>()) - d.centre_px).norm();
        if (on_table[k] == d.label && e < 10.0 && !matched[k]) {
          matched[k] = right = true;
          worst_px = std::max(worst_px, e);
        }
      }
      recognised += right;
      wrong += !right;
    }
    metrics["cards.on_table"] = static_cast<double>(on_table.size());
    metrics["cards.recognised"] = recognised;
    metrics["cards.wrong_label"] = wrong;
    metrics["cards.missed"] = static_cast<double>(on_table.size()) - recognised;
    metrics["cards.centre_error_px.max"] = program.surveyed() ? worst_px : std::nan("");
  }

  void score_picks(const apps::CardPickAndPlace& program, const sim::SimulatedCardOperator& person, const PickAndPlaceTruth& truth,
                   std::map<std::string, double>& metrics) const {
    const double nan = std::nan("");
    const auto& picks = program.picks();
    const auto& requests = person.requests();
    double shown = 0, counted_right = 0, chosen_right = 0, asked_again = 0;
    for (const auto& r : requests) asked_again += std::max(0, r.times_shown - 1);
    for (std::size_t i = 0; i < picks.size() && i < requests.size(); ++i) {
      if (requests[i].fingers_shown < 1) continue;  // a fist: the wanted card was not offered
      ++shown;
      counted_right += picks[i].fingers_counted == requests[i].fingers_shown;
      chosen_right += !picks[i].card.empty() && picks[i].card == requests[i].wanted;
    }
    metrics["gesture.shown"] = shown;
    metrics["gesture.correct"] = counted_right;
    metrics["gesture.asked_again"] = asked_again;
    metrics["selection.correct"] = chosen_right;
    metrics["picks.attempted"] = static_cast<double>(picks.size());
    for (std::size_t i = 0; i < task_.wanted.size(); ++i) {
      const std::string p = "pick_" + std::to_string(i + 1) + ".";
      metrics[p + "localisation_error_mm"] = metrics[p + "placement_error_mm"] = nan;
      metrics[p + "fingers_counted"] = i < picks.size() ? picks[i].fingers_counted : nan;
    }
    double held = 0, loc_sum = 0, loc_max = 0, place_sum = 0, place_max = 0, placed = 0;
    int located = 0, scored = 0;
    for (std::size_t i = 0; i < picks.size(); ++i) {
      const apps::PickRecord& a = picks[i];
      const std::string prefix = "pick_" + std::to_string(i + 1) + ".";
      if (a.estimate) {
        const double e = (*a.estimate - truth.face_at_pick[i]).norm();
        metrics[prefix + "localisation_error_mm"] = 1e3 * e;
        ++located;
        loc_sum += e, loc_max = std::max(loc_max, e);
      }
      const int part = i < truth.held_part.size() ? truth.held_part[i] : -1;
      if (part < 0) continue;
      ++held;
      // The card picked, where it lies now, against the pick's target.
      const int body = world_.id(mjOBJ_BODY, suction_.config().parts[part]);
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
  }

  const Scenario& sc_;
  const PickAndPlaceTask& task_;
  const sim::MujocoWorld& world_;
  const sim::SimulatedSuctionCup& suction_;
  double table_z_;
};

// The rig program on simulated devices, stepped by the runner's clock, and its scorer.
class PickAndPlace : public Task {
 public:
  PickAndPlace(const Scenario& sc, sim::MujocoWorld& world)
      : sc_(sc), world_(world), params_(program_params(sc.pick_and_place, world)),
        manipulator_(world, manipulator_device_config(sc.pick_and_place.rig, sc.seed)), suction_(world, suction_config(world)),
        webcam_(world, sc.pick_and_place.webcam, perception::CameraIntrinsics{640, 480, 554.0, 554.0, 319.5, 239.5, 0.0, 0.0},
                webcam_settings(sc.renderer), sc.pick_and_place.webcam_photometric, perception::splitmix64(sc.seed ^ kWebcamStream)),
        person_(world, sc.pick_and_place.webcam, sc.pick_and_place.wanted,
                sim::random_card_layout(sc.pick_and_place.cards_on_table, sim::CardLayoutParams{}, sc.seed), sc.seed,
                sc.pick_and_place.first_showings),
        program_(make_program()), scorer_(sc, world, suction_, params_.table_z_m) {
    control_every_ = std::max(1LL, std::llround(1.0 / (params_.control_rate_hz * world.timestep())));
    manipulator_.place_at(program_->geometry(), as_vector3d(params_.park));
  }

  void set_output(const std::filesystem::path& out_dir, bool record) override {
    program_->set_output(out_dir);
    if (!record) return;
    program_->log_manipulator(out_dir / "manipulator_log.csv");
    truth_log_ = std::make_unique<ManipulatorTruthLog>(out_dir / "manipulator_truth.csv");
  }

  // The manipulator's true state at the frame: rails, chambers and valves, the tool point, the cup.
  void frame_labels(nlohmann::ordered_json& labels) const override {
    nlohmann::ordered_json axes = nlohmann::ordered_json::array();
    for (int i = 0; i < 3; ++i) {
      const sim::PneumaticCylinder& c = manipulator_.cylinder(i);
      axes.push_back({{"travel_m", manipulator_.travel(i)},
                      {"velocity_m_s", manipulator_.velocity(i)},
                      {"chamber_pressures_pa", {c.p1(), c.p2()}},
                      {"valve_command", c.command()},
                      {"valve_spool", c.spool()}});
    }
    const mjModel* m = world_.model();
    const int tcp = mj_name2id(m, mjOBJ_SITE, "tcp");
    nlohmann::ordered_json arm = {{"axes", axes}};
    if (tcp >= 0) {
      const mjtNum* x = world_.data()->site_xpos + 3 * tcp;
      arm["tool_point_m"] = {x[0], x[1], x[2]};
    }
    const int held = suction_.held_part();
    arm["suction_holds"] = held >= 0 ? nlohmann::ordered_json(suction_.config().parts[held]) : nlohmann::ordered_json(nullptr);
    labels["manipulator"] = arm;
  }

  void before_step(long long step) override {
    if (step % control_every_ == 0) {
      program_->control_step();
      if (truth_log_) truth_log_->row(world_.time(), manipulator_);
      observe_truth();
    }
    manipulator_.before_step();
    suction_.before_step();
  }

  void on_frame(const perception::RgbdFrame& frame, const sim::SimulatedRgbdCamera& camera) override {
    if (!truth_.camera_to_world) truth_.camera_to_world = camera_pose(camera.renderer());
    program_->on_frame(frame);
    observe_truth();
  }

  void finish(std::map<std::string, double>& metrics, const std::filesystem::path&, std::map<std::string, std::string>& outputs) override {
    scorer_.score(*program_, person_, truth_, metrics);
    for (const auto& [k, v] : program_->images()) outputs[k] = v;
    if (truth_log_) {
      program_->close_manipulator_log();
      truth_log_->close();
      outputs["manipulator_log"] = "manipulator_log.csv";
      outputs["manipulator_truth"] = "manipulator_truth.csv";
    }
  }

  void annotate(std::map<std::string, std::string>& labels, std::map<std::string, double>&) override {
    std::string seen;
    const auto& cards = program_->cards();
    for (std::size_t i = 0; i < cards.size(); ++i) seen += (i ? " " : "") + std::to_string(i + 1) + ":" + cards[i].label;
    labels["cards.labelled"] = seen.empty() ? "none" : seen;
    std::string chosen;
    for (const apps::PickRecord& a : program_->picks()) chosen += (chosen.empty() ? "" : " ") + std::to_string(a.fingers_counted) + "->" + a.card;
    labels["picks.chosen"] = chosen.empty() ? "none" : chosen;
  }

 private:
  // Right after the program acted: the truth its latest results are scored against.
  void observe_truth() {
    if (program_->surveyed() && truth_.face_at_survey.empty())
      for (const auto& label : sc_.pick_and_place.cards_on_table) truth_.face_at_survey[label] = sim::card_face_truth(world_, label).centre;
    const auto& picks = program_->picks();
    while (truth_.face_at_pick.size() < picks.size()) {
      const std::string& card = picks[truth_.face_at_pick.size()].card;
      truth_.face_at_pick.push_back(card.empty() ? Eigen::Vector3d::Zero() : sim::card_face_truth(world_, card).centre);
      truth_.held_part.push_back(-1);
    }
    // The card the cup holds, for the pick in progress.
    if (const int part = suction_.held_part(); part >= 0 && !picks.empty()) truth_.held_part.back() = part;
  }

  // The program's parameter errors name the scenario's keys.
  std::unique_ptr<apps::CardPickAndPlace> make_program() {
    try {
      return std::make_unique<apps::CardPickAndPlace>(params_, manipulator_, suction_, webcam_, person_);
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(sc_.file.string() + ": task." + e.what());
    }
  }

  const Scenario& sc_;
  sim::MujocoWorld& world_;
  apps::CardPickAndPlaceParams params_;
  sim::SimulatedManipulator manipulator_;
  sim::SimulatedSuctionCup suction_;
  sim::SimulatedWebcam webcam_;
  sim::SimulatedCardOperator person_;
  std::unique_ptr<apps::CardPickAndPlace> program_;
  std::unique_ptr<ManipulatorTruthLog> truth_log_;  // with --record: the twin's truth beside the program's log
  PickAndPlaceScorer scorer_;
  PickAndPlaceTruth truth_;
  long long control_every_ = 1;
};

}  // namespace

std::unique_ptr<Task> make_pick_and_place(const Scenario& sc, sim::MujocoWorld& world) {
  return std::make_unique<PickAndPlace>(sc, world);
}

}  // namespace twinrig::scenarios
