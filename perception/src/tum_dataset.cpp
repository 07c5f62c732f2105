#include "twinrig/perception/tum_dataset.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/perception/file_writer.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/perception/opencv_image.hpp"
#include "twinrig/perception/raw_depth.hpp"
#include "twinrig/perception/image_codec.hpp"
#include "twinrig/perception/mjpeg_avi.hpp"

namespace twinrig::perception {
namespace fs = std::filesystem;

namespace {

std::string stamp(double t) { return tum_stamp(t); }

const char* format_name(DepthFormat f) { return f == DepthFormat::kRaw11 ? "raw11" : "metres"; }

}  // namespace

struct TumRecorder::State {
  fs::path folder;
  CameraIntrinsics intrinsics;
  DepthFormat format;
  double rate;
  bool preview;
  std::unique_ptr<FileWriter> own_writer;  // when none is given: write in the caller's thread
  FileWriter* writer = nullptr;
  // The indexes and the preview are the writer's: touched by its jobs only, until close() drains it.
  std::string rgb_index, depth_index, raw_index, assoc_index;
  int frames = 0, frames_done = 0;
  bool closed = false;
  std::unique_ptr<MjpegAviWriter> video;
  double depth_lo = 0, depth_hi = 0;

  void write_indexes() {
    const std::string header = "# twinrig synthetic footage\n# timestamp filename\n";
    atomic_write_file(folder / "rgb.txt", "# color images\n" + header + rgb_index);
    atomic_write_file(folder / "depth.txt", "# depth maps\n" + header + depth_index);
    if (format == DepthFormat::kRaw11)
      atomic_write_file(folder / "depth_raw.txt", "# raw 11-bit depth codes\n" + header + raw_index);
    atomic_write_file(folder / "associations.txt", assoc_index);
  }
};

TumRecorder::TumRecorder(fs::path folder, const CameraIntrinsics& k, DepthFormat format, double rate,
                         bool preview, FileWriter* writer)
    : state_(std::make_unique<State>()) {
  State& s = *state_;
  if (!writer) s.own_writer = std::make_unique<FileWriter>(false);
  s.writer = writer ? writer : s.own_writer.get();
  s.folder = std::move(folder);
  s.intrinsics = k;
  s.format = format;
  s.rate = rate;
  s.preview = preview;
  std::error_code ec;
  for (const char* sub : {"rgb", "depth", "depth_raw"}) {
    if (std::string(sub) == "depth_raw" && format != DepthFormat::kRaw11) continue;
    fs::create_directories(s.folder / sub, ec);
    if (ec) throw std::runtime_error((s.folder / sub).string() + ": cannot create folder: " + ec.message());
  }
  // Shortest decimal form that reads back to the same double.
  const auto num = [](double x) {
    char buf[32];
    return std::string(buf, std::to_chars(buf, buf + sizeof buf, x).ptr);
  };
  std::ostringstream cam;
  cam << "# camera intrinsics (pinhole, OpenCV convention) of the depth-registered colour stream\n"
      << "width: " << k.width << "\nheight: " << k.height << "\nfx: " << num(k.fx) << "\nfy: " << num(k.fy)
      << "\ncx: " << num(k.cx) << "\ncy: " << num(k.cy) << "\nk1: " << num(k.k1) << "\nk2: " << num(k.k2)
      << "\ndepth_format: " << format_name(format) << "\ndepth_scale: " << num(kTumDepthScale)
      << "\nframe_rate: " << num(rate) << "\n";
  atomic_write_file(s.folder / "camera.yaml", cam.str());
  s.write_indexes();
}

TumRecorder::~TumRecorder() {
  try {
    close();
  } catch (...) {
    // A destructor must not throw; close() explicitly to see write errors.
  }
}

int TumRecorder::frames_written() const { return state_->frames; }
const fs::path& TumRecorder::folder() const { return state_->folder; }

void TumRecorder::write(const RgbdFrame& frame) {
  State& s = *state_;
  if (s.closed) throw std::runtime_error(s.folder.string() + ": recorder already closed");
  const CameraIntrinsics& k = s.intrinsics;
  if (frame.colour.width != k.width || frame.colour.height != k.height || frame.colour.channels != 3)
    throw std::runtime_error(s.folder.string() + ": frame size does not match the camera");

  // The frame's files, index lines and preview frame, in the writer's thread (the state's indexes and
  // video are its own until close()).
  auto copy = std::make_shared<const RgbdFrame>(frame);
  const std::size_t bytes = frame.colour.data.size() + 4 * frame.depth_m.data.size() + 2 * frame.depth_raw.data.size();
  ++s.frames;
  s.writer->give([&s, copy] {
    const RgbdFrame& f = *copy;
    const CameraIntrinsics& k = s.intrinsics;
    const std::string t = stamp(f.timestamp);
    const std::string rgb_name = "rgb/" + t + ".png", depth_name = "depth/" + t + ".png";
    write_colour_png(s.folder / rgb_name, f.colour);
    const DepthImage depth = metric_depth(f);
    write_depth_png(s.folder / depth_name, depth);
    if (s.format == DepthFormat::kRaw11) {
      write_u16_png(s.folder / ("depth_raw/" + t + ".png"), f.depth_raw);
      s.raw_index += t + " depth_raw/" + t + ".png\n";
    }
    s.rgb_index += t + " " + rgb_name + "\n";
    s.depth_index += t + " " + depth_name + "\n";
    s.assoc_index += t + " " + rgb_name + " " + t + " " + depth_name + "\n";

    if (s.preview) {
      if (!s.video) {
        // The depth colour scale is fixed from the first frame so the preview does not flicker.
        depth_preview_range(depth, s.depth_lo, s.depth_hi);
        s.video = std::make_unique<MjpegAviWriter>(s.folder / "preview.partial.avi", 2 * k.width, k.height, s.rate > 0 ? s.rate : 30.0);
      }
      // Colour beside colour-mapped depth.
      ColourImage side(2 * k.width, k.height, 3);
      const ColourImage right = depth_preview(depth, s.depth_lo, s.depth_hi);
      for (int v = 0; v < k.height; ++v) {
        std::copy_n(&f.colour.at(0, v), 3 * k.width, &side.at(0, v));
        std::copy_n(&right.at(0, v), 3 * k.width, &side.at(k.width, v));
      }
      s.video->add_frame(side.data.data());
    }
    ++s.frames_done;
    if (s.rate <= 0 || s.frames_done % std::max(1, static_cast<int>(std::lround(s.rate))) == 0) s.write_indexes();
  }, bytes);
}

void TumRecorder::close() {
  State& s = *state_;
  if (s.closed) return;
  s.closed = true;
  std::exception_ptr failure;
  try {
    s.writer->drain();
  } catch (...) {
    failure = std::current_exception();
  }
  // The indexes of the frames written, the preview as far as it got.
  const auto finalise = [&] {
    s.write_indexes();
    if (!s.video) return;
    s.video->finish();
    std::error_code ec;
    fs::rename(s.folder / "preview.partial.avi", s.folder / "preview.avi", ec);
    if (ec) throw std::runtime_error((s.folder / "preview.avi").string() + ": " + ec.message());
  };
  if (!failure) return finalise();
  try {
    finalise();
  } catch (const std::exception&) {  // the first error is the one to report
  }
  std::rethrow_exception(failure);
}

// ---------------------------------------------------------------------------------------------
namespace {

// The columns of one line as associate.py splits them (commas and tabs are spaces); none for a
// comment or blank line.
std::vector<std::string> columns(std::string line) {
  if (!line.empty() && line.back() == '\r') line.pop_back();
  for (char& c : line)
    if (c == ',' || c == '\t' || c == '\r') c = ' ';
  std::vector<std::string> out;
  std::istringstream ls(line);
  for (std::string w; ls >> w;) out.push_back(w);
  if (!out.empty() && out[0][0] == '#') out.clear();
  return out;
}

// A finite number spelled exactly by `s`.
std::optional<double> number(const std::string& s) {
  double v = 0;
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, v);
  if (r.ec != std::errc() || r.ptr != end || !std::isfinite(v)) return std::nullopt;
  return v;
}

template <class OnLine>
void for_each_line(const std::string& text, OnLine on_line) {
  std::istringstream in(text);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const auto cols = columns(line);
    if (!cols.empty()) on_line(cols, number);
  }
}

