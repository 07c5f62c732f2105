#include "twinrig/apps/validation.hpp"

#include "twinrig/perception/tum_dataset.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "twinrig/perception/opencv_image.hpp"
#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/perception/image_codec.hpp"

namespace twinrig::apps {

namespace fs = std::filesystem;

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

bool is_number(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
}

}  // namespace

std::vector<LabelledFile> read_labels_csv(const fs::path& folder) { return read_labels_file(folder / "labels.csv", folder); }

std::vector<LabelledFile> read_labels_file(const fs::path& csv, const fs::path& folder) {
  std::ifstream in(csv);
  if (!in) throw DatasetError(csv.string() + ": cannot open (a labelled folder needs labels.csv: file,label)");
  std::vector<LabelledFile> rows;
  std::set<std::string> seen;
  std::vector<std::string> missing;
  std::string line;
  bool header = true;
  for (int n = 1; std::getline(in, line); ++n) {
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    const auto comma = line.find(',');
    if (comma == std::string::npos)
      throw DatasetError(csv.string() + ":" + std::to_string(n) + ": expected 'file,label', got '" + line + "'");
    LabelledFile row{trim(line.substr(0, comma)), trim(line.substr(comma + 1)), n};
    if (header) {  // a first row that names no file (no such file, no extension) names the columns
      header = false;
      if (!fs::is_regular_file(folder / row.file) && !fs::path(row.file).has_extension()) continue;
    }
    if (const auto extra = row.label.find(','); extra != std::string::npos) row.label = trim(row.label.substr(0, extra));
    if (row.file.empty() || row.label.empty())
      throw DatasetError(csv.string() + ":" + std::to_string(n) + ": empty file or label in '" + line + "'");
    if (!seen.insert(row.file).second)
      throw DatasetError(csv.string() + ":" + std::to_string(n) + ": '" + row.file + "' is listed twice");
    if (!fs::is_regular_file(folder / row.file)) missing.push_back(row.file);
    rows.push_back(std::move(row));
  }
  if (!missing.empty()) {
    std::string names;
    for (std::size_t i = 0; i < std::min<std::size_t>(3, missing.size()); ++i) names += (i ? ", " : "") + missing[i];
    throw DatasetError(csv.string() + ": " + std::to_string(missing.size()) + " listed file(s) not in the folder: " + names +
                       (missing.size() > 3 ? ", ..." : ""));
  }
  if (rows.empty()) throw DatasetError(csv.string() + ": no labelled file");
  return rows;
}

std::vector<std::string> ClassificationReport::classes() const {
  std::set<std::string> set;
  for (const auto& c : cases) set.insert(c.truth);
  std::vector<std::string> out(set.begin(), set.end());
  std::stable_sort(out.begin(), out.end(), [](const std::string& a, const std::string& b) {
    if (is_number(a) != is_number(b)) return is_number(a);
    if (is_number(a)) return std::stoi(a) < std::stoi(b);
    return a < b;
  });
  return out;
}

int ClassificationReport::count(const std::string& truth) const {
  return static_cast<int>(std::count_if(cases.begin(), cases.end(), [&](const ValidationCase& c) { return c.truth == truth; }));
}

double ClassificationReport::rate(const std::string& truth) const {
  const int n = count(truth);
  if (n == 0) return 0;
  const auto ok = std::count_if(cases.begin(), cases.end(), [&](const ValidationCase& c) { return c.truth == truth && c.correct(); });
  return static_cast<double>(ok) / n;
}

int ClassificationReport::correct_count() const {
  return static_cast<int>(std::count_if(cases.begin(), cases.end(), [](const ValidationCase& c) { return c.correct(); }));
}

double ClassificationReport::overall_rate() const {
  return cases.empty() ? 0.0 : static_cast<double>(correct_count()) / cases.size();
}

int ClassificationReport::wrong_count() const {
  return static_cast<int>(std::count_if(cases.begin(), cases.end(),
                                        [](const ValidationCase& c) { return !c.correct() && c.answer != kNoAnswer; }));
}

std::map<std::string, std::map<std::string, int>> ClassificationReport::confusion() const {
  std::map<std::string, std::map<std::string, int>> m;
  for (const auto& c : cases) ++m[c.truth][c.answer];
  return m;
}

