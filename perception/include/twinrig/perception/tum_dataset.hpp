#pragma once
// RGB-D footage in the TUM RGB-D benchmark layout (Sturm et al., IROS 2012):
//   rgb/<t>.png        8-bit colour          rgb.txt    "timestamp filename" lines
//   depth/<t>.png      16-bit, depth * 5000  depth.txt
//   associations.txt   "t_rgb rgb/<t>.png t_depth depth/<t>.png" (optional when reading)
// twinrig adds camera.yaml (intrinsics, device depth format) and, for devices that deliver raw
// 11-bit codes, depth_raw/<t>.png with the codes themselves, so replay gives back the device format.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "twinrig/perception/rgbd_source.hpp"

namespace twinrig::perception {

class FileWriter;

/// TUM depth PNG scale: a 16-bit value of 5000 is one metre.
inline constexpr double kTumDepthScale = 5000.0;

/// Writes frames in the TUM layout under `folder`, plus a preview video (colour beside colour-mapped
/// depth). Every file is written atomically; index files are rewritten once a second of footage and
/// on close(), so a killed run leaves complete frames and indexes that name only complete files.
/// Frames are encoded and written by `writer` (file_writer.hpp) when one is given, in this thread when not.
class TumRecorder {
 public:
  /// @throws std::runtime_error when the folder cannot be created.
  TumRecorder(std::filesystem::path folder, const CameraIntrinsics& intrinsics, DepthFormat format,
              double frame_rate_hz, bool preview_video = true, FileWriter* writer = nullptr);
  ~TumRecorder();
  TumRecorder(const TumRecorder&) = delete;
  TumRecorder& operator=(const TumRecorder&) = delete;

  /// Appends one frame. @throws std::runtime_error on a write failure or a frame of the wrong size.
  void write(const RgbdFrame& frame);
  /// Waits for the writer, writes the indexes of the frames written and finalises the preview video.
  /// Called by the destructor if needed. @throws the writer's first error, after the indexes.
  void close();
  /// Frames given to write().
  int frames_written() const;
  const std::filesystem::path& folder() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// One data line of a TUM list file (rgb.txt, depth.txt): "timestamp filename [more columns]".
struct TumListEntry {
  double t = 0;        ///< s
  std::string file;    ///< relative to the folder
  int line = 0;        ///< 1-based line in the file
};

/// One data line of associations.txt: two "timestamp filename [more columns]" groups, in the file's
/// order (TUM's associate.py writes the first list it was given first: either rgb or depth).
struct TumAssociation {
  double t1 = 0, t2 = 0;
  std::string file1, file2;
  int line = 0;
};

/// Parses a TUM list file as TUM's associate.py reads it: '#' comment lines, blank lines, CR line
/// ends, commas or tabs between columns and columns after the filename are accepted.
/// @throws std::runtime_error "name:line: ..." for a line without a finite timestamp and a filename.
std::vector<TumListEntry> parse_tum_list(const std::string& text, const std::string& name);

/// Parses associations.txt (same rules as parse_tum_list; the second group starts at the first numeric
/// column after the first filename that is followed by a non-numeric one). @throws std::runtime_error "name:line: ...".
std::vector<TumAssociation> parse_tum_associations(const std::string& text, const std::string& name);

/// One pose of a TUM trajectory (groundtruth.txt): the colour camera's optical centre and orientation
/// in the world, "timestamp tx ty tz qx qy qz qw" (metres; unit quaternion, scalar last).
struct TumPose {
  double t = 0;
  double position[3] = {0, 0, 0};
  double quaternion[4] = {0, 0, 0, 1};  ///< qx qy qz qw
  int line = 0;
};

/// Parses a TUM trajectory file (same line rules as parse_tum_list). @throws std::runtime_error
/// "name:line: ..." for a line without eight finite numbers or whose quaternion is not of unit length
/// (within 1e-3).
std::vector<TumPose> parse_tum_trajectory(const std::string& text, const std::string& name);

/// The TUM layout's name of a timestamp ("%.6f" seconds), as in rgb/<stamp>.png.
std::string tum_stamp(double t);

/// TUM's associate.py rule: candidate pairs with |a - b| < max_difference, taken greedily from the
/// smallest difference, each stamp used at most once; the pairs (index into a, index into b) sorted by a.
std::vector<std::pair<std::size_t, std::size_t>> associate_by_time(const std::vector<double>& a, const std::vector<double>& b,
                                                                   double max_difference = 0.02);

/// The 16-bit depth value of one metre in a TUM-layout folder: camera.yaml's depth_scale (or
/// DepthMapFactor) when the file is there, else 5000. @throws std::runtime_error for a bad camera.yaml.
double tum_depth_scale(const std::filesystem::path& folder);

/// Replays footage in the TUM layout as an RgbdSource. Reads associations.txt when present (either
/// order: which column is depth is decided from rgb.txt / depth.txt, the folder names, or which file
/// reads as 16-bit), else pairs rgb.txt with depth.txt by associate.py's rule (max difference 0.02 s).
/// Intrinsics and the depth scale (`depth_scale`, or ORB-SLAM's `DepthMapFactor`; default 5000) come
/// from camera.yaml when present, else from `fallback` (default: Kinect v1 as in the TUM benchmark).
class TumReplaySource : public RgbdSource {
 public:
  /// @throws std::runtime_error naming the file when the layout is incomplete or malformed, and the
  /// count and first names of listed files that are missing.
  explicit TumReplaySource(std::filesystem::path folder,
                           std::optional<CameraIntrinsics> fallback = std::nullopt);
  std::optional<RgbdFrame> next() override;
  CameraIntrinsics intrinsics() const override { return intrinsics_; }
  std::size_t size() const { return entries_.size(); }
  /// Passes over up to `frames` frames without reading their files (a frame deep in a long recording);
  /// returns how many it passed.
  std::size_t skip(std::size_t frames);
  DepthFormat depth_format() const { return format_; }
  /// 16-bit depth value of one metre in the depth PNGs.
  double depth_scale() const { return depth_scale_; }

 private:
  struct Entry {
    double t_rgb, t_depth;
    std::string rgb, depth;
  };
  std::filesystem::path folder_;
  CameraIntrinsics intrinsics_;
  DepthFormat format_ = DepthFormat::kMetres;
  double depth_scale_ = kTumDepthScale;
  std::vector<Entry> entries_;
  std::size_t cursor_ = 0;
};

}  // namespace twinrig::perception
