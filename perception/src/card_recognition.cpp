#include "twinrig/perception/card_recognition.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <optional>
#include <cmath>
#include <limits>
#include <numeric>

#include "twinrig/perception/opencv_image.hpp"
#include "twinrig/perception/image_codec.hpp"

namespace twinrig::perception {
namespace {

// Corners of a w x h image: the outer corners of its corner pixels, TL, TR, BR, BL.
std::array<Eigen::Vector2d, 4> image_corners(double w, double h) {
  return {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(w - 0.5, -0.5), Eigen::Vector2d(w - 0.5, h - 0.5),
          Eigen::Vector2d(-0.5, h - 0.5)};
}

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// True if the quadrilateral is strictly convex with the orientation of TL, TR, BR, BL in image
// coordinates (clockwise on screen, positive cross products with y down).
bool convex_same_orientation(const std::array<Eigen::Vector2d, 4>& q) {
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d e0 = q[(i + 1) % 4] - q[i], e1 = q[(i + 2) % 4] - q[(i + 1) % 4];
    if (!(cross(e0, e1) > 0.0)) return false;
  }
  return true;
}

double quad_area(const std::array<Eigen::Vector2d, 4>& q) {
  double a = 0.0;
  for (int i = 0; i < 4; ++i) a += cross(q[i], q[(i + 1) % 4]);
  return 0.5 * std::abs(a);
}

bool inside_convex(const std::array<Eigen::Vector2d, 4>& q, const Eigen::Vector2d& p) {
  for (int i = 0; i < 4; ++i)
    if (cross(q[(i + 1) % 4] - q[i], p - q[i]) < 0.0) return false;
  return true;
}

float distance_squared(const SurfDescriptor& a, const SurfDescriptor& b) {
  float s = 0.0f;
  for (int k = 0; k < kSurfDescriptorLength; ++k) {
    const float d = a[static_cast<std::size_t>(k)] - b[static_cast<std::size_t>(k)];
    s += d * d;
  }
  return s;
}

// distance_squared, abandoned once the partial sum reaches `bound` (checked every 16 elements; the sum is
// taken in the same order, so a distance below the bound is exactly distance_squared's).
float distance_squared_below(const SurfDescriptor& a, const SurfDescriptor& b, float bound) {
  float s = 0.0f;
  for (int k0 = 0; k0 < kSurfDescriptorLength; k0 += 16) {
    for (int k = k0; k < k0 + 16; ++k) {
      const float d = a[static_cast<std::size_t>(k)] - b[static_cast<std::size_t>(k)];
      s += d * d;
    }
    if (s >= bound) return s;
  }
  return s;
}

}  // namespace

Image<std::uint8_t> to_grey(const ColourImage& rgb) { return to_grey(rgb, CardGrey::kLuma); }

Image<std::uint8_t> to_grey(const ColourImage& rgb, CardGrey grey) {
  if (rgb.empty() || rgb.channels != 3) throw std::invalid_argument("to_grey: need a non-empty 3-channel image");
  Image<std::uint8_t> g(rgb.width, rgb.height, 1);
  for (std::size_t i = 0, n = g.data.size(); i < n; ++i) {
    const std::uint8_t r = rgb.data[3 * i], gr = rgb.data[3 * i + 1], b = rgb.data[3 * i + 2];
    if (grey == CardGrey::kDarkestChannel) {
      g.data[i] = std::min({r, gr, b});
      continue;
    }
    const double v = 0.299 * r + 0.587 * gr + 0.114 * b;
    g.data[i] = static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
  }
  return g;
}

