#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <opencv2/videoio.hpp>
#include <opencv2/core.hpp>

#include "twinrig/perception/file_writer.hpp"
#include "twinrig/perception/raw_depth.hpp"
#include "twinrig/perception/tum_dataset.hpp"

using namespace twinrig::perception;
namespace fs = std::filesystem;

namespace {

fs::path fresh_folder(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("twinrig_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

RgbdFrame synthetic_frame(const CameraIntrinsics& k, int i, DepthFormat format) {
  RgbdFrame f;
  f.index = i;
  f.timestamp = i / 30.0;
  f.intrinsics = k;
  f.colour = ColourImage(k.width, k.height, 3);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
      for (int c = 0; c < 3; ++c) f.colour.at(u, v, c) = static_cast<std::uint8_t>((u * 7 + v * 3 + c * 50 + i) & 0xFF);
  f.depth_format = format;
  if (format == DepthFormat::kMetres) {
    f.depth_m = DepthImage(k.width, k.height);
    for (int v = 0; v < k.height; ++v)
      for (int u = 0; u < k.width; ++u) f.depth_m.at(u, v) = (u + v) % 11 == 0 ? 0.0f : 0.6f + 0.001f * u + 0.01f * i;
  } else {
    f.depth_raw = RawDepthImage(k.width, k.height);
    for (int v = 0; v < k.height; ++v)
      for (int u = 0; u < k.width; ++u)
        f.depth_raw.at(u, v) = (u + v) % 11 == 0 ? kRawNoReading : static_cast<std::uint16_t>(600 + u + i);
  }
  return f;
}

CameraIntrinsics small_camera() { return {64, 48, 57.7, 58.0, 31.7, 24.3, -0.01, 0.001}; }

}  // namespace

TEST(TumDataset, ReplayReadsWhatRecordingWroteFrameForFrame) {
  for (DepthFormat format : {DepthFormat::kMetres, DepthFormat::kRaw11}) {
    for (bool background : {false, true}) {
      SCOPED_TRACE(background ? "written off this thread" : "written in this thread");
      const fs::path dir = fresh_folder(std::string(format == DepthFormat::kRaw11 ? "raw" : "metres") + (background ? "_bg" : ""));
      const CameraIntrinsics k = small_camera();
      std::vector<RgbdFrame> written;
      {
        FileWriter writer(background);
        TumRecorder rec(dir, k, format, 30.0, true, &writer);
        for (int i = 0; i < 5; ++i) {
          written.push_back(synthetic_frame(k, i, format));
          rec.write(written.back());
        }
        rec.close();
        EXPECT_EQ(rec.frames_written(), 5);
      }
      // The preview video opens and holds every frame, colour beside depth.
      cv::VideoCapture video((dir / "preview.avi").string());
      ASSERT_TRUE(video.isOpened());
      EXPECT_EQ(video.get(cv::CAP_PROP_FRAME_COUNT), 5);
      cv::Mat first;
      ASSERT_TRUE(video.read(first));
      EXPECT_EQ(first.cols, 2 * k.width);
      EXPECT_EQ(first.rows, k.height);
      for (const auto& e : fs::recursive_directory_iterator(dir))
        EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << "left over: " << e.path();

      TumReplaySource replay(dir);
      EXPECT_EQ(replay.intrinsics(), k);
      EXPECT_EQ(replay.size(), 5u);
      EXPECT_EQ(replay.depth_format(), format);
      for (const RgbdFrame& w : written) {
        auto r = replay.next();
        ASSERT_TRUE(r.has_value());
        EXPECT_NEAR(r->timestamp, w.timestamp, 1e-6);
        EXPECT_EQ(r->colour, w.colour);
        if (format == DepthFormat::kRaw11) {
          EXPECT_EQ(r->depth_raw, w.depth_raw);
        } else {
          ASSERT_EQ(r->depth_m.data.size(), w.depth_m.data.size());
          for (std::size_t i = 0; i < w.depth_m.data.size(); ++i)
            ASSERT_NEAR(r->depth_m.data[i], w.depth_m.data[i], 0.5 / kTumDepthScale + 1e-7);
        }
      }
      EXPECT_FALSE(replay.next().has_value());
      fs::remove_all(dir);
    }
  }
}

// Skipping passes over frames without reading them: the frame after a skip is the one next() would give
// there, and a skip past the end stops at it. A skipped frame's file may be missing: it is never opened.
TEST(TumDataset, SkipPassesOverFramesUnread) {
  const fs::path dir = fresh_folder("skip");
  const CameraIntrinsics k = small_camera();
  {
    TumRecorder rec(dir, k, DepthFormat::kMetres, 30.0, false);
    for (int i = 0; i < 5; ++i) rec.write(synthetic_frame(k, i, DepthFormat::kMetres));
    rec.close();
  }
  std::vector<RgbdFrame> all;
  {
    TumReplaySource replay(dir);
    while (auto f = replay.next()) all.push_back(std::move(*f));
  }
  ASSERT_EQ(all.size(), 5u);
  TumReplaySource replay(dir);
  // The second frame's colour file gone after the listing was read: skipping it must not notice.
  std::vector<fs::path> colour_files;
  for (const auto& e : fs::directory_iterator(dir / "rgb")) colour_files.push_back(e.path());
  std::sort(colour_files.begin(), colour_files.end());
  ASSERT_EQ(colour_files.size(), 5u);
  fs::remove(colour_files[1]);
  EXPECT_EQ(replay.skip(3), 3u);
  auto f = replay.next();
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->index, all[3].index);
  EXPECT_NEAR(f->timestamp, all[3].timestamp, 1e-9);
  EXPECT_EQ(f->colour, all[3].colour);
  EXPECT_EQ(replay.skip(10), 1u);
  EXPECT_FALSE(replay.next().has_value());
  EXPECT_EQ(replay.skip(1), 0u);
  fs::remove_all(dir);
}

// A write failure (a full disk, an unwritable path) is the recorder's error naming the file, from a later
// write() or close(); the frames written before it stay listed and readable, none after it is listed.
TEST(TumDataset, AFailedWriteNamesTheFileAndKeepsTheFramesBeforeIt) {
  for (bool background : {false, true}) {
    SCOPED_TRACE(background ? "written off this thread" : "written in this thread");
    const fs::path dir = fresh_folder(background ? "fail_bg" : "fail");
    const CameraIntrinsics k = small_camera();
    // Frame 3's depth file cannot be written: a folder stands at its path.
    const fs::path blocked = dir / "depth" / (tum_stamp(3 / 30.0) + ".png");
    fs::create_directories(blocked / "in_the_way");
    FileWriter writer(background);
    TumRecorder rec(dir, k, DepthFormat::kMetres, 30.0, true, &writer);
    std::string error;
    try {
      for (int i = 0; i < 6; ++i) rec.write(synthetic_frame(k, i, DepthFormat::kMetres));
    } catch (const std::runtime_error& e) {
      error = e.what();
    }
    try {
      rec.close();  // finalises what was written, and throws the writer's error again
      ADD_FAILURE() << "close() after a failed write should throw it";
    } catch (const std::runtime_error& e) {
      if (error.empty()) error = e.what();
    }
    EXPECT_NE(error.find(blocked.string()), std::string::npos) << error;
    fs::remove_all(blocked);
    TumReplaySource replay(dir);
    EXPECT_EQ(replay.size(), 3u);
    for (int i = 0; i < 3; ++i) {
      auto r = replay.next();
      ASSERT_TRUE(r.has_value());
      EXPECT_EQ(r->colour, synthetic_frame(k, i, DepthFormat::kMetres).colour);
    }
    cv::VideoCapture video((dir / "preview.avi").string());
    ASSERT_TRUE(video.isOpened());
    EXPECT_EQ(video.get(cv::CAP_PROP_FRAME_COUNT), 3);
    fs::remove_all(dir);
  }
}

TEST(TumDataset, WithoutAssociationsPairsNearestInTime) {
  const fs::path dir = fresh_folder("assoc");
  const CameraIntrinsics k = small_camera();
  {
    TumRecorder rec(dir, k, DepthFormat::kMetres, 30.0, false);
    for (int i = 0; i < 3; ++i) rec.write(synthetic_frame(k, i, DepthFormat::kMetres));
  }
  fs::remove(dir / "associations.txt");
  fs::remove(dir / "camera.yaml");  // real TUM sequences have none: the Kinect defaults apply
  TumReplaySource replay(dir);
  EXPECT_EQ(replay.size(), 3u);
  EXPECT_EQ(replay.intrinsics().fx, kinect_v1_intrinsics().fx);
  fs::remove_all(dir);
}

TEST(TumDataset, MalformedIndexNamesFileAndLine) {
  const fs::path dir = fresh_folder("bad");
  fs::create_directories(dir);
  std::ofstream(dir / "rgb.txt") << "# comment\n0.000000 rgb/0.png\nnot-a-line\n";
  std::ofstream(dir / "depth.txt") << "0.000000 depth/0.png\n";
  try {
    TumReplaySource replay(dir);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("rgb.txt:3"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(TumDataset, MissingFolderAndImagesAreClearErrors) {
  EXPECT_THROW(TumReplaySource(fs::path("/nonexistent/twinrig")), std::runtime_error);
  const fs::path dir = fresh_folder("missing");
  fs::create_directories(dir);
  std::ofstream(dir / "rgb.txt") << "0.000000 rgb/0.png\n";
  std::ofstream(dir / "depth.txt") << "0.000000 depth/0.png\n";
  try {
    TumReplaySource replay(dir);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("2 of 2 files named in rgb.txt and depth.txt are missing: rgb/0.png, depth/0.png"), std::string::npos)
        << e.what();
  }
  fs::remove(dir / "rgb.txt");
  EXPECT_THROW(TumReplaySource{dir}, std::runtime_error);
  fs::remove_all(dir);
}

// ---- Lists as other tools write them ------------------------------------------------------------

namespace {

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Three synthetic frames recorded by TumRecorder, then changed by the test.
fs::path recorded(const std::string& name, int frames = 3) {
  const fs::path dir = fresh_folder(name);
  const CameraIntrinsics k = small_camera();
  TumRecorder rec(dir, k, DepthFormat::kMetres, 30.0, false);
  for (int i = 0; i < frames; ++i) rec.write(synthetic_frame(k, i, DepthFormat::kMetres));
  return dir;
}

// The associations with each line's two halves swapped: "t_depth depth t_rgb rgb", as written by
// `associate.py depth.txt rgb.txt`.
std::string depth_first(const std::string& associations) {
  std::istringstream in(associations);
  std::string out, t1, f1, t2, f2;
  while (in >> t1 >> f1 >> t2 >> f2) out += t2 + " " + f2 + " " + t1 + " " + f1 + "\n";
  return out;
}

void expect_same_frames(const fs::path& a, const fs::path& b, std::size_t expected) {
  TumReplaySource ra(a), rb(b);
  ASSERT_EQ(ra.size(), expected);
  ASSERT_EQ(rb.size(), expected);
  for (std::size_t i = 0; i < expected; ++i) {
    const auto fa = ra.next(), fb = rb.next();
    ASSERT_TRUE(fa && fb);
    EXPECT_EQ(fa->timestamp, fb->timestamp) << i;
    EXPECT_EQ(fa->colour.data, fb->colour.data) << i;
    EXPECT_EQ(fa->depth_m.data, fb->depth_m.data) << i;
  }
}

}  // namespace

TEST(TumDataset, AssociationsInEitherOrderGiveTheSameFrames) {
  const fs::path ours = recorded("order_ours");
  // Decided by depth.txt / rgb.txt, then with neither list by the folder names, then with folders
  // named neither way by which file reads as 16-bit.
  const fs::path swapped = recorded("order_swapped");
  std::ofstream(swapped / "associations.txt") << depth_first(read_file(ours / "associations.txt"));
  expect_same_frames(ours, swapped, 3);
  fs::remove(swapped / "rgb.txt");
  fs::remove(swapped / "depth.txt");
  expect_same_frames(ours, swapped, 3);
  fs::rename(swapped / "rgb", swapped / "a");
  fs::rename(swapped / "depth", swapped / "b");
  std::string text = depth_first(read_file(ours / "associations.txt"));
  text = std::regex_replace(std::regex_replace(text, std::regex("rgb/"), "a/"), std::regex("depth/"), "b/");
  std::ofstream(swapped / "associations.txt") << text;
  expect_same_frames(ours, swapped, 3);
  fs::remove_all(ours);
  fs::remove_all(swapped);
}

TEST(TumDataset, CommentsBlankLinesCrLfCommasAndExtraColumnsAreRead) {
  const fs::path ours = recorded("columns_ours");
  const fs::path other = recorded("columns_other");
  std::string assoc = "# associations made by another tool\r\n\r\n";
  std::istringstream in(read_file(ours / "associations.txt"));
  for (std::string t1, f1, t2, f2; in >> t1 >> f1 >> t2 >> f2;) assoc += "  " + t1 + "\t" + f1 + " extra 1 " + t2 + "," + f2 + " 7 8\r\n   \r\n";
  std::ofstream(other / "associations.txt") << assoc;
  expect_same_frames(ours, other, 3);
  // The lists likewise, read without associations.
  fs::remove(other / "associations.txt");
  for (const char* list : {"rgb.txt", "depth.txt"})
    std::ofstream(other / list) << std::regex_replace(read_file(ours / list), std::regex("\n"), " 1 2 3\r\n\n# note\n");
  expect_same_frames(ours, other, 3);
  fs::remove_all(ours);
  fs::remove_all(other);
}

TEST(TumDataset, ListParsersNameFileAndLine) {
  EXPECT_EQ(parse_tum_list("# c\n\n1.5 rgb/a.png x y\n", "l").size(), 1u);
  for (const char* bad : {"1.5\n", "nan rgb/a.png\n", "inf rgb/a.png\n", "1.5x rgb/a.png\n", "rgb/a.png 1.5\n"}) {
    try {
      parse_tum_list(std::string("# c\n") + bad, "list.txt");
      ADD_FAILURE() << bad;
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("list.txt:2: ", 0), 0u) << e.what();
    }
  }
  const auto a = parse_tum_associations("1 rgb/1.png extra 2 depth/2.png more\n", "a");
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].file1, "rgb/1.png");
  EXPECT_EQ(a[0].t2, 2.0);
  EXPECT_EQ(a[0].file2, "depth/2.png");
  EXPECT_THROW(parse_tum_associations("1 rgb/1.png depth/2.png\n", "a"), std::runtime_error);
  EXPECT_THROW(parse_tum_associations("1 rgb/1.png 2\n", "a"), std::runtime_error);
}

