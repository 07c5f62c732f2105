// The operator's hand (models/operator_hand.xml, sim::OperatorHand): it loads inside the gesture stage
// and inside another scene through <include>, touches nothing, keeps its finger pose while physics steps,
// and the webcam's render of k extended fingers is counted as k by the perception code.
#include <gtest/gtest.h>

#include <cstdlib>
#include <set>
#include <filesystem>
#include <fstream>

#include "twinrig/perception/gesture.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/sim/operator_hand.hpp"
#include "twinrig/sim/rgbd_renderer.hpp"
#include "test_models.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace operator_hand_test {

using namespace twinrig;

namespace {

const std::filesystem::path kModels = std::filesystem::path(TWINRIG_SOURCE_DIR) / "models";

perception::CameraIntrinsics webcam() { return test::gesture_webcam(); }

// The hand's and the booth's textures beside a scene written into `dir` (operator_hand.xml and gesture_booth.xml
// name textures/*.png).
void copy_hand_textures(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir / "textures");
  for (const char* f : {"operator_skin.png", "operator_fabric.png", "gesture_wall.png"})
    std::filesystem::copy_file(kModels / "textures" / f, dir / "textures" / f, std::filesystem::copy_options::overwrite_existing);
}

// Pixels of `a` that differ from `b` (any channel by more than `tol` levels).
perception::Image<std::uint8_t> differs(const perception::ColourImage& a, const perception::ColourImage& b, int tol = 6) {
  perception::Image<std::uint8_t> out(a.width, a.height, 1, 0);
  for (int v = 0; v < a.height; ++v)
    for (int u = 0; u < a.width; ++u)
      for (int c = 0; c < 3; ++c)
        if (std::abs(int(a.at(u, v, c)) - int(b.at(u, v, c))) > tol) out.at(u, v) = 255;
  return out;
}

int count(const perception::Image<std::uint8_t>& m) {
  int n = 0;
  for (auto x : m.data) n += x != 0;
  return n;
}

}  // namespace

TEST(OperatorHand, ExtendedFingersAreTheNaturalOnes) {
  EXPECT_EQ(sim::extended_fingers(0), (std::array<bool, 5>{false, false, false, false, false}));
  EXPECT_EQ(sim::extended_fingers(1), (std::array<bool, 5>{false, true, false, false, false}));
  EXPECT_EQ(sim::extended_fingers(2), (std::array<bool, 5>{false, true, true, false, false}));
  EXPECT_EQ(sim::extended_fingers(4), (std::array<bool, 5>{false, true, true, true, true}));
  EXPECT_EQ(sim::extended_fingers(5), (std::array<bool, 5>{true, true, true, true, true}));
  EXPECT_THROW(sim::extended_fingers(6), std::invalid_argument);
  EXPECT_THROW(sim::extended_fingers(-1), std::invalid_argument);
}

TEST(OperatorHand, PoseHoldsWhilePhysicsStepsAndRenderCountsK) {
  sim::MujocoWorld world(kModels / "gesture_stage.xml");
  sim::OperatorHand hand(world);
  sim::RgbdRenderer renderer(world, "webcam", webcam());
  const char* dump = std::getenv("TWINRIG_GESTURE_DUMP");
  const std::array<std::array<double, 3>, 3> tones{{{0.86, 0.68, 0.56}, {0.58, 0.38, 0.26}, {0.25, 0.15, 0.11}}};
  for (int k = 0; k <= 5; ++k) {
    const auto pose = sim::hand_facing_camera(world, "webcam", 0.45 + 0.05 * k, 0.02, -0.01, 0.15 * (k - 2), 0.1, -0.1);
    hand.show(k, pose, tones[k % 3]);
    EXPECT_LT(hand.max_joint_error(), 1e-12);
    for (int s = 0; s < 250; ++s) world.step();  // half a second of physics
    EXPECT_LT(hand.max_joint_error(), 1e-3) << "k " << k;
    const Eigen::Vector3d moved = Eigen::Vector3d(world.data()->xpos + 3 * world.id(mjOBJ_BODY, "operator_hand")) - pose.position;
    EXPECT_LT(moved.norm(), 1e-9);
    sim::IdealFrame f;
    renderer.render(f);
    const perception::GestureResult r = perception::count_fingers(f.colour);
    EXPECT_TRUE(r.hand_found);
    EXPECT_EQ(r.fingers, k);
    if (dump) perception::write_colour_png(std::filesystem::path(dump) / ("hand_" + std::to_string(k) + ".png"), f.colour);
  }
  EXPECT_EQ(world.data()->ncon, 0) << "the hand touches nothing";
  hand.hide();
  sim::IdealFrame f;
  renderer.render(f);
  EXPECT_FALSE(perception::count_fingers(f.colour).hand_found);
}

