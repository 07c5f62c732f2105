#include "twinrig/perception/mjpeg_avi.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "twinrig/perception/image_codec.hpp"

namespace twinrig::perception {
namespace {

// File offsets of the fields patched by finish() (the header below has a fixed layout).
constexpr std::uint64_t kRiffSize = 4, kAvihMaxBytesPerSec = 36, kAvihTotalFrames = 48, kAvihBuffer = 60,
                        kStrhBuffer = 144, kStrhLength = 140, kMoviSize = 216;
constexpr std::uint64_t kMaxFileBytes = std::uint64_t{1} << 31;  // AVI 1.0's 32-bit offsets, with a margin

void put32_le(std::vector<std::uint8_t>& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put16_le(std::vector<std::uint8_t>& b, std::uint16_t v) {
  b.push_back(static_cast<std::uint8_t>(v));
  b.push_back(static_cast<std::uint8_t>(v >> 8));
}
void fourcc(std::vector<std::uint8_t>& b, const char* c) { b.insert(b.end(), c, c + 4); }

}  // namespace

MjpegAviWriter::MjpegAviWriter(const std::filesystem::path& path, int width, int height, double fps, int quality)
    : path_(path), width_(width), height_(height), quality_(quality), fps_(fps) {
  if (width <= 0 || height <= 0 || width > 65535 || height > 65535) throw std::invalid_argument(path.string() + ": bad video frame size");
  if (!(fps > 0.0) || fps > 1e6) throw std::invalid_argument(path.string() + ": the frame rate must be in (0, 1e6]");
  if (quality < 1 || quality > 100) throw std::invalid_argument(path.string() + ": JPEG quality must be in [1, 100]");
  out_.open(path, std::ios::binary | std::ios::trunc);
  if (!out_) fail("cannot create the video file");

  // Rate as a rational: dwRate / dwScale frames per second.
  const std::uint32_t scale = 1000, rate = static_cast<std::uint32_t>(std::lround(fps * scale));
  std::vector<std::uint8_t> h;
  fourcc(h, "RIFF"); put32_le(h, 0); fourcc(h, "AVI ");
  fourcc(h, "LIST"); put32_le(h, 4 + 8 + 56 + 8 + 4 + 8 + 56 + 8 + 40); fourcc(h, "hdrl");
  fourcc(h, "avih"); put32_le(h, 56);
  put32_le(h, static_cast<std::uint32_t>(std::lround(1e6 / fps)));  // microseconds per frame
  put32_le(h, 0);                                                     // max bytes per second (patched)
  put32_le(h, 0);                                                     // padding granularity
  put32_le(h, 0x10);                                                  // AVIF_HASINDEX
  put32_le(h, 0);                                                     // total frames (patched)
  put32_le(h, 0);                                                     // initial frames
  put32_le(h, 1);                                                     // streams
  put32_le(h, 0);                                                     // suggested buffer size (patched)
  put32_le(h, static_cast<std::uint32_t>(width)); put32_le(h, static_cast<std::uint32_t>(height));
  for (int i = 0; i < 4; ++i) put32_le(h, 0);
  fourcc(h, "LIST"); put32_le(h, 4 + 8 + 56 + 8 + 40); fourcc(h, "strl");
  fourcc(h, "strh"); put32_le(h, 56);
  fourcc(h, "vids"); fourcc(h, "MJPG");
  put32_le(h, 0);                      // flags
  put16_le(h, 0); put16_le(h, 0);         // priority, language
  put32_le(h, 0);                      // initial frames
  put32_le(h, scale); put32_le(h, rate);  // dwScale, dwRate
  put32_le(h, 0);                      // start
  put32_le(h, 0);                      // length in frames (patched)
  put32_le(h, 0);                      // suggested buffer size (patched)
  put32_le(h, 0xffffffffu);            // quality: default
  put32_le(h, 0);                      // sample size: varies
  put16_le(h, 0); put16_le(h, 0); put16_le(h, static_cast<std::uint16_t>(width)); put16_le(h, static_cast<std::uint16_t>(height));
  fourcc(h, "strf"); put32_le(h, 40);  // BITMAPINFOHEADER
  put32_le(h, 40); put32_le(h, static_cast<std::uint32_t>(width)); put32_le(h, static_cast<std::uint32_t>(height));
  put16_le(h, 1); put16_le(h, 24); fourcc(h, "MJPG");
  put32_le(h, static_cast<std::uint32_t>(width) * static_cast<std::uint32_t>(height) * 3);
  for (int i = 0; i < 4; ++i) put32_le(h, 0);
  fourcc(h, "LIST"); put32_le(h, 0); fourcc(h, "movi");
  movi_start_ = h.size() - 4;
  if (movi_start_ != kMoviSize + 4) throw std::logic_error("AVI header layout");
  out_.write(reinterpret_cast<const char*>(h.data()), static_cast<std::streamsize>(h.size()));
  if (!out_) fail("cannot write the video header");
}

MjpegAviWriter::~MjpegAviWriter() {
  try {
    finish();
  } catch (...) {
  }
}

void MjpegAviWriter::fail(const char* what) const { throw std::runtime_error(path_.string() + ": " + what); }

void MjpegAviWriter::add_frame(const std::uint8_t* rgb, std::size_t stride) {
  if (finished_) fail("frame added after the video was finished");
  const std::vector<std::uint8_t> jpeg = encode_jpeg(rgb, width_, height_, 3, quality_, stride);
  const std::uint64_t at = static_cast<std::uint64_t>(out_.tellp());
  const std::uint64_t padded = jpeg.size() + (jpeg.size() & 1);
  if (at + 8 + padded + 16 * (index_.size() + 1) > kMaxFileBytes) fail("over 2 GiB: the AVI format's limit (record fewer frames)");
  std::vector<std::uint8_t> head;
  fourcc(head, "00dc");
  put32_le(head, static_cast<std::uint32_t>(jpeg.size()));
  out_.write(reinterpret_cast<const char*>(head.data()), 8);
  out_.write(reinterpret_cast<const char*>(jpeg.data()), static_cast<std::streamsize>(jpeg.size()));
  if (jpeg.size() & 1) out_.put('\0');
  if (!out_) fail("cannot write a video frame");
  index_.push_back({static_cast<std::uint32_t>(at - movi_start_), static_cast<std::uint32_t>(jpeg.size())});
  largest_ = std::max<std::uint32_t>(largest_, static_cast<std::uint32_t>(jpeg.size()));
}

void MjpegAviWriter::finish() {
  if (finished_) return;
  finished_ = true;
  const std::uint64_t movi_end = static_cast<std::uint64_t>(out_.tellp());
  std::vector<std::uint8_t> idx;
  fourcc(idx, "idx1");
  put32_le(idx, static_cast<std::uint32_t>(16 * index_.size()));
  for (const Chunk& c : index_) {
    fourcc(idx, "00dc");
    put32_le(idx, 0x10);  // AVIIF_KEYFRAME: every MJPEG frame is one
    put32_le(idx, c.offset);
    put32_le(idx, c.size);
  }
  out_.write(reinterpret_cast<const char*>(idx.data()), static_cast<std::streamsize>(idx.size()));
  const std::uint64_t end = static_cast<std::uint64_t>(out_.tellp());
  const auto patch = [&](std::uint64_t at, std::uint64_t value) {
    std::vector<std::uint8_t> b;
    put32_le(b, static_cast<std::uint32_t>(value));
    out_.seekp(static_cast<std::streamoff>(at));
    out_.write(reinterpret_cast<const char*>(b.data()), 4);
  };
  const std::uint64_t buffer = largest_ + 8;
  patch(kRiffSize, end - 8);
  patch(kAvihMaxBytesPerSec, static_cast<std::uint64_t>(std::ceil(static_cast<double>(buffer) * fps_)));
  patch(kAvihTotalFrames, index_.size());
  patch(kAvihBuffer, buffer);
  patch(kStrhLength, index_.size());
  patch(kStrhBuffer, buffer);
  patch(kMoviSize, movi_end - (kMoviSize + 4));
  out_.close();
  if (!out_) fail("cannot finish the video file");
}

}  // namespace twinrig::perception
