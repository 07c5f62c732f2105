#include "twinrig/perception/image_codec.hpp"

#include <jpeglib.h>
#include <png.h>

#include <bit>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>

// libpng and libjpeg report errors by longjmp. Every function below that calls into them sets its jump
// point first and creates no C++ object with a destructor after it, so a jump skips nothing.

namespace twinrig::perception {
namespace {

static_assert(std::endian::native == std::endian::little, "16-bit PNG samples are swapped to little-endian");
// A bound on decoded pixels (as OpenCV's 2^30), so that a corrupt header cannot ask for terabytes.
constexpr double kMaxPixels = 1 << 30;

// ---------------------------------------------------------------- PNG

struct PngStatus {
  std::jmp_buf jump;
  char message[256] = "";
};

void png_fail(png_structp png, png_const_charp message) {
  auto* s = static_cast<PngStatus*>(png_get_error_ptr(png));
  std::snprintf(s->message, sizeof s->message, "%s", message);
  std::longjmp(s->jump, 1);
}
void png_ignore_warning(png_structp, png_const_charp) {}

struct PngSource {
  const std::uint8_t* data;
  std::size_t size, at;
};
void png_read_memory(png_structp png, png_bytep out, png_size_t n) {
  auto* src = static_cast<PngSource*>(png_get_io_ptr(png));
  if (n > src->size - src->at) png_error(png, "the file ends early");
  std::memcpy(out, src->data + src->at, n);
  src->at += n;
}

struct PngLayout {
  png_uint_32 width = 0, height = 0;
  int channels = 0, bits = 0;
  std::size_t row_bytes = 0;
};

// Reads the header and sets the transforms: palette -> RGB, grey < 8 bits -> 8, tRNS -> alpha, 16-bit
// samples in host (little-endian) order.
bool png_start(png_structp png, png_infop info, PngStatus& status, PngLayout& layout) {
  if (setjmp(status.jump)) return false;
  png_read_info(png, info);
  const int colour = png_get_color_type(png, info), depth = png_get_bit_depth(png, info);
  if (colour == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (colour == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  if (depth == 16) png_set_swap(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  layout.width = png_get_image_width(png, info);
  layout.height = png_get_image_height(png, info);
  layout.channels = png_get_channels(png, info);
  layout.bits = png_get_bit_depth(png, info);
  layout.row_bytes = png_get_rowbytes(png, info);
  return true;
}

bool png_rows(png_structp png, png_infop info, PngStatus& status, png_bytepp rows) {
  if (setjmp(status.jump)) return false;
  png_read_image(png, rows);
  png_read_end(png, info);
  return true;
}

DecodedImage decode_png(const std::uint8_t* bytes, std::size_t size, const std::string& name) {
  PngStatus status;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &status, png_fail, png_ignore_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    throw ImageFileError(name + ": out of memory reading the PNG");
  }
  PngSource source{bytes, size, 0};
  png_set_read_fn(png, &source, png_read_memory);
  png_set_user_limits(png, 1u << 16, 1u << 16);
  PngLayout layout;
  DecodedImage out;
  bool ok = png_start(png, info, status, layout);
  if (ok && static_cast<double>(layout.width) * layout.height > kMaxPixels) {
    std::snprintf(status.message, sizeof status.message, "%u x %u pixels is too large", layout.width, layout.height);
    ok = false;
  }
  if (ok && (layout.bits != 8 && layout.bits != 16)) {
    std::snprintf(status.message, sizeof status.message, "%d-bit samples are not supported", layout.bits);
    ok = false;
  }
  if (ok) {
    out.width = static_cast<int>(layout.width);
    out.height = static_cast<int>(layout.height);
    out.channels = layout.channels;
    out.bits = layout.bits;
    const std::size_t samples = static_cast<std::size_t>(out.width) * out.height * out.channels;
    std::uint8_t* base = nullptr;
    if (out.bits == 8) {
      out.samples8.resize(samples);
      base = out.samples8.data();
    } else {
      out.samples16.resize(samples);
      base = reinterpret_cast<std::uint8_t*>(out.samples16.data());
    }
    std::vector<png_bytep> rows(layout.height);
    for (png_uint_32 r = 0; r < layout.height; ++r) rows[r] = base + r * layout.row_bytes;
    ok = png_rows(png, info, status, rows.data());
  }
  png_destroy_read_struct(&png, &info, nullptr);
  if (!ok) throw ImageFileError(name + ": not a readable PNG (" + status.message + ")");
  return out;
}

struct PngSink {
  std::vector<std::uint8_t>* bytes;
};
void png_write_memory(png_structp png, png_bytep data, png_size_t n) {
  auto* sink = static_cast<PngSink*>(png_get_io_ptr(png));
  sink->bytes->insert(sink->bytes->end(), data, data + n);
}
void png_flush_nothing(png_structp) {}

bool png_write_all(png_structp png, png_infop info, PngStatus& status, int width, int height, int bits, int colour,
                   PngFilter filter, png_bytepp rows) {
  if (setjmp(status.jump)) return false;
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), bits, colour,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 1);
  png_set_compression_strategy(png, 3);  // Z_RLE: fast, and small on rendered frames
  if (filter == PngFilter::none) png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
  if (filter == PngFilter::up) png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_UP);
  png_write_info(png, info);
  if (bits == 16) png_set_swap(png);
  png_write_image(png, rows);
  png_write_end(png, info);
  return true;
}

// ---------------------------------------------------------------- JPEG

struct JpegError {
  jpeg_error_mgr manager;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = "";
};

void jpeg_fail(j_common_ptr cinfo) {
  auto* e = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, e->message);
  std::longjmp(e->jump, 1);
}
void jpeg_quiet(j_common_ptr, int) {}