TEST(OperatorHand, TheFoldedThumbLiesAcrossThePalmOrOverTheCurledFingers) {
  // The two folds of a thumb that is not shown: its tip in another place (over the curled fingers it is
  // farther up the hand, towards the fingers), and either way no finger.
  sim::MujocoWorld world(kModels / "gesture_stage.xml");
  sim::OperatorHand hand(world);
  sim::RgbdRenderer renderer(world, "webcam", webcam());
  const int thumb_tip = world.id(mjOBJ_BODY, "operator_thumb_2"), palm = world.id(mjOBJ_BODY, "operator_hand");
  for (int k : {0, 1, 3}) {
    std::array<Eigen::Vector3d, 2> tip;
    for (bool over : {false, true}) {
      sim::OperatorHandStyle style;
      style.thumb_over_fingers = over;
      hand.show(k, sim::hand_facing_camera(world, "webcam", 0.45, 0.0, -0.02, 0.1), {0.65, 0.45, 0.32}, style);
      const mjData* d = world.data();
      const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> r_palm(d->xmat + 9 * palm);
      tip[over] = r_palm.transpose() * (Eigen::Vector3d(d->xpos + 3 * thumb_tip) - Eigen::Vector3d(d->xpos + 3 * palm));
      sim::IdealFrame f;
      renderer.render(f);
      EXPECT_EQ(perception::count_fingers(f.colour).fingers, k) << "k " << k << (over ? ", thumb over the fingers" : ", thumb across the palm");
    }
    EXPECT_GT((tip[1] - tip[0]).norm(), 0.01) << "k " << k;
    EXPECT_GT(tip[1].z(), tip[0].z()) << "over the fingers, the tip is farther along the hand";
  }
}

TEST(OperatorHand, IncludedInAnotherSceneTouchesNothing) {
  // A scene in degrees with a falling box right through the hand: no contact, pose kept.
  const auto dir = std::filesystem::temp_directory_path() / ("twinrig_operator_hand_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(kModels / "operator_hand.xml", dir / "operator_hand.xml",
                             std::filesystem::copy_options::overwrite_existing);
  copy_hand_textures(dir);
  std::ofstream(dir / "scene.xml")
      << "<mujoco><compiler angle='degree'/><include file='operator_hand.xml'/><worldbody>"
         "<geom name='floor' type='plane' size='2 2 0.1'/><camera name='cam' pos='0 -1 0.5' xyaxes='1 0 0 0 0 1'/>"
         "<body name='box' pos='0 -0.5 0.9'><freejoint/><geom type='box' size='0.05 0.05 0.05'/></body>"
         "</worldbody></mujoco>";
  sim::MujocoWorld world(dir / "scene.xml", 0.001);
  sim::OperatorHand hand(world);
  const auto pose = sim::hand_facing_camera(world, "cam", 0.5, 0, 0.1, 0.3);
  EXPECT_NEAR(pose.position.y(), -0.5, 1e-9);
  hand.show(3, pose, {0.7, 0.5, 0.4});
  for (int s = 0; s < 1000; ++s) world.step();
  EXPECT_LT(hand.max_joint_error(), 1e-3);
  const mjModel* m = world.model();
  for (int c = 0; c < world.data()->ncon; ++c)
    for (int g : {world.data()->contact[c].geom1, world.data()->contact[c].geom2})
      EXPECT_EQ(std::string(mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[g])).rfind("operator_", 0), std::string::npos);
  EXPECT_LT(world.data()->xpos[3 * world.id(mjOBJ_BODY, "box") + 2], 0.06) << "the box fell through the hand to the floor";
  std::filesystem::remove_all(dir);
}

