// Ground truth beside recorded footage: masks, camera trajectory and labels.jsonl, checked against the
// files as written (PNG decoded by libpng, the trajectory by the TUM reader, the JSON by nlohmann) and
// against MuJoCo's own camera and body state, not against the writer's code.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "twinrig/perception/image_codec.hpp"
#include "twinrig/perception/tum_dataset.hpp"
#include "twinrig/scenarios/dataset.hpp"
#include "run_test_support.hpp"
#include "twinrig/scenarios/runner.hpp"
#include "twinrig/sim/mujoco_world.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace footage_labels_test {

using namespace twinrig;
namespace fs = std::filesystem;

namespace {

using test::kSource;
using test::read;
using test::short_table_scenario;
fs::path temp(const std::string& name) { return test::temp("labels", name); }

std::vector<nlohmann::json> jsonl(const fs::path& p) {
  std::vector<nlohmann::json> out;
  std::istringstream in(read(p));
  for (std::string line; std::getline(in, line);) out.push_back(nlohmann::json::parse(line));
  return out;
}

// Quaternion x y z w to a row-major rotation matrix.
void quaternion_matrix(const double q[4], double r[9]) {
  const double wxyz[4] = {q[3], q[0], q[1], q[2]};
  mju_quat2Mat(r, wxyz);
}

}  // namespace

TEST(FootageLabels, ARecordedRunCarriesMasksTrajectoryAndLabelsThatAgreeWithTheFiles) {
  const fs::path out = temp("table");
  const scenarios::Report r = scenarios::run_scenario(short_table_scenario(), {out, true, false, std::nullopt});
  ASSERT_TRUE(r.error.empty()) << r.error;

  const auto rgb = perception::parse_tum_list(read(out / "rgb.txt"), "rgb.txt");
  const auto poses = perception::parse_tum_trajectory(read(out / "groundtruth.txt"), "groundtruth.txt");
  const auto labels = jsonl(out / "labels.jsonl");
  const auto instances = nlohmann::json::parse(read(out / "instances.json"));
  ASSERT_EQ(rgb.size(), 7u);
  ASSERT_EQ(poses.size(), rgb.size());
  ASSERT_EQ(labels.size(), rgb.size());
  EXPECT_TRUE(fs::exists(out / "mask_preview.avi"));
  EXPECT_TRUE(fs::exists(out / "snapshot_mask.png"));
  std::map<int, std::string> names;
  for (const auto& e : instances["instances"]) names[e["id"].get<int>()] = e["name"].get<std::string>();
  EXPECT_EQ(names.at(5), "table_top");

  // The camera's pose from MuJoCo itself: its position, and OpenCV axes = MuJoCo's x, -y, -z.
  sim::MujocoWorld world(kSource / "models/camera_table.xml");
  const mjModel* m = world.model();
  const mjData* d = world.data();
  const int cam = mj_name2id(m, mjOBJ_CAMERA, "xtion");
  ASSERT_GE(cam, 0);
  const perception::CameraIntrinsics k = short_table_scenario().camera.intrinsics;

  for (std::size_t f = 0; f < rgb.size(); ++f) {
    const auto& L = labels[f];
    EXPECT_EQ(L["rgb"], rgb[f].file);
    EXPECT_NEAR(poses[f].t, rgb[f].t, 1e-9);
    EXPECT_EQ(L["mask"], "mask/" + perception::tum_stamp(rgb[f].t) + ".png");

    for (int i = 0; i < 3; ++i) EXPECT_NEAR(poses[f].position[i], d->cam_xpos[3 * cam + i], 1e-6);
    double rc[9];
    quaternion_matrix(poses[f].quaternion, rc);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(rc[3 * i + 0], d->cam_xmat[9 * cam + 3 * i + 0], 1e-6);
      EXPECT_NEAR(rc[3 * i + 1], -d->cam_xmat[9 * cam + 3 * i + 1], 1e-6);
      EXPECT_NEAR(rc[3 * i + 2], -d->cam_xmat[9 * cam + 3 * i + 2], 1e-6);
    }

    // Pixel counts and boxes from the decoded mask.
    const perception::DecodedImage mask = perception::read_image_file(out / L["mask"].get<std::string>());
    ASSERT_EQ(mask.bits, 16);
    ASSERT_EQ(mask.channels, 1);
    struct Extent {
      long long n = 0;
      int u0 = 1 << 30, v0 = 1 << 30, u1 = -1, v1 = -1;
      double su = 0, sv = 0;
    };
    std::map<int, Extent> extent;
    for (int v = 0; v < mask.height; ++v)
      for (int u = 0; u < mask.width; ++u) {
        const int id = mask.samples16[static_cast<std::size_t>(v) * mask.width + u];
        if (id == 0) continue;
        ASSERT_TRUE(names.count(id)) << "mask id " << id << " is not in instances.json";
        Extent& e = extent[id];
        ++e.n, e.su += u, e.sv += v;
        e.u0 = std::min(e.u0, u), e.v0 = std::min(e.v0, v), e.u1 = std::max(e.u1, u), e.v1 = std::max(e.v1, v);
      }
    std::set<int> listed;
    for (const auto& o : L["objects"]) {
      const int id = o["id"];
      listed.insert(id);
      ASSERT_TRUE(extent.count(id)) << names[id];
      const Extent& e = extent[id];
      EXPECT_EQ(o["pixels"].get<long long>(), e.n) << names[id];
      EXPECT_EQ(o["bbox"], nlohmann::json::array({e.u0, e.v0, e.u1 - e.u0 + 1, e.v1 - e.v0 + 1})) << names[id];
      EXPECT_EQ(o["name"], names[id]);
      // The full (amodal) mask: the instance drawn alone covers every pixel it shows, and more where hidden.
      ASSERT_TRUE(o.contains("mask_full")) << names[id];
      const perception::DecodedImage full = perception::read_image_file(out / o["mask_full"].get<std::string>());
      ASSERT_EQ(full.bits, 8);
      ASSERT_EQ(full.channels, 1);
      long long full_pixels = 0, visible_outside = 0;
      int fu0 = 1 << 30, fv0 = 1 << 30, fu1 = -1, fv1 = -1;
      for (int v = 0; v < full.height; ++v)
        for (int u = 0; u < full.width; ++u) {
          const std::size_t i = static_cast<std::size_t>(v) * full.width + u;
          const bool in_full = full.samples8[i] == 255;
          ASSERT_TRUE(full.samples8[i] == 0 || in_full);
          if (in_full) ++full_pixels, fu0 = std::min(fu0, u), fv0 = std::min(fv0, v), fu1 = std::max(fu1, u), fv1 = std::max(fv1, v);
          visible_outside += mask.samples16[i] == id && !in_full;
        }
      EXPECT_EQ(visible_outside, 0) << names[id];
      EXPECT_EQ(o["pixels_full"].get<long long>(), full_pixels) << names[id];
      EXPECT_EQ(o["bbox_full"], nlohmann::json::array({fu0, fv0, fu1 - fu0 + 1, fv1 - fv0 + 1})) << names[id];
      EXPECT_DOUBLE_EQ(o["visible_fraction"].get<double>(), static_cast<double>(e.n) / static_cast<double>(full_pixels));
      if (names[id] == "leg_3") {
        EXPECT_LT(o["visible_fraction"].get<double>(), 0.1);  // mostly under the table top
      }
      if (names[id] == "ball") {
        EXPECT_DOUBLE_EQ(o["visible_fraction"].get<double>(), 1.0);
      }
      // Round trip for the ball (a sphere about its body origin): its projected centre is its mask's centroid.
      if (names[id] == "ball") {
        const auto t = o["t_cam"];
        const double u = k.fx * t[0].get<double>() / t[2].get<double>() + k.cx;
        const double v = k.fy * t[1].get<double>() / t[2].get<double>() + k.cy;
        EXPECT_NEAR(u, e.su / e.n, 1.0);
        EXPECT_NEAR(v, e.sv / e.n, 1.0);
      }
    }
    for (const auto& [id, e] : extent) EXPECT_TRUE(listed.count(id)) << names[id] << " is in the mask, not in labels.jsonl";
  }
  EXPECT_EQ(r.outputs.at("labels"), "labels.jsonl");
  fs::remove_all(out);
}