// The EXIF orientation tag (0x0112) of an APP1 "Exif" marker, 1 when absent or unreadable.
int exif_orientation(const jpeg_decompress_struct& cinfo) {
  for (jpeg_saved_marker_ptr m = cinfo.marker_list; m; m = m->next) {
    if (m->marker != JPEG_APP0 + 1 || m->data_length < 14 || std::memcmp(m->data, "Exif\0\0", 6) != 0) continue;
    const std::uint8_t* t = m->data + 6;
    const std::size_t n = m->data_length - 6;
    const bool little = t[0] == 'I';
    auto u16 = [&](std::size_t at) -> unsigned { return little ? t[at] | t[at + 1] << 8 : t[at] << 8 | t[at + 1]; };
    auto u32 = [&](std::size_t at) -> std::size_t {
      return little ? std::size_t{t[at]} | std::size_t{t[at + 1]} << 8 | std::size_t{t[at + 2]} << 16 | std::size_t{t[at + 3]} << 24
                    : std::size_t{t[at]} << 24 | std::size_t{t[at + 1]} << 16 | std::size_t{t[at + 2]} << 8 | std::size_t{t[at + 3]};
    };
    const std::size_t ifd = u32(4);
    if (ifd + 2 > n) return 1;
    const unsigned entries = u16(ifd);
    for (unsigned i = 0; i < entries && ifd + 2 + 12 * (i + 1) <= n; ++i) {
      const std::size_t e = ifd + 2 + 12 * i;
      if (u16(e) == 0x0112) {
        const unsigned v = u16(e + 8);
        return v >= 1 && v <= 8 ? static_cast<int>(v) : 1;
      }
    }
  }
  return 1;
}

struct JpegLayout {
  int width = 0, height = 0, channels = 0, orientation = 1;
};

bool jpeg_start(jpeg_decompress_struct& cinfo, JpegError& error, const std::uint8_t* bytes, std::size_t size,
                JpegLayout& layout) {
  if (setjmp(error.jump)) return false;
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, bytes, static_cast<unsigned long>(size));
  jpeg_save_markers(&cinfo, JPEG_APP0 + 1, 0xffff);
  jpeg_read_header(&cinfo, TRUE);
  if (cinfo.num_components != 1 && cinfo.num_components != 3) {  // CMYK / YCCK
    std::snprintf(error.message, sizeof error.message, "%d-component (CMYK) JPEGs are not supported", cinfo.num_components);
    return false;
  }
  cinfo.out_color_space = cinfo.num_components == 1 ? JCS_GRAYSCALE : JCS_RGB;
  jpeg_start_decompress(&cinfo);
  layout.width = static_cast<int>(cinfo.output_width);
  layout.height = static_cast<int>(cinfo.output_height);
  layout.channels = cinfo.output_components;
  layout.orientation = exif_orientation(cinfo);
  return true;
}

bool jpeg_rows(jpeg_decompress_struct& cinfo, JpegError& error, std::uint8_t* out, std::size_t row_bytes) {
  if (setjmp(error.jump)) return false;
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = out + cinfo.output_scanline * row_bytes;
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  return true;
}

DecodedImage decode_jpeg(const std::uint8_t* bytes, std::size_t size, const std::string& name) {
  jpeg_decompress_struct cinfo;
  JpegError error;
  cinfo.err = jpeg_std_error(&error.manager);
  error.manager.error_exit = jpeg_fail;
  error.manager.emit_message = jpeg_quiet;
  JpegLayout layout;
  DecodedImage out;
  bool ok = jpeg_start(cinfo, error, bytes, size, layout);
  if (ok && static_cast<double>(layout.width) * layout.height > kMaxPixels) {
    std::snprintf(error.message, sizeof error.message, "%d x %d pixels is too large", layout.width, layout.height);
    ok = false;
  }
  if (ok) {
    out.width = layout.width;
    out.height = layout.height;
    out.channels = layout.channels;
    out.exif_orientation = layout.orientation;
    out.samples8.resize(static_cast<std::size_t>(out.width) * out.height * out.channels);
    ok = jpeg_rows(cinfo, error, out.samples8.data(), static_cast<std::size_t>(out.width) * out.channels);
  }
  jpeg_destroy_decompress(&cinfo);
  if (!ok) throw ImageFileError(name + ": not a readable JPEG (" + error.message + ")");
  return out;
}

