#include "twinrig/sim/rgbd_renderer.hpp"

#include <GL/gl.h>
#include <GL/glext.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <vector>

#include "gl_context.hpp"
#include "parallel_rows.hpp"

namespace twinrig::sim {

namespace {

// The coverage pass's depth range past the near plane, relative to it: a surface there could hide another.
constexpr float kCoverageDepthBand = 1e-4f;

}  // namespace

struct RgbdRenderer::Gl {
  // The GL calls render_coverage() makes around MuJoCo's, from the context's library. (A member type, as a
  // file-local type in a member of RgbdRenderer would have other linkage than its owner in a unity build.)
  struct GlState {
    void (*enable)(GLenum) = nullptr;
    void (*disable)(GLenum) = nullptr;
    void (*logic_op)(GLenum) = nullptr;
  };

  std::unique_ptr<GlContext> context;
  mjvScene scene;
  mjrContext con;
  mjvOption option;
  mjvCamera camera;
  std::vector<unsigned char> rgb;
  std::vector<float> depth;
  std::vector<float> seg_depth;   // depth buffer of the segmentation pass
  std::vector<int> skin_geoms;    // geoms of the skins' bone bodies: the ids given to skin pixels
  bool scene_made = false, con_made = false;

  GlState& state() {
    if (!gl_state.enable) {
      gl_state.enable = reinterpret_cast<void (*)(GLenum)>(context->gl_function("glEnable"));
      gl_state.disable = reinterpret_cast<void (*)(GLenum)>(context->gl_function("glDisable"));
      gl_state.logic_op = reinterpret_cast<void (*)(GLenum)>(context->gl_function("glLogicOp"));
    }
    return gl_state;
  }
  GlState gl_state;

  ~Gl() {
    if (context && con_made) {
      try {
        context->make_current();
        mjr_freeContext(&con);
      } catch (const std::exception&) {  // the driver refused: the context goes with its objects
      }
    }
    if (scene_made) mjv_freeScene(&scene);
  }
  void make_current() { context->make_current(); }
};

RgbdRenderer::RgbdRenderer(MujocoWorld& world, const std::string& camera,
                           const perception::CameraIntrinsics& k, const RenderSettings& settings)
    : world_(world), camera_id_(world.id(mjOBJ_CAMERA, camera)), k_(k), settings_(settings),
      gl_(std::make_unique<Gl>()) {
  if (k.width <= 0 || k.height <= 0 || k.fx <= 0 || k.fy <= 0)
    throw std::invalid_argument("camera intrinsics: width, height, fx and fy must be > 0");
  mjModel* m = world_.mutable_model();
  // MuJoCo sizes its off-screen buffer from the model.
  m->vis.global.offwidth = std::max(m->vis.global.offwidth, k.width);
  m->vis.global.offheight = std::max(m->vis.global.offheight, k.height);
  m->vis.quality.offsamples = settings.multisamples;

  Gl& g = *gl_;
  g.context = GlContext::create(settings.backend);
  g.make_current();
  mjv_defaultScene(&g.scene);
  mjv_makeScene(m, &g.scene, 10000);
  g.scene_made = true;
  mjr_defaultContext(&g.con);
  mjr_makeContext(m, &g.con, mjFONTSCALE_100);
  g.con_made = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &g.con);
  if (g.con.currentBuffer != mjFB_OFFSCREEN || g.con.offWidth < k.width || g.con.offHeight < k.height)
    throw std::runtime_error("MuJoCo: off-screen buffer unavailable at the camera resolution");
  mjv_defaultOption(&g.option);
  mjv_defaultCamera(&g.camera);
  g.camera.type = mjCAMERA_FIXED;
  g.camera.fixedcamid = camera_id_;
  g.rgb.resize(static_cast<std::size_t>(k.width) * k.height * 3);
  g.depth.resize(static_cast<std::size_t>(k.width) * k.height);
  g.seg_depth.resize(g.depth.size());
  // Geoms of the bodies that skins are bound to (their bones), for the geom ids of skin pixels.
  std::vector<bool> bone(static_cast<std::size_t>(m->nbody), false);
  for (int i = 0; i < m->nskinbone; ++i) bone[static_cast<std::size_t>(m->skin_bonebodyid[i])] = true;
  for (int i = 0; i < m->ngeom; ++i)
    if (bone[static_cast<std::size_t>(m->geom_bodyid[i])]) g.skin_geoms.push_back(i);
}