TEST(TumDataset, AssociationFollowsTumsRule) {
  // associate.py: pairs under 0.02 s, smallest difference first, each stamp used once.
  const std::vector<double> rgb{0.000, 0.030, 0.045, 0.100, 0.200};
  const std::vector<double> depth{0.010, 0.040, 0.0405, 0.1199, 0.1201, 0.300};
  const auto pairs = associate_by_time(rgb, depth);
  const std::vector<std::pair<std::size_t, std::size_t>> expected{{0, 0}, {1, 1}, {2, 2}, {3, 3}};
  EXPECT_EQ(pairs, expected);
  // 0.045 takes 0.0405 (4.5 ms) before 0.030 can; 0.030 then takes 0.040 (10 ms); 0.100 - 0.1199 is
  // under 20 ms, 0.1201 is not; 0.200 has none.
  EXPECT_TRUE(associate_by_time({}, depth).empty());
  EXPECT_TRUE(associate_by_time({1.0}, {1.02}).empty()) << "the difference must be under 0.02 s";
}

TEST(TumDataset, DepthScaleFromCameraYaml) {
  const fs::path dir = recorded("scale");
  const std::string camera = read_file(dir / "camera.yaml");
  ASSERT_NE(camera.find("depth_scale: 5000\n"), std::string::npos) << "what the recorder writes";
  TumReplaySource at5000(dir);
  EXPECT_EQ(at5000.depth_scale(), 5000.0);
  const fs::path bare = fresh_folder("scale_bare");
  fs::create_directories(bare);
  EXPECT_EQ(tum_depth_scale(bare), 5000.0) << "no camera.yaml: TUM's scale";
  fs::remove_all(bare);
  const auto f5000 = at5000.next();
  ASSERT_TRUE(f5000);
  // The same PNGs said to be at 1000 per metre (e.g. a RealSense recording): five times the depth.
  for (const char* key : {"depth_scale", "DepthMapFactor"}) {
    std::ofstream(dir / "camera.yaml") << std::regex_replace(camera, std::regex("depth_scale: 5000"), std::string(key) + ": 1000");
    TumReplaySource at1000(dir);
    EXPECT_EQ(at1000.depth_scale(), 1000.0) << key;
    EXPECT_EQ(tum_depth_scale(dir), 1000.0) << key;
    const auto f1000 = at1000.next();
    ASSERT_TRUE(f1000);
    for (std::size_t i = 0; i < f5000->depth_m.data.size(); i += 97)
      EXPECT_NEAR(f1000->depth_m.data[i], 5.0f * f5000->depth_m.data[i], 1e-5f) << key;
  }
  // ORB-SLAM's settings file: OpenCV header, Camera.* keys.
  std::ofstream(dir / "camera.yaml") << "%YAML:1.0\n---\nCamera.width: 64\nCamera.height: 48\nCamera.fx: 57.7\nCamera.fy: 58.0\n"
                                        "Camera.cx: 31.7\nCamera.cy: 24.3\nDepthMapFactor: 5000.0\n";
  EXPECT_EQ(TumReplaySource(dir).intrinsics().fx, 57.7);
  for (const char* bad : {"depth_scale: 0", "depth_scale: -5", "depth_scale: many"}) {
    std::ofstream(dir / "camera.yaml") << std::regex_replace(camera, std::regex("depth_scale: 5000"), bad);
    EXPECT_THROW(TumReplaySource{dir}, std::runtime_error) << bad;
  }
  fs::remove_all(dir);
}

