#pragma once
// Ground truth beside recorded footage (docs/footage.md): per frame an instance mask of the colour
// frame, each visible instance's full (amodal) mask, the camera's pose (TUM groundtruth.txt), one
// labels.jsonl line with every visible instance's pixel counts, boxes and pose in the camera frame, and
// COCO instances. Scorer side: it reads the simulator's truth. The world is read when a frame is given;
// the files are written by a FileWriter, off the simulation's thread when it has one.
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "twinrig/perception/mjpeg_avi.hpp"
#include "twinrig/perception/rgbd_frame.hpp"
#include "twinrig/scenarios/record_labels.hpp"
#include "twinrig/sim/simulated_camera.hpp"

namespace twinrig::perception {
class FileWriter;
}

namespace twinrig::scenarios {

/// The instances of a model: every body but the world that has geoms (id = body id), and every geom
/// of the world body on its own (id = nbody + geom id). 0 is "no surface". Stable for a model file.
struct Instances {
  struct Entry {
    int id = 0;
    std::string name;  ///< the body's or geom's name, or "body<N>" / "geom<N>" when unnamed
    bool world_geom = false;
    int object = -1;  ///< body id, or geom id for a world geom
    std::vector<int> geoms;  ///< its geoms
    bool skinned = false;    ///< a bone of a skin (MuJoCo <skin>): seen through the skin, no full mask
  };
  std::vector<Entry> entries;  ///< by id order
  std::vector<int> of_geom;    ///< instance id of each geom
  std::vector<int> entry_of;   ///< index into entries of each instance id (-1: none)
  explicit Instances(const mjModel& m);
};

/// The colour the previews give instance `id` (0: black), the same in every recording.
void instance_colour(int id, std::uint8_t rgb[3]);

/// BOP's models_info.json entry of an instance, in mm in its frame (the body's, or a world geom's): the
/// box of its geoms, and as diameter the largest distance between its geoms' bounding spheres (exact for
/// one sphere, box or capsule; an upper bound otherwise).
struct ModelInfo {
  double min[3] = {0, 0, 0}, size[3] = {0, 0, 0};
  double diameter = 0;
};
ModelInfo model_info(const mjModel& m, const Instances::Entry& instance);

/// One frame to label: its colour (as delivered), the truth rendered with it, and its names.
struct LabelledFrame {
  const perception::ColourImage& colour;
  const sim::IdealFrame& truth;           ///< with geom ids
  const perception::CameraIntrinsics& intrinsics;
  std::int64_t index = 0;
  double timestamp = 0;                   ///< s
  std::string stem;                       ///< file stem of its masks, e.g. the TUM stamp
  std::string rgb, depth;                 ///< its footage files, relative to the folder ("" = none)
  const perception::DepthImage* depth_m = nullptr;  ///< the delivered depth (m), for BOP's valid pixels; null: none
};

class FootageLabels {
 public:
  /// Labels of `camera_name`'s frames under `folder`, their files written by `writer` (in this thread
  /// when none is given). @throws std::runtime_error naming the folder when it cannot be written.
  /// `sets`: what it writes (tum and previews' preview.avi are TumRecorder's); labels.jsonl,
  /// groundtruth.txt and instances.json always.
  FootageLabels(std::filesystem::path folder, const sim::MujocoWorld& world, const std::string& camera_name, double rate_hz,
                perception::FileWriter* writer = nullptr, const RecordLabels& sets = {});
  ~FootageLabels();
  FootageLabels(const FootageLabels&) = delete;
  FootageLabels& operator=(const FootageLabels&) = delete;

  /// The labels of a frame in the world's current state, with the task's own (`task`, an object;
  /// empty: none). `renderer` (the frame's) draws the visible instances' full masks.
  /// @throws std::runtime_error on a truth without geom ids, or the writer's first error.
  void write(const LabelledFrame& frame, const sim::MujocoWorld& world, sim::RgbdRenderer& renderer,
             const nlohmann::ordered_json& task);
  /// A delivered frame of a simulated RGB-D camera (its last truth), named as the TUM layout names it.
  void write(const perception::RgbdFrame& frame, const sim::MujocoWorld& world, sim::SimulatedRgbdCamera& camera,
             const nlohmann::ordered_json& task);
  /// Waits for the writer, flushes the files, writes coco_instances.json and finalises the mask preview
  /// (of the frames written, when the writer failed). @throws the writer's first error.
  void close();

 private:
  void finalise();

  std::filesystem::path folder_;
  RecordLabels sets_;
  Instances instances_;
  std::vector<std::string> cards_;  // the model's card labels (card_<label> bodies)
  // coco_instances.json's images and annotations, a JSON object per line, streamed to scratch files and
  // joined on close (a long recording's RLE masks do not fit in memory as JSON).
  std::ofstream coco_images_, coco_annotations_;
  long long coco_image_count_ = 0, coco_annotation_count_ = 0;
  std::unique_ptr<nlohmann::ordered_json> bop_camera_, bop_gt_, bop_gt_info_;  // bop/: frames with depth only
  std::unique_ptr<nlohmann::ordered_json> bop_models_;          // models_info.json, from the model at construction
  std::unique_ptr<nlohmann::ordered_json> bop_dataset_camera_;  // camera.json, from the first frame
  int bop_images_ = 0;          // given to the writer
  int bop_images_written_ = 0;  // written by it
  std::ofstream labels_, trajectory_;
  std::unique_ptr<perception::MjpegAviWriter> preview_;
  std::vector<std::uint8_t> preview_colours_;  // instance_colour() of each id
  bool snapshot_mask_written_ = false;
  double rate_hz_;
  std::unique_ptr<perception::FileWriter> own_writer_;
  perception::FileWriter* writer_;
  bool closed_ = false;
};

}  // namespace twinrig::scenarios