RgbdRenderer::~RgbdRenderer() = default;

void RgbdRenderer::camera_pose(double r[9], double p[3]) const { camera_pose(*world_.data(), r, p); }

void RgbdRenderer::camera_pose(const mjData& data, double r[9], double p[3]) const {
  const mjData* d = &data;
  const mjtNum* x = d->cam_xmat + 9 * camera_id_;  // MuJoCo camera: x right, y up, z backward
  for (int i = 0; i < 3; ++i) {
    r[3 * i + 0] = x[3 * i + 0];
    r[3 * i + 1] = -x[3 * i + 1];
    r[3 * i + 2] = -x[3 * i + 2];
    p[i] = d->cam_xpos[3 * camera_id_ + i];
  }
}

namespace {

// A pixel whose colour-pass surface is this much nearer than its segmentation-pass geom shows a skin (m).
constexpr double kSkinDepthGapM = 0.002;

// Distance (m) from world point x to geom i's surface (negative inside): exact for capsules, spheres,
// boxes and cylinders taken as capsules; the bounding sphere for other types.
double geom_distance(const mjModel* m, const mjData* d, int i, const double x[3]) {
  const mjtNum* c = d->geom_xpos + 3 * i;
  const mjtNum* r = d->geom_xmat + 9 * i;  // columns: the geom's axes in the world
  double l[3];                             // x in the geom frame
  for (int k = 0; k < 3; ++k) l[k] = r[k] * (x[0] - c[0]) + r[3 + k] * (x[1] - c[1]) + r[6 + k] * (x[2] - c[2]);
  const mjtNum* s = m->geom_size + 3 * i;
  switch (m->geom_type[i]) {
    case mjGEOM_SPHERE: return std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]) - s[0];
    case mjGEOM_CAPSULE:
    case mjGEOM_CYLINDER: {
      const double z = std::clamp(l[2], -s[1], s[1]) - l[2];
      return std::sqrt(l[0] * l[0] + l[1] * l[1] + z * z) - s[0];
    }
    case mjGEOM_BOX: {
      double out = 0.0, in = -1e9;
      for (int k = 0; k < 3; ++k) {
        const double q = std::abs(l[k]) - s[k];
        out += q > 0 ? q * q : 0.0;
        in = std::max(in, q);
      }
      return out > 0 ? std::sqrt(out) : in;
    }
    default: return std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]) - m->geom_rbound[i];
  }
}

// Scales the scene by `factor` along unit axis `a` about point `c`: x' = c + S (x - c),
// S = I + (factor - 1) a a^T. Applied to geoms, skins and lights after mjv_updateScene.
void stretch_scene(mjvScene& scn, const double a[3], const double c[3], double factor) {
  double s[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s[3 * i + j] = (i == j ? 1.0 : 0.0) + (factor - 1.0) * a[i] * a[j];
  const auto point = [&](float* x) {
    double v[3] = {x[0] - c[0], x[1] - c[1], x[2] - c[2]};
    for (int i = 0; i < 3; ++i) x[i] = static_cast<float>(c[i] + s[3 * i] * v[0] + s[3 * i + 1] * v[1] + s[3 * i + 2] * v[2]);
  };
  for (int g = 0; g < scn.ngeom; ++g) {
    mjvGeom& geom = scn.geoms[g];
    point(geom.pos);
    float m[9];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        m[3 * i + j] = static_cast<float>(s[3 * i] * geom.mat[j] + s[3 * i + 1] * geom.mat[3 + j] + s[3 * i + 2] * geom.mat[6 + j]);
    std::copy(m, m + 9, geom.mat);
  }
  for (int k = 0; k < scn.nskin; ++k)
    for (int v = 0; v < scn.skinvertnum[k]; ++v) point(scn.skinvert + 3 * (scn.skinvertadr[k] + v));
  for (int l = 0; l < scn.nlight; ++l) point(scn.lights[l].pos);
}

}  // namespace