TEST(TumDataset, MissingFilesAreCountedAndTheFirstNamed) {
  const fs::path dir = recorded("gone", 8);
  std::vector<std::string> removed;
  for (const auto& e : fs::directory_iterator(dir / "rgb")) removed.push_back(e.path().filename().string());
  std::sort(removed.begin(), removed.end());
  for (std::size_t i = 0; i < 7; ++i) fs::remove(dir / "rgb" / removed[i]);
  try {
    TumReplaySource replay(dir);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("7 of 16 files named in associations.txt are missing: rgb/" + removed[0] + ", rgb/" + removed[1]), std::string::npos) << msg;
    EXPECT_NE(msg.find(", ..."), std::string::npos) << msg;
    EXPECT_EQ(msg.find(removed[5]), std::string::npos) << "only the first five: " << msg;
  }
  fs::remove_all(dir);
}

// ---- A real Kinect v1 sequence of the TUM benchmark, read in place --------------------------------

namespace {

const fs::path kRealTum = fs::path(TWINRIG_SOURCE_DIR) / "../shared/real/kinect_tum_fr1";

// A folder of links to the real sequence's images, with list files the test writes.
fs::path linked_real(const std::string& name) {
  const fs::path dir = fresh_folder(name);
  fs::create_directories(dir);
  fs::create_directory_symlink(fs::canonical(kRealTum / "rgb"), dir / "rgb");
  fs::create_directory_symlink(fs::canonical(kRealTum / "depth"), dir / "depth");
  return dir;
}

}  // namespace