TEST(OperatorHand, BoothInARigSceneCountsAgainstItsBackdropNotTheTable) {
  // A rig-like scene (a wooden, skin-coloured table top and an orange platform in the middle) with the
  // hand and the booth included; the booth moved aside and turned, the hand before its webcam.
  const auto dir = std::filesystem::temp_directory_path() / ("twinrig_booth_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (const char* f : {"operator_hand.xml", "gesture_booth.xml"})
    std::filesystem::copy_file(kModels / f, dir / f, std::filesystem::copy_options::overwrite_existing);
  copy_hand_textures(dir);
  std::ofstream(dir / "scene.xml")
      << "<mujoco><compiler angle='degree'/><include file='operator_hand.xml'/><include file='gesture_booth.xml'/>"
         "<visual><global offwidth='640' offheight='480'/></visual><worldbody><light pos='0 0 3'/>"
         "<geom name='floor' type='plane' size='6 6 0.1' rgba='0.3 0.3 0.3 1'/>"
         "<geom name='table' type='box' pos='0 0 0.7' size='0.6 0.4 0.02' rgba='0.55 0.45 0.35 1'/>"
         "<geom name='platform' type='cylinder' pos='0 0 0.8' size='0.1 0.01' rgba='0.85 0.55 0.15 1'/>"
         "</worldbody></mujoco>";
  sim::MujocoWorld world(dir / "scene.xml", 0.001);
  sim::place_gesture_booth(world, Eigen::Vector3d(1.5, -2.5, 0.0), 0.6);
  const double* cam = world.data()->cam_xpos + 3 * world.id(mjOBJ_CAMERA, "webcam");
  EXPECT_NEAR(cam[0], 1.5, 1e-9);
  EXPECT_NEAR(cam[2], 1.2, 1e-9);
  sim::OperatorHand hand(world);
  sim::RgbdRenderer renderer(world, "webcam", webcam());
  for (int k = 0; k <= 5; ++k) {
    hand.show(k, sim::hand_facing_camera(world, "webcam", 0.5, 0.0, -0.04, 0.2), {0.65, 0.45, 0.32});
    for (int s = 0; s < 20; ++s) world.step();
    sim::IdealFrame f;
    renderer.render(f);
    EXPECT_EQ(perception::count_fingers(f.colour).fingers, k);
  }
  // The table's own colour passes the skin test (why the booth has a backdrop of its own).
  perception::ColourImage wood(2, 2, 3);
  for (std::size_t i = 0; i < wood.data.size(); i += 3) wood.data[i] = 140, wood.data[i + 1] = 115, wood.data[i + 2] = 89;
  EXPECT_EQ(perception::skin_mask(wood).at(0, 0), 255);
  std::filesystem::remove_all(dir);
}

TEST(OperatorHand, MissingHandIsAModelError) {
  const auto dir = std::filesystem::temp_directory_path();
  const auto file = dir / ("twinrig_no_hand_" + std::to_string(::getpid()) + ".xml");
  std::ofstream(file) << "<mujoco><worldbody><geom type='sphere' size='0.1'/></worldbody></mujoco>";
  sim::MujocoWorld world(file);
  EXPECT_THROW(sim::OperatorHand{world}, sim::ModelError);
  std::filesystem::remove(file);
}

TEST(OperatorHand, SkinsAreBoundToTheHandBodiesAndTheCapsulesAreNotDrawn) {
  sim::MujocoWorld world(kModels / "gesture_stage.xml");
  const mjModel* m = world.model();
  const int skin = world.id(mjOBJ_SKIN, "operator_skin");
  world.id(mjOBJ_SKIN, "operator_nails");
  world.id(mjOBJ_SKIN, "operator_sleeve");
  // Every hand body is a bone of the skin; per vertex the weights sum to 1.
  std::set<std::string> bones;
  std::vector<double> weight(m->skin_vertnum[skin], 0.0);
  for (int b = m->skin_boneadr[skin]; b < m->skin_boneadr[skin] + m->skin_bonenum[skin]; ++b) {
    bones.insert(mj_id2name(m, mjOBJ_BODY, m->skin_bonebodyid[b]));
    for (int i = m->skin_bonevertadr[b]; i < m->skin_bonevertadr[b] + m->skin_bonevertnum[b]; ++i)
      weight[m->skin_bonevertid[i]] += m->skin_bonevertweight[i];
  }
  EXPECT_TRUE(bones.count("operator_hand"));
  for (const auto& j : sim::OperatorHand::joint_names()) EXPECT_TRUE(bones.count(j)) << j << " is not a bone of the skin";
  for (double w : weight) ASSERT_NEAR(w, 1.0, 1e-3);
  EXPECT_GT(m->skin_vertnum[skin], 3000);
  EXPECT_GE(m->skin_texcoordadr[skin], 0) << "the skin has texture coordinates";
  EXPECT_GE(m->mat_texid[m->skin_matid[skin]], 0) << "the skin's material has its detail texture";
  // The nails: on each of the five distal phalanges.
  const int nails = world.id(mjOBJ_SKIN, "operator_nails");
  std::set<std::string> nail_bones;
  for (int b = m->skin_boneadr[nails]; b < m->skin_boneadr[nails] + m->skin_bonenum[nails]; ++b)
    nail_bones.insert(mj_id2name(m, mjOBJ_BODY, m->skin_bonebodyid[b]));
  for (const char* d : {"operator_index_3", "operator_middle_3", "operator_ring_3", "operator_little_3", "operator_thumb_2"})
    EXPECT_TRUE(nail_bones.count(d)) << d << " has no nail";
  // The capsules keep mass and inertia but are in a geom group the renderer does not draw.
  mjvOption option;
  mjv_defaultOption(&option);
  for (int g = 0; g < m->ngeom; ++g) {
    const char* body = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[g]);
    if (body && std::string(body).rfind("operator_", 0) == 0) {
      EXPECT_FALSE(option.geomgroup[m->geom_group[g]]) << mj_id2name(m, mjOBJ_GEOM, g) << " would be drawn";
      EXPECT_GT(m->body_mass[m->geom_bodyid[g]], 0.0);
    }
  }
  for (int k = 0; k < m->nskin; ++k) EXPECT_TRUE(option.skingroup[m->skin_group[k]]);
}

