#include "twinrig/perception/mask_png.hpp"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <stdexcept>
#include <string>

namespace twinrig::perception {
namespace {

// Deflate's bits, least significant first (RFC 1951 3.1.1); Huffman codes go in most significant bit first.
class BitWriter {
 public:
  explicit BitWriter(std::vector<std::uint8_t>& out) : out_(out) {}
  void bits(std::uint32_t value, int count) {  // value's low `count` bits, LSB first
    acc_ |= static_cast<std::uint64_t>(value) << used_;
    used_ += count;
    while (used_ >= 8) {
      out_.push_back(static_cast<std::uint8_t>(acc_));
      acc_ >>= 8;
      used_ -= 8;
    }
  }
  void code(std::uint32_t code, int length) {  // a Huffman code, MSB first
    std::uint32_t reversed = 0;
    for (int i = 0; i < length; ++i) reversed |= ((code >> i) & 1u) << (length - 1 - i);
    bits(reversed, length);
  }
  void flush() {
    if (used_ > 0) out_.push_back(static_cast<std::uint8_t>(acc_));
    acc_ = 0, used_ = 0;
  }

 private:
  std::vector<std::uint8_t>& out_;
  std::uint64_t acc_ = 0;
  int used_ = 0;
};

// A Huffman code's bits and length.
struct Code {
  std::uint32_t bits = 0;
  int length = 0;
};

// The canonical codes of a set of code lengths (RFC 1951 3.2.2; 0 = symbol unused).
template <std::size_t N>
std::array<Code, N> canonical(const std::array<int, N>& lengths) {
  int count[16] = {}, next[16] = {};
  for (int l : lengths) ++count[l];
  count[0] = 0;
  for (int bits = 1, code = 0; bits < 16; ++bits) next[bits] = code = (code + count[bits - 1]) << 1;
  std::array<Code, N> codes{};
  for (std::size_t s = 0; s < N; ++s)
    if (lengths[s] > 0) codes[s] = {static_cast<std::uint32_t>(next[lengths[s]]++), lengths[s]};
  return codes;
}

// One dynamic-Huffman block's codes, chosen once for masks: match length 258 (long runs) in 1 bit, the
// literals 0 and 255 in 3, the other lengths and the end of block in 6 or 7; the one distance (1) in 1.
// Every code complete, as inflate wants them.
constexpr int kLiteralLengthCodes = 286;
struct MaskCodes {
  std::array<int, kLiteralLengthCodes> lengths{};
  std::array<Code, kLiteralLengthCodes> codes;
  MaskCodes() {
    lengths[0] = lengths[255] = 3;
    lengths[285] = 1;
    for (int s = 256; s < 285; ++s) lengths[s] = s >= 257 && s <= 259 ? 6 : 7;
    codes = canonical(lengths);
  }
  static const MaskCodes& get() {
    static const MaskCodes c;
    return c;
  }
};

void symbol(BitWriter& w, int s) {
  const Code& c = MaskCodes::get().codes[static_cast<std::size_t>(s)];
  w.code(c.bits, c.length);
}

// The block header: the code lengths above, themselves Huffman-coded (RFC 1951 3.2.7).
void block_header(BitWriter& w) {
  w.bits(1, 1);  // BFINAL: the only block
  w.bits(2, 2);  // BTYPE 10: dynamic Huffman codes
  // The code-length alphabet's codes for the symbols used: 1, 3, 6, 7 and 18 (a run of 11-138 zeros).
  std::array<int, 19> cl_lengths{};
  cl_lengths[3] = cl_lengths[7] = cl_lengths[18] = 2;
  cl_lengths[1] = cl_lengths[6] = 3;
  const std::array<Code, 19> cl = canonical(cl_lengths);
  static const int order[19] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};
  constexpr int kOrderUsed = 18;  // up to symbol 1's place
  w.bits(kLiteralLengthCodes - 257, 5);  // HLIT
  w.bits(0, 5);                          // HDIST: one distance code
  w.bits(kOrderUsed - 4, 4);             // HCLEN
  for (int i = 0; i < kOrderUsed; ++i) w.bits(static_cast<std::uint32_t>(cl_lengths[order[i]]), 3);
  const auto length = [&](int l) { w.code(cl[l].bits, cl[l].length); };
  const auto zeros = [&](int n) {  // n in 11..138
    w.code(cl[18].bits, cl[18].length);
    w.bits(static_cast<std::uint32_t>(n - 11), 7);
  };
  const auto& lengths = MaskCodes::get().lengths;
  length(lengths[0]);
  zeros(138), zeros(254 - 138);  // symbols 1..254
  for (int s = 255; s < kLiteralLengthCodes; ++s) length(lengths[static_cast<std::size_t>(s)]);
  length(1);  // distance code 0
}

// A match of `length` (3..258) at distance 1: the previous byte repeated.
void repeat_previous(BitWriter& w, int length) {
  static const int base[] = {3,  4,  5,  6,  7,  8,  9,  10, 11,  13,  15,  17,  19,  23, 27,
                             31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
  static const int extra[] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
  int i = 28;
  while (base[i] > length) --i;
  symbol(w, 257 + i);
  if (extra[i] > 0) w.bits(static_cast<std::uint32_t>(length - base[i]), extra[i]);
  w.code(0, 1);  // distance code 0 (its one-bit code): distance 1
}

// The deflate stream and Adler-32 of a sequence of runs of equal bytes, a run at a time.
class RunDeflater {
 public:
  explicit RunDeflater(std::vector<std::uint8_t>& out) : w_(out) { block_header(w_); }
  void run(std::uint8_t value, long long n) {
    if (n <= 0) return;
    if (n_ > 0 && value == value_) {
      n_ += n;
      return;
    }
    emit();
    value_ = value, n_ = n;
  }
  std::uint32_t finish() {
    emit();
    symbol(w_, 256);  // end of block
    w_.flush();
    return static_cast<std::uint32_t>((b_ << 16) | a_);
  }

 private:
  void emit() {
    if (n_ == 0) return;
    // Adler-32 over n equal bytes v: A += n v, B += n A + v n (n + 1) / 2 (mod 65521).
    constexpr std::uint64_t kMod = 65521;
    const std::uint64_t n = static_cast<std::uint64_t>(n_) % kMod, v = value_;
    const std::uint64_t tri = (static_cast<std::uint64_t>(n_) % (2 * kMod)) * ((static_cast<std::uint64_t>(n_) + 1) % (2 * kMod)) / 2 % kMod;
    b_ = (b_ + n * a_ + v * tri) % kMod;
    a_ = (a_ + n * v) % kMod;
    // The byte once, then matches of up to 258 repeating it; a tail under 3 as literals.
    symbol(w_, value_);
    long long left = n_ - 1;
    while (left >= 3) {
      const int length = static_cast<int>(std::min<long long>(left, 258));
      repeat_previous(w_, length);
      left -= length;
    }
    for (; left > 0; --left) symbol(w_, value_);
    n_ = 0;
  }

  BitWriter w_;
  std::uint8_t value_ = 0;
  long long n_ = 0;
  std::uint64_t a_ = 1, b_ = 0;
};

void put32_be(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<std::uint8_t>(v >> s));
}

// A PNG chunk: length, type, data, CRC of type and data.
void chunk(std::vector<std::uint8_t>& png, const char type[4], const std::vector<std::uint8_t>& data) {
  put32_be(png, static_cast<std::uint32_t>(data.size()));
  const std::size_t at = png.size();
  png.insert(png.end(), type, type + 4);
  png.insert(png.end(), data.begin(), data.end());
  put32_be(png, static_cast<std::uint32_t>(crc32(0, png.data() + at, static_cast<uInt>(png.size() - at))));
}

}  // namespace

