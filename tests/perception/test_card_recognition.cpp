// Card recognition (perception/card_recognition.hpp) on synthetic scenes with known homographies, and the
// card-face generator against its committed output.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>
#include <utility>
#include <vector>
#include <unistd.h>

#include "sanitizer_budget.hpp"
#include "twinrig/perception/card_recognition.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace card_recognition_test {

using namespace twinrig::perception;
namespace fs = std::filesystem;

namespace {
const fs::path kFaces = fs::path(TWINRIG_SOURCE_DIR) / "models/textures/cards";

const CardDatabase& database() {
  static const CardDatabase db = CardDatabase::load_folder(kFaces);
  return db;
}

cv::Mat to_mat(const ColourImage& img) {
  cv::Mat m(img.height, img.width, CV_8UC3);
  std::copy(img.data.begin(), img.data.end(), m.data);
  return m;
}
ColourImage from_mat(const cv::Mat& m) {
  ColourImage img(m.cols, m.rows, 3);
  std::copy(m.data, m.data + img.data.size(), img.data.begin());
  return img;
}

// A table-like background: smooth brown shading with fine deterministic noise.
cv::Mat background() {
  cv::Mat bg(480, 640, CV_8UC3);
  unsigned s = 12345;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      s = s * 1103515245u + 12345u;
      const int n = static_cast<int>((s >> 16) % 7) - 3;
      const int base = 150 + static_cast<int>(20 * std::sin(u * 0.01) + 15 * std::cos(v * 0.013));
      bg.at<cv::Vec3b>(v, u) = cv::Vec3b(static_cast<uchar>(base + n + 40), static_cast<uchar>(base + n), static_cast<uchar>(base + n - 40));
    }
  return bg;
}

// Pastes card `label` into `scene` with its centre at (cx, cy) px, turned by `deg`, `width_px` wide and a
// slight perspective tilt; returns the homography face-image px -> scene px.
Eigen::Matrix3d paste(cv::Mat& scene, const std::string& label, double cx, double cy, double deg, double width_px,
                      double tilt = 0.0) {
  const ColourImage face = read_colour_image(kFaces / (label + ".png"));
  const cv::Mat f = to_mat(face);
  const double s = width_px / f.cols, a = deg * M_PI / 180.0;
  Eigen::Matrix3d centre_face;  // face centre to the origin
  centre_face << 1, 0, -(f.cols - 1) / 2.0, 0, 1, -(f.rows - 1) / 2.0, 0, 0, 1;
  Eigen::Matrix3d rs;
  rs << s * std::cos(a), -s * std::sin(a), cx, s * std::sin(a), s * std::cos(a), cy, tilt, 0, 1;
  const Eigen::Matrix3d h = rs * centre_face;
  // Render by super-sampling: warp at 4x and shrink with area averaging (a camera integrates), only over
  // the card's bounding box.
  double x0 = scene.cols, y0 = scene.rows, x1 = 0, y1 = 0;
  for (const Eigen::Vector2d& c : {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(f.cols - 0.5, -0.5),
                                   Eigen::Vector2d(f.cols - 0.5, f.rows - 0.5), Eigen::Vector2d(-0.5, f.rows - 0.5)}) {
    const Eigen::Vector3d q = h * Eigen::Vector3d(c.x(), c.y(), 1.0);
    x0 = std::min(x0, q.x() / q.z()), x1 = std::max(x1, q.x() / q.z());
    y0 = std::min(y0, q.y() / q.z()), y1 = std::max(y1, q.y() / q.z());
  }
  const cv::Rect roi = cv::Rect(static_cast<int>(std::floor(x0)) - 2, static_cast<int>(std::floor(y0)) - 2,
                                static_cast<int>(std::ceil(x1 - x0)) + 5, static_cast<int>(std::ceil(y1 - y0)) + 5) &
                       cv::Rect(0, 0, scene.cols, scene.rows);
  Eigen::Matrix3d up = Eigen::Matrix3d::Identity();
  up(0, 0) = up(1, 1) = 4.0;
  up(0, 2) = 1.5 - 4.0 * roi.x;  // pixel centres: x_4 = 4 (x - roi.x) + 1.5
  up(1, 2) = 1.5 - 4.0 * roi.y;
  const Eigen::Matrix3d h4 = up * h;
  cv::Mat hm(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) hm.at<double>(r, c) = h4(r, c);
  cv::Mat big, mask_big, ones(f.rows, f.cols, CV_8UC1, cv::Scalar(255));
  cv::warpPerspective(f, big, hm, cv::Size(roi.width * 4, roi.height * 4), cv::INTER_LINEAR);
  cv::warpPerspective(ones, mask_big, hm, big.size(), cv::INTER_LINEAR);
  cv::Mat small, mask;
  cv::resize(big, small, roi.size(), 0, 0, cv::INTER_AREA);
  cv::resize(mask_big, mask, roi.size(), 0, 0, cv::INTER_AREA);
  for (int v = 0; v < roi.height; ++v)
    for (int u = 0; u < roi.width; ++u) {
      const double w = mask.at<uchar>(v, u) / 255.0;
      if (w <= 0) continue;
      cv::Vec3b& p = scene.at<cv::Vec3b>(roi.y + v, roi.x + u);
      const cv::Vec3b q = small.at<cv::Vec3b>(v, u);
      // `small` is premultiplied by the coverage w (black outside the face).
      for (int k = 0; k < 3; ++k) p[k] = static_cast<uchar>(std::clamp(std::lround((1 - w) * p[k] + q[k]), 0L, 255L));
    }
  return h;
}

