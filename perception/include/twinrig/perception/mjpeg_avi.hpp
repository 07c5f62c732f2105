#pragma once
// Motion-JPEG in an AVI file (RIFF AVI 1.0 with an idx1 index), the preview format of recordings: every
// player and OpenCV read it, and writing it needs only libjpeg (no video library at start-up).
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <vector>

namespace twinrig::perception {

class MjpegAviWriter {
 public:
  /// Creates `path` for frames of width x height at `fps` frames per second, JPEG `quality` 1..100.
  /// @throws std::invalid_argument for a bad size, rate or quality; std::runtime_error naming the path.
  MjpegAviWriter(const std::filesystem::path& path, int width, int height, double fps, int quality = 90);
  /// Closes the file (as finish()); errors are swallowed: call finish() to see them.
  ~MjpegAviWriter();
  MjpegAviWriter(const MjpegAviWriter&) = delete;
  MjpegAviWriter& operator=(const MjpegAviWriter&) = delete;

  /// Appends one 8-bit RGB frame, rows `stride` bytes apart (0 = width * 3).
  /// @throws std::runtime_error naming the path on a write error or past the format's 2 GiB.
  void add_frame(const std::uint8_t* rgb, std::size_t stride = 0);
  /// Writes the index and the final sizes; the file is complete after it. Idempotent.
  void finish();

  int frames() const { return static_cast<int>(index_.size()); }

 private:
  struct Chunk {
    std::uint32_t offset, size;  // offset from the 'movi' fourcc, size without padding
  };
  void fail(const char* what) const;

  std::filesystem::path path_;
  int width_, height_, quality_;
  double fps_;
  std::ofstream out_;
  std::vector<Chunk> index_;
  std::uint32_t largest_ = 0;
  std::uint64_t movi_start_ = 0;  // file offset of the 'movi' fourcc
  bool finished_ = false;
};

}  // namespace twinrig::perception