// COCO's instances format as published (cocodataset.org/#format-data; pycocotools' mask.py): images,
// annotations with an uncompressed RLE (counts alternate, starting with pixels outside the object, in
// column-major order over a [height, width] mask), categories.
TEST(FootageLabels, CocoInstancesDecodeToTheMasks) {
  const fs::path out = temp("coco");
  const scenarios::Report r = scenarios::run_scenario(short_table_scenario(), {out, true, false, std::nullopt});
  ASSERT_TRUE(r.error.empty()) << r.error;
  const auto coco = nlohmann::json::parse(read(out / "coco_instances.json"));
  ASSERT_EQ(coco["images"].size(), 7u);
  std::map<long long, std::string> image_file;
  for (const auto& im : coco["images"]) image_file[im["id"].get<long long>()] = im["file_name"];
  std::set<int> categories;
  for (const auto& c : coco["categories"]) categories.insert(c["id"].get<int>());
  std::map<long long, int> per_image;
  for (const auto& a : coco["annotations"]) {
    const long long image = a["image_id"];
    ASSERT_TRUE(image_file.count(image));
    const int category = a["category_id"];
    ASSERT_TRUE(categories.count(category));
    ++per_image[image];
    const std::string rgb = image_file[image];
    const std::string mask_file = "mask/" + rgb.substr(4);  // rgb/<stamp>.png -> mask/<stamp>.png
    const perception::DecodedImage mask = perception::read_image_file(out / mask_file);
    const int h = a["segmentation"]["size"][0], w = a["segmentation"]["size"][1];
    ASSERT_EQ(h, mask.height);
    ASSERT_EQ(w, mask.width);
    std::vector<std::uint8_t> decoded(static_cast<std::size_t>(w) * h, 0);  // column-major
    std::size_t at = 0;
    bool inside = false;
    for (const auto& c : a["segmentation"]["counts"]) {
      const std::size_t n = c.get<std::size_t>();
      ASSERT_LE(at + n, decoded.size());
      if (inside) std::fill_n(decoded.begin() + static_cast<std::ptrdiff_t>(at), n, 1);
      at += n, inside = !inside;
    }
    EXPECT_EQ(at, decoded.size());
    long long area = 0, mismatches = 0;
    int u0 = w, v0 = h, u1 = -1, v1 = -1;
    for (int u = 0; u < w; ++u)
      for (int v = 0; v < h; ++v) {
        const bool in_rle = decoded[static_cast<std::size_t>(u) * h + v] != 0;
        const bool in_mask = mask.samples16[static_cast<std::size_t>(v) * w + u] == category;
        mismatches += in_rle != in_mask;
        if (in_rle) ++area, u0 = std::min(u0, u), v0 = std::min(v0, v), u1 = std::max(u1, u), v1 = std::max(v1, v);
      }
    EXPECT_EQ(mismatches, 0) << "category " << category << " in " << rgb;
    EXPECT_EQ(a["area"].get<long long>(), area);
    EXPECT_EQ(a["bbox"], nlohmann::json::array({u0, v0, u1 - u0 + 1, v1 - v0 + 1}));
  }
  EXPECT_EQ(per_image.size(), 7u);
  fs::remove_all(out);
}

TEST(FootageLabels, TheSameSeedGivesByteIdenticalLabels) {
  const fs::path a = temp("a"), b = temp("b");
  scenarios::run_scenario(short_table_scenario(), {a, true, false, std::nullopt});
  scenarios::run_scenario(short_table_scenario(), {b, true, false, std::nullopt});
  for (const char* f : {"labels.jsonl", "groundtruth.txt", "instances.json", "coco_instances.json"}) EXPECT_EQ(read(a / f), read(b / f)) << f;
  std::size_t masks = 0;
  for (const auto& e : fs::directory_iterator(a / "mask")) {
    EXPECT_EQ(read(e.path()), read(b / "mask" / e.path().filename())) << e.path().filename();
    ++masks;
  }
  EXPECT_EQ(masks, 7u);
  fs::remove_all(a);
  fs::remove_all(b);
}

