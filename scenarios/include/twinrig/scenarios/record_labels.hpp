#pragma once
// What a recording writes (docs/footage.md), chosen with `--labels`: each set of files on its own.
#include <string>

namespace twinrig::scenarios {

struct RecordLabels {
  bool tum = true;         ///< rgb/, depth/ (depth_raw/), rgb.txt, depth.txt, associations.txt, camera.yaml
  bool masks = true;       ///< mask/: 16-bit instance masks
  bool full_masks = true;  ///< mask_full/: each visible object's full (amodal) mask, and its visible fraction
  bool coco = true;        ///< coco_instances.json
  bool bop = true;         ///< bop/: BOP's scene layout (links to tum's frames, so it needs tum)
  bool previews = true;    ///< preview.avi (colour beside depth), mask_preview.avi (colour beside the mask)

  /// Any set that needs the ground truth of each frame: labels.jsonl, groundtruth.txt, instances.json.
  bool ground_truth() const { return masks || full_masks || coco || bop; }
  /// The names `parse` takes, comma separated.
  static const char* names();
  /// "all", or a comma-separated list of tum, masks, full_masks, coco, bop, previews.
  /// @throws std::invalid_argument naming a name it does not know, an empty list or bop without tum.
  static RecordLabels parse(const std::string& list);
  /// The list `parse` reads back.
  std::string to_string() const;
};

}  // namespace twinrig::scenarios
