// PNG and JPEG through libpng / libjpeg-turbo (image_codec.hpp, read_mat, png_of), checked against OpenCV's
// own codecs as the reader and writer that are not ours.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "twinrig/perception/image_codec.hpp"
#include "twinrig/perception/mjpeg_avi.hpp"
#include "twinrig/perception/opencv_image.hpp"
#include "twinrig/perception/random.hpp"

using namespace twinrig;
namespace fs = std::filesystem;

namespace {

// A test picture: smooth gradients, sharp edges and seeded noise (what JPEG and PNG filters differ on).
cv::Mat picture(int width, int height, int type, std::uint64_t seed) {
  cv::Mat m(height, width, type);
  std::uint64_t state = seed;
  const int channels = m.channels();
  const bool sixteen = m.depth() == CV_16U;
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u)
      for (int c = 0; c < channels; ++c) {
        const double noise = static_cast<double>(perception::splitmix64(state) % 32);
        double x = (u * (c + 1) * 3 + v * 2) % 256 + ((u / 16 + v / 16) % 2) * 60 + noise;
        x = std::min(x, 255.0);
        if (sixteen) m.ptr<std::uint16_t>(v)[channels * u + c] = static_cast<std::uint16_t>(x * 257);
        else m.ptr<std::uint8_t>(v)[channels * u + c] = static_cast<std::uint8_t>(x);
      }
  return m;
}

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "twinrig_test_image_codec";
  fs::create_directories(dir);
  return dir / name;
}

void write_bytes(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

// A JPEG with an APP1 EXIF segment carrying orientation `o` (little-endian TIFF header, one IFD entry).
std::vector<std::uint8_t> with_orientation(const std::vector<std::uint8_t>& jpeg, int o) {
  const std::vector<std::uint8_t> tiff = {'I', 'I', 42, 0, 8, 0, 0, 0, 1, 0, 0x12, 0x01, 3, 0, 1, 0, 0, 0,
                                          static_cast<std::uint8_t>(o), 0, 0, 0, 0, 0, 0, 0};
  std::vector<std::uint8_t> app1 = {0xff, 0xe1, 0, 0, 'E', 'x', 'i', 'f', 0, 0};
  app1.insert(app1.end(), tiff.begin(), tiff.end());
  const std::size_t length = app1.size() - 2;
  app1[2] = static_cast<std::uint8_t>(length >> 8);
  app1[3] = static_cast<std::uint8_t>(length & 0xff);
  std::vector<std::uint8_t> out = app1;
  out.insert(out.begin(), {jpeg[0], jpeg[1]});  // SOI first
  for (std::size_t i = 2; i < jpeg.size(); ++i) out.push_back(jpeg[i]);
  return out;
}

}  // namespace

TEST(ImageCodec, PngRoundTripsEveryLayoutAndOpenCvReadsItAlike) {
  for (int type : {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1, CV_16UC3}) {
    const cv::Mat m = picture(97, 61, type, 7);
    const fs::path file = scratch("layout_" + std::to_string(type) + ".png");
    write_bytes(file, perception::png_of(m));
    EXPECT_TRUE(same(cv::imread(file.string(), cv::IMREAD_UNCHANGED), m)) << "type " << type;
    EXPECT_TRUE(same(perception::read_mat(file, perception::ImreadMode::unchanged), m)) << "type " << type;
  }
  // A region of a larger image (rows not contiguous).
  const cv::Mat big = picture(120, 90, CV_8UC3, 3);
  const cv::Mat roi = big(cv::Rect(10, 5, 64, 40));
  const fs::path file = scratch("roi.png");
  write_bytes(file, perception::png_of(roi));
  EXPECT_TRUE(same(cv::imread(file.string(), cv::IMREAD_UNCHANGED), roi));
}