std::string where(const std::string& name, int line) { return name + ":" + std::to_string(line) + ": "; }

}  // namespace

std::vector<TumListEntry> parse_tum_list(const std::string& text, const std::string& name) {
  std::vector<TumListEntry> out;
  for_each_line(text, [&](const std::vector<std::string>& cols, int line) {
    const auto t = number(cols[0]);
    if (!t || cols.size() < 2)
      throw std::runtime_error(where(name, line) + "expected 'timestamp filename', got '" + cols[0] + (cols.size() > 1 ? " " + cols[1] : "") + "'");
    out.push_back({*t, cols[1], line});
  });
  return out;
}

std::vector<TumPose> parse_tum_trajectory(const std::string& text, const std::string& name) {
  std::vector<TumPose> out;
  for_each_line(text, [&](const std::vector<std::string>& cols, int line) {
    TumPose p;
    p.line = line;
    double v[8];
    for (int i = 0; i < 8; ++i) {
      const auto x = i < static_cast<int>(cols.size()) ? number(cols[i]) : std::nullopt;
      if (!x) throw std::runtime_error(where(name, line) + "expected 'timestamp tx ty tz qx qy qz qw' (eight numbers)");
      v[i] = *x;
    }
    p.t = v[0];
    std::copy_n(v + 1, 3, p.position);
    std::copy_n(v + 4, 4, p.quaternion);
    const double n = std::sqrt(v[4] * v[4] + v[5] * v[5] + v[6] * v[6] + v[7] * v[7]);
    if (std::abs(n - 1.0) > 1e-3) throw std::runtime_error(where(name, line) + "the quaternion's length is " + std::to_string(n) + ", not 1");
    out.push_back(p);
  });
  return out;
}