ColourImage read_colour_image(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw CardDatabaseError("card database: " + file.string() + ": no such file");
  // An image with an alpha channel (a card face with transparent rounded corners) is composited over
  // white, the colour of card stock; any other is read as colour (a photo's EXIF orientation is applied
  // there, as OpenCV's imread does, not when the alpha channel is kept).
  cv::Mat bgr;
  try {
    bgr = read_mat(file, ImreadMode::unchanged);
  } catch (const ImageFileError& e) {
    throw CardDatabaseError(std::string("card database: ") + e.what());
  }
  if (bgr.channels() == 4) {
    cv::Mat bgra;
    if (bgr.depth() == CV_8U) bgra = bgr;
    else bgr.convertTo(bgra, CV_8U, bgr.depth() == CV_16U ? 1.0 / 257.0 : 255.0);
    bgr.create(bgra.rows, bgra.cols, CV_8UC3);
    for (int v = 0; v < bgra.rows; ++v) {
      const std::uint8_t* in = bgra.ptr<std::uint8_t>(v);
      std::uint8_t* o = bgr.ptr<std::uint8_t>(v);
      for (int u = 0; u < bgra.cols; ++u) {
        const int a = in[4 * u + 3];
        for (int k = 0; k < 3; ++k) o[3 * u + k] = static_cast<std::uint8_t>((in[4 * u + k] * a + 255 * (255 - a) + 127) / 255);
      }
    }
  } else {
    bgr = read_mat(file, ImreadMode::colour);
  }
  return from_bgr(bgr);
}