bool jpeg_write_all(jpeg_compress_struct& cinfo, JpegError& error, const std::uint8_t* samples, int width, int height,
                    int channels, int quality, std::size_t stride, unsigned char** buffer, unsigned long* size) {
  if (setjmp(error.jump)) return false;
  jpeg_create_compress(&cinfo);
  jpeg_mem_dest(&cinfo, buffer, size);
  cinfo.image_width = static_cast<JDIMENSION>(width);
  cinfo.image_height = static_cast<JDIMENSION>(height);
  cinfo.input_components = channels;
  cinfo.in_color_space = channels == 1 ? JCS_GRAYSCALE : JCS_RGB;
  jpeg_set_defaults(&cinfo);
  jpeg_set_quality(&cinfo, quality, TRUE);
  jpeg_start_compress(&cinfo, TRUE);
  while (cinfo.next_scanline < cinfo.image_height) {
    JSAMPROW row = const_cast<std::uint8_t*>(samples + cinfo.next_scanline * stride);
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  return true;
}

void check_size(int width, int height, int channels, const char* what) {
  if (width <= 0 || height <= 0 || channels < 1 || channels > 4)
    throw std::invalid_argument(std::string(what) + ": bad image size " + std::to_string(width) + " x " +
                                std::to_string(height) + " x " + std::to_string(channels));
}

}  // namespace

DecodedImage decode_image(const std::uint8_t* bytes, std::size_t size, const std::string& name) {
  static const std::uint8_t png_signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (size >= 8 && std::memcmp(bytes, png_signature, 8) == 0) return decode_png(bytes, size, name);
  if (size >= 3 && bytes[0] == 0xff && bytes[1] == 0xd8 && bytes[2] == 0xff) return decode_jpeg(bytes, size, name);
  throw ImageFileError(name + ": neither a PNG nor a JPEG file");
}

DecodedImage read_image_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ImageFileError(path.string() + ": cannot open the image file");
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw ImageFileError(path.string() + ": cannot read the image file");
  return decode_image(bytes.data(), bytes.size(), path.string());
}

std::vector<std::uint8_t> encode_png(const void* samples, int width, int height, int channels, int bits, std::size_t stride,
                                     PngFilter filter) {
  check_size(width, height, channels, "encode_png");
  if (bits != 8 && bits != 16) throw std::invalid_argument("encode_png: bits must be 8 or 16");
  if (stride == 0) stride = static_cast<std::size_t>(width) * channels;
  static const int colour_types[] = {PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGBA};
  std::vector<std::uint8_t> bytes;
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  const std::size_t row_bytes = stride * static_cast<std::size_t>(bits / 8);
  for (int r = 0; r < height; ++r)
    rows[static_cast<std::size_t>(r)] = const_cast<png_bytep>(static_cast<const std::uint8_t*>(samples) + r * row_bytes);
  PngStatus status;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &status, png_fail, png_ignore_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw std::runtime_error("encode_png: out of memory");
  }
  PngSink sink{&bytes};
  png_set_write_fn(png, &sink, png_write_memory, png_flush_nothing);
  const bool ok = png_write_all(png, info, status, width, height, bits, colour_types[channels - 1], filter, rows.data());
  png_destroy_write_struct(&png, &info);
  if (!ok) throw std::runtime_error(std::string("PNG encoding failed: ") + status.message);
  return bytes;
}

std::vector<std::uint8_t> encode_jpeg(const std::uint8_t* samples, int width, int height, int channels, int quality,
                                      std::size_t stride) {
  check_size(width, height, channels, "encode_jpeg");
  if (channels != 1 && channels != 3) throw std::invalid_argument("encode_jpeg: 1 or 3 channels");
  if (quality < 1 || quality > 100) throw std::invalid_argument("encode_jpeg: quality must be in [1, 100]");
  if (stride == 0) stride = static_cast<std::size_t>(width) * channels;
  jpeg_compress_struct cinfo;
  JpegError error;
  cinfo.err = jpeg_std_error(&error.manager);
  error.manager.error_exit = jpeg_fail;
  error.manager.emit_message = jpeg_quiet;
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  const bool ok = jpeg_write_all(cinfo, error, samples, width, height, channels, quality, stride, &buffer, &size);
  jpeg_destroy_compress(&cinfo);
  std::vector<std::uint8_t> bytes;
  if (ok) bytes.assign(buffer, buffer + size);
  std::free(buffer);
  if (!ok) throw std::runtime_error(std::string("JPEG encoding failed: ") + error.message);
  return bytes;
}

}  // namespace twinrig::perception