void RgbdRenderer::prepare_scene(mjData& d, double r[9], double p[3]) {
  Gl& g = *gl_;
  g.make_current();
  mjv_updateScene(world_.model(), &d, &g.option, nullptr, &g.camera, mjCAT_ALL, &g.scene);

  // Camera frame from the model, with our own frustum (OpenCV pixel-centre convention).
  camera_pose(d, r, p);
  const double n = settings_.near_m, f = settings_.far_m;
  const double focal = k_.fy;  // square pixels of this focal length before the column stretch
  for (mjvGLCamera& c : g.scene.camera) {
    for (int i = 0; i < 3; ++i) {
      c.pos[i] = static_cast<float>(p[i]);
      c.forward[i] = static_cast<float>(r[3 * i + 2]);
      c.up[i] = static_cast<float>(-r[3 * i + 1]);
    }
    c.frustum_near = static_cast<float>(n);
    c.frustum_far = static_cast<float>(f);
    c.frustum_center = static_cast<float>(n * ((k_.width - 1) / 2.0 - k_.cx) / focal);
    c.frustum_top = static_cast<float>(n * (k_.cy + 0.5) / focal);
    c.frustum_bottom = static_cast<float>(-n * (k_.height - 0.5 - k_.cy) / focal);
  }
  if (std::abs(k_.fx / k_.fy - 1.0) > 1e-12) {
    const double axis[3] = {r[0], r[3], r[6]};
    stretch_scene(g.scene, axis, p, k_.fx / k_.fy);
  }
  g.scene.flags[mjRND_SHADOW] = settings_.shadows;
  g.scene.flags[mjRND_REFLECTION] = 0;
  g.scene.flags[mjRND_SKYBOX] = 0;
  g.scene.flags[mjRND_SEGMENT] = 0;
  g.scene.flags[mjRND_IDCOLOR] = 0;
}

void RgbdRenderer::render_colour(mjData& d, perception::ColourImage& out) {
  Gl& g = *gl_;
  double r[9], p[3];
  prepare_scene(d, r, p);
  const mjrRect viewport{0, 0, k_.width, k_.height};
  mjr_render(viewport, &g.scene, &g.con);
  mjr_readPixels(g.rgb.data(), nullptr, viewport, &g.con);
  const int w = k_.width, h = k_.height;
  if (out.width != w || out.height != h || out.channels != 3) out = perception::ColourImage(w, h, 3);
  for (int v = 0; v < h; ++v)
    std::copy_n(g.rgb.data() + static_cast<std::size_t>(h - 1 - v) * w * 3, w * 3, out.data.data() + static_cast<std::size_t>(v) * w * 3);
}