std::string tum_stamp(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6f", t);
  return buf;
}

std::vector<TumAssociation> parse_tum_associations(const std::string& text, const std::string& name) {
  std::vector<TumAssociation> out;
  for_each_line(text, [&](const std::vector<std::string>& cols, int line) {
    TumAssociation a;
    a.line = line;
    const auto t1 = number(cols[0]);
    std::size_t second = 2;
    // The second group starts at the first number followed by a column that is not one (a file).
    while (second + 1 < cols.size() && !(number(cols[second]) && !number(cols[second + 1]))) ++second;
    if (!t1 || cols.size() < 4 || second + 1 >= cols.size())
      throw std::runtime_error(where(name, line) + "expected 'timestamp file timestamp file'");
    a.t1 = *t1, a.file1 = cols[1];
    a.t2 = *number(cols[second]), a.file2 = cols[second + 1];
    out.push_back(std::move(a));
  });
  return out;
}

std::vector<std::pair<std::size_t, std::size_t>> associate_by_time(const std::vector<double>& a, const std::vector<double>& b,
                                                                   double max_difference) {
  // Candidates within the window (b searched in time order), then greedy by (difference, t_a, t_b)
  // as associate.py sorts its tuples.
  std::vector<std::size_t> by_time(b.size());
  for (std::size_t j = 0; j < b.size(); ++j) by_time[j] = j;
  std::sort(by_time.begin(), by_time.end(), [&](std::size_t x, std::size_t y) { return b[x] < b[y]; });
  struct Candidate {
    double diff;
    std::size_t i, j;
  };
  std::vector<Candidate> candidates;
  for (std::size_t i = 0; i < a.size(); ++i) {
    auto it = std::lower_bound(by_time.begin(), by_time.end(), a[i] - max_difference,
                               [&](std::size_t j, double t) { return b[j] < t; });
    for (; it != by_time.end() && b[*it] <= a[i] + max_difference; ++it)
      if (std::abs(a[i] - b[*it]) < max_difference) candidates.push_back({std::abs(a[i] - b[*it]), i, *it});
  }
  std::sort(candidates.begin(), candidates.end(), [&](const Candidate& x, const Candidate& y) {
    if (x.diff != y.diff) return x.diff < y.diff;
    if (a[x.i] != a[y.i]) return a[x.i] < a[y.i];
    return b[x.j] < b[y.j];
  });
  std::vector<bool> used_a(a.size()), used_b(b.size());
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (const Candidate& c : candidates)
    if (!used_a[c.i] && !used_b[c.j]) {
      used_a[c.i] = used_b[c.j] = true;
      pairs.emplace_back(c.i, c.j);
    }
  std::sort(pairs.begin(), pairs.end(), [&](const auto& x, const auto& y) { return a[x.first] < a[y.first]; });
  return pairs;
}

