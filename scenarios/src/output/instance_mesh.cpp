#include "instance_mesh.hpp"

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>

namespace twinrig::scenarios {
namespace {

constexpr int kSlices = 48;  // around the axis: a chord's largest gap to the circle is 0.2 % of the radius
constexpr int kStacks = 24;  // pole to pole

using Vec = std::array<double, 3>;

// Appends a vertex in the geom frame (m) and returns its index.
struct Builder {
  TriangleMesh& mesh;
  std::vector<Vec> points, normals;
  int add(const Vec& p, const Vec& n) {
    points.push_back(p);
    normals.push_back(n);
    return static_cast<int>(points.size()) - 1;
  }
  void triangle(int a, int b, int c) { mesh.faces.push_back({a, b, c}); }
};

Vec normalised(const Vec& v) {
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return n > 0 ? Vec{v[0] / n, v[1] / n, v[2] / n} : Vec{0, 0, 1};
}

// A closed surface of rings about z, pole to pole: ring k at polar angle theta[k] (0 = +z pole, pi = -z
// pole), shifted by z_offset[k], the unit sphere's points scaled by `scale` per axis (an ellipsoid; the
// normals scaled by its inverse). Spheres, ellipsoids and capsules (two hemispheres apart).
void ring_stack(Builder& b, const std::vector<double>& theta, const std::vector<double>& z_offset, const Vec& scale) {
  const auto vertex = [&](double t, double phi, double dz) {
    const Vec u{std::sin(t) * std::cos(phi), std::sin(t) * std::sin(phi), std::cos(t)};
    return b.add({scale[0] * u[0], scale[1] * u[1], scale[2] * u[2] + dz},
                 normalised({u[0] / scale[0], u[1] / scale[1], u[2] / scale[2]}));
  };
  const int top = vertex(0, 0, z_offset.front());
  std::vector<int> previous;
  for (std::size_t k = 1; k + 1 < theta.size(); ++k) {
    std::vector<int> ring;
    for (int i = 0; i < kSlices; ++i) ring.push_back(vertex(theta[k], 2 * std::numbers::pi * i / kSlices, z_offset[k]));
    for (int i = 0; i < kSlices; ++i) {
      const int j = (i + 1) % kSlices;
      if (previous.empty()) {
        b.triangle(top, ring[i], ring[j]);
      } else {
        b.triangle(previous[i], ring[i], ring[j]);
        b.triangle(previous[i], ring[j], previous[j]);
      }
    }
    previous = std::move(ring);
  }
  const int bottom = vertex(std::numbers::pi, 0, z_offset.back());
  for (int i = 0; i < kSlices; ++i) b.triangle(bottom, previous[(i + 1) % kSlices], previous[i]);
}

void sphere_like(Builder& b, const Vec& scale) {
  std::vector<double> theta, dz;
  for (int k = 0; k <= kStacks; ++k) theta.push_back(std::numbers::pi * k / kStacks), dz.push_back(0);
  ring_stack(b, theta, dz, scale);
}

void capsule(Builder& b, double r, double half_length) {
  std::vector<double> theta, dz;
  for (int k = 0; k <= kStacks / 2; ++k) theta.push_back(std::numbers::pi * k / kStacks), dz.push_back(half_length);
  for (int k = kStacks / 2; k <= kStacks; ++k) theta.push_back(std::numbers::pi * k / kStacks), dz.push_back(-half_length);
  ring_stack(b, theta, dz, {r, r, r});
}

void cylinder(Builder& b, double r, double h) {
  std::vector<int> top_side, bottom_side, top_cap, bottom_cap;
  for (int i = 0; i < kSlices; ++i) {
    const double phi = 2 * std::numbers::pi * i / kSlices, c = std::cos(phi), s = std::sin(phi);
    top_side.push_back(b.add({r * c, r * s, h}, {c, s, 0}));
    bottom_side.push_back(b.add({r * c, r * s, -h}, {c, s, 0}));
    top_cap.push_back(b.add({r * c, r * s, h}, {0, 0, 1}));
    bottom_cap.push_back(b.add({r * c, r * s, -h}, {0, 0, -1}));
  }
  const int top = b.add({0, 0, h}, {0, 0, 1}), bottom = b.add({0, 0, -h}, {0, 0, -1});
  for (int i = 0; i < kSlices; ++i) {
    const int j = (i + 1) % kSlices;
    b.triangle(top_side[i], bottom_side[i], bottom_side[j]);
    b.triangle(top_side[i], bottom_side[j], top_side[j]);
    b.triangle(top, top_cap[i], top_cap[j]);
    b.triangle(bottom, bottom_cap[j], bottom_cap[i]);
  }
}

// A rectangle about centre c with outward normal n = t1 x t2, half extents along the tangents.
void rectangle(Builder& b, const Vec& c, const Vec& n, const Vec& t1, const Vec& t2) {
  int v[4];
  const double sign[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  for (int k = 0; k < 4; ++k)
    v[k] = b.add({c[0] + sign[k][0] * t1[0] + sign[k][1] * t2[0], c[1] + sign[k][0] * t1[1] + sign[k][1] * t2[1],
                  c[2] + sign[k][0] * t1[2] + sign[k][1] * t2[2]},
                 n);
  b.triangle(v[0], v[1], v[2]);
  b.triangle(v[0], v[2], v[3]);
}

void box(Builder& b, const mjtNum* s) {
  for (int axis = 0; axis < 3; ++axis)
    for (double side : {1.0, -1.0}) {
      // The face's normal along +-axis, its tangents along the next two axes in cyclic order.
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      Vec c{0, 0, 0}, n{0, 0, 0}, t1{0, 0, 0}, t2{0, 0, 0};
      c[axis] = side * s[axis], n[axis] = side;
      t1[a1] = side * s[a1], t2[a2] = s[a2];  // (side t1) x t2 = side * axis
      rectangle(b, c, n, t1, t2);
    }
}

void mesh_geom(Builder& b, const mjModel& m, int mesh) {
  const int first = m.mesh_vertadr[mesh];
  for (int v = 0; v < m.mesh_vertnum[mesh]; ++v) {
    const float* p = m.mesh_vert + 3 * (first + v);
    const float* n = m.mesh_normal + 3 * (first + v);
    b.add({p[0], p[1], p[2]}, normalised({n[0], n[1], n[2]}));
  }
  const int base = static_cast<int>(b.points.size()) - m.mesh_vertnum[mesh];
  for (int f = 0; f < m.mesh_facenum[mesh]; ++f) {
    const int* t = m.mesh_face + 3 * (m.mesh_faceadr[mesh] + f);
    b.triangle(base + t[0], base + t[1], base + t[2]);
  }
}

std::uint8_t to_byte(float x) { return static_cast<std::uint8_t>(std::lround(255.0f * std::fmin(1.0f, std::fmax(0.0f, x)))); }

}  // namespace

TriangleMesh instance_mesh(const mjModel& m, const Instances::Entry& instance) {
  TriangleMesh mesh;
  for (int g : instance.geoms) {
    Builder b{mesh, {}, {}};
    const std::size_t first_face = mesh.faces.size();
    const mjtNum* s = m.geom_size + 3 * g;
    switch (m.geom_type[g]) {
      case mjGEOM_SPHERE: sphere_like(b, {s[0], s[0], s[0]}); break;
      case mjGEOM_ELLIPSOID: sphere_like(b, {s[0], s[1], s[2]}); break;
      case mjGEOM_CAPSULE: capsule(b, s[0], s[1]); break;
      case mjGEOM_CYLINDER: cylinder(b, s[0], s[1]); break;
      case mjGEOM_BOX: box(b, s); break;
      case mjGEOM_PLANE:
        if (s[0] > 0 && s[1] > 0) rectangle(b, {0, 0, 0}, {0, 0, 1}, {s[0], 0, 0}, {0, s[1], 0});
        break;
      case mjGEOM_MESH:
        if (m.geom_dataid[g] >= 0) mesh_geom(b, m, m.geom_dataid[g]);
        break;
      default: break;  // height fields: no surface here
    }
    // The geom frame to the instance frame (a world geom is its own frame), metres to mm.
    double pos[3] = {0, 0, 0}, rot[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    if (!instance.world_geom) {
      std::copy_n(m.geom_pos + 3 * g, 3, pos);
      mju_quat2Mat(rot, m.geom_quat + 4 * g);
    }
    const float* rgba = m.geom_matid[g] >= 0 ? m.mat_rgba + 4 * m.geom_matid[g] : m.geom_rgba + 4 * g;
    const int offset = static_cast<int>(mesh.vertices.size());
    for (std::size_t v = 0; v < b.points.size(); ++v) {
      std::array<float, 3> p{}, n{};
      for (int i = 0; i < 3; ++i) {
        const Vec& x = b.points[v];
        const Vec& y = b.normals[v];
        p[i] = static_cast<float>(1e3 * (pos[i] + rot[3 * i] * x[0] + rot[3 * i + 1] * x[1] + rot[3 * i + 2] * x[2]));
        n[i] = static_cast<float>(rot[3 * i] * y[0] + rot[3 * i + 1] * y[1] + rot[3 * i + 2] * y[2]);
      }
      mesh.vertices.push_back(p);
      mesh.normals.push_back(n);
      mesh.colours.push_back({to_byte(rgba[0]), to_byte(rgba[1]), to_byte(rgba[2])});
    }
    for (std::size_t f = first_face; f < mesh.faces.size(); ++f)
      for (std::int32_t& i : mesh.faces[f]) i += offset;
  }
  return mesh;
}

std::string bop_model_file(int obj_id) {
  char name[32];
  std::snprintf(name, sizeof name, "obj_%06d.ply", obj_id);
  return name;
}

std::string ply_bytes(const TriangleMesh& mesh) {
  static_assert(std::endian::native == std::endian::little, "the PLY is written as the host's little-endian bytes");
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment twinrig: an instance's MuJoCo geoms, mm\n";
  out += "element vertex " + std::to_string(mesh.vertices.size()) + "\n";
  for (const char* p : {"x", "y", "z", "nx", "ny", "nz"}) out += std::string("property float ") + p + "\n";
  for (const char* p : {"red", "green", "blue"}) out += std::string("property uchar ") + p + "\n";
  out += "element face " + std::to_string(mesh.faces.size()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  const auto put = [&out](const void* data, std::size_t n) { out.append(static_cast<const char*>(data), n); };
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    put(mesh.vertices[v].data(), 12);
    put(mesh.normals[v].data(), 12);
    put(mesh.colours[v].data(), 3);
  }
  for (const auto& f : mesh.faces) {
    const std::uint8_t three = 3;
    put(&three, 1);
    put(f.data(), 12);
  }
  return out;
}

}  // namespace twinrig::scenarios