TEST(ImageCodec, ReadModesMatchOpenCvsImreadOnPngs) {
  // Files written by OpenCV: grey, BGR, BGRA, 16-bit grey and 16-bit colour.
  for (int type : {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1, CV_16UC3}) {
    const fs::path file = scratch("opencv_" + std::to_string(type) + ".png");
    ASSERT_TRUE(cv::imwrite(file.string(), picture(80, 50, type, 11)));
    for (auto [mode, flag] : {std::pair{perception::ImreadMode::unchanged, cv::IMREAD_UNCHANGED},
                              std::pair{perception::ImreadMode::colour, cv::IMREAD_COLOR}}) {
      EXPECT_TRUE(same(perception::read_mat(file, mode), cv::imread(file.string(), flag))) << "type " << type << " flag " << flag;
    }
    if (CV_MAT_CN(type) == 1) {
      EXPECT_TRUE(same(perception::read_mat(file, perception::ImreadMode::any_depth), cv::imread(file.string(), cv::IMREAD_ANYDEPTH)));
    }
  }
}

TEST(ImageCodec, JpegBytesAndPixelsAreOpenCvsAtEveryQuality) {
  const cv::Mat bgr = picture(160, 120, CV_8UC3, 5);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  for (int quality : {30, 75, 90, 95}) {
    const auto ours = perception::encode_jpeg(rgb.data, rgb.cols, rgb.rows, 3, quality);
    std::vector<std::uint8_t> theirs;
    ASSERT_TRUE(cv::imencode(".jpg", bgr, theirs, {cv::IMWRITE_JPEG_QUALITY, quality}));
    EXPECT_EQ(ours, theirs) << "quality " << quality;
    const perception::DecodedImage d = perception::decode_image(ours.data(), ours.size(), "test");
    ASSERT_EQ(d.channels, 3);
    const cv::Mat decoded(d.height, d.width, CV_8UC3, const_cast<std::uint8_t*>(d.samples8.data()));
    cv::Mat reference;
    cv::cvtColor(cv::imdecode(theirs, cv::IMREAD_COLOR), reference, cv::COLOR_BGR2RGB);
    EXPECT_TRUE(same(decoded, reference)) << "quality " << quality;
  }
}

TEST(ImageCodec, ExifOrientationIsAppliedAsOpenCvDoes) {
  const cv::Mat bgr = picture(64, 40, CV_8UC3, 9);  // not square: a transpose shows
  std::vector<std::uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, 90}));
  for (int o = 1; o <= 8; ++o) {
    const fs::path file = scratch("orientation_" + std::to_string(o) + ".jpg");
    write_bytes(file, with_orientation(jpeg, o));
    EXPECT_EQ(perception::read_image_file(file).exif_orientation, o);
    const cv::Mat ours = perception::read_mat(file, perception::ImreadMode::colour);
    EXPECT_TRUE(same(ours, cv::imread(file.string(), cv::IMREAD_COLOR))) << "orientation " << o;
    EXPECT_EQ(ours.cols, o >= 5 ? 40 : 64) << "orientation " << o;
    EXPECT_TRUE(same(perception::read_mat(file, perception::ImreadMode::unchanged), cv::imread(file.string(), cv::IMREAD_UNCHANGED)));
  }
}

TEST(ImageCodec, BadFilesAreErrorsNamingTheFile) {
  const auto expect_error = [](const fs::path& file, const std::string& words) {
    try {
      perception::read_image_file(file);
      ADD_FAILURE() << file << " was read";
    } catch (const perception::ImageFileError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(file.string()), std::string::npos) << what;
      EXPECT_NE(what.find(words), std::string::npos) << what;
    }
  };
  expect_error(scratch("missing.png"), "cannot open");
  const fs::path text = scratch("text.png");
  std::ofstream(text) << "name: not an image\n";
  expect_error(text, "neither a PNG nor a JPEG");
  const cv::Mat m = picture(50, 40, CV_8UC3, 1);
  auto png = perception::png_of(m);
  png.resize(png.size() / 2);
  write_bytes(scratch("half.png"), png);
  expect_error(scratch("half.png"), "not a readable PNG");
  std::vector<std::uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", m, jpeg));
  jpeg.resize(200);
  write_bytes(scratch("half.jpg"), jpeg);
  // libjpeg pads a truncated scan (a warning, as OpenCV reads it); a header cut short is an error.
  jpeg.resize(20);
  write_bytes(scratch("header.jpg"), jpeg);
  expect_error(scratch("header.jpg"), "not a readable JPEG");
  EXPECT_THROW(perception::encode_jpeg(m.data, 50, 40, 3, 0), std::invalid_argument);
  EXPECT_THROW(perception::encode_png(m.data, 0, 40, 3, 8), std::invalid_argument);
}

