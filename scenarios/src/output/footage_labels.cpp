#include "footage_labels.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "instance_mesh.hpp"
#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/perception/file_writer.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/perception/mask_png.hpp"
#include "twinrig/perception/random.hpp"
#include "twinrig/perception/tum_dataset.hpp"
#include "twinrig/sim/card_layout.hpp"

namespace twinrig::scenarios {
namespace fs = std::filesystem;
namespace {

std::string name_or(const mjModel& m, mjtObj type, int id, const char* fallback) {
  const char* n = mj_id2name(&m, type, id);
  return n && *n ? std::string(n) : std::string(fallback) + std::to_string(id);
}

// Rotation matrix (row-major, columns = rotated axes) to a unit quaternion x y z w with w >= 0.
void matrix_to_quaternion(const double r[9], double q[4]) {
  double wxyz[4];
  mju_mat2Quat(wxyz, r);
  const double s = wxyz[0] < 0 ? -1.0 : 1.0;
  q[0] = s * wxyz[1], q[1] = s * wxyz[2], q[2] = s * wxyz[3], q[3] = s * wxyz[0];
}

std::string fixed(double x, int digits) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

// COCO's uncompressed RLE of every instance of a mask: run lengths over the pixels in column-major
// order (down each column, columns left to right), alternating, starting with a run of pixels not in
// the instance (0 when the first pixel is). One pass: each change of id toggles the two ids' runs.
std::vector<std::vector<std::uint32_t>> coco_rle(const perception::Image<std::uint16_t>& mask, std::size_t ids) {
  const int w = mask.width, h = mask.height;
  std::vector<std::vector<std::uint32_t>> toggles(ids);  // positions where the instance starts or stops
  std::uint16_t previous = 0;
  std::uint32_t i = 0;
  for (int u = 0; u < w; ++u)
    for (int v = 0; v < h; ++v, ++i) {
      const std::uint16_t id = mask.at(u, v);
      if (id == previous) continue;
      if (previous != 0) toggles[previous].push_back(i);
      if (id != 0) toggles[id].push_back(i);
      previous = id;
    }
  if (previous != 0) toggles[previous].push_back(i);
  std::vector<std::vector<std::uint32_t>> rle(ids);
  for (std::size_t id = 1; id < ids; ++id) {
    if (toggles[id].empty()) continue;
    std::uint32_t at = 0;
    for (std::uint32_t t : toggles[id]) rle[id].push_back(t - at), at = t;
    rle[id].push_back(i - at);  // the last run: to the end (0 when the instance reaches it)
    if (rle[id].back() == 0) rle[id].pop_back();
  }
  return rle;
}

}  // namespace

void instance_colour(int id, std::uint8_t rgb[3]) {
  if (id == 0) {
    rgb[0] = rgb[1] = rgb[2] = 0;
    return;
  }
  const std::uint64_t h = perception::splitmix64(static_cast<std::uint64_t>(id));
  for (int c = 0; c < 3; ++c) rgb[c] = static_cast<std::uint8_t>(64 + ((h >> (8 * c)) & 0xFF) * 191 / 255);
}

Instances::Instances(const mjModel& m) : of_geom(m.ngeom, 0) {
  if (m.nbody + m.ngeom > 65535) throw std::runtime_error("the model has more than 65535 bodies and geoms: instance ids do not fit a 16-bit mask");
  std::vector<std::vector<int>> body_geoms(m.nbody);
  for (int g = 0; g < m.ngeom; ++g) body_geoms[m.geom_bodyid[g]].push_back(g);
  std::vector<bool> bone(m.nbody, false);
  for (int i = 0; i < m.nskinbone; ++i) bone[m.skin_bonebodyid[i]] = true;
  for (int b = 1; b < m.nbody; ++b)
    if (!body_geoms[b].empty()) entries.push_back({b, name_or(m, mjOBJ_BODY, b, "body"), false, b, body_geoms[b], bone[b]});
  for (int g = 0; g < m.ngeom; ++g) {
    if (m.geom_bodyid[g] == 0) {
      of_geom[g] = m.nbody + g;
      entries.push_back({m.nbody + g, name_or(m, mjOBJ_GEOM, g, "geom"), true, g, {g}, false});
    } else {
      of_geom[g] = m.geom_bodyid[g];
    }
  }
  entry_of.assign(m.nbody + m.ngeom, -1);
  for (std::size_t i = 0; i < entries.size(); ++i) entry_of[entries[i].id] = static_cast<int>(i);
}

ModelInfo model_info(const mjModel& m, const Instances::Entry& e) {
  double lo[3] = {1e30, 1e30, 1e30}, hi[3] = {-1e30, -1e30, -1e30};
  std::vector<std::array<double, 4>> spheres;  // centre and radius in the instance frame
  for (int g : e.geoms) {
    // The geom's local box (half sizes) by type; a plane of size 0 (infinite) counts as a point.
    const mjtNum* s = m.geom_size + 3 * g;
    double half[3] = {0, 0, 0};
    switch (m.geom_type[g]) {
      case mjGEOM_SPHERE: half[0] = half[1] = half[2] = s[0]; break;
      case mjGEOM_CAPSULE: half[0] = half[1] = s[0], half[2] = s[1] + s[0]; break;
      case mjGEOM_CYLINDER: half[0] = half[1] = s[0], half[2] = s[1]; break;
      case mjGEOM_PLANE: half[0] = s[0], half[1] = s[1]; break;
      case mjGEOM_BOX:
      case mjGEOM_ELLIPSOID: std::copy_n(s, 3, half); break;
      default: half[0] = half[1] = half[2] = m.geom_rbound[g]; break;  // meshes, height fields: the bounding sphere
    }
    // Its pose in the instance frame: the body's geoms by geom_pos / geom_quat, a world geom is its own frame.
    double pos[3] = {0, 0, 0}, mat[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    if (!e.world_geom) {
      std::copy_n(m.geom_pos + 3 * g, 3, pos);
      mju_quat2Mat(mat, m.geom_quat + 4 * g);
    }
    for (int c = 0; c < 8; ++c) {
      const double l[3] = {(c & 1 ? 1 : -1) * half[0], (c & 2 ? 1 : -1) * half[1], (c & 4 ? 1 : -1) * half[2]};
      for (int i = 0; i < 3; ++i) {
        const double x = pos[i] + mat[3 * i] * l[0] + mat[3 * i + 1] * l[1] + mat[3 * i + 2] * l[2];
        lo[i] = std::min(lo[i], x), hi[i] = std::max(hi[i], x);
      }
    }
    const double r = m.geom_type[g] == mjGEOM_PLANE ? std::hypot(half[0], half[1]) : m.geom_rbound[g];
    spheres.push_back({pos[0], pos[1], pos[2], r});
  }
  ModelInfo info;
  for (int i = 0; i < 3; ++i) info.min[i] = 1e3 * lo[i], info.size[i] = 1e3 * (hi[i] - lo[i]);
  for (const auto& a : spheres)
    for (const auto& b : spheres)
      info.diameter = std::max(info.diameter, 1e3 * (std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]) + a[3] + b[3]));
  return info;
}

