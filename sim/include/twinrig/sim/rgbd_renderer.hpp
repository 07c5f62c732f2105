#pragma once
// Off-screen rendering (OSMesa or EGL) of a MuJoCo camera into ideal colour and metric depth.
#include <memory>
#include <vector>
#include <string>

#include "twinrig/perception/camera_intrinsics.hpp"
#include "twinrig/perception/image.hpp"
#include "twinrig/sim/mujoco_world.hpp"

namespace twinrig::sim {

/// The OpenGL provider: OSMesa (Mesa's off-screen software rasteriser) or EGL on Mesa's surfaceless
/// platform (llvmpipe on a CPU, a GPU's EGL driver where there is one).
enum class GlBackend { osmesa, egl };

/// Rendering settings beyond the intrinsics.
struct RenderSettings {
  double near_m = 0.05;     ///< near clipping plane, metres
  double far_m = 10.0;      ///< far clipping plane, metres
  int multisamples = 0;     ///< MSAA samples for colour (0 = off); depth is never blended
  bool shadows = false;     ///< shadows cast by the model's lights (MuJoCo renders one more pass per shadow light)
  GlBackend backend = GlBackend::osmesa;
};

/// One ideal (noise-free) render: colour, metric depth and, on request, per-pixel geom ids.
struct IdealFrame {
  perception::ColourImage colour;      ///< RGB 8 bit, row 0 at the top
  perception::DepthImage depth;        ///< metres along the optical axis; 0 where nothing is hit
  /// MuJoCo geom id per pixel, -1 for none (if requested). Skins (MuJoCo <skin>, e.g. the operator's
  /// hand) are not geoms: their pixels carry the id of the geom, among those of the skins' bone bodies
  /// (drawn or not, e.g. the hand's hidden capsules), nearest the surface point seen; -1 if the model
  /// has no such geom.
  perception::Image<int> geom_id;
};

/// Renders the named MJCF camera with exact pinhole intrinsics, although MuJoCo 2.2.2 cameras only
/// know `fovy`: the principal point comes from an asymmetric OpenGL frustum (set on the scene's
/// cameras after mjv_updateScene), and fx != fy from scaling the rendered scene along the camera's
/// x axis by fx / fy about the camera centre, which scales image columns without changing depth.
/// Owns its GL context; one renderer per thread.
class RgbdRenderer {
 public:
  /// @throws ModelError if the camera is missing; std::runtime_error if the GL library is missing
  /// or its context or MuJoCo's cannot be created.
  RgbdRenderer(MujocoWorld& world, const std::string& camera, const perception::CameraIntrinsics& k,
               const RenderSettings& settings = {});
  ~RgbdRenderer();
  RgbdRenderer(const RgbdRenderer&) = delete;
  RgbdRenderer& operator=(const RgbdRenderer&) = delete;

  /// Renders the world's current state. With `with_geom_ids`, a second segmentation pass fills
  /// IdealFrame::geom_id.
  void render(IdealFrame& out, bool with_geom_ids = false);

  /// Renders the colour alone of another state of the world's model (`d` made with mj_makeData from
  /// it, its positions computed, e.g. an earlier physics state for motion blur), from the same camera
  /// with the same intrinsics and settings. Call it before render(): render_coverage() uses the
  /// last scene drawn.
  void render_colour(mjData& d, perception::ColourImage& out);

  /// Groups render_coverage() draws in one pass (a bit of the colour buffer's 24 each).
  static constexpr int kCoverageGroups = 24;
  /// After render(): which pixels each group of geoms covers when drawn alone (the others and the skins
  /// hidden), from the same camera and state: the full (amodal) masks of up to kCoverageGroups objects
  /// at once. Bit k of a pixel of `covered` is set where group k covers it.
  /// @throws std::invalid_argument for more than kCoverageGroups groups.
  void render_coverage(const std::vector<std::vector<int>>& groups, perception::Image<std::uint32_t>& covered);
  /// Whether a geom of the groups may come nearer to the camera than its near plane's corners (then
  /// render_coverage() draws each group alone, as the one pass would draw what the frame clips).
  bool reaches_near_plane(const std::vector<std::vector<int>>& groups) const;

  const perception::CameraIntrinsics& intrinsics() const { return k_; }
  /// Camera pose in the world: OpenCV axes (x right, y down, z forward) as columns, and position.
  void camera_pose(double rotation_world_from_cam[9], double position[3]) const;
  int camera_id() const { return camera_id_; }

 private:
  struct Gl;
  void camera_pose(const mjData& d, double rotation_world_from_cam[9], double position[3]) const;
  // mjv_updateScene of `d`, then our camera frustum and the fx / fy column stretch; the camera pose out.
  void prepare_scene(mjData& d, double rotation_world_from_cam[9], double position[3]);
  MujocoWorld& world_;
  int camera_id_;
  perception::CameraIntrinsics k_;
  RenderSettings settings_;
  std::unique_ptr<Gl> gl_;
};

}  // namespace twinrig::sim