TEST(OperatorHand, RenderedSkinCoversTheCapsulesHidesAndIsDeterministic) {
  constexpr double kCuffZ = -0.12;   // m in the hand frame: the sleeve's cuff (generate_operator_hand.py, SLEEVE_CUFF_Z)
  const char* dump = std::getenv("TWINRIG_GESTURE_DUMP");
  sim::MujocoWorld world(kModels / "gesture_stage.xml");
  sim::OperatorHand hand(world);
  sim::RgbdRenderer renderer(world, "webcam", webcam());
  mjModel* m = world.mutable_model();
  // The backdrop alone.
  hand.hide();
  sim::IdealFrame empty;
  renderer.render(empty);
  const std::array<double, 3> tone{0.65, 0.45, 0.32};
  for (int k : {0, 2, 5}) {
    const auto pose = sim::hand_facing_camera(world, "webcam", 0.5, 0.0, -0.04, 0.2 * (k - 2), 0.05, 0.05);
    hand.show(k, pose, tone);
    hand.set_sleeve_colour({0.75, 0.75, 0.78});   // a light grey sleeve: different from the backdrop
    sim::IdealFrame skin;
    renderer.render(skin);
    // The capsules drawn instead of the skins (groups swapped), same pose.
    std::vector<int> geom_group(m->geom_group, m->geom_group + m->ngeom), skin_group(m->skin_group, m->skin_group + m->nskin);
    for (int g = 0; g < m->ngeom; ++g)
      if (m->geom_group[g] == 3) m->geom_group[g] = 0;
    for (int s = 0; s < m->nskin; ++s) m->skin_group[s] = 3;
    sim::IdealFrame capsules;
    renderer.render(capsules);
    std::copy(geom_group.begin(), geom_group.end(), m->geom_group);
    std::copy(skin_group.begin(), skin_group.end(), m->skin_group);
    // The hand's silhouette against the capsules' in the image, above the cuff of the sleeve (the
    // forearm capsule runs on under the sleeve): pixels whose 3-D point lies above the cuff in the hand frame.
    double r[9], c[3];
    renderer.camera_pose(r, c);
    const Eigen::Matrix3d r_wc = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r);
    const auto above_cuff = [&](perception::Image<std::uint8_t> mask, const perception::DepthImage& depth) {
      for (int v = 0; v < mask.height; ++v)
        for (int u = 0; u < mask.width; ++u) {
          if (!mask.at(u, v)) continue;
          const Eigen::Vector3d x = r_wc * webcam().back_project(u, v, depth.at(u, v)) + Eigen::Vector3d(c[0], c[1], c[2]);
          if ((pose.orientation.conjugate() * (x - pose.position)).z() < kCuffZ) mask.at(u, v) = 0;
        }
      return mask;
    };
    const auto a = above_cuff(differs(skin.colour, empty.colour), skin.depth);
    const auto b = above_cuff(differs(capsules.colour, empty.colour), capsules.depth);
    int both = 0, either = 0;
    for (std::size_t i = 0; i < a.data.size(); ++i) both += a.data[i] && b.data[i], either += a.data[i] || b.data[i];
    const double iou = static_cast<double>(both) / either;
    EXPECT_GT(iou, 0.75) << "k " << k;
    EXPECT_GT(count(a), 0.9 * count(b)) << "k " << k;
    EXPECT_LT(count(a), 1.5 * count(b)) << "k " << k;
    // The skin in skin colour: the counting code finds the hand and counts k.
    EXPECT_EQ(perception::count_fingers(skin.colour).fingers, k);
    // Same scene, same bytes.
    sim::IdealFrame again;
    renderer.render(again);
    EXPECT_EQ(again.colour.data, skin.colour.data);
    if (dump) {
      perception::write_colour_png(std::filesystem::path(dump) / ("skin_" + std::to_string(k) + ".png"), skin.colour);
      perception::write_colour_png(std::filesystem::path(dump) / ("capsules_" + std::to_string(k) + ".png"), capsules.colour);
    }
  }
  hand.hide();
  sim::IdealFrame hidden;
  renderer.render(hidden);
  EXPECT_EQ(count(differs(hidden.colour, empty.colour, 0)), 0) << "hide() leaves no pixel of the hand";
  // Another world from the same files renders the same bytes.
  sim::MujocoWorld world2(kModels / "gesture_stage.xml");
  sim::OperatorHand hand2(world2);
  sim::RgbdRenderer renderer2(world2, "webcam", webcam());
  const auto pose = sim::hand_facing_camera(world, "webcam", 0.5, 0.0, -0.04, 0.2, 0.05, 0.05);
  hand.show(3, pose, tone);
  hand2.show(3, sim::hand_facing_camera(world2, "webcam", 0.5, 0.0, -0.04, 0.2, 0.05, 0.05), tone);
  hand2.set_sleeve_colour({0.75, 0.75, 0.78});
  sim::IdealFrame f1, f2;
  renderer.render(f1);
  renderer2.render(f2);
  EXPECT_EQ(f1.colour.data, f2.colour.data);
}