FootageLabels::FootageLabels(fs::path folder, const sim::MujocoWorld& world, const std::string& camera_name, double rate_hz,
                             perception::FileWriter* writer, const RecordLabels& sets)
    : folder_(std::move(folder)), sets_(sets), instances_(*world.model()), cards_(sim::model_card_labels(world)), rate_hz_(rate_hz),
      own_writer_(writer ? nullptr : std::make_unique<perception::FileWriter>(false)),
      writer_(writer ? writer : own_writer_.get()) {
  std::error_code ec;
  for (const auto& [dir, chosen] : {std::pair{"mask", sets_.masks}, std::pair{"mask_full", sets_.full_masks}}) {
    if (!chosen) continue;
    fs::create_directories(folder_ / dir, ec);
    if (ec) throw std::runtime_error((folder_ / dir).string() + ": cannot create: " + ec.message());
  }
  nlohmann::ordered_json inst = nlohmann::ordered_json::array();
  for (const auto& e : instances_.entries)
    inst.push_back({{"id", e.id}, {"name", e.name}, {"kind", e.world_geom ? "geom" : "body"}, {"mujoco_id", e.object}});
  nlohmann::ordered_json doc;
  doc["mask_format"] = "16-bit PNG, value = instance id, 0 = no surface";
  doc["model"] = world.file().string();
  doc["camera"] = camera_name;
  doc["instances"] = inst;
  perception::atomic_write_file(folder_ / "instances.json", doc.dump(2) + "\n");
  // Appended a frame at a time and flushed: a killed run keeps every frame written before.
  labels_.open(folder_ / "labels.jsonl", std::ios::trunc);
  trajectory_.open(folder_ / "groundtruth.txt", std::ios::trunc);
  if (!labels_ || !trajectory_) throw std::runtime_error(folder_.string() + ": cannot write labels.jsonl / groundtruth.txt");
  if (sets_.bop) {
    bop_models_ = std::make_unique<nlohmann::ordered_json>(nlohmann::ordered_json::object());
    const fs::path models = folder_ / "bop" / "models";
    fs::create_directories(models, ec);
    if (ec) throw std::runtime_error(models.string() + ": cannot create: " + ec.message());
    for (const auto& e : instances_.entries) {
      if (e.skinned) continue;
      const ModelInfo i = model_info(*world.model(), e);
      (*bop_models_)[std::to_string(e.id)] = {{"diameter", i.diameter}, {"min_x", i.min[0]}, {"min_y", i.min[1]}, {"min_z", i.min[2]},
                                              {"size_x", i.size[0]},    {"size_y", i.size[1]}, {"size_z", i.size[2]}};
      // Its surface for BOP's pose-error metrics (none for an infinite plane).
      const TriangleMesh mesh = instance_mesh(*world.model(), e);
      if (!mesh.faces.empty()) perception::atomic_write_file(models / bop_model_file(e.id), ply_bytes(mesh));
    }
    bop_camera_ = std::make_unique<nlohmann::ordered_json>(nlohmann::ordered_json::object());
    bop_gt_ = std::make_unique<nlohmann::ordered_json>(nlohmann::ordered_json::object());
    bop_gt_info_ = std::make_unique<nlohmann::ordered_json>(nlohmann::ordered_json::object());
  }
  if (sets_.coco) {
    coco_images_.open(folder_ / "coco_images.partial.jsonl", std::ios::trunc);
    coco_annotations_.open(folder_ / "coco_annotations.partial.jsonl", std::ios::trunc);
    if (!coco_images_ || !coco_annotations_) throw std::runtime_error(folder_.string() + ": cannot write the COCO scratch files");
  }
  trajectory_ << "# ground truth trajectory of the colour camera (twinrig)\n"
              << "# timestamp tx ty tz qx qy qz qw\n";
}