const CardDetection* find(const std::vector<CardDetection>& d, const std::string& label) {
  for (const auto& x : d)
    if (x.label == label) return &x;
  return nullptr;
}
}  // namespace

TEST(CardFaces, GeneratorReproducesTheCommittedFaces) {
#ifndef TWINRIG_CARD_GENERATOR
  GTEST_SKIP() << "generate_card_faces not built (TWINRIG_BUILD_TOOLS=OFF)";
#else
  const fs::path out = fs::temp_directory_path() / ("twinrig_cards_" + std::to_string(::getpid()));
  const std::string cmd = std::string(TWINRIG_CARD_GENERATOR) + " " + out.string() + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  int n = 0;
  for (const auto& e : fs::directory_iterator(kFaces)) {
    if (e.path().extension() != ".png") continue;
    ++n;
    const cv::Mat a = cv::imread(e.path().string(), cv::IMREAD_UNCHANGED), b = cv::imread((out / e.path().filename()).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(b.empty()) << e.path().filename() << " not regenerated";
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << e.path().filename() << ": regenerate with generate_card_faces";
  }
  EXPECT_EQ(n, 12);
  fs::remove_all(out);
#endif
}

TEST(CardRecognition, DatabaseHoldsTwelveFacesWithSymmetricTwins) {
  const CardDatabase& db = database();
  ASSERT_EQ(db.size(), 12u);
  for (const auto& c : db.cards()) {
    EXPECT_EQ(c.width, 252);
    EXPECT_EQ(c.height, 352);
    EXPECT_GT(c.features.keypoints.size(), 200u) << c.label;
    int twins = 0;
    for (auto t : c.twin) twins += t;
    // The faces are point symmetric: nearly every feature has its mirror partner.
    EXPECT_GT(twins, 0.9 * static_cast<double>(c.twin.size())) << c.label;
  }
  EXPECT_EQ(db.find("KH"), db.find("KH"));
  EXPECT_LT(db.find("XX"), 0);
}

TEST(CardRecognition, OneCardUnderAKnownHomographyIsFoundWithSubPixelCentre) {
  cv::Mat scene = background();
  const Eigen::Matrix3d h = paste(scene, "KH", 300.5, 220.25, 33.0, 85.0, 2e-4);
  const auto dets = recognise_cards(from_mat(scene), database());
  ASSERT_EQ(dets.size(), 1u);
  EXPECT_EQ(dets[0].label, "KH");
  const auto& ref = database().cards()[static_cast<std::size_t>(database().find("KH"))];
  const Eigen::Vector2d truth = projected_centre(h, ref.corners);
  EXPECT_LT((dets[0].centre_px - truth).norm(), 1.0) << dets[0].centre_px.transpose() << " vs " << truth.transpose();
  // Corners up to the face's 180-degree symmetry.
  double e0 = 0, e1 = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    e0 = std::max(e0, (dets[0].corners_px[k] - apply_homography(h, ref.corners[k])).norm());
    e1 = std::max(e1, (dets[0].corners_px[k] - apply_homography(h, ref.corners[(k + 2) % 4])).norm());
  }
  EXPECT_LT(std::min(e0, e1), 3.0);
  EXPECT_GE(dets[0].inliers, 10);
}