TEST(OperatorHand, SkinColourIsTheMeanAlbedoAndColoursAreChecked) {
  sim::MujocoWorld world(kModels / "gesture_stage.xml");
  sim::OperatorHand hand(world);
  const mjModel* m = world.model();
  const int mat = world.id(mjOBJ_MATERIAL, "operator_skin"), nail = world.id(mjOBJ_MATERIAL, "operator_nail");
  hand.show(1, sim::hand_facing_camera(world, "webcam", 0.5), {0.42, 0.27, 0.18});
  const int tex = m->mat_texid[mat];
  ASSERT_GE(tex, 0);
  double mean_r = 0;
  const int n = m->tex_width[tex] * m->tex_height[tex];
  for (int i = 0; i < n; ++i) mean_r += m->tex_rgb[m->tex_adr[tex] + 3 * i] / 255.0;
  mean_r /= n;
  EXPECT_NEAR(m->mat_rgba[4 * mat] * mean_r, 0.42, 1e-3);
  EXPECT_GT(m->mat_rgba[4 * nail], 0.42) << "nails are lighter";
  EXPECT_GT(m->mat_rgba[4 * nail + 2] / m->mat_rgba[4 * nail + 1], 0.18 / 0.27) << "and pinker";
  EXPECT_THROW(hand.set_sleeve_colour({1.2, 0, 0}), std::invalid_argument);
  EXPECT_THROW(hand.show(1, sim::hand_facing_camera(world, "webcam", 0.5), {-0.1, 0, 0}), std::invalid_argument);
}