namespace {

perception::ColourImage read_photo(const fs::path& file) {
  try {
    return perception::read_colour_image(file);
  } catch (const perception::CardDatabaseError&) {
    throw DatasetError(file.string() + ": cannot be read as an image (" + (std::filesystem::exists(file) ? "not a PNG, JPEG or other image OpenCV reads" : "no such file") + ")");
  }
}

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

}  // namespace

namespace {

// The photo beside the masks of one count (see validate_gestures).
void write_gesture_masks(const perception::ColourImage& rgb, const perception::GestureResult& g, const fs::path& png) {
  const int w = rgb.width, h = rgb.height;
  cv::Mat out(h, 2 * w, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::cvtColor(perception::mat_view(rgb), out(cv::Rect(0, 0, w, h)), cv::COLOR_RGB2BGR);
  cv::Mat right = out(cv::Rect(w, 0, w, h));
  const auto paint = [&](const perception::Image<std::uint8_t>& m, cv::Scalar colour) {
    if (m.empty()) return;
    right.setTo(colour, perception::mat_view(m));
  };
  paint(g.skin_mask, cv::Scalar(60, 60, 60));
  paint(g.hand_mask, cv::Scalar(150, 150, 150));
  paint(g.palm_mask, cv::Scalar(200, 90, 40));
  if (!g.finger_mask.empty()) {
    const cv::Mat fingers = perception::mat_view(g.finger_mask);
    cv::Mat labels;
    cv::connectedComponents(fingers, labels, 8, CV_32S);
    for (std::size_t c = 0; c < g.candidates.size(); ++c)
      right.setTo(g.candidates[c].counted ? cv::Scalar(40, 200, 40) : cv::Scalar(40, 40, 220), labels == static_cast<int>(c + 1));
  }
  if (g.hand_found) {
    const cv::Point centre(w + static_cast<int>(std::lround(g.palm_centre_px.x())), static_cast<int>(std::lround(g.palm_centre_px.y())));
    cv::circle(out, centre, static_cast<int>(std::lround(g.palm_radius_px)), cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  fs::create_directories(png.parent_path());
  perception::atomic_write_file(png, perception::png_of(out));
}

}  // namespace

ClassificationReport validate_gestures(const fs::path& folder, const perception::GestureParams& params, const fs::path& masks_dir,
                                       const fs::path& background) {
  perception::GestureParams p = params;
  if (!masks_dir.empty()) p.keep_debug = true;
  ClassificationReport report;
  report.task = "gestures";
  report.source = folder.string();
  std::optional<perception::ColourImage> empty_scene;
  if (!background.empty()) empty_scene = read_photo(background);
  for (const LabelledFile& row : read_labels_csv(folder)) {
    if (row.label != kNoAnswer && !(row.label.size() == 1 && is_number(row.label) && row.label[0] <= '5'))
      throw DatasetError((folder / "labels.csv").string() + ":" + std::to_string(row.line) + ": count '" + row.label +
                         "': expected 0-5 or 'none'");
    const perception::ColourImage photo = read_photo(folder / row.file);
    const bool same_size = empty_scene && empty_scene->width == photo.width && empty_scene->height == photo.height;
    if (empty_scene && !same_size)
      throw DatasetError((folder / row.file).string() + ": " + std::to_string(photo.width) + "x" + std::to_string(photo.height) +
                         ", the background frame " + background.string() + " is " + std::to_string(empty_scene->width) + "x" +
                         std::to_string(empty_scene->height));
    const perception::GestureResult g = perception::count_fingers(photo, p, same_size ? &*empty_scene : nullptr);
    ValidationCase c{row.file, row.label, g.hand_found ? std::to_string(g.fingers) : kNoAnswer, {}};
    if (!masks_dir.empty() && !c.correct()) write_gesture_masks(photo, g, masks_dir / (fs::path(row.file).stem().string() + ".png"));
    if (g.hand_found)
      c.detail = "palm r " + fixed(g.palm_radius_px, 1) + " px, hand " + std::to_string(g.hand_area_px) + " px, " +
                 std::to_string(g.candidates.size()) + " candidates";
    if (g.hand_found)
      for (const auto& f : g.candidates) {
        const double fw = g.hand_width_px / 4.0;
        if (f.area_px < 0.3 * fw * fw) continue;  // specks
        c.detail += std::string(" [") + (f.counted ? "+" : "-") + " area " + fixed(f.area_px / (fw * fw), 2) + " reach " +
                    fixed(f.reach_px / g.palm_radius_px, 2) + " out " + fixed(f.protrusion_px / fw, 2) + (f.tips > 1 ? " tips " + std::to_string(f.tips) : "") + (f.wrist_side ? " wrist" : "") +
                    (f.touches_border ? " border" : "") + "]";
      }
    report.cases.push_back(std::move(c));
  }
  return report;
}

namespace {

constexpr double kThumbGapDeg = 40.0;  // a gap between neighbouring fingers wider than this is the thumb's

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::lround(q * (v.size() - 1)))];
}

}  // namespace