TEST(CardRecognition, SeveralCardsAtOnceEachWithItsLabel) {
  cv::Mat scene = background();
  struct P { std::string label; double x, y, deg; };
  const std::vector<P> cards = {{"QD", 150, 140, -20}, {"JS", 470, 130, 95}, {"KC", 200, 360, 160}, {"QH", 480, 350, 60}};
  std::vector<Eigen::Matrix3d> hs;
  for (const auto& c : cards) hs.push_back(paste(scene, c.label, c.x, c.y, c.deg, 88.0));
  const auto dets = recognise_cards(from_mat(scene), database());
  EXPECT_EQ(dets.size(), cards.size());
  for (std::size_t i = 0; i < cards.size(); ++i) {
    const CardDetection* d = find(dets, cards[i].label);
    ASSERT_NE(d, nullptr) << cards[i].label << " not found";
    const auto& ref = database().cards()[static_cast<std::size_t>(d->database_index)];
    EXPECT_LT((d->centre_px - projected_centre(hs[i], ref.corners)).norm(), 1.0) << cards[i].label;
  }
}

// Court cards of one rank share their figure (the generator draws one per rank, the suits differ in their
// pips, colours and ornaments): every face, turned in 30-degree steps at the size the rig's Xtion sees
// (82 px), four at a time, is found with its own label; nothing else is found.
TEST(CardRecognition, EveryFaceAtEveryTurnWithItsLabel) {
  const std::vector<std::string> labels = {"KH", "QH", "JH", "KD", "QD", "JD", "KS", "QS", "JS", "KC", "QC", "JC"};
  const std::array<Eigen::Vector2d, 4> places = {Eigen::Vector2d(150, 130), Eigen::Vector2d(470, 125),
                                                 Eigen::Vector2d(190, 355), Eigen::Vector2d(480, 350)};
  int found = 0, total = 0, wrong = 0;
  double worst = 0.0;
  // Every 30 degrees; under the sanitizers every 90 (the same code, a third of the scenes).
  const int step_deg = twinrig::test::kSanitized ? 90 : 30;
  for (int deg = 0; deg < 360; deg += step_deg) {
    for (std::size_t first = 0; first < labels.size(); first += 4) {
      cv::Mat scene = background();
      std::vector<Eigen::Matrix3d> hs;
      for (std::size_t k = 0; k < 4; ++k)
        hs.push_back(paste(scene, labels[first + k], places[k].x(), places[k].y(), deg + 7.0 * k, 82.0));
      const auto dets = recognise_cards(from_mat(scene), database());
      for (std::size_t k = 0; k < 4; ++k) {
        ++total;
        const CardDetection* d = find(dets, labels[first + k]);
        if (d == nullptr) {
          ADD_FAILURE() << labels[first + k] << " at " << deg + 7 * k << " deg not found";
          continue;
        }
        const auto& ref = database().cards()[static_cast<std::size_t>(d->database_index)];
        const double err = (d->centre_px - projected_centre(hs[k], ref.corners)).norm();
        if (err < 10.0) ++found, worst = std::max(worst, err);
      }
      wrong += static_cast<int>(dets.size()) - 4;
      for (const auto& d : dets)
        if (std::find(labels.begin() + static_cast<long>(first), labels.begin() + static_cast<long>(first) + 4, d.label) ==
            labels.begin() + static_cast<long>(first) + 4)
          ADD_FAILURE() << "wrong label " << d.label << " at " << deg << " deg";
    }
  }
  std::printf("every face at every turn: %d / %d found, centre error max %.2f px\n", found, total, worst);
  EXPECT_EQ(found, total);
  EXPECT_EQ(wrong, 0);
  EXPECT_LT(worst, 1.5);
}

TEST(CardRecognition, NoCardAndDistractorsGiveNoDetection) {
  cv::Mat scene = background();
  EXPECT_TRUE(recognise_cards(from_mat(scene), database()).empty());
  // Distractors: coloured blobs, a white rectangle with a red border and text (a card-like object).
  cv::circle(scene, {100, 100}, 20, cv::Scalar(200, 30, 30), cv::FILLED);
  cv::rectangle(scene, {300, 200}, {380, 310}, cv::Scalar(250, 250, 250), cv::FILLED);
  cv::rectangle(scene, {305, 205}, {375, 305}, cv::Scalar(200, 20, 20), 2);
  cv::putText(scene, "A", {320, 270}, cv::FONT_HERSHEY_TRIPLEX, 1.5, cv::Scalar(20, 20, 20), 2);
  cv::ellipse(scene, {500, 380}, {40, 25}, 30, 0, 360, cv::Scalar(30, 60, 200), cv::FILLED);
  EXPECT_TRUE(recognise_cards(from_mat(scene), database()).empty());
  // A mirrored card is not the card (SURF is not mirror invariant, the quadrilateral test rejects it).
  cv::Mat mirrored = background();
  paste(mirrored, "JD", 320, 240, 10, 88.0);
  cv::flip(mirrored, mirrored, 1);
  const auto mirrored_dets = recognise_cards(from_mat(mirrored), database());
  for (const auto& d : mirrored_dets)
    ADD_FAILURE() << "mirrored card: " << d.label << " at " << d.centre_px.transpose() << ", " << d.inliers << " inliers (" << d.distinct_inliers << " distinct) of "
                  << d.matches << " matches";
}