TEST(OperatorHand, SkinPixelsCarryTheGeomIdOfTheirNearestBone) {
  // Skins are not geoms: the renderer gives a skin pixel the id of the nearest geom of the skins' bone
  // bodies (the hand's hidden capsules), so the hand can be labelled finger by finger.
  sim::MujocoWorld world(kModels / "gesture_stage.xml");
  sim::OperatorHand hand(world);
  sim::RgbdRenderer renderer(world, "webcam", webcam());
  const mjModel* m = world.model();
  hand.hide();
  sim::IdealFrame empty;
  renderer.render(empty, true);
  const int backdrop = world.id(mjOBJ_GEOM, "gesture_backdrop");
  hand.show(5, sim::hand_facing_camera(world, "webcam", 0.5, 0.0, -0.04), {0.65, 0.45, 0.32});
  hand.set_sleeve_colour({0.75, 0.75, 0.78});
  sim::IdealFrame f;
  renderer.render(f, true);
  const int hand_body = world.id(mjOBJ_BODY, "operator_hand");
  std::set<std::string> bodies;
  int hand_pixels = 0, unlabelled = 0, backdrop_pixels = 0;
  const auto drawn = differs(f.colour, empty.colour);
  for (int v = 0; v < f.colour.height; ++v)
    for (int u = 0; u < f.colour.width; ++u) {
      const int id = f.geom_id.at(u, v);
      if (id == backdrop) ++backdrop_pixels;
      if (!drawn.at(u, v)) continue;   // the hand's pixels: those that differ from the backdrop alone
      if (id < 0) { ++unlabelled; continue; }
      int b = m->geom_bodyid[id];
      if (b == hand_body || m->body_rootid[b] == hand_body) {
        ++hand_pixels;
        bodies.insert(mj_id2name(m, mjOBJ_BODY, b));
      }
    }
  EXPECT_GT(hand_pixels, 5000);
  EXPECT_LT(unlabelled, hand_pixels / 100);
  EXPECT_GT(backdrop_pixels, 640 * 480 / 2) << "the backdrop keeps its own id";
  // Every finger's distal phalanx is seen (k = 5) and labelled as such; the palm and forearm too.
  for (const char* b : {"operator_hand", "operator_thumb_2", "operator_index_3", "operator_middle_3", "operator_ring_3",
                        "operator_little_3"})
    EXPECT_TRUE(bodies.count(b)) << b;
  // The backdrop alone: no hand id anywhere.
  for (int id : empty.geom_id.data) EXPECT_TRUE(id == -1 || m->geom_bodyid[id] != hand_body) << id;
}

TEST(OperatorHand, StyleSpreadsTheFingersAndSwingsTheThumb) {
  sim::MujocoWorld world(kModels / "gesture_stage.xml");
  sim::OperatorHand hand(world);
  const mjModel* m = world.model();
  const mjData* d = world.data();
  const auto pose = sim::hand_facing_camera(world, "webcam", 0.5, 0.0, -0.04);
  const int index = world.id(mjOBJ_BODY, "operator_index_3"), little = world.id(mjOBJ_BODY, "operator_little_3");
  const auto tip_gap = [&] {
    return (Eigen::Vector3d(d->xpos + 3 * index) - Eigen::Vector3d(d->xpos + 3 * little)).norm();
  };
  hand.show(5, pose, {0.65, 0.45, 0.32});
  const double gap1 = tip_gap();
  const double thumb1 = d->qpos[m->jnt_qposadr[world.id(mjOBJ_JOINT, "operator_thumb_0")]];
  sim::OperatorHandStyle wide;
  wide.spread = 1.3;
  wide.thumb_swing_rad = 0.2;
  hand.show(5, pose, {0.65, 0.45, 0.32}, wide);
  EXPECT_GT(tip_gap(), gap1 * 1.1);
  EXPECT_NEAR(d->qpos[m->jnt_qposadr[world.id(mjOBJ_JOINT, "operator_thumb_0")]], thumb1 + 0.2, 1e-12);
  EXPECT_LT(hand.max_joint_error(), 1e-12);
  sim::OperatorHandStyle closed;
  closed.spread = 0.0;
  hand.show(5, pose, {0.65, 0.45, 0.32}, closed);
  EXPECT_LT(tip_gap(), gap1 * 0.8);
  hand.show(5, pose, {0.65, 0.45, 0.32});
  EXPECT_NEAR(tip_gap(), gap1, 1e-12) << "the default style is the model's own hand";
  sim::OperatorHandStyle bad;
  bad.spread = 2.5;
  EXPECT_THROW(hand.show(5, pose, {0.65, 0.45, 0.32}, bad), std::invalid_argument);
  bad.spread = 1.0, bad.thumb_swing_rad = 0.6;
  EXPECT_THROW(hand.show(5, pose, {0.65, 0.45, 0.32}, bad), std::invalid_argument);
}

}  // namespace operator_hand_test