MaskSpans::MaskSpans(int w, int h) : width(w), height(h) { row_begin.reserve(static_cast<std::size_t>(h) + 1); }

long long MaskSpans::pixels() const {
  long long n = 0;
  for (const Span& s : spans) n += s.end - s.begin;
  return n;
}

MaskSpans spans_of(const Image<std::uint8_t>& mask) {
  if (mask.channels != 1) throw std::invalid_argument("spans_of: a one-channel mask is needed");
  MaskSpans m(mask.width, mask.height);
  for (int v = 0; v < mask.height; ++v) {
    m.start_row();
    const std::uint8_t* row = &mask.at(0, v);
    for (int u = 0; u < mask.width;) {
      if (!row[u]) {
        ++u;
        continue;
      }
      const int begin = u;
      while (u < mask.width && row[u]) ++u;
      m.add(begin, u);
    }
  }
  m.finish();
  return m;
}

std::vector<std::uint8_t> encode_mask_png(const MaskSpans& m) {
  if (m.width <= 0 || m.height <= 0 || m.width > (1 << 24) || m.height > (1 << 24))
    throw std::invalid_argument("encode_mask_png: size " + std::to_string(m.width) + " x " + std::to_string(m.height) + " out of range");
  if (m.row_begin.size() != static_cast<std::size_t>(m.height) + 1 || m.row_begin.back() != m.spans.size())
    throw std::invalid_argument("encode_mask_png: " + std::to_string(m.row_begin.size()) + " row starts for " +
                                std::to_string(m.height) + " rows");
  std::vector<std::uint8_t> idat = {0x78, 0x01};  // zlib header: deflate, 32 KiB window, no dictionary
  RunDeflater deflater(idat);
  for (int v = 0; v < m.height; ++v) {
    if (m.row_begin[v + 1] < m.row_begin[v])
      throw std::invalid_argument("encode_mask_png: row " + std::to_string(v) + " ends before it begins");
    deflater.run(0, 1);  // the row's filter byte: none
    int at = 0;
    for (std::uint32_t i = m.row_begin[v]; i < m.row_begin[v + 1]; ++i) {
      const MaskSpans::Span& s = m.spans[i];
      if (s.begin < at || s.end <= s.begin || s.end > m.width)
        throw std::invalid_argument("encode_mask_png: row " + std::to_string(v) + ": span [" + std::to_string(s.begin) + ", " +
                                    std::to_string(s.end) + ") out of the row or out of order");
      deflater.run(0, s.begin - at);
      deflater.run(255, s.end - s.begin);
      at = s.end;
    }
    deflater.run(0, m.width - at);
  }
  put32_be(idat, deflater.finish());

  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<std::uint8_t> header;
  put32_be(header, static_cast<std::uint32_t>(m.width));
  put32_be(header, static_cast<std::uint32_t>(m.height));
  header.insert(header.end(), {8, 0, 0, 0, 0});  // 8-bit grey, deflate, adaptive filtering, no interlace
  chunk(png, "IHDR", header);
  chunk(png, "IDAT", idat);
  chunk(png, "IEND", {});
  return png;
}

}  // namespace twinrig::perception