void CardDatabase::add(const std::string& label, const ColourImage& face, const CardDatabaseParams& params) {
  if (label.empty()) throw CardDatabaseError("card database: empty label");
  if (find(label) >= 0) throw CardDatabaseError("card database: label '" + label + "' added twice");
  if (face.channels != 3 || face.width < 32 || face.height < 32)
    throw CardDatabaseError("card database: face '" + label + "' must be RGB and at least 32 x 32 px");
  if (params.face_width_px < 32 || params.twin_tolerance < 0.0 ||
      std::any_of(params.extra_face_widths_px.begin(), params.extra_face_widths_px.end(), [](int e) { return e < 32; }))
    throw CardDatabaseError("card database: face widths >= 32 px and twin_tolerance >= 0 expected");

  CardReference ref;
  ref.label = label;
  ref.width = face.width;
  ref.height = face.height;
  const int w = params.face_width_px;
  const int h = static_cast<int>(std::lround(static_cast<double>(face.height) * w / face.width));
  ref.scale_x = static_cast<double>(w) / face.width;
  ref.scale_y = static_cast<double>(h) / face.height;
  ref.corners = image_corners(face.width, face.height);

  // Every width: resize (area averaging, as a camera integrates) and describe; keypoints are kept in the
  // pixels of the face at face_width_px, so that one face point has one position at every width.
  if (!cards_.empty() && params.grey != grey_)
    throw CardDatabaseError("card database: face '" + label + "' with another grey conversion than the faces before it");
  grey_ = params.grey;
  const Image<std::uint8_t> face_grey = to_grey(face, params.grey);
  const cv::Mat grey = mat_view(face_grey);
  std::vector<int> widths{w};
  for (int e : params.extra_face_widths_px)
    if (std::find(widths.begin(), widths.end(), e) == widths.end()) widths.push_back(e);
  for (const int wk : widths) {
    const int hk = static_cast<int>(std::lround(static_cast<double>(face.height) * wk / face.width));
    const double to_ref_x = static_cast<double>(w) / wk, to_ref_y = static_cast<double>(h) / hk;
    cv::Mat small;
    cv::resize(grey, small, cv::Size(wk, hk), 0, 0, wk < face.width ? cv::INTER_AREA : cv::INTER_LINEAR);
    // Turned views: the face on a canvas as large as its diagonal (table-coloured border does not matter:
    // keypoints outside the face are dropped), SURF, keypoints mapped back into the face.
    const int side = static_cast<int>(std::ceil(std::hypot(wk, hk))) + 8;
    const cv::Point2f face_centre((wk - 1) / 2.0f, (hk - 1) / 2.0f), canvas_centre((side - 1) / 2.0f, (side - 1) / 2.0f);
    for (double angle : params.view_angles_deg) {
      cv::Mat rot = cv::getRotationMatrix2D(face_centre, angle, 1.0);
      rot.at<double>(0, 2) += canvas_centre.x - face_centre.x;
      rot.at<double>(1, 2) += canvas_centre.y - face_centre.y;
      cv::Mat view;
      cv::warpAffine(small, view, rot, cv::Size(side, side), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
      Image<std::uint8_t> g(side, side, 1);
      for (int v = 0; v < side; ++v) std::copy_n(view.ptr<std::uint8_t>(v), side, &g.at(0, v));
      const SurfFeatures f = detect_and_describe_surf(g, params.surf);
      cv::Mat inv;
      cv::invertAffineTransform(rot, inv);
      for (std::size_t i = 0; i < f.keypoints.size(); ++i) {
        SurfKeypoint k = f.keypoints[i];
        const double x = inv.at<double>(0, 0) * k.x + inv.at<double>(0, 1) * k.y + inv.at<double>(0, 2);
        const double y = inv.at<double>(1, 0) * k.x + inv.at<double>(1, 1) * k.y + inv.at<double>(1, 2);
        // Keep keypoints whose neighbourhood lies on the face.
        const double margin = 0.5 * k.size;
        if (x < margin || y < margin || x > wk - 1 - margin || y > hk - 1 - margin) continue;
        k.x = (x + 0.5) * to_ref_x - 0.5, k.y = (y + 0.5) * to_ref_y - 0.5;
        k.size *= to_ref_x, k.scale *= to_ref_x;
        ref.features.keypoints.push_back(k);
        ref.features.descriptors.push_back(f.descriptors[i]);
      }
    }
  }

  // Point-symmetric features: a keypoint with the same Laplacian at the mirrored position.
  const auto& kp = ref.features.keypoints;
  ref.twin.assign(kp.size(), 0);
  for (std::size_t i = 0; i < kp.size(); ++i) {
    const double mx = (w - 1) - kp[i].x, my = (h - 1) - kp[i].y;
    const double tol = std::max(1.0, params.twin_tolerance * kp[i].scale);
    for (std::size_t j = 0; j < kp.size() && !ref.twin[i]; ++j) {
      if (kp[j].laplacian != kp[i].laplacian) continue;
      const double ratio = kp[j].scale / kp[i].scale;
      if (ratio > 1.5 || ratio < 1.0 / 1.5) continue;
      if (std::hypot(kp[j].x - mx, kp[j].y - my) < tol) ref.twin[i] = 1;
    }
  }
  cards_.push_back(std::move(ref));
}

int CardDatabase::find(const std::string& label) const {
  for (std::size_t i = 0; i < cards_.size(); ++i)
    if (cards_[i].label == label) return static_cast<int>(i);
  return -1;
}

CardDatabase CardDatabase::load_folder(const std::filesystem::path& folder, const std::vector<std::string>& labels,
                                       const CardDatabaseParams& params) {
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec))
    throw CardDatabaseError("card database: " + folder.string() + ": no such folder");
  std::vector<std::filesystem::path> files;
  if (labels.empty()) {
    for (const auto& entry : std::filesystem::directory_iterator(folder, ec))
      if (entry.path().extension() == ".png") files.push_back(entry.path());
    if (ec) throw CardDatabaseError("card database: " + folder.string() + ": " + ec.message());
    std::sort(files.begin(), files.end());
    if (files.empty()) throw CardDatabaseError("card database: " + folder.string() + ": no .png faces");
  } else {
    for (const auto& l : labels) files.push_back(folder / (l + ".png"));
  }
  CardDatabase db;
  for (const auto& f : files) db.add(f.stem().string(), read_colour_image(f), params);
  return db;
}