// Each label set alone writes its own files, the same bytes as a recording of all of them (the PNGs the
// same pixels), and nothing of the others; a list that names no set, an unknown one or bop without tum
// is refused naming it.
TEST(FootageLabels, EachLabelSetWritesItsFilesAndOnlyThose) {
  const fs::path all = temp("sets_all");
  ASSERT_TRUE(scenarios::run_scenario(short_table_scenario(), {all, true}).error.empty());
  const auto pixels = [](const fs::path& png) { return perception::read_image_file(png).samples8; };
  const auto same_files = [&](const fs::path& a, const fs::path& b, bool png) {
    std::size_t n = 0;
    for (const auto& e : fs::recursive_directory_iterator(a)) {
      if (!e.is_regular_file()) continue;
      const fs::path rel = fs::relative(e.path(), a);
      ASSERT_TRUE(fs::exists(b / rel)) << rel;
      if (png && e.path().extension() == ".png") {
        EXPECT_EQ(pixels(e.path()), pixels(b / rel)) << rel;
      } else {
        EXPECT_EQ(read(e.path()), read(b / rel)) << rel;
      }
      ++n;
    }
    EXPECT_GT(n, 0u) << a;
  };
  struct Case {
    const char* list;
    std::vector<const char*> present, absent;
  };
  const Case cases[] = {
      {"tum", {"rgb", "depth", "rgb.txt", "associations.txt", "camera.yaml"}, {"preview.avi", "labels.jsonl", "mask", "mask_full", "coco_instances.json", "bop"}},
      {"tum,previews", {"rgb", "preview.avi"}, {"labels.jsonl", "mask_preview.avi"}},
      {"masks", {"mask", "labels.jsonl", "groundtruth.txt", "instances.json", "snapshot_mask.png"}, {"rgb", "mask_full", "coco_instances.json", "bop", "mask_preview.avi"}},
      {"full_masks", {"mask_full", "labels.jsonl"}, {"rgb", "mask", "coco_instances.json", "bop"}},
      {"coco", {"coco_instances.json", "labels.jsonl"}, {"rgb", "mask", "mask_full", "bop"}},
      {"tum,bop", {"rgb", "bop"}, {"mask", "mask_full", "coco_instances.json"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.list);
    const fs::path out = temp(std::string("sets_") + c.list);
    scenarios::RunOptions opt(out, true);
    opt.labels = scenarios::RecordLabels::parse(c.list);
    ASSERT_TRUE(scenarios::run_scenario(short_table_scenario(), opt).error.empty());
    for (const char* f : c.present) EXPECT_TRUE(fs::exists(out / f)) << f;
    for (const char* f : c.absent) EXPECT_FALSE(fs::exists(out / f)) << f;
    for (const char* dir : {"rgb", "depth", "mask", "mask_full", "bop"})
      if (fs::exists(out / dir)) same_files(out / dir, all / dir, true);
    if (opt.labels.tum) {
      EXPECT_EQ(read(out / "rgb.txt"), read(all / "rgb.txt"));
    }
    if (fs::exists(out / "labels.jsonl")) {
      EXPECT_EQ(read(out / "groundtruth.txt"), read(all / "groundtruth.txt"));
      const auto lines = jsonl(out / "labels.jsonl"), full = jsonl(all / "labels.jsonl");
      ASSERT_EQ(lines.size(), full.size());
      for (std::size_t i = 0; i < lines.size(); ++i) {
        EXPECT_EQ(lines[i].contains("mask"), opt.labels.masks);
        EXPECT_EQ(lines[i].contains("rgb"), opt.labels.tum);
        ASSERT_EQ(lines[i]["objects"].size(), full[i]["objects"].size());
        for (std::size_t o = 0; o < lines[i]["objects"].size(); ++o) {
          const auto& mine = lines[i]["objects"][o];
          EXPECT_EQ(mine["bbox"], full[i]["objects"][o]["bbox"]);
          EXPECT_EQ(mine.contains("mask_full"), opt.labels.full_masks);
          if (mine.contains("pixels_full")) {
            EXPECT_EQ(mine["pixels_full"], full[i]["objects"][o]["pixels_full"]);
          }
        }
      }
    }
    if (opt.labels.coco) {
      const auto mine = nlohmann::json::parse(read(out / "coco_instances.json")), theirs = nlohmann::json::parse(read(all / "coco_instances.json"));
      EXPECT_EQ(mine["annotations"], theirs["annotations"]);
    }
    fs::remove_all(out);
  }
  fs::remove_all(all);

  EXPECT_EQ(scenarios::RecordLabels::parse("all").to_string(), "tum,masks,full_masks,coco,bop,previews");
  EXPECT_EQ(scenarios::RecordLabels::parse("coco,masks").to_string(), "masks,coco");
  for (const char* bad : {"", ",", "mask", "tum,,coco", "bop"}) {
    try {
      scenarios::RecordLabels::parse(bad);
      ADD_FAILURE() << "'" << bad << "' was taken";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_TRUE(what.find("tum") != std::string::npos) << what;
    }
  }
}

TEST(FootageLabels, TumTrajectoryReaderRejectsBadLinesWithTheirLine) {
  const auto ok = perception::parse_tum_trajectory("# comment\n\n1.5 0 0 1 0 0 0 1\n", "gt.txt");
  ASSERT_EQ(ok.size(), 1u);
  EXPECT_EQ(ok[0].line, 3);
  EXPECT_DOUBLE_EQ(ok[0].position[2], 1.0);
  const auto message = [](const std::string& text) {
    try {
      perception::parse_tum_trajectory(text, "gt.txt");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n").find("gt.txt:2"), std::string::npos);
  EXPECT_NE(message("1 0 0 0 0 0 0 2\n").find("quaternion"), std::string::npos);
  EXPECT_NE(message("1 0 0 x 0 0 0 1\n").find("gt.txt:1"), std::string::npos);
}

TEST(FootageLabels, CardRunsLabelEachCardWithItsProjectedFace) {
  const fs::path out = temp("cards");
  scenarios::ScenarioOverrides o;
  o.settings = {"duration=1", "task.layouts=3"};
  const scenarios::Report r =
      scenarios::run_scenario(scenarios::load_scenario(kSource / "scenarios/card_recognition.yaml", o), {out, true, false, std::nullopt});
  ASSERT_TRUE(r.error.empty()) << r.error;
  int checked = 0;
  for (const auto& L : jsonl(out / "labels.jsonl")) {
    ASSERT_TRUE(L.contains("cards"));
    std::map<int, nlohmann::json> object;
    for (const auto& ob : L["objects"]) object[ob["id"].get<int>()] = ob;
    for (const auto& c : L["cards"]) {
      const long long visible = c["visible_pixels"];
      if (visible == 0) continue;
      ASSERT_TRUE(object.count(c["id"].get<int>())) << c["label"];
      EXPECT_EQ(object[c["id"].get<int>()]["pixels"].get<long long>(), visible);
      // The projected face (shoelace area) covers the card's visible pixels: an unoccluded card's mask is its face.
      double area = 0;
      const auto& q = c["corners_px"];
      for (int i = 0; i < 4; ++i)
        area += q[i][0].get<double>() * q[(i + 1) % 4][1].get<double>() - q[(i + 1) % 4][0].get<double>() * q[i][1].get<double>();
      area = std::abs(area) / 2;
      EXPECT_NEAR(visible / area, 1.0, 0.06) << c["label"] << " in frame " << L["index"];
      const auto& box = object[c["id"].get<int>()]["bbox"];
      const double cu = c["centre_px"][0], cv = c["centre_px"][1];
      EXPECT_GT(cu, box[0].get<double>());
      EXPECT_LT(cu, box[0].get<double>() + box[2].get<double>());
      EXPECT_GT(cv, box[1].get<double>());
      EXPECT_LT(cv, box[1].get<double>() + box[3].get<double>());
      ++checked;
    }
  }
  EXPECT_GE(checked, 9);  // three layouts of three to four cards, each seen at least once
  fs::remove_all(out);
}

TEST(FootageLabels, SqueezeRunsLabelTheObjectsCompressionAndClass) {
  const fs::path out = temp("squeeze");
  scenarios::ScenarioOverrides o;
  o.settings = {"duration=2"};
  scenarios::Scenario sc = scenarios::load_scenario(kSource / "scenarios/squeeze_elastic.yaml", o);
  sc.criteria.clear();
  const scenarios::Report r = scenarios::run_scenario(sc, {out, true, false, std::nullopt});
  ASSERT_TRUE(r.error.empty()) << r.error;
  const auto labels = jsonl(out / "labels.jsonl");
  ASSERT_GT(labels.size(), 30u);
  double most = 0;
  for (const auto& L : labels) {
    ASSERT_TRUE(L.contains("task"));
    const auto& t = L["task"];
    EXPECT_EQ(t["material"], "elastic");
    const double c = t["compression_pct"];
    EXPECT_NEAR(c, 100.0 * (1.0 - t["object_length_mm"].get<double>() / t["object_rest_length_mm"].get<double>()), 1e-9);
    most = std::max(most, c);
    // The object's slices are instances, and the camera sees the object.
    std::set<int> seen;
    for (const auto& ob : L["objects"]) seen.insert(ob["id"].get<int>());
    ASSERT_GE(t["object_instances"].size(), 2u);
    long long object_pixels = 0;
    for (const auto& id : t["object_instances"])
      for (const auto& ob : L["objects"])
        if (ob["id"] == id) object_pixels += ob["pixels"].get<long long>();
    EXPECT_GT(object_pixels, 500) << "frame " << L["index"];
  }
  EXPECT_NEAR(labels.front()["task"]["compression_pct"].get<double>(), 0.0, 0.5);
  EXPECT_GT(most, 1.0);  // the hand has squeezed within 2 s
  fs::remove_all(out);
}

TEST(FootageLabels, GestureRendersCarryTheFingersShownAndTheHandsMask) {
  const fs::path out = temp("gesture");
  scenarios::ScenarioOverrides o;
  o.settings = {"task.renders=6"};
  scenarios::Scenario sc = scenarios::load_scenario(kSource / "scenarios/gesture_counting.yaml", o);
  sc.criteria.clear();
  const scenarios::Report r = scenarios::run_scenario(sc, {out, true, false, std::nullopt});
  ASSERT_TRUE(r.error.empty()) << r.error;
  const fs::path renders = out / "gesture_renders";
  const auto labels = jsonl(renders / "labels.jsonl");
  ASSERT_EQ(labels.size(), 6u);
  // The truth the task scores against (gesture_renders.csv: render,true_k,...).
  std::istringstream csv(read(out / "gesture_renders.csv"));
  std::string row;
  std::getline(csv, row);
  for (const auto& L : labels) {
    ASSERT_TRUE(std::getline(csv, row));
    const int true_k = std::stoi(row.substr(row.find(',') + 1));
    EXPECT_EQ(L["task"]["fingers_shown"].get<int>(), true_k);
    EXPECT_TRUE(fs::exists(renders / L["rgb"].get<std::string>()));
    const perception::DecodedImage mask = perception::read_image_file(renders / L["mask"].get<std::string>());
    long long hand_pixels = 0, listed = 0;
    std::set<int> hand_ids;
    for (const auto& ob : L["objects"])
      if (ob["name"].get<std::string>().rfind("operator_", 0) == 0) hand_ids.insert(ob["id"].get<int>()), listed += ob["pixels"].get<long long>();
    for (std::uint16_t id : mask.samples16) hand_pixels += hand_ids.count(id);
    EXPECT_GT(hand_pixels, 5000) << "render " << L["index"];  // the hand fills a good part of the webcam's view
    EXPECT_EQ(hand_pixels, listed);
  }
  EXPECT_EQ(r.outputs.at("gesture_render_labels"), "gesture_renders/labels.jsonl");
  fs::remove_all(out);
}

TEST(FootageLabels, PickAndPlaceFramesCarryTheManipulatorsTrueState) {
  const fs::path out = temp("pick");
  scenarios::ScenarioOverrides o;
  o.settings = {"duration=1"};
  scenarios::Scenario sc = scenarios::load_scenario(kSource / "scenarios/pick_and_place.yaml", o);
  sc.criteria.clear();
  const scenarios::Report r = scenarios::run_scenario(sc, {out, true, false, std::nullopt});
  ASSERT_TRUE(r.error.empty()) << r.error;
  const auto labels = jsonl(out / "labels.jsonl");
  ASSERT_GE(labels.size(), 10u);  // 10 Hz over 1 s
  sim::MujocoWorld world(sc.model);
  const mjModel* m = world.model();
  for (const auto& L : labels) {
    ASSERT_TRUE(L.contains("task")) << L["index"];
    const auto& arm = L["task"]["manipulator"];
    ASSERT_EQ(arm["axes"].size(), 3u);
    for (int i = 0; i < 3; ++i) {
      const auto& a = arm["axes"][i];
      // Travel within the rail's range; chamber pressures between vacuum and the supply's order.
      const int j = mj_name2id(m, mjOBJ_JOINT, (std::string("rail_") + "abc"[i]).c_str());
      ASSERT_GE(j, 0);
      EXPECT_GE(a["travel_m"].get<double>(), -1e-3);
      EXPECT_LE(a["travel_m"].get<double>(), m->jnt_range[2 * j + 1] - m->jnt_range[2 * j] + 1e-3);
      for (const auto& p : a["chamber_pressures_pa"]) {
        EXPECT_GT(p.get<double>(), 0.5e5);
        EXPECT_LT(p.get<double>(), 10e5);
      }
    }
    ASSERT_EQ(arm["tool_point_m"].size(), 3u);
    EXPECT_TRUE(arm["suction_holds"].is_null());  // nothing is picked in the first second
  }
  fs::remove_all(out);
}

// The BOP format as published (bop_toolkit's docs/bop_datasets_format.md): scene_camera.json (cam_K row-major,
// depth_scale = mm per depth unit, cam_R_w2c / cam_t_w2c in mm), scene_gt.json (cam_R_m2c, cam_t_m2c mm,
// obj_id), scene_gt_info.json (bbox_obj, bbox_visib, px_count_all / valid / visib, visib_fract), masks
// mask/ and mask_visib/ as IMID_GTID.png, rgb/ and depth/ as IMID.png, models/models_info.json.
TEST(FootageLabels, BopSceneAgreesWithItsMasksDepthAndPoses) {
  const fs::path out = temp("bop");
  const scenarios::Report r = scenarios::run_scenario(short_table_scenario(), {out, true, false, std::nullopt});
  ASSERT_TRUE(r.error.empty()) << r.error;
  const fs::path scene = out / "bop" / "train" / "000000";
  const auto cameras = nlohmann::json::parse(read(scene / "scene_camera.json"));
  const auto gt = nlohmann::json::parse(read(scene / "scene_gt.json"));
  const auto info = nlohmann::json::parse(read(scene / "scene_gt_info.json"));
  const auto models = nlohmann::json::parse(read(out / "bop" / "models" / "models_info.json"));
  const auto poses = perception::parse_tum_trajectory(read(out / "groundtruth.txt"), "groundtruth.txt");
  ASSERT_EQ(gt.size(), 7u);
  ASSERT_EQ(cameras.size(), 7u);
  EXPECT_DOUBLE_EQ(models["3"]["diameter"].get<double>(), 100.0);  // the ball: a sphere of radius 50 mm
  char name[64];  // room for any two ints: -Wformat-truncation at -O1
  for (int im = 0; im < 7; ++im) {
    const std::string key = std::to_string(im);
    const auto& cam = cameras[key];
    const auto& K = cam["cam_K"];
    // cam_R_w2c, cam_t_w2c: the inverse of the trajectory's camera pose.
    double rc[9];
    quaternion_matrix(poses[im].quaternion, rc);
    for (int i = 0; i < 3; ++i) {
      double t = 0;
      for (int j = 0; j < 3; ++j) {
        EXPECT_NEAR(cam["cam_R_w2c"][3 * i + j].get<double>(), rc[3 * j + i], 1e-6);
        t -= rc[3 * j + i] * poses[im].position[j];
      }
      EXPECT_NEAR(cam["cam_t_w2c"][i].get<double>(), 1e3 * t, 1e-3);
    }
    std::snprintf(name, sizeof name, "%06d.png", im);
    const perception::DecodedImage depth = perception::read_image_file(scene / "depth" / name);
    ASSERT_EQ(depth.bits, 16);
    ASSERT_TRUE(fs::exists(scene / "rgb" / name));
    ASSERT_EQ(gt[key].size(), info[key].size());
    for (std::size_t g = 0; g < gt[key].size(); ++g) {
      std::snprintf(name, sizeof name, "%06d_%06zu.png", im, g);
      const perception::DecodedImage full = perception::read_image_file(scene / "mask" / name);
      const perception::DecodedImage visib = perception::read_image_file(scene / "mask_visib" / name);
      long long all = 0, visible = 0, valid = 0, outside = 0;
      double su = 0, sv = 0;
      for (std::size_t i = 0; i < full.samples8.size(); ++i) {
        all += full.samples8[i] != 0;
        if (visib.samples8[i] == 0) continue;
        ++visible, valid += depth.samples16[i] != 0, outside += full.samples8[i] == 0;
        su += static_cast<double>(i % visib.width), sv += static_cast<double>(i / visib.width);
      }
      const auto& in = info[key][g];
      EXPECT_EQ(in["px_count_all"].get<long long>(), all);
      EXPECT_EQ(in["px_count_visib"].get<long long>(), visible);
      EXPECT_EQ(in["px_count_valid"].get<long long>(), valid);
      EXPECT_EQ(outside, 0);
      EXPECT_DOUBLE_EQ(in["visib_fract"].get<double>(), static_cast<double>(visible) / static_cast<double>(all));
      ASSERT_TRUE(models.contains(std::to_string(gt[key][g]["obj_id"].get<int>())));
      if (gt[key][g]["obj_id"] == 3) {  // the ball: its centre projected by cam_K lands on its visible mask's centroid
        const auto& t = gt[key][g]["cam_t_m2c"];
        const double u = K[0].get<double>() * t[0].get<double>() / t[2].get<double>() + K[2].get<double>();
        const double v = K[4].get<double>() * t[1].get<double>() / t[2].get<double>() + K[5].get<double>();
        EXPECT_NEAR(u, su / visible, 1.0);
        EXPECT_NEAR(v, sv / visible, 1.0);
        // Its depth: the sensor's mean over the mask (depth_scale mm per unit) near the centre's distance less the radius.
        double dsum = 0;
        long long dn = 0;
        for (std::size_t i = 0; i < visib.samples8.size(); ++i)
          if (visib.samples8[i] && depth.samples16[i]) dsum += depth.samples16[i] * cam["depth_scale"].get<double>(), ++dn;
        EXPECT_NEAR(dsum / dn, t[2].get<double>() - 50.0 * 2.0 / 3.0, 15.0);  // a sphere's mean visible depth: z - 2r/3
      }
    }
  }
  fs::remove_all(out);
}

namespace {

// A binary little-endian PLY as BOP's toolkit reads it: float x y z nx ny nz, uchar red green blue, faces as
// uchar-counted int lists. Written from the PLY format, not from the writer.
struct Ply {
  std::vector<std::array<float, 6>> vertices;  // x y z nx ny nz
  std::vector<std::array<int, 3>> faces;
};
Ply read_ply(const fs::path& path) {
  const std::string bytes = read(path);
  const std::size_t end = bytes.find("end_header\n");
  EXPECT_NE(end, std::string::npos) << path;
  std::istringstream header(bytes.substr(0, end));
  std::string line, properties;
  std::size_t vertices = 0, faces = 0;
  std::getline(header, line);
  EXPECT_EQ(line, "ply");
  while (std::getline(header, line)) {
    std::istringstream words(line);
    std::string word, kind;
    words >> word;
    if (word == "format") {
      EXPECT_EQ(line, "format binary_little_endian 1.0");
    }
    if (word == "element") {
      words >> kind;
      (kind == "vertex" ? vertices : faces) = std::stoul(line.substr(line.rfind(' ') + 1));
    }
    if (word == "property") properties += line.substr(9) + ";";
  }
  EXPECT_EQ(properties, "float x;float y;float z;float nx;float ny;float nz;uchar red;uchar green;uchar blue;list uchar int vertex_indices;");
  Ply ply;
  const char* p = bytes.data() + end + 11;
  EXPECT_EQ(bytes.size(), end + 11 + vertices * 27 + faces * 13) << path;
  for (std::size_t v = 0; v < vertices; ++v, p += 27) {
    std::array<float, 6> x;
    std::memcpy(x.data(), p, 24);
    ply.vertices.push_back(x);
  }
  for (std::size_t f = 0; f < faces; ++f, p += 13) {
    EXPECT_EQ(static_cast<unsigned char>(*p), 3u);
    std::array<int, 3> t;
    std::memcpy(t.data(), p + 1, 12);
    ply.faces.push_back(t);
  }
  return ply;
}

}  // namespace

TEST(FootageLabels, BopObjectModelsAreTheGeomsSurfacesInThePosesFrames) {
  const fs::path out = temp("bop_models");
  const scenarios::Scenario sc = short_table_scenario();
  const scenarios::Report r = scenarios::run_scenario(sc, {out, true, false, std::nullopt});
  ASSERT_TRUE(r.error.empty()) << r.error;
  const fs::path models = out / "bop" / "models";
  const auto info = nlohmann::json::parse(read(models / "models_info.json"));
  const std::map<int, double> volumes = {{1, 120.0 * 90 * 120}, {2, M_PI * 33 * 33 * 120}, {3, 4.0 / 3 * M_PI * 50 * 50 * 50}};
  std::map<int, Ply> meshes;
  char name[64];
  for (const auto& [key, box] : info.items()) {
    const int id = std::stoi(key);
    std::snprintf(name, sizeof name, "obj_%06d.ply", id);
    ASSERT_TRUE(fs::exists(models / name)) << name;  // camera_table has no infinite plane
    Ply ply = read_ply(models / name);
    ASSERT_FALSE(ply.faces.empty()) << name;
    // The box of models_info.json (mm, the same frame), unit normals, indices in range.
    double lo[3] = {1e30, 1e30, 1e30}, hi[3] = {-1e30, -1e30, -1e30};
    for (const auto& v : ply.vertices) {
      for (int i = 0; i < 3; ++i) lo[i] = std::min<double>(lo[i], v[i]), hi[i] = std::max<double>(hi[i], v[i]);
      EXPECT_NEAR(std::hypot(v[3], v[4], v[5]), 1.0, 1e-5) << name;
    }
    const char* axis[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(lo[i], box[std::string("min_") + axis[i]].get<double>(), 0.05) << name;
      EXPECT_NEAR(hi[i] - lo[i], box[std::string("size_") + axis[i]].get<double>(), 0.05) << name;
    }
    double volume = 0;  // divergence theorem: positive when the faces wind counter-clockwise seen from outside
    for (const auto& f : ply.faces) {
      for (int i : f) ASSERT_TRUE(i >= 0 && i < static_cast<int>(ply.vertices.size())) << name;
      const auto& a = ply.vertices[f[0]];
      const auto& b = ply.vertices[f[1]];
      const auto& c = ply.vertices[f[2]];
      volume += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6;
    }
    if (volumes.count(id)) {
      EXPECT_NEAR(volume / volumes.at(id), 1.0, 0.01) << name;
    }
    if (box["size_z"].get<double>() > 0) {
      EXPECT_GT(volume, 0) << name;
    }
    meshes[id] = std::move(ply);
  }
  EXPECT_EQ(meshes.size(), info.size());

  // The last image: each object's mesh placed by cam_R_m2c / cam_t_m2c and projected by cam_K covers its
  // full mask, pixel centres at integer coordinates, to within the mask's border pixels.
  const fs::path scene = out / "bop" / "train" / "000000";
  const auto gt = nlohmann::json::parse(read(scene / "scene_gt.json"));
  const auto cameras = nlohmann::json::parse(read(scene / "scene_camera.json"));
  const std::string image = std::to_string(gt.size() - 1);
  const auto& K = cameras[image]["cam_K"];
  int checked = 0;
  for (std::size_t g = 0; g < gt[image].size(); ++g) {
    const auto& o = gt[image][g];
    const int id = o["obj_id"];
    if (!volumes.count(id)) continue;
    std::snprintf(name, sizeof name, "%06d_%06zu.png", static_cast<int>(gt.size() - 1), g);
    const perception::DecodedImage full = perception::read_image_file(scene / "mask" / name);
    const int w = full.width, h = full.height;
    std::vector<std::array<double, 2>> uv;
    for (const auto& v : meshes[id].vertices) {
      double c[3];
      for (int i = 0; i < 3; ++i)
        c[i] = o["cam_t_m2c"][i].get<double>() + o["cam_R_m2c"][3 * i].get<double>() * v[0] +
               o["cam_R_m2c"][3 * i + 1].get<double>() * v[1] + o["cam_R_m2c"][3 * i + 2].get<double>() * v[2];
      uv.push_back({K[0].get<double>() * c[0] / c[2] + K[2].get<double>(), K[4].get<double>() * c[1] / c[2] + K[5].get<double>()});
    }
    std::vector<std::uint8_t> drawn(static_cast<std::size_t>(w) * h, 0);
    for (const auto& f : meshes[id].faces) {
      const auto &a = uv[f[0]], &b = uv[f[1]], &c = uv[f[2]];
      const auto edge = [](const std::array<double, 2>& p, const std::array<double, 2>& q, double x, double y) {
        return (q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0]);
      };
      const int u0 = std::max(0, static_cast<int>(std::floor(std::min({a[0], b[0], c[0]})))), u1 = std::min(w - 1, static_cast<int>(std::ceil(std::max({a[0], b[0], c[0]}))));
      const int v0 = std::max(0, static_cast<int>(std::floor(std::min({a[1], b[1], c[1]})))), v1 = std::min(h - 1, static_cast<int>(std::ceil(std::max({a[1], b[1], c[1]}))));
      for (int v = v0; v <= v1; ++v)
        for (int u = u0; u <= u1; ++u) {
          const double e0 = edge(a, b, u, v), e1 = edge(b, c, u, v), e2 = edge(c, a, u, v);
          if ((e0 >= 0 && e1 >= 0 && e2 >= 0) || (e0 <= 0 && e1 <= 0 && e2 <= 0)) drawn[static_cast<std::size_t>(v) * w + u] = 1;
        }
    }
    long long inside = 0, off = 0;
    for (int v = 1; v + 1 < h; ++v)
      for (int u = 1; u + 1 < w; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * w + u;
        const bool in_mask = full.samples8[i] != 0;
        inside += in_mask;
        if (in_mask == (drawn[i] != 0)) continue;
        bool border = false;  // the projection has both values in the pixel's 3x3 neighbourhood
        for (int dv = -1; dv <= 1; ++dv)
          for (int du = -1; du <= 1; ++du) border |= (drawn[i + dv * w + du] != 0) != (drawn[i] != 0);
        off += !border;
      }
    EXPECT_GT(inside, 200) << "obj " << id;
    EXPECT_EQ(off, 0) << "obj " << id << ": " << off << " pixels of the mask and the projected mesh differ beyond its border";
    ++checked;
  }
  EXPECT_EQ(checked, 3);
  fs::remove_all(out);
}

TEST(Dataset, ASweepBecomesOneDatasetThatResumesWithoutRedoingRuns) {
  const fs::path dir = temp("dataset");
  fs::create_directories(dir);
  {
    std::ofstream(dir / "table.yaml") << "name: table_dataset\nscenario: " << (kSource / "scenarios/camera_table.yaml").string()
                                      << "\nset:\n  duration: 0.2\nseeds: 6\n";
  }
  const scenarios::Sweep sweep = scenarios::load_sweep(dir / "table.yaml");
  scenarios::DatasetOptions o;
  o.frames = 20;  // three runs of 7 frames
  o.val_fraction = 0.5;
  o.sweep.out_dir = dir / "out";
  o.sweep.jobs = 2;
  o.sweep.quiet = true;
  o.sweep.executable = TWINRIG_BINARY;
  const scenarios::DatasetTally t = scenarios::make_dataset(sweep, o);
  ASSERT_TRUE(t.assembled);
  EXPECT_EQ(t.runs, 3u);
  EXPECT_EQ(t.sweep.executed, 3u);
  EXPECT_EQ(t.frames, 21u);
  EXPECT_EQ(t.train_frames + t.val_frames, t.frames);

  const auto manifest = nlohmann::json::parse(read(o.sweep.out_dir / "manifest.json"));
  ASSERT_EQ(manifest["runs"].size(), 3u);
  std::size_t images = 0;
  for (const char* split : {"train", "val"}) {
    const auto coco = nlohmann::json::parse(read(o.sweep.out_dir / (std::string("coco_") + split + ".json")));
    std::set<long long> ids;
    for (const auto& im : coco["images"]) {
      EXPECT_TRUE(ids.insert(im["id"].get<long long>()).second);
      EXPECT_TRUE(fs::exists(o.sweep.out_dir / im["file_name"].get<std::string>())) << im["file_name"];
    }
    for (const auto& a : coco["annotations"]) EXPECT_TRUE(ids.count(a["image_id"].get<long long>()));
    images += coco["images"].size();
  }
  EXPECT_EQ(images, 21u);
  for (const auto& r : manifest["runs"]) {
    const fs::path scene = o.sweep.out_dir / r["bop_scene"].get<std::string>();
    EXPECT_TRUE(fs::exists(scene / "scene_gt.json")) << scene;
    EXPECT_EQ(nlohmann::json::parse(read(scene / "scene_gt.json")).size(), r["frames"].get<std::size_t>());
  }
  EXPECT_TRUE(fs::exists(o.sweep.out_dir / "preview.png"));
  EXPECT_TRUE(fs::exists(o.sweep.out_dir / "bop/models/models_info.json"));
  EXPECT_EQ(read(o.sweep.out_dir / "bop/models/obj_000003.ply"), read(o.sweep.out_dir / "runs" / manifest["runs"][0]["id"].get<std::string>() / "bop/models/obj_000003.ply"));

  // Again: nothing is run, and the dataset's files come out the same.
  const std::string manifest_text = read(o.sweep.out_dir / "manifest.json"), train = read(o.sweep.out_dir / "coco_train.json");
  const scenarios::DatasetTally again = scenarios::make_dataset(sweep, o);
  EXPECT_EQ(again.sweep.executed, 0u);
  EXPECT_EQ(again.sweep.resumed, 3u);
  EXPECT_EQ(read(o.sweep.out_dir / "manifest.json"), manifest_text);
  EXPECT_EQ(read(o.sweep.out_dir / "coco_train.json"), train);

  // A run that left no labels (here its scene's ground truth is gone) is named with what its outcome says.
  const std::string lost = manifest["runs"][1]["id"].get<std::string>();
  ASSERT_TRUE(fs::remove(o.sweep.out_dir / "runs" / lost / "bop/train/000000/scene_gt.json"));
  try {
    scenarios::make_dataset(sweep, o);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("1 of 3 runs left no labels: " + lost +
                                         " (no bop/train/000000/scene_gt.json, failed: criteria failed: frames.scored)"),
              std::string::npos)
        << e.what();
  }

  // Bad options are errors before anything runs.
  o.frames = 0;
  EXPECT_THROW(scenarios::make_dataset(sweep, o), scenarios::ScenarioError);
  o.frames = 1000;  // more than six runs of 7 frames give
  EXPECT_THROW(scenarios::make_dataset(sweep, o), scenarios::ScenarioError);
  o.frames = 5;
  o.val_fraction = 1.5;
  EXPECT_THROW(scenarios::make_dataset(sweep, o), scenarios::ScenarioError);
  fs::remove_all(dir);
}

namespace {

struct Point2 {
  double u, v;
};

// Convex hull (Andrew's monotone chain), counter-clockwise in image coordinates.
std::vector<Point2> convex_hull(std::vector<Point2> p) {
  std::sort(p.begin(), p.end(), [](const Point2& a, const Point2& b) { return a.u < b.u || (a.u == b.u && a.v < b.v); });
  const auto cross = [](const Point2& o, const Point2& a, const Point2& b) { return (a.u - o.u) * (b.v - o.v) - (a.v - o.v) * (b.u - o.u); };
  std::vector<Point2> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

// Signed distance of (u, v) to a convex polygon's border: negative inside.
double polygon_distance(const std::vector<Point2>& h, double u, double v) {
  double outside = -1e30, nearest = 1e30;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const Point2 a = h[i], b = h[(i + 1) % h.size()];
    const double ex = b.u - a.u, ey = b.v - a.v, len = std::hypot(ex, ey);
    outside = std::max(outside, (ex * (v - a.v) - ey * (u - a.u)) / len * -1.0);  // > 0 on the outer side (CCW)
    const double t = std::clamp(((u - a.u) * ex + (v - a.v) * ey) / (len * len), 0.0, 1.0);
    nearest = std::min(nearest, std::hypot(u - (a.u + t * ex), v - (a.v + t * ey)));
  }
  return outside > 0 ? nearest : -nearest;
}

}  // namespace

// The labels' pose of each object and the model's geometry, projected by the intrinsics, give its full
// mask to within a pixel at the border: the pose, the camera model and the masks agree.
TEST(FootageLabels, ProjectedPoseAndGeometryGiveTheMaskWithinAPixel) {
  const fs::path out = temp("roundtrip");
  const scenarios::Scenario sc = short_table_scenario();
  const scenarios::Report r = scenarios::run_scenario(sc, {out, true, false, std::nullopt});
  ASSERT_TRUE(r.error.empty()) << r.error;
  const perception::CameraIntrinsics& k = sc.camera.intrinsics;
  sim::MujocoWorld world(kSource / "models/camera_table.xml");
  const mjModel* m = world.model();
  const auto L = jsonl(out / "labels.jsonl").back();
  int checked = 0;
  for (const auto& o : L["objects"]) {
    const std::string name = o["name"];
    if (name != "block" && name != "can" && name != "ball") continue;
    const int g = mj_name2id(m, mjOBJ_GEOM, name.c_str());
    ASSERT_GE(g, 0);
    // Surface points of the geom in its body frame: a box's corners, a cylinder's rims, a sphere's Fibonacci points.
    std::vector<std::array<double, 3>> local;
    const mjtNum* s = m->geom_size + 3 * g;
    if (m->geom_type[g] == mjGEOM_BOX) {
      for (int c = 0; c < 8; ++c) local.push_back({(c & 1 ? 1 : -1) * s[0], (c & 2 ? 1 : -1) * s[1], (c & 4 ? 1 : -1) * s[2]});
    } else if (m->geom_type[g] == mjGEOM_CYLINDER) {
      for (int i = 0; i < 720; ++i)
        for (double z : {-s[1], s[1]}) local.push_back({s[0] * std::cos(i * M_PI / 360), s[0] * std::sin(i * M_PI / 360), z});
    } else {
      for (int i = 0; i < 20000; ++i) {
        const double z = 1 - 2 * (i + 0.5) / 20000, rho = std::sqrt(1 - z * z), phi = i * M_PI * (3 - std::sqrt(5.0));
        local.push_back({s[0] * rho * std::cos(phi), s[0] * rho * std::sin(phi), s[0] * z});
      }
    }
    double rg[9], rb[9];
    mju_quat2Mat(rg, m->geom_quat + 4 * g);
    const double q[4] = {o["q_cam"][0], o["q_cam"][1], o["q_cam"][2], o["q_cam"][3]};
    quaternion_matrix(q, rb);
    std::vector<Point2> image;
    for (const auto& x : local) {
      double b[3], c[3];
      for (int i = 0; i < 3; ++i) b[i] = m->geom_pos[3 * g + i] + rg[3 * i] * x[0] + rg[3 * i + 1] * x[1] + rg[3 * i + 2] * x[2];
      for (int i = 0; i < 3; ++i) c[i] = o["t_cam"][i].get<double>() + rb[3 * i] * b[0] + rb[3 * i + 1] * b[1] + rb[3 * i + 2] * b[2];
      image.push_back({k.fx * c[0] / c[2] + k.cx, k.fy * c[1] / c[2] + k.cy});
    }
    const std::vector<Point2> hull = convex_hull(image);
    const perception::DecodedImage full = perception::read_image_file(out / o["mask_full"].get<std::string>());
    long long off = 0, border = 0;
    double worst = 0;
    for (int v = 0; v < full.height; ++v)
      for (int u = 0; u < full.width; ++u) {
        const double d = polygon_distance(hull, u, v);  // pixel centres at integer coordinates
        const bool in_mask = full.samples8[static_cast<std::size_t>(v) * full.width + u] != 0;
        if (std::abs(d) <= 1.0) ++border;
        if (in_mask != (d < 0)) {
          worst = std::max(worst, std::abs(d));
          off += std::abs(d) > 1.0;
        }
      }
    EXPECT_EQ(off, 0) << name << ": " << off << " pixels disagree by more than 1 px (worst " << worst << " px)";
    EXPECT_GT(border, 50) << name;
    std::cout << name << ": " << border << " border pixels, the mask and the projection differ by at most " << worst << " px\n";
    ++checked;
  }
  EXPECT_EQ(checked, 3);
  fs::remove_all(out);
}

}  // namespace footage_labels_test