FootageLabels::~FootageLabels() {
  try {
    close();
  } catch (const std::exception&) {
  }
}

void FootageLabels::write(const perception::RgbdFrame& frame, const sim::MujocoWorld& world, sim::SimulatedRgbdCamera& camera,
                          const nlohmann::ordered_json& task) {
  const std::string t = perception::tum_stamp(frame.timestamp);
  perception::DepthImage raw_in_metres;
  if (frame.depth_format != perception::DepthFormat::kMetres) raw_in_metres = perception::metric_depth(frame);
  write({frame.colour, camera.last_truth(), frame.intrinsics, frame.index, frame.timestamp, t, sets_.tum ? "rgb/" + t + ".png" : "",
         sets_.tum ? "depth/" + t + ".png" : "", frame.depth_format == perception::DepthFormat::kMetres ? &frame.depth_m : &raw_in_metres},
        world, camera.renderer(), task);
}

namespace {

// Pixel count and box of an instance's mask.
struct Extent {
  long long pixels = 0;
  int u0 = 1 << 30, v0 = 1 << 30, u1 = -1, v1 = -1;
  void add(int u, int v) { add_span(u, u + 1, v); }
  void add_span(int begin, int end, int v) {  // [begin, end) of row v
    pixels += end - begin;
    u0 = std::min(u0, begin), v0 = std::min(v0, v), u1 = std::max(u1, end - 1), v1 = std::max(v1, v);
  }
  nlohmann::ordered_json box() const { return {u0, v0, u1 - u0 + 1, v1 - v0 + 1}; }
};

void link_or_copy(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::remove(to, ec);
  fs::create_hard_link(from, to, ec);
  if (ec) fs::copy_file(from, to, fs::copy_options::overwrite_existing);  // another file system: a copy
}

}  // namespace