// The real photos of ../shared/real (phone JPEGs) read as OpenCV reads them: the same pixels.
TEST(ImageCodec, RealPhotosReadAsOpenCvReadsThem) {
  const fs::path real = fs::path(TWINRIG_SOURCE_DIR "/../shared/real");
  if (!fs::is_directory(real)) GTEST_SKIP() << "no " << real.string() << " (real data is not part of a clone)";
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(real)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".jpg" || ext == ".JPG" || ext == ".jpeg" || ext == ".png")) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty());
  int checked = 0;
  for (std::size_t i = 0; i < files.size(); i += 13) {  // every 13th file: each set, bounded time
    const cv::Mat theirs = cv::imread(files[i].string(), cv::IMREAD_COLOR);
    if (theirs.empty()) {  // a file OpenCV cannot read either (the sets hold an empty one)
      EXPECT_THROW(perception::read_mat(files[i], perception::ImreadMode::colour), perception::ImageFileError) << files[i];
      continue;
    }
    EXPECT_TRUE(same(perception::read_mat(files[i], perception::ImreadMode::colour), theirs)) << files[i];
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

// The preview videos: Motion-JPEG AVI read back by OpenCV's video reader (FFmpeg), frame count, rate and
// pixels; the index and sizes complete only after finish().
TEST(MjpegAvi, OpenCvsVideoReaderReadsTheFramesBack) {
  const fs::path file = scratch("preview.avi");
  std::vector<cv::Mat> frames;
  {
    perception::MjpegAviWriter writer(file, 96, 64, 12.5);
    for (int i = 0; i < 7; ++i) {
      cv::Mat rgb = picture(96, 64, CV_8UC3, 100 + static_cast<std::uint64_t>(i));
      writer.add_frame(rgb.data);
      frames.push_back(rgb);
    }
    EXPECT_EQ(writer.frames(), 7);
    writer.finish();
    EXPECT_THROW(writer.add_frame(frames[0].data), std::runtime_error);
  }
  cv::VideoCapture reader(file.string());
  ASSERT_TRUE(reader.isOpened());
  EXPECT_EQ(static_cast<int>(reader.get(cv::CAP_PROP_FRAME_COUNT)), 7);
  EXPECT_NEAR(reader.get(cv::CAP_PROP_FPS), 12.5, 1e-6);
  for (int i = 0; i < 7; ++i) {
    cv::Mat bgr, rgb;
    ASSERT_TRUE(reader.read(bgr)) << "frame " << i;
    ASSERT_EQ(bgr.size(), cv::Size(96, 64));
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    cv::Mat diff;
    cv::absdiff(rgb, frames[static_cast<std::size_t>(i)], diff);
    EXPECT_LT(cv::mean(diff)[0], 8.0) << "frame " << i;  // JPEG at quality 90 on a noisy picture
  }
  cv::Mat extra;
  EXPECT_FALSE(reader.read(extra));
  EXPECT_THROW(perception::MjpegAviWriter(scratch("bad.avi"), 0, 10, 30), std::invalid_argument);
  EXPECT_THROW(perception::MjpegAviWriter(scratch("bad.avi"), 10, 10, 0), std::invalid_argument);
  EXPECT_THROW(perception::MjpegAviWriter(scratch("no_such_folder/x.avi"), 10, 10, 30), std::runtime_error);
}