void RgbdRenderer::render(IdealFrame& out, bool with_geom_ids) {
  Gl& g = *gl_;
  const mjModel* m = world_.model();
  mjData* d = world_.mutable_data();
  double r[9], p[3];
  prepare_scene(*d, r, p);
  const double n = settings_.near_m, f = settings_.far_m;

  const mjrRect viewport{0, 0, k_.width, k_.height};
  mjr_render(viewport, &g.scene, &g.con);
  mjr_readPixels(g.rgb.data(), g.depth.data(), viewport, &g.con);

  // OpenGL rows run bottom-up; the camera's run top-down. Depth buffer -> metres along z.
  const int w = k_.width, h = k_.height;
  // Buffers are reused from frame to frame; every pixel is overwritten below.
  if (out.colour.width != w || out.colour.height != h) out.colour = perception::ColourImage(w, h, 3);
  if (out.depth.width != w || out.depth.height != h) out.depth = perception::DepthImage(w, h);
  const double a = 1.0 - n / f;
  parallel_rows(h, [&](int v) {
    const int src = h - 1 - v;
    std::copy_n(g.rgb.data() + static_cast<std::size_t>(src) * w * 3, w * 3,
                out.colour.data.data() + static_cast<std::size_t>(v) * w * 3);
    const float* zb = g.depth.data() + static_cast<std::size_t>(src) * w;
    float* z = out.depth.data.data() + static_cast<std::size_t>(v) * w;
    for (int u = 0; u < w; ++u) z[u] = zb[u] >= 1.0f ? 0.0f : static_cast<float>(n / (1.0 - zb[u] * a));
  });

  if (with_geom_ids) {
    // Segmentation pass: each scene geom drawn flat in the colour of its index + 1.
    g.scene.flags[mjRND_SEGMENT] = 1;
    g.scene.flags[mjRND_IDCOLOR] = 1;
    g.scene.flags[mjRND_SHADOW] = 0;
    mjr_render(viewport, &g.scene, &g.con);
    mjr_readPixels(g.rgb.data(), g.seg_depth.data(), viewport, &g.con);
    g.scene.flags[mjRND_SEGMENT] = 0;
    g.scene.flags[mjRND_IDCOLOR] = 0;
    if (out.geom_id.width != w || out.geom_id.height != h) out.geom_id = perception::Image<int>(w, h, 1, -1);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const std::size_t gl_pixel = static_cast<std::size_t>(h - 1 - v) * w + u;
        const unsigned char* c = g.rgb.data() + gl_pixel * 3;
        const int seg = (c[0] | (c[1] << 8) | (c[2] << 16)) - 1;
        const bool geom = seg >= 0 && seg < g.scene.ngeom && g.scene.geoms[seg].objtype == mjOBJ_GEOM;
        int id = geom ? g.scene.geoms[seg].objid : -1;
        // A skin: something of the colour pass that is no geom of the segmentation pass, or nearer than it
        // (MuJoCo's segmentation pass gives skins no geom colour). Its id: the nearest bone geom.
        const float zc = g.depth[gl_pixel], zs = g.seg_depth[gl_pixel];
        const bool skin =
            zc < 1.0f && (!geom || (zs >= 1.0f ? true : n / (1.0 - zc * a) < n / (1.0 - zs * a) - kSkinDepthGapM));
        if (skin && !g.skin_geoms.empty()) {
          const double z = out.depth.at(u, v);
          const double xc[3] = {(u - k_.cx) / k_.fx * z, (v - k_.cy) / k_.fy * z, z};
          double xw[3];
          for (int i = 0; i < 3; ++i) xw[i] = p[i] + r[3 * i] * xc[0] + r[3 * i + 1] * xc[1] + r[3 * i + 2] * xc[2];
          double best = 1e18;
          for (int gi : g.skin_geoms)
            if (const double dist = geom_distance(m, d, gi, xw); dist < best) best = dist, id = gi;
        } else if (skin) {
          id = -1;
        }
        out.geom_id.at(u, v) = id;
      }
  }
}