void FootageLabels::write(const LabelledFrame& frame, const sim::MujocoWorld& world, sim::RgbdRenderer& renderer,
                          const nlohmann::ordered_json& task) {
  if (closed_) throw std::runtime_error(folder_.string() + ": labels already closed");
  const sim::IdealFrame& truth = frame.truth;
  const int w = truth.geom_id.width, h = truth.geom_id.height;
  if (w != frame.colour.width || h != frame.colour.height)
    throw std::runtime_error(folder_.string() + ": labels need the frame's truth with geom ids");
  const mjModel& m = *world.model();
  const mjData& d = *world.data();
  const std::string& t = frame.stem;

  // What needs the world is worked out here; the files are the writer's (Files below).
  struct Files {
    perception::Image<std::uint16_t> mask;
    std::vector<int> full;                                   // the instances with a full mask
    std::vector<perception::MaskSpans> full_mask, visible;   // theirs
    std::vector<std::string> bop_gt_names;                   // of `full`'s instances with a BOP GT ("": none)
    perception::ColourImage colour;                          // for the preview
    std::string rgb, depth;                                  // footage files to link into bop/ ("": none)
    std::string im_id;
    std::string trajectory, labels, coco_image;
    std::vector<std::string> coco_annotations;
    nlohmann::ordered_json bop_camera, bop_gt, bop_info;
  };
  auto files = std::make_shared<Files>();
  Files& f = *files;

  // Instance mask and per-instance pixel count and box; BOP's valid (depth) pixels of each.
  std::vector<Extent> seen(m.nbody + m.ngeom);
  std::vector<long long> valid(seen.size(), 0);
  f.mask = perception::Image<std::uint16_t>(w, h);
  for (int v = 0; v < h; ++v) {
    const int* geom = &truth.geom_id.at(0, v);
    std::uint16_t* mask = &f.mask.at(0, v);
    for (int u = 0; u < w;) {  // a run of one geom at a time
      const int g = geom[u];
      const int begin = u;
      while (u < w && geom[u] == g) ++u;
      if (g < 0 || g >= m.ngeom) continue;
      const int id = instances_.of_geom[g];
      std::fill(mask + begin, mask + u, static_cast<std::uint16_t>(id));
      seen[id].add_span(begin, u, v);
      if (frame.depth_m) {
        const float* z = &frame.depth_m->at(0, v);
        valid[id] += std::count_if(z + begin, z + u, [](float d) { return d > 0; });
      }
    }
  }

  // Full masks of the visible instances (not of skin bones, seen only through their skin), a
  // coverage pass per kCoverageGroups of them, as spans; their visible masks' spans from the mask.
  std::vector<Extent> full(seen.size());
  std::vector<int> index_of(seen.size(), -1);
  std::vector<std::vector<int>> groups;
  for (const auto& e : instances_.entries) {
    if (seen[e.id].pixels == 0 || e.skinned || !(sets_.full_masks || sets_.bop)) continue;
    index_of[e.id] = static_cast<int>(f.full.size());
    f.full.push_back(e.id);
    groups.push_back(e.geoms);
  }
  f.full_mask.assign(f.full.size(), perception::MaskSpans(w, h));
  f.visible.assign(f.full.size(), perception::MaskSpans(w, h));
  constexpr int kPass = sim::RgbdRenderer::kCoverageGroups;
  perception::Image<std::uint32_t> covered;
  for (std::size_t first = 0; first < f.full.size(); first += kPass) {
    const std::size_t n = std::min<std::size_t>(kPass, groups.size() - first);
    renderer.render_coverage({groups.begin() + first, groups.begin() + first + n}, covered);
    std::vector<int> open(n, 0);
    for (int v = 0; v < h; ++v) {
      for (std::size_t k = 0; k < n; ++k) f.full_mask[first + k].start_row();
      std::uint32_t previous = 0;
      const std::uint32_t* row = &covered.at(0, v);
      for (int u = 0; u <= w; ++u) {
        const std::uint32_t bits = u < w ? row[u] : 0;
        for (std::uint32_t changed = bits ^ previous; changed != 0; changed &= changed - 1) {
          const int k = std::countr_zero(changed);
          if (bits >> k & 1u) open[k] = u;
          else f.full_mask[first + k].add(open[k], u);
        }
        previous = bits;
      }
    }
  }
  for (std::size_t i = 0; i < f.full.size(); ++i) {
    perception::MaskSpans& m = f.full_mask[i];
    m.finish();
    Extent& fe = full[f.full[i]];
    for (int v = 0; v < h; ++v)
      for (std::uint32_t j = m.row_begin[v]; j < m.row_begin[v + 1]; ++j) fe.add_span(m.spans[j].begin, m.spans[j].end, v);
  }
  for (int v = 0; v < h; ++v) {
    for (auto& m : f.visible) m.start_row();
    int previous = 0, open = 0;
    for (int u = 0; u <= w; ++u) {
      const int id = u < w ? f.mask.at(u, v) : 0;
      if (id == previous) continue;
      if (previous != 0 && index_of[previous] >= 0) f.visible[index_of[previous]].add(open, u);
      open = u, previous = id;
    }
  }
  for (auto& m : f.visible) m.finish();

  // Camera pose in the world, and each visible instance's pose in the camera frame.
  double r[9], p[3];
  renderer.camera_pose(r, p);
  double q[4];
  matrix_to_quaternion(r, q);
  f.trajectory = perception::tum_stamp(frame.timestamp);
  for (double x : p) f.trajectory += ' ' + fixed(x, 9);
  for (double x : q) f.trajectory += ' ' + fixed(x, 9);

  // BOP (frames with colour and depth files): image IMID = its order; a GT per visible instance with a full mask.
  const bool bop = sets_.bop && frame.depth_m && !frame.rgb.empty() && !frame.depth.empty();
  char im_id[16];
  std::snprintf(im_id, sizeof im_id, "%06d", bop_images_);
  f.im_id = im_id;
  f.bop_gt = nlohmann::ordered_json::array(), f.bop_info = nlohmann::ordered_json::array();
  if (bop) {
    f.rgb = frame.rgb, f.depth = frame.depth;
    const auto& k = frame.intrinsics;
    if (!bop_dataset_camera_)
      bop_dataset_camera_ = std::make_unique<nlohmann::ordered_json>(nlohmann::ordered_json{
          {"cx", k.cx}, {"cy", k.cy}, {"depth_scale", 1000.0 / perception::kTumDepthScale}, {"fx", k.fx}, {"fy", k.fy},
          {"height", k.height}, {"width", k.width}});
    double r_w2c[9], t_w2c[3];
    for (int i = 0; i < 3; ++i) {
      t_w2c[i] = 0;
      for (int j = 0; j < 3; ++j) r_w2c[3 * i + j] = r[3 * j + i], t_w2c[i] -= r[3 * j + i] * p[j];
    }
    f.bop_camera = {{"cam_K", {k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0}},
                    {"depth_scale", 1000.0 / perception::kTumDepthScale},
                    {"cam_R_w2c", std::vector<double>(r_w2c, r_w2c + 9)},
                    {"cam_t_w2c", {1e3 * t_w2c[0], 1e3 * t_w2c[1], 1e3 * t_w2c[2]}}};
    ++bop_images_;
  }
  f.bop_gt_names.assign(f.full.size(), "");

  nlohmann::ordered_json objects = nlohmann::ordered_json::array();
  for (const auto& e : instances_.entries) {
    const Extent& s = seen[e.id];
    if (s.pixels == 0) continue;
    const double* xpos = e.world_geom ? d.geom_xpos + 3 * e.object : d.xpos + 3 * e.object;
    double xmat[9];
    if (e.world_geom)
      std::copy_n(d.geom_xmat + 9 * e.object, 9, xmat);
    else
      mju_quat2Mat(xmat, d.xquat + 4 * e.object);
    // x_cam = R^T (x_world - p); R_cam_from_obj = R^T R_obj.
    double t_cam[3], r_cam[9];
    for (int i = 0; i < 3; ++i) {
      t_cam[i] = 0;
      for (int k = 0; k < 3; ++k) t_cam[i] += r[3 * k + i] * (xpos[k] - p[k]);
      for (int j = 0; j < 3; ++j) {
        double acc = 0;
        for (int k = 0; k < 3; ++k) acc += r[3 * k + i] * xmat[3 * k + j];
        r_cam[3 * i + j] = acc;
      }
    }
    double q_cam[4];
    matrix_to_quaternion(r_cam, q_cam);
    nlohmann::ordered_json o = {{"id", e.id}, {"name", e.name}, {"pixels", s.pixels}, {"bbox", s.box()}};
    const Extent& fe = full[e.id];
    if (fe.pixels > 0) {
      o["pixels_full"] = fe.pixels;
      o["bbox_full"] = fe.box();
      o["visible_fraction"] = static_cast<double>(s.pixels) / static_cast<double>(fe.pixels);
      if (sets_.full_masks) o["mask_full"] = "mask_full/" + t + "_" + std::to_string(e.id) + ".png";
    }
    o["t_cam"] = {t_cam[0], t_cam[1], t_cam[2]};
    o["q_cam"] = {q_cam[0], q_cam[1], q_cam[2], q_cam[3]};
    objects.push_back(std::move(o));

    if (bop && fe.pixels > 0) {
      char gt_name[48];
      std::snprintf(gt_name, sizeof gt_name, "%s_%06d.png", im_id, static_cast<int>(f.bop_gt.size()));
      f.bop_gt_names[std::find(f.full.begin(), f.full.end(), e.id) - f.full.begin()] = gt_name;
      f.bop_gt.push_back({{"cam_R_m2c", std::vector<double>(r_cam, r_cam + 9)},
                          {"cam_t_m2c", {1e3 * t_cam[0], 1e3 * t_cam[1], 1e3 * t_cam[2]}},
                          {"obj_id", e.id}});
      f.bop_info.push_back({{"bbox_obj", fe.box()},
                            {"bbox_visib", s.box()},
                            {"px_count_all", fe.pixels},
                            {"px_count_valid", valid[e.id]},
                            {"px_count_visib", s.pixels},
                            {"visib_fract", static_cast<double>(s.pixels) / static_cast<double>(fe.pixels)}});
    }
  }
  nlohmann::ordered_json line;
  line["index"] = frame.index;
  line["timestamp"] = frame.timestamp;
  if (!frame.rgb.empty()) line["rgb"] = frame.rgb;
  if (!frame.depth.empty()) line["depth"] = frame.depth;
  if (sets_.masks) line["mask"] = "mask/" + t + ".png";
  line["camera"] = {{"t", {p[0], p[1], p[2]}}, {"q", {q[0], q[1], q[2], q[3]}}};
  line["objects"] = objects;

  // Cards: identity, true face corners (face image order: top left, top right, bottom right, bottom
  // left) and centre projected into the image (pinhole, the frame's intrinsics), visible pixels.
  if (!cards_.empty()) {
    const auto& k = frame.intrinsics;
    const auto project = [&](const Eigen::Vector3d& x) {
      double c[3];
      for (int i = 0; i < 3; ++i) c[i] = r[i] * (x[0] - p[0]) + r[3 + i] * (x[1] - p[1]) + r[6 + i] * (x[2] - p[2]);
      return nlohmann::ordered_json::array({k.fx * c[0] / c[2] + k.cx, k.fy * c[1] / c[2] + k.cy});
    };
    nlohmann::ordered_json cards = nlohmann::ordered_json::array();
    for (const std::string& label : cards_) {
      const sim::CardFaceTruth card = sim::card_face_truth(world, label);
      const int body = mj_name2id(&m, mjOBJ_BODY, ("card_" + label).c_str());
      nlohmann::ordered_json corners = nlohmann::ordered_json::array();
      for (const auto& c : card.corners) corners.push_back(project(c));
      cards.push_back({{"label", label},
                       {"id", body},
                       {"visible_pixels", body > 0 ? seen[body].pixels : 0},
                       {"centre_px", project(card.centre)},
                       {"corners_px", corners}});
    }
    line["cards"] = cards;
  }
  if (!task.empty()) line["task"] = task;
  f.labels = line.dump();

  // COCO: the frame's image and an annotation per visible instance, the mask as uncompressed RLE.
  const long long image_id = sets_.coco ? ++coco_image_count_ : 0;
  f.coco_image = nlohmann::ordered_json{{"id", image_id}, {"file_name", frame.rgb}, {"width", w}, {"height", h},
                                        {"frame_index", frame.index}, {"timestamp", frame.timestamp}}.dump();
  const auto rle = sets_.coco ? coco_rle(f.mask, seen.size()) : std::vector<std::vector<std::uint32_t>>();
  for (const auto& e : instances_.entries) {
    const Extent& s = seen[e.id];
    if (s.pixels == 0 || !sets_.coco) continue;
    f.coco_annotations.push_back(nlohmann::ordered_json{{"id", ++coco_annotation_count_},
                                                        {"image_id", image_id},
                                                        {"category_id", e.id},
                                                        {"segmentation", {{"size", {h, w}}, {"counts", rle[e.id]}}},
                                                        {"area", s.pixels},
                                                        {"bbox", s.box()},
                                                        {"iscrowd", 0}}
                                     .dump());
  }
  f.colour = frame.colour;

  std::size_t bytes = f.mask.data.size() * 2 + f.colour.data.size() + f.labels.size();
  for (const auto& m : f.full_mask) bytes += m.spans.size() * sizeof(perception::MaskSpans::Span) + m.row_begin.size() * 4;
  for (const auto& m : f.visible) bytes += m.spans.size() * sizeof(perception::MaskSpans::Span) + m.row_begin.size() * 4;
  writer_->give(
      [this, files, t, bop] {
        const Files& f = *files;
        const int w = f.mask.width, h = f.mask.height;
        if (sets_.masks) perception::write_u16_png(folder_ / "mask" / (t + ".png"), f.mask);
        const fs::path scene = folder_ / "bop" / "train" / "000000";
        if (bop) {
          for (const char* dir : {"rgb", "depth", "mask", "mask_visib"}) fs::create_directories(scene / dir);
          link_or_copy(folder_ / f.rgb, scene / "rgb" / (f.im_id + ".png"));
          link_or_copy(folder_ / f.depth, scene / "depth" / (f.im_id + ".png"));
        }
        for (std::size_t i = 0; i < f.full.size(); ++i) {
          const fs::path full_file = folder_ / "mask_full" / (t + "_" + std::to_string(f.full[i]) + ".png");
          if (sets_.full_masks) perception::atomic_write_file(full_file, perception::encode_mask_png(f.full_mask[i]));
          if (f.bop_gt_names[i].empty()) continue;
          if (sets_.full_masks)
            link_or_copy(full_file, scene / "mask" / f.bop_gt_names[i]);
          else
            perception::atomic_write_file(scene / "mask" / f.bop_gt_names[i], perception::encode_mask_png(f.full_mask[i]));
          perception::atomic_write_file(scene / "mask_visib" / f.bop_gt_names[i], perception::encode_mask_png(f.visible[i]));
        }
        if (bop) {
          const std::string image = std::to_string(std::stoi(f.im_id));
          (*bop_camera_)[image] = f.bop_camera;
          (*bop_gt_)[image] = f.bop_gt;
          (*bop_gt_info_)[image] = f.bop_info;
          ++bop_images_written_;
        }
        trajectory_ << f.trajectory << '\n' << std::flush;
        if (sets_.coco) {
          coco_images_ << f.coco_image << '\n';
          for (const std::string& a : f.coco_annotations) coco_annotations_ << a << '\n';
        }
        labels_ << f.labels << '\n' << std::flush;
        if (!labels_ || !trajectory_ || (sets_.coco && (!coco_images_ || !coco_annotations_)))
          throw std::runtime_error(folder_.string() + ": cannot append to labels.jsonl / groundtruth.txt / the COCO scratch files");

        // Preview: the colour frame beside the colourised mask; its first frame as snapshot_mask.png.
        if (!sets_.previews && snapshot_mask_written_) return;
        perception::ColourImage side(2 * w, h, 3);
        if (preview_colours_.empty()) {
          preview_colours_.resize(3 * instances_.entry_of.size());
          for (std::size_t id = 0; id < instances_.entry_of.size(); ++id) instance_colour(static_cast<int>(id), &preview_colours_[3 * id]);
        }
        for (int v = 0; v < h; ++v) {
          std::copy_n(&f.colour.at(0, v), 3 * w, &side.at(0, v));
          for (int u = 0; u < w; ++u) std::copy_n(&preview_colours_[3 * f.mask.at(u, v)], 3, &side.at(w + u, v));
        }
        if (!snapshot_mask_written_) perception::write_colour_png(folder_ / "snapshot_mask.png", side), snapshot_mask_written_ = true;
        if (!sets_.previews) return;
        if (!preview_)
          preview_ = std::make_unique<perception::MjpegAviWriter>(folder_ / "mask_preview.partial.avi", 2 * w, h, rate_hz_ > 0 ? rate_hz_ : 30.0);
        preview_->add_frame(side.data.data());
      },
      bytes);
}

