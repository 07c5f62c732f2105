#pragma once
// 0 / 255 masks as 8-bit grey PNG files, encoded from their runs: a recording writes a full and a
// visible mask per object per frame, mostly empty, and this costs what the runs cost, not the pixels.
#include <cstdint>
#include <vector>

#include "twinrig/perception/image.hpp"

namespace twinrig::perception {

/// A mask by rows of spans of 255 (the rest 0): row v's spans are spans[row_begin[v] .. row_begin[v + 1]),
/// each [begin, end) columns, left to right, apart.
struct MaskSpans {
  int width = 0, height = 0;
  std::vector<std::uint32_t> row_begin;  ///< height + 1 entries
  struct Span {
    int begin, end;
  };
  std::vector<Span> spans;

  MaskSpans() = default;
  MaskSpans(int width, int height);
  /// Adds [begin, end) to the last row started (rows are started in order by start_row()).
  void start_row() { row_begin.push_back(static_cast<std::uint32_t>(spans.size())); }
  void add(int begin, int end) { spans.push_back({begin, end}); }
  /// Ends the last row (row_begin gets its closing entry once every row is started).
  void finish() { row_begin.push_back(static_cast<std::uint32_t>(spans.size())); }
  long long pixels() const;
};

/// The spans of a one-channel image's non-zero pixels. @throws std::invalid_argument for more channels.
MaskSpans spans_of(const Image<std::uint8_t>& mask);

/// The 8-bit grey PNG (filter none, one deflate block with codes made for masks) of a mask, 255 inside its spans.
/// @throws std::invalid_argument for a size out of range, spans out of the row or out of order.
std::vector<std::uint8_t> encode_mask_png(const MaskSpans& mask);

}  // namespace twinrig::perception
