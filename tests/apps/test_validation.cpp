// The validation of the perception on labelled real folders: its readers and report on generated
// folders, and the real sets of ../shared/real/ (skipped with a message when that folder is absent).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "twinrig/apps/validation.hpp"

namespace fs = std::filesystem;
using namespace twinrig;

namespace {

const fs::path kReal = fs::path(TWINRIG_SOURCE_DIR) / ".." / "shared" / "real";

fs::path temp_folder(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("twinrig_validation_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write(const fs::path& file, const std::string& text) { std::ofstream(file) << text; }

// A synthetic hand photo: a skin-coloured palm disc with k finger bars on a grey wall, forearm to the bottom.
void write_hand(const fs::path& file, int k) {
  cv::Mat img(480, 640, CV_8UC3, cv::Scalar(105, 110, 100));
  const cv::Scalar skin(120, 150, 200);  // BGR
  const cv::Point centre(320, 270);
  cv::circle(img, centre, 60, skin, cv::FILLED);
  cv::rectangle(img, cv::Rect(280, 300, 80, 180), skin, cv::FILLED);  // forearm leaves the image
  for (int f = 0; f < k; ++f) {
    const double a = (-150 + 30 * f) * CV_PI / 180;
    const cv::Point tip(centre.x + static_cast<int>(150 * std::cos(a)), centre.y + static_cast<int>(150 * std::sin(a)));
    cv::line(img, centre, tip, skin, 26);
  }
  cv::imwrite(file.string(), img);
}

}  // namespace

TEST(Labels, ReadsRowsAndNamesTheFileAndLineOfEveryProblem) {
  const fs::path d = temp_folder("labels");
  write(d / "a.png", "x");
  write(d / "b.png", "x");
  // The header row is optional: a first row naming a photo is a photo; a missing first photo is an error.
  write(d / "labels.csv", "a.png,1\nb.png,2\n");
  const auto headless = apps::read_labels_csv(d);
  ASSERT_EQ(headless.size(), 2u) << "the first row is a photo, not a header";
  EXPECT_EQ(headless[0].file, "a.png");
  EXPECT_EQ(headless[0].line, 1);
  write(d / "labels.csv", "c.png,1\na.png,1\n");
  EXPECT_THROW(apps::read_labels_csv(d), apps::DatasetError);
  write(d / "labels.csv", "file,count\n# a comment\n\na.png,3\nb.png, none\n");
  const auto rows = apps::read_labels_csv(d);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].file, "b.png");
  EXPECT_EQ(rows[1].label, "none");
  EXPECT_EQ(rows[1].line, 5);