TEST(CardRecognition, LoadingErrorsNameTheFile) {
  const fs::path dir = fs::temp_directory_path() / ("twinrig_carddb_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  try {
    CardDatabase::load_folder(dir / "nope");
    FAIL();
  } catch (const CardDatabaseError& e) {
    EXPECT_NE(std::string(e.what()).find("nope"), std::string::npos);
  }
  EXPECT_THROW(CardDatabase::load_folder(dir), CardDatabaseError);  // no PNG
  std::ofstream(dir / "KH.png") << "not a png";
  try {
    CardDatabase::load_folder(dir);
    FAIL();
  } catch (const CardDatabaseError& e) {
    EXPECT_NE(std::string(e.what()).find("KH.png"), std::string::npos) << e.what();
  }
  try {
    CardDatabase::load_folder(kFaces, {"KH", "QX"});
    FAIL();
  } catch (const CardDatabaseError& e) {
    EXPECT_NE(std::string(e.what()).find("QX.png"), std::string::npos) << e.what();
  }
  CardDatabase db;
  db.add("KH", read_colour_image(kFaces / "KH.png"));
  EXPECT_THROW(db.add("KH", read_colour_image(kFaces / "KH.png")), CardDatabaseError);
  EXPECT_THROW(recognise_cards(ColourImage(), db), std::invalid_argument);
  fs::remove_all(dir);
}

// A face with transparent rounded corners (as the English pattern PNGs): the transparent pixels, whose
// colour is black, become white card stock; partly transparent ones are blended over white.
TEST(CardRecognition, AlphaChannelIsCompositedOverWhite) {
  const fs::path file = fs::temp_directory_path() / ("twinrig_alpha_" + std::to_string(::getpid()) + ".png");
  cv::Mat bgra(40, 40, CV_8UC4, cv::Scalar(40, 80, 160, 255));  // opaque, B G R A
  bgra.at<cv::Vec4b>(0, 0) = cv::Vec4b(0, 0, 0, 0);               // transparent black corner
  bgra.at<cv::Vec4b>(0, 1) = cv::Vec4b(0, 0, 0, 128);             // half transparent black
  ASSERT_TRUE(cv::imwrite(file.string(), bgra));
  const ColourImage img = read_colour_image(file);
  fs::remove(file);
  ASSERT_EQ(img.channels, 3);
  ASSERT_EQ(img.width, 40);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(img.at(0, 0, k), 255) << k;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(img.at(1, 0, k), 127, 1) << k;
  EXPECT_EQ(img.at(5, 5, 0), 160);  // R
  EXPECT_EQ(img.at(5, 5, 1), 80);   // G
  EXPECT_EQ(img.at(5, 5, 2), 40);   // B
}

TEST(CardRecognition, GreyConversions) {
  ColourImage rgb(2, 1, 3);
  rgb.data = {200, 100, 50, 10, 250, 240};
  const auto luma = to_grey(rgb, CardGrey::kLuma), dark = to_grey(rgb, CardGrey::kDarkestChannel);
  EXPECT_EQ(luma.data[0], 124);  // 0.299 200 + 0.587 100 + 0.114 50 = 124.2
  EXPECT_EQ(dark.data[0], 50);
  EXPECT_EQ(dark.data[1], 10);
  EXPECT_EQ(to_grey(rgb).data, luma.data);
  // One database, one conversion: the frame is converted as its faces were.
  CardDatabaseParams p;
  p.extra_face_widths_px.clear();
  p.grey = CardGrey::kDarkestChannel;
  CardDatabase db;
  db.add("KH", read_colour_image(kFaces / "KH.png"), p);
  EXPECT_EQ(db.grey(), CardGrey::kDarkestChannel);
  p.grey = CardGrey::kLuma;
  EXPECT_THROW(db.add("QH", read_colour_image(kFaces / "QH.png"), p), CardDatabaseError);
}