namespace {

// camera.yaml: one "key: value" per line, '#' comments. Ours, or an ORB-SLAM settings file
// ("Camera.fx", "DepthMapFactor").
struct CameraFile {
  CameraIntrinsics intrinsics;
  DepthFormat format = DepthFormat::kMetres;
  double depth_scale = kTumDepthScale;
};

CameraFile read_camera_yaml(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot read");
  std::map<std::string, std::string> values;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (line.rfind("%YAML", 0) == 0 || line.rfind("---", 0) == 0) continue;  // OpenCV FileStorage header
    const auto colon = line.find(':');
    if (colon == std::string::npos)
      throw std::runtime_error(path.string() + ":" + std::to_string(number) + ": expected 'key: value'");
    const auto trim = [](std::string s) {
      s.erase(0, s.find_first_not_of(" \t\r"));
      s.erase(s.find_last_not_of(" \t\r") + 1);
      return s;
    };
    std::string key = trim(line.substr(0, colon));
    if (key.rfind("Camera.", 0) == 0) key.erase(0, 7);
    values[key] = trim(line.substr(colon + 1));
  }
  const auto need = [&](std::initializer_list<const char*> keys, std::optional<double> fallback = std::nullopt) {
    auto it = values.end();
    for (const char* k : keys)
      if (it == values.end()) it = values.find(k);
    if (it == values.end()) {
      if (fallback) return *fallback;
      throw std::runtime_error(path.string() + ": key '" + *keys.begin() + "' missing");
    }
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(it->second, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != it->second.size() || !std::isfinite(v))
      throw std::runtime_error(path.string() + ": key '" + it->first + "': expected a number, got '" + it->second + "'");
    return v;
  };
  CameraFile c;
  CameraIntrinsics& k = c.intrinsics;
  const double width = need({"width"}), height = need({"height"});
  if (!(width >= 1 && width <= 100000 && height >= 1 && height <= 100000) || width != std::floor(width) || height != std::floor(height))
    throw std::runtime_error(path.string() + ": width and height must be whole numbers of pixels in 1..100000");
  k.width = static_cast<int>(width);
  k.height = static_cast<int>(height);
  k.fx = need({"fx"});
  k.fy = need({"fy"});
  k.cx = need({"cx"});
  k.cy = need({"cy"});
  k.k1 = need({"k1"}, 0.0);
  k.k2 = need({"k2"}, 0.0);
  if (k.fx <= 0 || k.fy <= 0) throw std::runtime_error(path.string() + ": fx and fy must be > 0");
  c.depth_scale = need({"depth_scale", "DepthMapFactor", "depth_factor"}, kTumDepthScale);
  if (!(c.depth_scale > 0)) throw std::runtime_error(path.string() + ": depth_scale must be > 0 (16-bit units per metre)");
  const std::string f = values.count("depth_format") ? values["depth_format"] : "metres";
  if (f != "metres" && f != "raw11")
    throw std::runtime_error(path.string() + ": depth_format must be 'metres' or 'raw11', got '" + f + "'");
  c.format = f == "raw11" ? DepthFormat::kRaw11 : DepthFormat::kMetres;
  return c;
}