TEST(TumDataset, RealTumSequenceReplays) {
  if (!fs::is_directory(kRealTum)) GTEST_SKIP() << kRealTum << " is absent: the real TUM frames are not on this machine";
  TumReplaySource replay(kRealTum);
  EXPECT_EQ(replay.size(), 30u);
  EXPECT_EQ(replay.depth_scale(), 5000.0);
  const auto f = replay.next();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->colour.width, 640);
  EXPECT_DOUBLE_EQ(f->timestamp, 1305031229.528748);
  // The office in metres: most pixels between 0.4 and 6 m.
  std::size_t valid = 0, plausible = 0;
  for (float d : f->depth_m.data)
    if (d > 0) ++valid, plausible += d > 0.4f && d < 6.0f;
  EXPECT_GT(valid, f->depth_m.data.size() / 2);
  EXPECT_GT(plausible, valid * 9 / 10);
}

TEST(TumDataset, RealTumSequenceInEveryVariant) {
  if (!fs::is_directory(kRealTum)) GTEST_SKIP() << kRealTum << " is absent: the real TUM frames are not on this machine";
  const std::string assoc = read_file(kRealTum / "associations.txt");
  // associations.txt depth first, as `associate.py depth.txt rgb.txt` writes it.
  const fs::path swapped = linked_real("real_swapped");
  std::ofstream(swapped / "associations.txt") << depth_first(assoc);
  expect_same_frames(kRealTum, swapped, 30);
  // No associations.txt: rgb.txt and depth.txt paired by TUM's rule give TUM's own associations.
  const fs::path lists = linked_real("real_lists");
  fs::copy_file(kRealTum / "rgb.txt", lists / "rgb.txt");
  fs::copy_file(kRealTum / "depth.txt", lists / "depth.txt");
  expect_same_frames(kRealTum, lists, 30);
  const auto rgb = parse_tum_list(read_file(kRealTum / "rgb.txt"), "rgb.txt");
  const auto depth = parse_tum_list(read_file(kRealTum / "depth.txt"), "depth.txt");
  const auto theirs = parse_tum_associations(assoc, "associations.txt");
  std::vector<double> tr, td;
  for (const auto& e : rgb) tr.push_back(e.t);
  for (const auto& e : depth) td.push_back(e.t);
  const auto ours = associate_by_time(tr, td);
  ASSERT_EQ(ours.size(), theirs.size());
  for (std::size_t i = 0; i < ours.size(); ++i) {
    EXPECT_EQ(rgb[ours[i].first].file, theirs[i].file1);
    EXPECT_EQ(depth[ours[i].second].file, theirs[i].file2);
  }
  // Lists naming frames the folder lacks: the count and the first names.
  std::ofstream(lists / "rgb.txt", std::ios::app) << "1305031300.000000 rgb/1305031300.000000.png\n1305031300.100000 rgb/1305031300.100000.png\n";
  std::ofstream(lists / "depth.txt", std::ios::app) << "1305031300.000010 depth/1305031300.000010.png\n1305031300.100010 depth/1305031300.100010.png\n";
  try {
    TumReplaySource replay(lists);
    ADD_FAILURE() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("4 of 64 files named in rgb.txt and depth.txt are missing: rgb/1305031300.000000.png, "
                                         "depth/1305031300.000010.png"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(swapped);
  fs::remove_all(lists);
}