void RgbdRenderer::render_coverage(const std::vector<std::vector<int>>& groups, perception::Image<std::uint32_t>& covered) {
  if (groups.size() > static_cast<std::size_t>(kCoverageGroups))
    throw std::invalid_argument("render_coverage: at most " + std::to_string(kCoverageGroups) + " groups a pass");
  Gl& g = *gl_;
  g.make_current();
  const int w = k_.width, h = k_.height;
  if (covered.width != w || covered.height != h || covered.channels != 1) covered = perception::Image<std::uint32_t>(w, h);
  std::fill(covered.data.begin(), covered.data.end(), 0u);
  std::vector<int> bit_of(static_cast<std::size_t>(world_.model()->ngeom), -1);
  for (std::size_t k = 0; k < groups.size(); ++k)
    for (int geom : groups[k]) bit_of.at(static_cast<std::size_t>(geom)) = static_cast<int>(k);

  // The last render's scene (camera, column stretch and all) with only some geoms, drawn in segmentation
  // colours; the scene is put back after.
  const std::vector<mjvGeom> all(g.scene.geoms, g.scene.geoms + g.scene.ngeom);
  const mjvGLCamera cameras[2] = {g.scene.camera[0], g.scene.camera[1]};
  const int nskin = g.scene.nskin;
  const mjrRect viewport{0, 0, w, h};
  const auto draw = [&](const std::function<int(int group)>& segid_of, bool one_pass) {
    int n = 0;
    for (const mjvGeom& geom : all)
      if (geom.objtype == mjOBJ_GEOM && geom.objid >= 0 && bit_of[static_cast<std::size_t>(geom.objid)] >= 0)
        if (const int segid = segid_of(bit_of[static_cast<std::size_t>(geom.objid)]); segid >= 0) {
          g.scene.geoms[n] = geom;
          g.scene.geoms[n++].segid = segid;
        }
    g.scene.ngeom = n;
    g.scene.nskin = 0;
    g.scene.flags[mjRND_SEGMENT] = 1;
    g.scene.flags[mjRND_IDCOLOR] = 1;
    g.scene.flags[mjRND_SHADOW] = 0;
    Gl::GlState& gl = g.state();
    if (one_pass) {
      for (mjvGLCamera& c : g.scene.camera) c.frustum_far = c.frustum_near * (1.0f + kCoverageDepthBand);
      gl.enable(GL_DEPTH_CLAMP);
      gl.enable(GL_COLOR_LOGIC_OP);
      gl.logic_op(GL_OR);
    }
    mjr_render(viewport, &g.scene, &g.con);
    if (one_pass) {
      gl.disable(GL_COLOR_LOGIC_OP);
      gl.disable(GL_DEPTH_CLAMP);
      g.scene.camera[0] = cameras[0], g.scene.camera[1] = cameras[1];
    }
    mjr_readPixels(g.rgb.data(), nullptr, viewport, &g.con);
    g.scene.flags[mjRND_SEGMENT] = 0;
    g.scene.flags[mjRND_IDCOLOR] = 0;
    g.scene.nskin = nskin;
    g.scene.ngeom = static_cast<int>(all.size());
    std::copy(all.begin(), all.end(), g.scene.geoms);
  };
  // The colour buffer's bits OR-ed into `covered`: all of them, or one bit where anything was drawn.
  const auto read_bits = [&](std::uint32_t only_bit) {
    parallel_rows(h, [&](int v) {
      const unsigned char* c = g.rgb.data() + static_cast<std::size_t>(h - 1 - v) * w * 3;
      std::uint32_t* out = &covered.at(0, v);
      for (int u = 0; u < w; ++u, c += 3)
        if (const std::uint32_t bits = c[0] | (c[1] << 8) | (static_cast<std::uint32_t>(c[2]) << 16); bits) out[u] |= only_bit ? only_bit : bits;
    });
  };

  // One pass: each group in the colour 1 << its index, OR-ed into the colour buffer (GL's logic op), and
  // every fragment on the cleared depth so that none hides another: the far plane a hair past the near
  // one, depth clamped. The frustum's sides are the frame's, so each group covers the pixels it covers
  // alone. The clamp keeps a surface nearer than the near plane, which would then hide the groups drawn
  // after it: where a group's geoms may reach that near, each group is drawn alone instead.
  if (!reaches_near_plane(groups)) {
    draw([](int group) { return (1 << group) - 1; }, true);
    read_bits(0);
    return;
  }
  for (std::size_t k = 0; k < groups.size(); ++k) {
    draw([k](int group) { return group == static_cast<int>(k) ? 0 : -1; }, false);
    read_bits(1u << k);
  }
}

bool RgbdRenderer::reaches_near_plane(const std::vector<std::vector<int>>& groups) const {
  const mjModel* m = world_.model();
  const mjData* d = world_.data();
  const Gl& g = *gl_;
  const mjvGLCamera& c = g.scene.camera[0];
  // The near plane's farthest corner from the eye (MuJoCo's frustum: the width from the aspect ratio); a
  // column stretch can bring a geom nearer by its factor.
  const double half_width = 0.5 * k_.width / k_.height * (c.frustum_top - c.frustum_bottom);
  const double corner = std::sqrt(double(c.frustum_near) * c.frustum_near +
                                  std::pow(std::abs(c.frustum_center) + half_width, 2) +
                                  std::pow(std::max(std::abs(c.frustum_top), std::abs(c.frustum_bottom)), 2));
  const double stretch = std::max(k_.fx / k_.fy, k_.fy / k_.fx);
  for (const auto& group : groups)
    for (int i : group) {
      const mjtNum* x = d->geom_xpos + 3 * i;
      double distance;
      if (m->geom_type[i] == mjGEOM_PLANE) {  // infinite: its distance from the eye along its normal
        const mjtNum* r = d->geom_xmat + 9 * i;
        distance = std::abs(r[2] * (c.pos[0] - x[0]) + r[5] * (c.pos[1] - x[1]) + r[8] * (c.pos[2] - x[2]));
      } else {  // exact for boxes, spheres and capsules, the bounding sphere for meshes
        const double eye[3] = {c.pos[0], c.pos[1], c.pos[2]};
        distance = geom_distance(m, d, i, eye);
      }
      if (distance <= stretch * corner) return true;
    }
  return false;
}

}  // namespace twinrig::sim