// Whether an image file holds one 16-bit channel (a depth map), from its header only.
bool reads_as_16bit(const fs::path& file) {
  try {
    const DecodedImage d = read_image_file(file);
    return d.bits == 16 && d.channels == 1;
  } catch (const ImageFileError&) {
    return false;
  }
}

// The first path component says "depth" or "rgb" (TUM: rgb/, depth/; others: color/, image/).
std::optional<bool> folder_says_depth(const std::string& file) {
  const std::string top = fs::path(file).begin()->string();
  std::string lower;
  for (char c : top) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower.find("depth") != std::string::npos) return true;
  if (lower.find("rgb") != std::string::npos || lower.find("colo") != std::string::npos || lower.find("image") != std::string::npos)
    return false;
  return std::nullopt;
}

}  // namespace

double tum_depth_scale(const fs::path& folder) {
  return fs::exists(folder / "camera.yaml") ? read_camera_yaml(folder / "camera.yaml").depth_scale : kTumDepthScale;
}

TumReplaySource::TumReplaySource(fs::path folder, std::optional<CameraIntrinsics> fallback)
    : folder_(std::move(folder)) {
  if (!fs::is_directory(folder_)) throw std::runtime_error(folder_.string() + ": no such folder");
  if (fs::exists(folder_ / "camera.yaml")) {
    const CameraFile c = read_camera_yaml(folder_ / "camera.yaml");
    intrinsics_ = c.intrinsics;
    format_ = c.format;
    depth_scale_ = c.depth_scale;
  } else {
    intrinsics_ = fallback.value_or(kinect_v1_intrinsics());
  }
  const fs::path rgb_list = folder_ / "rgb.txt", depth_list = folder_ / "depth.txt", assoc_list = folder_ / "associations.txt";
  std::optional<std::vector<TumListEntry>> rgb, depth;
  if (fs::exists(rgb_list)) rgb = parse_tum_list(read_file(rgb_list), rgb_list.string());
  if (fs::exists(depth_list)) depth = parse_tum_list(read_file(depth_list), depth_list.string());

  if (fs::exists(assoc_list)) {
    const auto pairs = parse_tum_associations(read_file(assoc_list), assoc_list.string());
    // Which column is depth: the lists name it, else the folder names, else the file reads as 16-bit.
    bool depth_first = false;
    if (!pairs.empty()) {
      const TumAssociation& a = pairs.front();
      const auto listed = [](const std::optional<std::vector<TumListEntry>>& list, const std::string& file) {
        return list && std::any_of(list->begin(), list->end(), [&](const TumListEntry& e) { return e.file == file; });
      };
      if (listed(depth, a.file1) != listed(depth, a.file2))
        depth_first = listed(depth, a.file1);
      else if (listed(rgb, a.file1) != listed(rgb, a.file2))
        depth_first = listed(rgb, a.file2);
      else if (const auto d1 = folder_says_depth(a.file1), d2 = folder_says_depth(a.file2); d1 && d2 && *d1 != *d2)
        depth_first = *d1;
      else if (const bool b1 = reads_as_16bit(folder_ / a.file1), b2 = reads_as_16bit(folder_ / a.file2); b1 != b2)
        depth_first = b1;
      else
        throw std::runtime_error(assoc_list.string() + ":" + std::to_string(a.line) + ": cannot tell which of '" + a.file1 + "' and '" +
                                 a.file2 + "' is the depth image (neither rgb.txt / depth.txt, the folder names nor the images say)");
    }
    for (const TumAssociation& a : pairs)
      entries_.push_back(depth_first ? Entry{a.t2, a.t1, a.file2, a.file1} : Entry{a.t1, a.t2, a.file1, a.file2});
  } else {
    if (!rgb || !depth)
      throw std::runtime_error(folder_.string() + ": neither associations.txt nor both rgb.txt and depth.txt (TUM RGB-D layout)");
    std::vector<double> tr, td;
    for (const auto& e : *rgb) tr.push_back(e.t);
    for (const auto& e : *depth) td.push_back(e.t);
    for (const auto& [i, j] : associate_by_time(tr, td)) entries_.push_back({tr[i], td[j], (*rgb)[i].file, (*depth)[j].file});
  }
  if (format_ == DepthFormat::kRaw11)
    for (auto& e : entries_) e.depth = "depth_raw/" + fs::path(e.depth).filename().string();

  // Every file named must be there: say how many are not, and the first few.
  std::vector<std::string> missing;
  std::size_t named = 0;
  for (const Entry& e : entries_)
    for (const std::string* f : {&e.rgb, &e.depth}) {
      ++named;
      std::error_code ec;
      if (!fs::is_regular_file(folder_ / *f, ec)) missing.push_back(*f);
    }
  if (!missing.empty()) {
    constexpr std::size_t kShown = 5;
    std::string list;
    for (std::size_t i = 0; i < std::min(kShown, missing.size()); ++i) list += (i ? ", " : "") + missing[i];
    if (missing.size() > kShown) list += ", ...";
    throw std::runtime_error(folder_.string() + ": " + std::to_string(missing.size()) + " of " + std::to_string(named) + " files named in " +
                             (fs::exists(assoc_list) ? "associations.txt" : "rgb.txt and depth.txt") + " are missing: " + list);
  }
}