// Extra face widths add features of the same face points, stored in the pixels of the face at
// face_width_px; a card half the rig's size in the frame is found through them.
TEST(CardRecognition, ExtraFaceWidthsDescribeSmallCards) {
  CardDatabaseParams one;
  one.extra_face_widths_px.clear();
  CardDatabaseParams three;
  three.extra_face_widths_px = {90, 65};
  const ColourImage face = read_colour_image(kFaces / "QS.png");
  CardDatabase a, b;
  a.add("QS", face, one);
  b.add("QS", face, three);
  const CardReference& ra = a.cards()[0];
  const CardReference& rb = b.cards()[0];
  EXPECT_GT(rb.features.keypoints.size(), ra.features.keypoints.size() + 100);
  const double w = std::lround(ra.width * ra.scale_x), h = std::lround(ra.height * ra.scale_y);
  EXPECT_EQ(w, 120);
  double largest = 0.0;
  for (const auto& k : rb.features.keypoints) {
    EXPECT_GE(k.x, 0.0);
    EXPECT_GE(k.y, 0.0);
    EXPECT_LE(k.x, w - 1);
    EXPECT_LE(k.y, h - 1);
    largest = std::max(largest, k.scale);
  }
  EXPECT_GT(largest, 1.2 * 120.0 / 65.0);  // a 65 px face's smallest scale, in the 120 px face's pixels
  int twins = 0;
  for (auto t : rb.twin) twins += t;
  EXPECT_GT(twins, 0.9 * static_cast<double>(rb.twin.size()));  // the mirror test holds across widths
  EXPECT_THROW(CardDatabase().add("QS", face, [] { CardDatabaseParams p; p.extra_face_widths_px = {20}; return p; }()),
               CardDatabaseError);

  // A 55 px wide card (the smallest in the real photos).
  cv::Mat scene = background();
  const Eigen::Matrix3d hq = paste(scene, "QS", 320.0, 240.0, 25.0, 55.0);
  const auto dets = recognise_cards(from_mat(scene), b);
  ASSERT_FALSE(dets.empty()) << "a 55 px queen of spades not found with face widths 120, 90, 65";
  EXPECT_EQ(dets[0].label, "QS");
  EXPECT_LT((dets[0].centre_px - projected_centre(hq, rb.corners)).norm(), 2.0);
  std::printf("55 px card: %d inliers with face widths 120, 90, 65; %zu detections with 120 only\n", dets[0].inliers,
              recognise_cards(from_mat(scene), a).size());
}

// Real photos (../shared/real, not part of the repository): 67 phone photos of one court card of a real
// deck (EdjeElectronics, TensorFlow Object Detection API tutorial, Apache-2.0) against the English pattern
// faces by Dmitry Fomin (Wikimedia Commons, CC0), a design similar to the deck's but not the same. The
// rank of the first detection must be right in >= 90 % of the photos and never wrong (docs/cards.md).
TEST(CardRecognition, RealPhotosRankRateWithTheEnglishPattern) {
  const fs::path real = fs::path(TWINRIG_SOURCE_DIR "/../shared/real");
  const fs::path photos = real / "card_photos", faces = real / "cards_english_pattern";
  if (!fs::is_regular_file(photos / "labels.csv") || !fs::is_directory(faces))
    GTEST_SKIP() << "no real card photos at " << photos.string() << " (../shared/real is not part of a clone)";
#ifdef TWINRIG_SANITIZED
  GTEST_SKIP() << "sanitizer build: the 67 photos take minutes here; the rate is checked in the optimised builds";
#endif
  // The library's parameters, which the twin's scenarios, `cards` and the pick-and-place program use too.
  const CardDatabase db = CardDatabase::load_folder(faces);
  std::ifstream in(photos / "labels.csv");
  std::string line;
  std::getline(in, line);  // header
  std::vector<std::pair<std::string, char>> rows;  // file, rank letter
  while (std::getline(in, line)) {
    const auto comma = line.find(',');
    if (comma != std::string::npos && comma + 1 < line.size())
      rows.emplace_back(line.substr(0, comma), static_cast<char>(std::toupper(static_cast<unsigned char>(line[comma + 1]))));
  }
  // Two threads (recognise_cards keeps no state): the set takes ~50 s of CPU.
  std::vector<std::string> first(rows.size());
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t i = next++; i < rows.size(); i = next++) {
      const auto dets = recognise_cards(read_colour_image(photos / rows[i].first), db);
      if (!dets.empty()) first[i] = dets[0].label;
    }
  };
  std::thread helper(work);
  work();
  helper.join();
  const int total = static_cast<int>(rows.size());
  int right = 0, wrong = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (first[i].empty()) continue;
    if (first[i][0] == rows[i].second) ++right;
    else ++wrong, ADD_FAILURE() << rows[i].first << ": " << rows[i].second << " seen as " << first[i];
  }
  std::printf("real card photos: %d / %d ranks right, %d wrong\n", right, total, wrong);
  EXPECT_EQ(total, 67);
  EXPECT_GE(right, 0.9 * total);
  EXPECT_EQ(wrong, 0);
}

}  // namespace card_recognition_test
