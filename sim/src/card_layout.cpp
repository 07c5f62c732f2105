#include "twinrig/sim/card_layout.hpp"

#include <Eigen/Geometry>
#include <mujoco/mujoco.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <stdexcept>

#include "twinrig/perception/random.hpp"
#include "twinrig/perception/image_codec.hpp"
#include "twinrig/perception/opencv_image.hpp"

namespace twinrig::sim {
namespace {

std::array<Eigen::Vector2d, 4> rectangle(const CardPose& c, double w, double l) {
  const Eigen::Vector2d ex(std::cos(c.yaw), std::sin(c.yaw)), ey(-std::sin(c.yaw), std::cos(c.yaw)), o(c.x, c.y);
  return {o - ex * w / 2 + ey * l / 2, o + ex * w / 2 + ey * l / 2, o + ex * w / 2 - ey * l / 2, o - ex * w / 2 - ey * l / 2};
}

}  // namespace

bool cards_overlap(const CardPose& a, const CardPose& b, double w, double l, double gap) {
  const auto ra = rectangle(a, w + gap, l + gap), rb = rectangle(b, w + gap, l + gap);
  // Separating axes: the edge normals of both rectangles.
  for (const auto* r : {&ra, &rb})
    for (int e = 0; e < 2; ++e) {
      const Eigen::Vector2d edge = (*r)[static_cast<std::size_t>(e + 1)] - (*r)[static_cast<std::size_t>(e)];
      const Eigen::Vector2d n(-edge.y(), edge.x());
      double a0 = 1e300, a1 = -1e300, b0 = 1e300, b1 = -1e300;
      for (const auto& p : ra) a0 = std::min(a0, n.dot(p)), a1 = std::max(a1, n.dot(p));
      for (const auto& p : rb) b0 = std::min(b0, n.dot(p)), b1 = std::max(b1, n.dot(p));
      if (a1 < b0 || b1 < a0) return false;
    }
  return true;
}

std::vector<CardPose> random_card_layout(const std::vector<std::string>& labels, const CardLayoutParams& p,
                                         std::uint64_t seed) {
  if (!(p.x_max > p.x_min) || !(p.y_max > p.y_min) || !(p.yaw_max >= p.yaw_min) || p.card_width <= 0 || p.card_length <= 0)
    throw std::runtime_error("random_card_layout: empty card area or bad card size");
  perception::SplitMix64 rng(seed ^ 0xC0FFEE1234567ULL);
  std::vector<CardPose> out;
  int attempts = 0;
  // Place the cards one by one; start over when one does not fit after a few tries.
  while (out.size() < labels.size()) {
    if (++attempts > p.max_attempts)
      throw std::runtime_error("random_card_layout: cannot lay out " + std::to_string(labels.size()) +
                               " cards without overlap in the area within " + std::to_string(p.max_attempts) + " draws");
    CardPose c{labels[out.size()], rng.uniform(p.x_min, p.x_max), rng.uniform(p.y_min, p.y_max),
               rng.uniform(p.yaw_min, p.yaw_max)};
    bool clash = false;
    for (const auto& o : out) clash = clash || cards_overlap(c, o, p.card_width, p.card_length, p.min_gap);
    if (!clash) {
      out.push_back(c);
    } else if (attempts % 50 == 0) {
      out.clear();
    }
  }
  return out;
}

std::vector<std::string> model_card_labels(const MujocoWorld& world) {
  const mjModel* m = world.model();
  std::vector<std::string> out;
  for (int b = 0; b < m->nbody; ++b) {
    const std::string name = mj_id2name(m, mjOBJ_BODY, b) ? mj_id2name(m, mjOBJ_BODY, b) : "";
    if (name.rfind("card_", 0) != 0) continue;
    const std::string label = name.substr(5);
    if (mj_name2id(m, mjOBJ_JOINT, (name + "_free").c_str()) >= 0) out.push_back(label);
  }
  return out;
}

void place_cards(MujocoWorld& world, const std::vector<CardPose>& on_table) {
  const mjModel* m = world.model();
  mjData* d = world.mutable_data();
  const int table = world.id(mjOBJ_GEOM, "table_top"), shelf = world.id(mjOBJ_GEOM, "card_shelf");
  const double table_z = m->geom_pos[3 * table + 2] + m->geom_size[3 * table + 2];
  const double shelf_z = m->geom_pos[3 * shelf + 2] + m->geom_size[3 * shelf + 2];
  const auto set = [&](const std::string& label, double x, double y, double z, double yaw) {
    const int j = world.id(mjOBJ_JOINT, "card_" + label + "_free");
    const int g = world.id(mjOBJ_GEOM, "card_" + label);
    const int q = m->jnt_qposadr[j], v = m->jnt_dofadr[j];
    const double half = m->geom_size[3 * g + 2];
    d->qpos[q + 0] = x, d->qpos[q + 1] = y, d->qpos[q + 2] = z + half;
    d->qpos[q + 3] = std::cos(yaw / 2), d->qpos[q + 4] = 0, d->qpos[q + 5] = 0, d->qpos[q + 6] = std::sin(yaw / 2);
    for (int k = 0; k < 6; ++k) d->qvel[v + k] = 0;
  };
  for (const auto& c : on_table) world.id(mjOBJ_BODY, "card_" + c.label);  // missing cards throw here
  // Parked cards: a grid of 0.1 x 0.13 m slots on the shelf, in the model's card order.
  const std::vector<std::string> all = model_card_labels(world);
  for (std::size_t i = 0; i < all.size(); ++i) {
    bool used = false;
    for (const auto& c : on_table) used = used || c.label == all[i];
    if (used) continue;
    const double sx = m->geom_pos[3 * shelf] - m->geom_size[3 * shelf] + 0.05 + 0.1 * static_cast<double>(i % 5);
    const double sy = m->geom_pos[3 * shelf + 1] - m->geom_size[3 * shelf + 1] + 0.06 + 0.13 * static_cast<double>(i / 5);
    set(all[i], sx, sy, shelf_z, 0.0);
  }
  for (const auto& c : on_table) set(c.label, c.x, c.y, table_z, c.yaw);
  world.forward();
}

CardFaceTruth card_face_truth(const MujocoWorld& world, const std::string& label) {
  const int g = world.id(mjOBJ_GEOM, "card_" + label);
  const mjModel* m = world.model();
  const mjData* d = world.data();
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> r(d->geom_xmat + 9 * g);
  const Eigen::Vector3d c(d->geom_xpos + 3 * g);
  const double w = m->geom_size[3 * g], l = m->geom_size[3 * g + 1], t = m->geom_size[3 * g + 2];
  CardFaceTruth out;
  const double sx[4] = {-1, 1, 1, -1}, sy[4] = {1, 1, -1, -1};
  for (int k = 0; k < 4; ++k) out.corners[static_cast<std::size_t>(k)] = c + r * Eigen::Vector3d(sx[k] * w, sy[k] * l, t);
  out.centre = c + r * Eigen::Vector3d(0, 0, t);
  return out;
}

std::vector<std::string> set_card_faces(MujocoWorld& world, const std::filesystem::path& folder) {
  if (!std::filesystem::is_directory(folder)) throw ModelError(folder.string() + ": no such folder of card faces");
  mjModel* m = world.mutable_model();
  std::vector<std::string> replaced;
  for (int t = 0; t < m->ntex; ++t) {
    const char* name = mj_id2name(m, mjOBJ_TEXTURE, t);
    if (!name || std::string(name).rfind("card_", 0) != 0 || m->tex_type[t] != mjTEXTURE_2D) continue;
    const std::string label = std::string(name).substr(5);
    const std::filesystem::path file = folder / (label + ".png");
    if (!std::filesystem::exists(file)) continue;
    cv::Mat img;
    try {
      img = perception::read_mat(file, perception::ImreadMode::unchanged);
    } catch (const perception::ImageFileError& e) {
      throw ModelError(e.what());
    }
    if (img.depth() != CV_8U) throw ModelError(file.string() + ": not an 8-bit image");
    // To RGB over white card stock: transparent pixels (a design's rounded corners) show the card's white.
    cv::Mat rgb(img.rows, img.cols, CV_8UC3);
    for (int v = 0; v < img.rows; ++v)
      for (int u = 0; u < img.cols; ++u) {
        std::uint8_t b, g, r, a = 255;
        if (img.channels() == 1) {
          b = g = r = img.at<std::uint8_t>(v, u);
        } else if (img.channels() == 3) {
          const cv::Vec3b p = img.at<cv::Vec3b>(v, u);
          b = p[0], g = p[1], r = p[2];
        } else {
          const cv::Vec4b p = img.at<cv::Vec4b>(v, u);
          b = p[0], g = p[1], r = p[2], a = p[3];
        }
        const auto over_white = [a](std::uint8_t c) { return static_cast<std::uint8_t>((c * a + 255 * (255 - a) + 127) / 255); };
        rgb.at<cv::Vec3b>(v, u) = {over_white(r), over_white(g), over_white(b)};
      }
    cv::Mat sized;
    cv::resize(rgb, sized, cv::Size(m->tex_width[t], m->tex_height[t]), 0, 0, cv::INTER_AREA);
    std::copy(sized.data, sized.data + sized.total() * 3, m->tex_rgb + m->tex_adr[t]);
    replaced.push_back(label);
  }
  if (replaced.empty()) throw ModelError(folder.string() + ": holds no <label>.png for any card texture (card_<label>) of the model");
  return replaced;
}

}  // namespace twinrig::sim