namespace {

// Frame features matched to the database by the ratio test, per card: the face point (src), the frame
// point (dst), the frame feature's index, and whether the card was the feature's nearest (own).
struct CardMatches {
  std::vector<std::vector<Eigen::Vector2d>> srcs, dsts;
  std::vector<std::vector<int>> frame_indices;
  std::vector<int> matched_count, own_count;
  std::vector<std::vector<std::uint8_t>> owns;
  explicit CardMatches(std::size_t n) : srcs(n), dsts(n), frame_indices(n), matched_count(n, 0), own_count(n, 0), owns(n) {}
};

// Ratio-test matching over the whole database: a frame feature goes to the card of its nearest database
// feature if the nearest rival is far enough; the same face point seen in another view, and its mirror
// image on the point-symmetric face, are not rivals.
CardMatches match_to_database(const SurfFeatures& scene, const CardDatabase& db, const CardRecognitionParams& p) {
  const auto& skp = scene.keypoints;
  const double ratio2 = p.max_ratio * p.max_ratio;
  const std::size_t ncards = db.cards().size();
  CardMatches m(ncards);
  auto& [srcs, dsts, frame_indices, matched_count, own_count, owns] = m;
  constexpr int kKeep = 16;
  for (std::size_t q = 0; q < skp.size(); ++q) {
    std::array<float, kKeep> d;
    std::array<int, kKeep> card, idx;
    d.fill(std::numeric_limits<float>::infinity());
    card.fill(-1);
    idx.fill(-1);
    for (std::size_t c = 0; c < ncards; ++c) {
      const auto& rf = db.cards()[c].features;
      for (std::size_t t = 0; t < rf.keypoints.size(); ++t) {
        if (rf.keypoints[t].laplacian != skp[q].laplacian) continue;
        const float dist = distance_squared_below(scene.descriptors[q], rf.descriptors[t], d[kKeep - 1]);
        if (dist >= d[kKeep - 1]) continue;
        std::size_t k = kKeep - 1;
        while (k > 0 && dist < d[k - 1]) {
          d[k] = d[k - 1], card[k] = card[k - 1], idx[k] = idx[k - 1];
          --k;
        }
        d[k] = dist, card[k] = static_cast<int>(c), idx[k] = static_cast<int>(t);
      }
    }
    if (idx[0] < 0) continue;
    const CardReference& ref = db.cards()[static_cast<std::size_t>(card[0])];
    const double ref_w = std::lround(ref.width * ref.scale_x), ref_h = std::lround(ref.height * ref.scale_y);
    const SurfKeypoint& best = ref.features.keypoints[static_cast<std::size_t>(idx[0])];
    const Eigen::Vector2d p1(best.x, best.y), m1(ref_w - 1 - best.x, ref_h - 1 - best.y);
    const double tol = std::max(2.0, 1.5 * best.scale);
    // Entries nearer than the rival that are the same face point: of this card in another view, or of
    // another card of the same size at the same place (court cards of one rank share their figure).
    std::array<std::size_t, kKeep> same{};
    std::size_t nsame = 0;
    same[nsame++] = 0;
    float second = std::numeric_limits<float>::infinity();
    for (std::size_t k = 1; k < kKeep && idx[k] >= 0; ++k) {
      const CardReference& other = db.cards()[static_cast<std::size_t>(card[k])];
      if (card[k] == card[0] || (p.shared_points_vote && other.width == ref.width && other.height == ref.height)) {
        const SurfKeypoint& o = other.features.keypoints[static_cast<std::size_t>(idx[k])];
        const Eigen::Vector2d pj(o.x, o.y);
        if ((pj - p1).norm() < tol || (pj - m1).norm() < tol) {
          same[nsame++] = k;
          continue;
        }
      }
      second = d[k];
      break;
    }
    if (!(d[0] < ratio2 * second)) continue;
    // The match votes for its card and, as a shared point, for every other card holding it (each once):
    // which of them lies here is decided by the features they do not share (see the candidates below).
    const Eigen::Vector2d at(skp[q].x, skp[q].y);
    std::vector<int> voted;
    for (std::size_t j = 0; j < nsame; ++j) {
      const int cj = card[same[j]];
      if (std::find(voted.begin(), voted.end(), cj) != voted.end()) continue;
      voted.push_back(cj);
      const auto c = static_cast<std::size_t>(cj);
      const CardReference& r = db.cards()[c];
      const auto t = static_cast<std::size_t>(idx[same[j]]);
      const SurfKeypoint& k = r.features.keypoints[t];
      const std::uint8_t own = j == 0;
      ++matched_count[c];
      own_count[c] += own;
      srcs[c].emplace_back(k.x, k.y), dsts[c].push_back(at), frame_indices[c].push_back(static_cast<int>(q));
      owns[c].push_back(own);
      if (r.twin[t]) {
        srcs[c].emplace_back(ref_w - 1 - k.x, ref_h - 1 - k.y), dsts[c].push_back(at);
        frame_indices[c].push_back(static_cast<int>(q)), owns[c].push_back(own);
      }
    }
  }

  return m;
}

// Guided re-matching: with the card located by `h`, every frame feature near the projection of a face
// feature of the same Laplacian sign and with a close descriptor is a correspondence (the ratio test has
// dropped many of them); the homography re-fitted on these spreads over the whole face.
Eigen::Matrix3d guided_refit(Eigen::Matrix3d h, const SurfFeatures& scene, const CardReference& ref, int inliers,
                             const HomographyRansacParams& rp, const CardRecognitionParams& p) {
  const auto& skp = scene.keypoints;
  const auto& rkp = ref.features.keypoints;
  std::vector<Eigen::Vector2d> projected(rkp.size());
  for (std::size_t t = 0; t < rkp.size(); ++t) projected[t] = apply_homography(h, {rkp[t].x, rkp[t].y});
  std::vector<Eigen::Vector2d> gsrc, gdst;
  const double r2 = p.guided_radius_px * p.guided_radius_px;
  const float max_d2 = static_cast<float>(p.guided_max_distance * p.guided_max_distance);
  for (std::size_t q = 0; q < skp.size(); ++q) {
    const Eigen::Vector2d at(skp[q].x, skp[q].y);
    float best = max_d2;
    int bi = -1;
    for (std::size_t t = 0; t < rkp.size(); ++t) {
      if (rkp[t].laplacian != skp[q].laplacian || (projected[t] - at).squaredNorm() > r2) continue;
      const float d2 = distance_squared(scene.descriptors[q], ref.features.descriptors[t]);
      if (d2 < best) best = d2, bi = static_cast<int>(t);
    }
    if (bi < 0) continue;
    gsrc.emplace_back(rkp[static_cast<std::size_t>(bi)].x, rkp[static_cast<std::size_t>(bi)].y);
    gdst.push_back(at);
  }
  if (static_cast<int>(gsrc.size()) > inliers) {
    const HomographyFit refit = ransac_homography(gsrc, gdst, rp);
    if (refit.ok && refit.inlier_count >= inliers) h = refit.h;
  }
  return h;
}

// Card `c` located in the frame from its matches (RANSAC, the inlier tests, guided re-fit, a plausible
// quadrilateral), or nothing.
std::optional<CardDetection> locate_card(std::size_t c, const CardMatches& m, const SurfFeatures& scene, const CardDatabase& db,
                                         const ColourImage& frame, const CardRecognitionParams& p) {
  const CardReference& ref = db.cards()[c];
  const auto& src = m.srcs[c];
  const auto& dst = m.dsts[c];
  const auto& frame_index = m.frame_indices[c];
  const int matched = m.matched_count[c];
  if (matched < std::max(4, p.min_inliers) || m.own_count[c] < p.min_distinct_inliers) return std::nullopt;

  HomographyRansacParams rp = p.ransac;
  rp.seed = p.ransac.seed + c;
  const HomographyFit fit = ransac_homography(src, dst, rp);
  if (!fit.ok) return std::nullopt;
  std::vector<int> inlier_frames, own_inlier_frames;
  for (std::size_t i = 0; i < fit.inliers.size(); ++i) {
    if (!fit.inliers[i]) continue;
    inlier_frames.push_back(frame_index[i]);
    if (m.owns[c][i]) own_inlier_frames.push_back(frame_index[i]);
  }
  const auto count_unique = [](std::vector<int>& v) {
    std::sort(v.begin(), v.end());
    return static_cast<int>(std::unique(v.begin(), v.end()) - v.begin());
  };
  const int inliers = count_unique(inlier_frames);
  // The inlier share is taken over the matches this card won outright: shared points voting for it from
  // another card of its rank elsewhere in the frame are no evidence against it.
  const int own_inliers = count_unique(own_inlier_frames);
  if (inliers < p.min_inliers || own_inliers < p.min_distinct_inliers || own_inliers < p.min_inlier_ratio * m.own_count[c])
    return std::nullopt;
  const Eigen::Matrix3d h = p.guided_radius_px > 0 ? guided_refit(fit.h, scene, ref, inliers, rp, p) : fit.h;
    // The homography in the face image's own pixels: loaded -> resized -> frame.
    Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
    a(0, 0) = ref.scale_x;
    a(1, 1) = ref.scale_y;
    a(0, 2) = 0.5 * ref.scale_x - 0.5;
    a(1, 2) = 0.5 * ref.scale_y - 0.5;
    CardDetection det;
    det.label = ref.label;
    det.database_index = static_cast<int>(c);
    det.homography = h * a;
    if (std::abs(det.homography(2, 2)) > 1e-12) det.homography /= det.homography(2, 2);
    for (int k = 0; k < 4; ++k) det.corners_px[static_cast<std::size_t>(k)] = apply_homography(det.homography, ref.corners[static_cast<std::size_t>(k)]);
    det.centre_px = projected_centre(det.homography, ref.corners);
    det.inliers = inliers;
    det.distinct_inliers = own_inliers;
    det.matches = matched;

    // Plausible card: convex with the face's orientation, long enough sides, not too large, aspect kept.
    const auto& q = det.corners_px;
    if (!convex_same_orientation(q)) return std::nullopt;
    const double s0 = (q[1] - q[0]).norm(), s1 = (q[2] - q[1]).norm(), s2 = (q[3] - q[2]).norm(), s3 = (q[0] - q[3]).norm();
    if (std::min({s0, s1, s2, s3}) < p.min_side_px) return std::nullopt;
    if (quad_area(q) > p.max_area_fraction * frame.width * frame.height) return std::nullopt;
    const double aspect = (s1 + s3) / (s0 + s2), face_aspect = static_cast<double>(ref.height) / ref.width;
    if (aspect > face_aspect * p.max_aspect_factor || aspect < face_aspect / p.max_aspect_factor) return std::nullopt;
    return det;
}

}  // namespace

std::vector<CardDetection> recognise_cards(const ColourImage& frame, const CardDatabase& db,
                                           const CardRecognitionParams& p) {
  if (frame.empty() || frame.channels != 3) throw std::invalid_argument("recognise_cards: need a non-empty RGB frame");
  const SurfFeatures scene = detect_and_describe_surf(to_grey(frame, db.grey()), p.surf);
  const CardMatches matches = match_to_database(scene, db, p);
  std::vector<CardDetection> candidates;
  for (std::size_t c = 0; c < db.cards().size(); ++c)
    if (auto det = locate_card(c, matches, scene, db, frame, p)) candidates.push_back(std::move(*det));

  // Most inliers first; a candidate centred inside an accepted card is the same card seen as another face.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const CardDetection& x, const CardDetection& y) { return x.inliers > y.inliers; });
  std::vector<CardDetection> accepted;
  for (auto& cand : candidates) {
    bool clash = false;
    for (const auto& a : accepted)
      if (inside_convex(a.corners_px, cand.centre_px) || inside_convex(cand.corners_px, a.centre_px)) clash = true;
    if (!clash) accepted.push_back(std::move(cand));
  }
  return accepted;
}

}  // namespace twinrig::perception