  const auto message = [&](const std::string& csv) {
    write(d / "labels.csv", csv);
    try {
      apps::read_labels_csv(d);
    } catch (const apps::DatasetError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("file,count\na.png,1\na.png,2\n").find("labels.csv:3: 'a.png' is listed twice"), std::string::npos);
  EXPECT_NE(message("file,count\na.png\n").find("labels.csv:2: expected 'file,label'"), std::string::npos);
  EXPECT_NE(message("file,count\nc.png,1\nd.png,1\na.png,1\n").find("2 listed file(s) not in the folder: c.png, d.png"), std::string::npos);
  EXPECT_NE(message("file,count\n").find("no labelled file"), std::string::npos);
  fs::remove(d / "labels.csv");
  EXPECT_NE(message("").find("labels.csv"), std::string::npos);  // written again empty: header missing
  fs::remove(d / "labels.csv");
  EXPECT_THROW(apps::read_labels_csv(d), apps::DatasetError);
  fs::remove_all(d);
}

TEST(Validation, GestureReportCountsRatesConfusionAndMisses) {
  const fs::path d = temp_folder("gestures");
  std::string csv = "file,count\n";
  for (int k = 0; k <= 5; ++k) {
    write_hand(d / ("hand_" + std::to_string(k) + ".png"), k);
    csv += "hand_" + std::to_string(k) + ".png," + std::to_string(k) + "\n";
  }
  write_hand(d / "wrong.png", 2);
  csv += "wrong.png,4\n";  // a deliberate wrong label: the report must show it as a miss
  write(d / "labels.csv", csv);
  const apps::ClassificationReport r = apps::validate_gestures(d, {}, d / "masks");
  ASSERT_EQ(r.cases.size(), 7u);
  for (int k = 0; k <= 5; ++k) EXPECT_EQ(r.cases[k].answer, std::to_string(k)) << r.cases[k].detail;
  EXPECT_EQ(r.correct_count(), 6);
  EXPECT_EQ(r.wrong_count(), 1);
  EXPECT_DOUBLE_EQ(r.rate("4"), 0.5);
  EXPECT_EQ(r.confusion().at("4").at("2"), 1);
  EXPECT_EQ((r.classes()), (std::vector<std::string>{"0", "1", "2", "3", "4", "5"}));
  EXPECT_TRUE(fs::exists(d / "masks" / "wrong.png"));
  EXPECT_FALSE(fs::exists(d / "masks" / "hand_3.png"));  // only misses
  EXPECT_TRUE(apps::write_miss_mosaic(r, d, d / "misses.png"));
  EXPECT_EQ(cv::imread((d / "misses.png").string()).cols, 200);
  const std::string text = apps::format_report(r, &r);
  EXPECT_NE(text.find("wrong.png: 4 -> 2"), std::string::npos) << text;
  EXPECT_NE(text.find("6/7"), std::string::npos) << text;
  EXPECT_NE(text.find("both"), std::string::npos) << text;

  write(d / "labels.csv", "file,count\nhand_1.png,seven\n");
  EXPECT_THROW(apps::validate_gestures(d), apps::DatasetError);
  write(d / "labels.csv", "file,count\nhand_1.png,99999999999\n");  // too large for an int: a dataset error too
  EXPECT_THROW(apps::validate_gestures(d), apps::DatasetError);
  write(d / "labels.csv", "file,count\nhand_1.png,1\n");
  EXPECT_THROW(apps::validate_gestures(d, {}, {}, d / "missing_background.png"), apps::DatasetError);
  fs::remove_all(d);
}

TEST(Validation, HandSetConditionsAreMeasuredFromTheImagesAlone) {
  // Twelve synthetic photos: the wall, the skin, the palm's size and place and the forearm at the border
  // come back as drawn; the labels (all wrong here) play no part.
  const fs::path d = temp_folder("conditions");
  std::string csv = "file,count\n";
  for (int i = 0; i < 12; ++i) {
    write_hand(d / ("h" + std::to_string(i) + ".png"), i % 6);
    csv += "h" + std::to_string(i) + ".png,5\n";
  }
  write(d / "labels.csv", csv);
  const apps::HandSetConditions c = apps::measure_hand_conditions(d);
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_EQ(c.photos, 12);
  EXPECT_EQ(c.hands, 12);
  EXPECT_NEAR(c.wall_srgb[0], 100, 2);  // RGB of the BGR (105, 110, 100)
  EXPECT_NEAR(c.wall_srgb[1], 110, 2);
  EXPECT_NEAR(c.wall_srgb[2], 105, 2);
  EXPECT_LT(c.wall_spread, 2);
  for (const auto& skin : c.skin_srgb) {
    EXPECT_NEAR(skin[0], 200, 6);
    EXPECT_NEAR(skin[2], 120, 6);
  }
  EXPECT_NEAR(c.palm_radius[1], 60.0 / 480, 0.01);
  EXPECT_DOUBLE_EQ(c.skin_at_border, 1.0);
  EXPECT_NEAR(c.palm_height, -30.5 / 240, 0.03);  // the palm 30 px below the centre
  EXPECT_LT(c.palm_across, 0.02);
  EXPECT_NEAR(c.finger_gap_deg[1], 30, 3) << "the fingers are drawn 30 deg apart";
  EXPECT_NE(apps::format_conditions(c).find("image 640x480"), std::string::npos);
  // Too few hands to measure: an error naming the folder.
  write(d / "labels.csv", "file,count\nh0.png,1\nh1.png,2\n");
  try {
    apps::measure_hand_conditions(d);
    ADD_FAILURE() << "no error";
  } catch (const apps::DatasetError& e) {
    EXPECT_NE(std::string(e.what()).find(d.string() + ": too small to measure"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

TEST(Validation, DepthStepsOfAQuantisedRampFollowTheFocalLength) {
  // A ramp from 1 to 4.5 m quantised in 1/8-px disparity steps of a 591 px camera with a 7.5 cm baseline.
  const double f = 591, b = 0.075;
  perception::DepthImage d(640, 480, 1, 0.0f);
  for (int v = 0; v < d.height; ++v)
    for (int u = 0; u < d.width; ++u) {
      const double z = 1.0 + 3.5 * (v * d.width + u) / double(d.width * d.height);
      const double disparity = std::round(f * b / z * 8) / 8;
      d.at(u, v) = static_cast<float>(f * b / disparity);
    }
  const apps::DepthStepReport r = apps::measure_depth_steps({d}, f, b, 8, 0.5, 5);
  ASSERT_GE(r.bins.size(), 6u);
  for (const auto& bin : r.bins) EXPECT_NEAR(bin.ratio(), 1.0, 0.03) << bin.z_min;
  EXPECT_NEAR(r.fitted_focal_px, f, 0.02 * f);
  // The same ramp against the colour camera's 525 px is 11 % off.
  EXPECT_NEAR(apps::measure_depth_steps({d}, 525, b, 8, 0.5, 5).fitted_focal_px, f, 0.02 * f);
  EXPECT_LT(apps::measure_depth_steps({d}, 525, b, 8, 0.5, 5).bins.front().ratio(), 0.92);
}

// The real sets: the targets of the sim-to-real work (docs/validation.md).
// One parameter set (the defaults) on every shared hand set: >= 90 % each, every count >= 80 %.
void expect_finger_counting_holds(const fs::path& set, const fs::path& background = {}) {
  if (!fs::exists(set / "labels.csv")) GTEST_SKIP() << set << " is absent: real hand photos not checked";
  const apps::ClassificationReport r = apps::validate_gestures(set, {}, {}, background);
  std::cout << apps::format_report(r, nullptr, 20);
  EXPECT_GE(r.overall_rate(), 0.90);
  for (const auto& c : r.classes()) EXPECT_GE(r.rate(c), 0.80) << "count " << c;
}

TEST(RealData, FingerCountingOnHandsPlainWall) { expect_finger_counting_holds(kReal / "hands_plain_wall"); }

TEST(RealData, FingerCountingOnHandsPlainWallWithItsBackgroundFrame) {
  expect_finger_counting_holds(kReal / "hands_plain_wall", kReal / "hands_plain_wall" / "background.jpg");
}

TEST(RealData, FingerCountingOnHandsManyPeople) { expect_finger_counting_holds(kReal / "hands_many_people"); }

// Card rank on the real photos: CardRecognition.RealPhotosRankRateWithTheEnglishPattern (perception tests).

TEST(RealData, KinectDepthStepsFollowTheInfraredCamera) {
  const fs::path set = kReal / "kinect_tum_fr1";
  if (!fs::exists(set / "depth.txt")) GTEST_SKIP() << set << " is absent: real Kinect depth not checked";
  const apps::DepthStepReport r = apps::measure_depth_steps(set, 591, 0.075);
  std::cout << apps::format_depth_report(r);
  int checked = 0;
  for (const auto& b : r.bins)
    if (b.z_min >= 1.0 - 1e-9 && b.z_max <= 4.5 + 1e-9) {
      EXPECT_NEAR(b.ratio(), 1.0, 0.10) << b.z_min;
      ++checked;
    }
  EXPECT_GE(checked, 6);
}