HandSetConditions measure_hand_conditions(const fs::path& folder, const perception::GestureParams& params, const fs::path& background,
                                          int min_hands) {
  perception::GestureParams p = params;
  p.keep_debug = true;  // the hand mask, to keep the wall's pixels apart from the hand's
  HandSetConditions c;
  c.source = folder.string();
  std::optional<perception::ColourImage> empty_scene;
  if (!background.empty()) empty_scene = read_photo(background);
  std::map<std::pair<int, int>, int> sizes;
  std::vector<double> wall[3], spread, radius, height, across, gaps;
  std::vector<std::pair<double, std::array<double, 3>>> skins;  // (saturation, mean colour)
  int at_border = 0;
  for (const LabelledFile& row : read_labels_csv(folder)) {
    const perception::ColourImage photo = read_photo(folder / row.file);
    ++c.photos;
    ++sizes[{photo.width, photo.height}];
    const bool same_size = empty_scene && empty_scene->width == photo.width && empty_scene->height == photo.height;
    const perception::GestureResult g = perception::count_fingers(photo, p, same_size ? &*empty_scene : nullptr);
    if (!g.hand_found) continue;
    ++c.hands;
    radius.push_back(g.palm_radius_px / std::min(photo.width, photo.height));
    height.push_back(((photo.height - 1) / 2.0 - g.palm_centre_px.y()) / (photo.height / 2.0));
    // The fingers' spread: angles of the fingers counted one to a component, neighbours' gaps.
    std::vector<double> angles, photo_gaps;
    for (const auto& f : g.candidates)
      if (f.counted && f.tips == 1)
        angles.push_back(std::atan2(f.centroid_px.y() - g.palm_centre_px.y(), f.centroid_px.x() - g.palm_centre_px.x()) * 180 / std::numbers::pi);
    std::sort(angles.begin(), angles.end());
    for (std::size_t i = 1; i <= angles.size() && angles.size() > 1; ++i) {  // i = size: the gap across +-180 deg
      const double gap = i < angles.size() ? angles[i] - angles[i - 1] : angles.front() + 360 - angles.back();
      if (gap < kThumbGapDeg) photo_gaps.push_back(gap);
    }
    if (!photo_gaps.empty()) gaps.push_back(percentile(photo_gaps, 0.5));
    across.push_back(std::abs(g.palm_centre_px.x() - (photo.width - 1) / 2.0) / (photo.width / 2.0));
    // The hand's mean colour, and whether its skin reaches the border.
    const int w = photo.width, h = photo.height;
    std::array<double, 3> sum{};
    long long n = 0;
    bool border = false;
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        if (!g.hand_mask.at(u, v)) continue;
        for (int k = 0; k < 3; ++k) sum[k] += photo.at(u, v, k);
        ++n;
        border = border || u == 0 || v == 0 || u == w - 1 || v == h - 1;
      }
    at_border += border;
    std::array<double, 3> mean{};
    for (int k = 0; k < 3; ++k) mean[k] = sum[k] / static_cast<double>(std::max(1LL, n));
    const perception::Hsi hsi = perception::rgb_to_hsi(mean[0] / 255, mean[1] / 255, mean[2] / 255);
    skins.emplace_back(hsi.s, mean);
    // The wall: the border ring (3 % of the shorter side) outside the hand, or the background frame.
    const perception::ColourImage& scene = same_size ? *empty_scene : photo;
    const int ring = std::max(1, static_cast<int>(std::lround(0.03 * std::min(w, h))));
    std::vector<double> grey;
    std::array<double, 3> wsum{};
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        if ((u >= ring && u < w - ring && v >= ring && v < h - ring) || (!same_size && g.hand_mask.at(u, v))) continue;
        for (int k = 0; k < 3; ++k) wsum[k] += scene.at(u, v, k);
        grey.push_back((scene.at(u, v, 0) + scene.at(u, v, 1) + scene.at(u, v, 2)) / 3.0);
      }
    if (grey.empty()) continue;
    for (int k = 0; k < 3; ++k) wall[k].push_back(wsum[k] / static_cast<double>(grey.size()));
    spread.push_back(0.5 * (percentile(grey, 0.84) - percentile(grey, 0.16)));
  }
  if (c.hands < min_hands)
    throw DatasetError(folder.string() + ": too small to measure its conditions (--match): " + std::to_string(c.hands) + " of " +
                       std::to_string(c.photos) + " photos show a hand, at least " + std::to_string(min_hands) + " needed");
  const auto common = std::max_element(sizes.begin(), sizes.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  c.width = common->first.first, c.height = common->first.second;
  for (int k = 0; k < 3; ++k) c.wall_srgb[k] = percentile(wall[k], 0.5);
  c.wall_spread = percentile(spread, 0.5);
  std::sort(skins.begin(), skins.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  const double qs[3] = {0.1, 0.5, 0.9};
  for (int i = 0; i < 3; ++i) {
    const auto& s = skins[static_cast<std::size_t>(std::lround(qs[i] * (skins.size() - 1)))];
    c.skin_saturation[i] = s.first, c.skin_srgb[i] = s.second;
    c.palm_radius[i] = percentile(radius, qs[i]);
    c.finger_gap_deg[i] = percentile(gaps, qs[i]);
  }
  c.skin_at_border = static_cast<double>(at_border) / c.hands;
  c.palm_height = percentile(height, 0.5), c.palm_across = percentile(across, 0.9);
  return c;
}

std::string format_conditions(const HandSetConditions& c) {
  std::ostringstream s;
  const auto colour = [&](const std::array<double, 3>& x) {
    s << "(" << fixed(x[0], 0) << ", " << fixed(x[1], 0) << ", " << fixed(x[2], 0) << ")";
  };
  s << "conditions of " << c.source << " (measured on " << c.hands << " of " << c.photos << " photos, from the images alone)\n";
  s << "  image " << c.width << "x" << c.height << "; wall sRGB ";
  colour(c.wall_srgb);
  s << ", spread " << fixed(c.wall_spread, 1) << " levels\n  skin sRGB ";
  for (int i = 0; i < 3; ++i) {
    colour(c.skin_srgb[i]);
    s << (i < 2 ? " / " : "");
  }
  s << " (saturation p10 / p50 / p90 " << fixed(c.skin_saturation[0], 3) << " / " << fixed(c.skin_saturation[1], 3) << " / "
    << fixed(c.skin_saturation[2], 3) << ")\n  palm radius / shorter side p10 / p50 / p90 " << fixed(c.palm_radius[0], 3) << " / "
    << fixed(c.palm_radius[1], 3) << " / " << fixed(c.palm_radius[2], 3) << "; skin reaching the border "
    << fixed(100 * c.skin_at_border, 0) << " %\n  palm centre: median height " << fixed(c.palm_height, 2)
    << " of the half-image (+ up), across within " << fixed(c.palm_across, 2) << " of it (p90)\n  fingers' gaps p10 / p50 / p90 "
    << fixed(c.finger_gap_deg[0], 1) << " / " << fixed(c.finger_gap_deg[1], 1) << " / " << fixed(c.finger_gap_deg[2], 1) << " deg\n";
  return s.str();
}

std::string rank_name(const std::string& label) {
  if (label.empty()) return label;
  switch (label[0]) {
    case 'K': return "king";
    case 'Q': return "queen";
    case 'J': return "jack";
    default: return label;
  }
}

ClassificationReport validate_cards(const fs::path& folder, const fs::path& database,
                                    const perception::CardDatabaseParams& db_params,
                                    const perception::CardRecognitionParams& params) {
  const auto rows = read_labels_csv(folder);
  const perception::CardDatabase db = perception::CardDatabase::load_folder(database, {}, db_params);
  ClassificationReport report;
  report.task = "cards";
  report.source = folder.string();
  for (const LabelledFile& row : rows) {
    const std::string truth = row.label.size() == 1 ? rank_name(row.label) : row.label;
    if (truth != "king" && truth != "queen" && truth != "jack")
      throw DatasetError((folder / "labels.csv").string() + ":" + std::to_string(row.line) + ": rank '" + row.label +
                         "': expected king, queen or jack (or K, Q, J)");
    const auto found = perception::recognise_cards(read_photo(folder / row.file), db, params);
    ValidationCase c{row.file, truth, kNoAnswer, {}};
    if (!found.empty()) {
      c.answer = rank_name(found.front().label);
      c.detail = found.front().label + ", " + std::to_string(found.front().inliers) + " inliers (" +
                 std::to_string(found.front().distinct_inliers) + " distinct)";
    }
    report.cases.push_back(std::move(c));
  }
  return report;
}

std::string format_report(const ClassificationReport& real, const ClassificationReport* twin, int worst) {
  std::ostringstream o;
  std::vector<std::string> classes = real.classes();
  if (twin)
    for (const auto& c : twin->classes())
      if (std::find(classes.begin(), classes.end(), c) == classes.end()) classes.push_back(c);
  o << real.task << " on " << real.source << (twin ? "  (twin: " + twin->source + ")" : "") << "\n";
  o << "  " << std::left << std::setw(8) << "class" << std::right << std::setw(8) << "real" << std::setw(12) << "rate";
  if (twin) o << std::setw(8) << "twin" << std::setw(12) << "rate";
  o << "\n";
  const auto row = [&](const std::string& name, int n, int ok, const ClassificationReport* t, int tn, int tok) {
    o << "  " << std::left << std::setw(8) << name << std::right << std::setw(8) << (std::to_string(ok) + "/" + std::to_string(n))
      << std::setw(11) << (n ? fixed(100.0 * ok / n, 1) : "-") << "%";
    if (t) o << std::setw(8) << (std::to_string(tok) + "/" + std::to_string(tn)) << std::setw(11) << (tn ? fixed(100.0 * tok / tn, 1) : "-") << "%";
    o << "\n";
  };
  for (const auto& c : classes) {
    const int n = real.count(c), tn = twin ? twin->count(c) : 0;
    row(c, n, static_cast<int>(std::lround(real.rate(c) * n)), twin, tn, twin ? static_cast<int>(std::lround(twin->rate(c) * tn)) : 0);
  }
  row("all", static_cast<int>(real.cases.size()), real.correct_count(), twin, twin ? static_cast<int>(twin->cases.size()) : 0,
      twin ? twin->correct_count() : 0);
  if (twin) {
    // Over the classes both have, the figure to compare (the twin shows k = 0, a real set may not).
    int n = 0, ok = 0, tn = 0, tok = 0;
    for (const auto& c : classes)
      if (real.count(c) && twin->count(c)) {
        n += real.count(c), ok += static_cast<int>(std::lround(real.rate(c) * real.count(c)));
        tn += twin->count(c), tok += static_cast<int>(std::lround(twin->rate(c) * twin->count(c)));
      }
    row("both", n, ok, twin, tn, tok);
  }
  o << "  wrong answers (another class named): " << real.wrong_count() << (twin ? ", twin " + std::to_string(twin->wrong_count()) : "") << "\n";

  // Confusion matrix of the real set: rows truth, columns answer.
  const auto m = real.confusion();
  std::vector<std::string> answers = real.classes();
  for (const auto& [t, by] : m)
    for (const auto& [a, n] : by)
      if (std::find(answers.begin(), answers.end(), a) == answers.end()) answers.push_back(a);
  o << "  confusion (rows truth, columns answer)\n  " << std::setw(8) << "";
  for (const auto& a : answers) o << std::setw(7) << a;
  o << "\n";
  for (const auto& t : real.classes()) {
    o << "  " << std::left << std::setw(8) << t << std::right;
    for (const auto& a : answers) {
      const auto it = m.at(t).find(a);
      o << std::setw(7) << (it == m.at(t).end() ? 0 : it->second);
    }
    o << "\n";
  }
  int shown = 0;
  for (const auto& c : real.cases) {
    if (c.correct() || shown >= worst) continue;
    if (shown++ == 0) o << "  misses\n";
    o << "    " << c.file << ": " << c.truth << " -> " << c.answer << (c.detail.empty() ? "" : "  (" + c.detail + ")") << "\n";
  }
  return o.str();
}

bool write_miss_mosaic(const ClassificationReport& report, const fs::path& folder, const fs::path& png, int tile_width, int columns) {
  std::vector<cv::Mat> tiles;
  int tile_height = 0;
  for (const auto& c : report.cases) {
    if (c.correct()) continue;
    cv::Mat img;
    try {
      img = perception::read_mat(folder / c.file, perception::ImreadMode::colour);
    } catch (const perception::ImageFileError&) {
      continue;
    }
    cv::Mat tile;
    cv::resize(img, tile, cv::Size(tile_width, std::max(1, img.rows * tile_width / img.cols)), 0, 0, cv::INTER_AREA);
    if (tile_height == 0) tile_height = tile.rows;
    if (tile.rows != tile_height) cv::resize(tile, tile, cv::Size(tile_width, tile_height), 0, 0, cv::INTER_AREA);
    const std::string text = c.truth + " -> " + c.answer;
    cv::rectangle(tile, cv::Rect(0, 0, tile_width, 18), cv::Scalar(0, 0, 0), cv::FILLED);
    cv::putText(tile, text, cv::Point(3, 13), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(80, 80, 255), 1, cv::LINE_AA);
    tiles.push_back(tile);
  }
  if (tiles.empty()) return false;
  const int cols = std::min<int>(columns, static_cast<int>(tiles.size()));
  const int rows = (static_cast<int>(tiles.size()) + cols - 1) / cols;
  cv::Mat mosaic(rows * tile_height, cols * tile_width, CV_8UC3, cv::Scalar(40, 40, 40));
  for (std::size_t i = 0; i < tiles.size(); ++i)
    tiles[i].copyTo(mosaic(cv::Rect(static_cast<int>(i % cols) * tile_width, static_cast<int>(i / cols) * tile_height, tile_width, tile_height)));
  if (!png.parent_path().empty()) fs::create_directories(png.parent_path());
  perception::atomic_write_file(png, perception::png_of(mosaic));
  return true;
}

DepthStepReport measure_depth_steps(const std::vector<perception::DepthImage>& frames, double focal_px, double baseline_m,
                                    double subpixel, double bin_m, int min_gaps) {
  if (!(focal_px > 0 && baseline_m > 0 && subpixel > 0 && bin_m > 0))
    throw std::invalid_argument("measure_depth_steps: focal length, baseline, subpixel and bin width must be > 0");
  DepthStepReport r;
  r.focal_px = focal_px, r.baseline_m = baseline_m, r.subpixel = subpixel;
  // Per frame, the distinct depth values in order; a gap is the step from one to the next. Two levels
  // that have no pixel between them show as a double gap: the median per bin is not moved by a few.
  std::map<int, std::vector<std::pair<double, double>>> by_bin;  // bin -> (z, gap)
  for (const auto& f : frames) {
    std::vector<float> z;
    z.reserve(f.data.size());
    for (float v : f.data)
      if (v > 0 && std::isfinite(v)) z.push_back(v);
    std::sort(z.begin(), z.end());
    z.erase(std::unique(z.begin(), z.end()), z.end());
    for (std::size_t i = 1; i < z.size(); ++i) {
      const double mid = 0.5 * (z[i] + z[i - 1]);
      by_bin[static_cast<int>(std::floor(mid / bin_m))].emplace_back(mid, z[i] - z[i - 1]);
    }
  }
  std::vector<double> focal;  // per bin, the focal length its median gap implies
  for (auto& [bin, gaps] : by_bin) {
    if (static_cast<int>(gaps.size()) < min_gaps) continue;
    std::vector<double> g;
    double zsum = 0;
    for (const auto& [z, gap] : gaps) g.push_back(gap), zsum += z;
    std::nth_element(g.begin(), g.begin() + g.size() / 2, g.end());
    DepthStepBin b;
    b.z_min = bin * bin_m, b.z_max = (bin + 1) * bin_m;
    b.median_gap_m = g[g.size() / 2];
    const double zm = zsum / gaps.size();
    b.predicted_gap_m = zm * zm / (focal_px * baseline_m * subpixel);
    b.gaps = static_cast<int>(gaps.size());
    focal.push_back(focal_px / b.ratio());
    r.bins.push_back(b);
  }
  if (!focal.empty()) {
    std::nth_element(focal.begin(), focal.begin() + focal.size() / 2, focal.end());
    r.fitted_focal_px = focal[focal.size() / 2];
  }
  return r;
}

DepthStepReport measure_depth_steps(const fs::path& folder, double focal_px, double baseline_m, double subpixel,
                                    double depth_scale, double bin_m, int min_gaps) {
  if (!(depth_scale > 0)) throw std::invalid_argument("measure_depth_steps: depth_scale must be > 0");
  std::vector<fs::path> files;
  if (fs::exists(folder / "depth.txt")) {
    std::ifstream list(folder / "depth.txt", std::ios::binary);
    std::ostringstream text;
    text << list.rdbuf();
    try {
      for (const auto& e : perception::parse_tum_list(text.str(), (folder / "depth.txt").string())) files.push_back(folder / e.file);
    } catch (const std::runtime_error& e) {
      throw DatasetError(e.what());
    }
  } else if (fs::is_directory(folder / "depth")) {
    for (const auto& e : fs::directory_iterator(folder / "depth"))
      if (e.path().extension() == ".png") files.push_back(e.path());
    std::sort(files.begin(), files.end());
  }
  if (files.empty()) throw DatasetError(folder.string() + ": no depth.txt and no depth/*.png");
  std::vector<perception::DepthImage> frames;
  for (const auto& f : files) {
    cv::Mat m;
    try {
      m = perception::read_mat(f, perception::ImreadMode::any_depth);
    } catch (const perception::ImageFileError& e) {
      throw DatasetError(e.what());
    }
    if (m.type() != CV_16UC1) throw DatasetError(f.string() + ": not a 16-bit depth image");
    perception::DepthImage d(m.cols, m.rows, 1, 0.0f);
    for (int v = 0; v < m.rows; ++v)
      for (int u = 0; u < m.cols; ++u) d.at(u, v) = static_cast<float>(m.at<std::uint16_t>(v, u) / depth_scale);
    frames.push_back(std::move(d));
  }
  DepthStepReport r = measure_depth_steps(frames, focal_px, baseline_m, subpixel, bin_m, min_gaps);
  r.source = folder.string();
  return r;
}

std::string format_depth_report(const DepthStepReport& real, const DepthStepReport* twin) {
  std::ostringstream o;
  o << "depth steps on " << real.source << (twin ? "  (twin: " + twin->source + ")" : "") << "\n"
    << "  prediction z^2 / (f b " << fixed(real.subpixel, 0) << "), f = " << fixed(real.focal_px, 1) << " px, b = " << real.baseline_m << " m\n"
    << "  " << std::setw(11) << "z (m)" << std::setw(12) << "gap (mm)" << std::setw(12) << "predicted" << std::setw(8) << "ratio"
    << std::setw(8) << "gaps";
  if (twin) o << std::setw(12) << "twin gap" << std::setw(8) << "ratio" << std::setw(10) << "twin/real";
  o << "\n";
  for (const auto& b : real.bins) {
    o << "  " << std::setw(11) << (fixed(b.z_min, 1) + "-" + fixed(b.z_max, 1)) << std::setw(12) << fixed(1000 * b.median_gap_m, 2)
      << std::setw(12) << fixed(1000 * b.predicted_gap_m, 2) << std::setw(8) << fixed(b.ratio(), 3) << std::setw(8) << b.gaps;
    if (twin) {
      const auto t = std::find_if(twin->bins.begin(), twin->bins.end(), [&](const DepthStepBin& x) { return std::abs(x.z_min - b.z_min) < 1e-9; });
      if (t != twin->bins.end())
        o << std::setw(12) << fixed(1000 * t->median_gap_m, 2) << std::setw(8) << fixed(t->ratio(), 3) << std::setw(10)
          << fixed(t->median_gap_m / b.median_gap_m, 3);
    }
    o << "\n";
  }
  o << "  fitted focal length " << fixed(real.fitted_focal_px, 1) << " px" << (twin ? ", twin " + fixed(twin->fitted_focal_px, 1) + " px" : "") << "\n";
  return o.str();
}

}  // namespace twinrig::apps