std::size_t TumReplaySource::skip(std::size_t frames) {
  const std::size_t passed = std::min(frames, entries_.size() - cursor_);
  cursor_ += passed;
  return passed;
}

std::optional<RgbdFrame> TumReplaySource::next() {
  if (cursor_ >= entries_.size()) return std::nullopt;
  const Entry& e = entries_[cursor_];
  const CameraIntrinsics& k = intrinsics_;
  const fs::path rgb_path = folder_ / e.rgb, depth_path = folder_ / e.depth;
  const cv::Mat bgr = read_mat(rgb_path, ImreadMode::colour);
  const cv::Mat d16 = read_mat(depth_path, ImreadMode::any_depth);
  if (d16.type() != CV_16UC1) throw std::runtime_error(depth_path.string() + ": not a 16-bit depth image");
  if (bgr.cols != k.width || bgr.rows != k.height || d16.cols != k.width || d16.rows != k.height)
    throw std::runtime_error(rgb_path.string() + ": image size does not match the intrinsics");

  RgbdFrame f;
  f.index = static_cast<std::int64_t>(cursor_);
  f.timestamp = e.t_rgb;
  f.intrinsics = k;
  f.colour = ColourImage(k.width, k.height, 3);
  cv::Mat rgb = mat_view(f.colour);
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  f.depth_format = format_;
  if (format_ == DepthFormat::kRaw11) {
    f.depth_raw = RawDepthImage(k.width, k.height);
    std::copy(d16.begin<std::uint16_t>(), d16.end<std::uint16_t>(), f.depth_raw.data.begin());
  } else {
    f.depth_m = DepthImage(k.width, k.height);
    std::transform(d16.begin<std::uint16_t>(), d16.end<std::uint16_t>(), f.depth_m.data.begin(),
                   [scale = depth_scale_](std::uint16_t d) { return static_cast<float>(d / scale); });
  }
  ++cursor_;
  return f;
}

}  // namespace twinrig::perception