void FootageLabels::close() {
  if (closed_) return;
  closed_ = true;
  std::exception_ptr failure;
  try {
    writer_->drain();
  } catch (...) {
    failure = std::current_exception();
  }
  if (!failure) return finalise();
  try {
    finalise();  // what was written stays readable
  } catch (const std::exception&) {  // the first error is the one to report
  }
  std::rethrow_exception(failure);
}

void FootageLabels::finalise() {
  labels_.close();
  trajectory_.close();
  coco_images_.close();
  coco_annotations_.close();
  if (sets_.coco) {
    // {"info": ..., "images": [...], "annotations": [...], "categories": [...]}, streamed from the scratch files.
    const fs::path part = folder_ / "coco_instances.json.partial", done = folder_ / "coco_instances.json";
    std::ofstream out(part, std::ios::trunc);
    const nlohmann::ordered_json info = {{"description", "twinrig recording, ground truth of the colour frames (docs/footage.md)"}};
    out << "{\"info\":" << info.dump();
    const auto array = [&](const char* key, const fs::path& lines_file) {
      out << ",\"" << key << "\":[";
      std::ifstream in(lines_file);
      bool first = true;
      for (std::string line; std::getline(in, line); first = false) out << (first ? "" : ",") << line;
      out << "]";
    };
    array("images", folder_ / "coco_images.partial.jsonl");
    array("annotations", folder_ / "coco_annotations.partial.jsonl");
    nlohmann::ordered_json categories = nlohmann::ordered_json::array();
    for (const auto& e : instances_.entries)
      categories.push_back({{"id", e.id}, {"name", e.name}, {"supercategory", e.world_geom ? "scene" : "body"}});
    out << ",\"categories\":" << categories.dump() << "}\n";
    out.close();
    if (!out) throw std::runtime_error(done.string() + ": cannot write");
    std::error_code ec;
    fs::rename(part, done, ec);
    if (ec) throw std::runtime_error(done.string() + ": cannot finalise: " + ec.message());
    fs::remove(folder_ / "coco_images.partial.jsonl", ec);
    fs::remove(folder_ / "coco_annotations.partial.jsonl", ec);
  }
  if (bop_images_written_ > 0) {
    const fs::path scene = folder_ / "bop" / "train" / "000000";
    perception::atomic_write_file(scene / "scene_camera.json", bop_camera_->dump(2) + "\n");
    perception::atomic_write_file(scene / "scene_gt.json", bop_gt_->dump(2) + "\n");
    perception::atomic_write_file(scene / "scene_gt_info.json", bop_gt_info_->dump(2) + "\n");
    perception::atomic_write_file(folder_ / "bop" / "models" / "models_info.json", bop_models_->dump(2) + "\n");
    perception::atomic_write_file(folder_ / "bop" / "camera.json", bop_dataset_camera_->dump(2) + "\n");
  }
  if (preview_) {
    preview_->finish();
    std::error_code ec;
    fs::rename(folder_ / "mask_preview.partial.avi", folder_ / "mask_preview.avi", ec);
    if (ec) throw std::runtime_error((folder_ / "mask_preview.avi").string() + ": cannot finalise: " + ec.message());
  }
}

}  // namespace twinrig::scenarios
