// Generates the court-card faces models/textures/cards/<label>.png (K, Q, J of hearts, diamonds, spades
// and clubs: KH, QH, JH, KD, ..., JC) used as card textures in models/parallel_manipulator.xml and as the
// reference images of the card database (perception/card_recognition.hpp).
//
// Each face is 63 x 88 mm (the poker size) at kPixelsPerMm, drawn with OpenCV in the way real court cards
// are printed: flat inks (red, yellow, blue, light blue, black) inside black key lines on the white card.
// A thin border, the corner index (rank letter over a suit pip in the suit's colour), a big pip, a framed
// portrait: the figure's face in fine blue line, a head-dress by rank, its attribute (sword, flower,
// halberd), a robe of panels, bands and a sash printed with patterns (checks, dots, stripes, zigzags, Greek
// keys, pips, lattices) and jewels. As on real court cards the face is point symmetric: only the upper half
// is drawn, the lower half is the upper half turned by 180 degrees (so the index also appears turned at
// bottom right). The artwork's random choices come from a generator seeded by a hash of the label, so every
// card has its own panels and patterns (two cards do not share features beyond the rank letter, the pips,
// the border and the figure of their rank) and every run draws the same pixels.
//
// Usage: generate_card_faces <output folder>   (from the repository root: models/textures/cards)
// tests/perception/test_card_recognition.cpp runs it into a temporary folder and checks that the pixels
// equal the committed PNGs.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

namespace {

constexpr double kCardWidthMm = 63.0;   // poker card
constexpr double kCardHeightMm = 88.0;
constexpr double kPixelsPerMm = 4.0;    // 252 x 352 px
constexpr int kWidth = static_cast<int>(kCardWidthMm * kPixelsPerMm);
constexpr int kHeight = static_cast<int>(kCardHeightMm * kPixelsPerMm);

// A small deterministic generator (splitmix64): the standard distributions are not specified
// bit for bit across library versions, this is.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53; }
  int index(int n) { return static_cast<int>(next() % static_cast<std::uint64_t>(n)); }

 private:
  std::uint64_t state_;
};

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 0xCBF29CE484222325ULL;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001B3ULL;
  return h;
}

// The inks of a printed court card (BGR), as a real deck prints them: a black key line around every
// shape, flat fills of red, yellow, blue and a light blue, and the white card. In the darkest channel
// (min(R, G, B), the grey recognition uses) the three inks are alike (~85) against white (253), black (3)
// and the light blue (160): a face's structure is where black, ink and white meet, as on real cards.
const cv::Scalar kWhite(253, 253, 253), kBlack(3, 5, 6), kRed(85, 85, 254), kYellow(84, 249, 250), kBlue(171, 89, 89),
    kLightBlue(207, 160, 160);

int px(double mm) { return static_cast<int>(std::lround(mm * kPixelsPerMm)); }
cv::Point pt(double x_mm, double y_mm) { return {px(x_mm), px(y_mm)}; }
using Polygon = std::vector<cv::Point>;

// Key lines: 0.5 mm round shapes' outlines, 0.35 mm for fine line work (blue faces, curls).
const int kKeyLine = std::max(1, px(0.5));
const int kFineLine = std::max(1, px(0.3));

enum class Suit { kHearts, kDiamonds, kSpades, kClubs };
bool red(Suit s) { return s == Suit::kHearts || s == Suit::kDiamonds; }

void fill(cv::Mat& img, const Polygon& p, const cv::Scalar& colour) {
  cv::fillPoly(img, std::vector<Polygon>{p}, colour, cv::LINE_AA);
}
void outline(cv::Mat& img, const Polygon& p, const cv::Scalar& colour = kBlack, int thickness = kKeyLine) {
  cv::polylines(img, std::vector<Polygon>{p}, true, colour, thickness, cv::LINE_AA);
}

// A suit pip of height `size` mm centred at (x, y) mm, upright.
void draw_pip(cv::Mat& img, double x, double y, double size, Suit suit, const cv::Scalar& colour) {
  const double r = size * 0.27;
  switch (suit) {
    case Suit::kHearts:
      cv::circle(img, pt(x - r, y - size * 0.18), px(r), colour, cv::FILLED, cv::LINE_AA);
      cv::circle(img, pt(x + r, y - size * 0.18), px(r), colour, cv::FILLED, cv::LINE_AA);
      fill(img, {pt(x - 2 * r, y - size * 0.12), pt(x + 2 * r, y - size * 0.12), pt(x, y + size * 0.5)}, colour);
      break;
    case Suit::kDiamonds:
      fill(img, {pt(x, y - size * 0.5), pt(x + size * 0.36, y), pt(x, y + size * 0.5), pt(x - size * 0.36, y)}, colour);
      break;
    case Suit::kSpades:
      cv::circle(img, pt(x - r, y + size * 0.1), px(r), colour, cv::FILLED, cv::LINE_AA);
      cv::circle(img, pt(x + r, y + size * 0.1), px(r), colour, cv::FILLED, cv::LINE_AA);
      fill(img, {pt(x - 2 * r, y + size * 0.04), pt(x + 2 * r, y + size * 0.04), pt(x, y - size * 0.5)}, colour);
      fill(img, {pt(x, y + size * 0.1), pt(x + size * 0.18, y + size * 0.5), pt(x - size * 0.18, y + size * 0.5)}, colour);
      break;
    case Suit::kClubs:
      cv::circle(img, pt(x, y - size * 0.22), px(r), colour, cv::FILLED, cv::LINE_AA);
      cv::circle(img, pt(x - size * 0.26, y + size * 0.08), px(r), colour, cv::FILLED, cv::LINE_AA);
      cv::circle(img, pt(x + size * 0.26, y + size * 0.08), px(r), colour, cv::FILLED, cv::LINE_AA);
      fill(img, {pt(x, y - size * 0.05), pt(x + size * 0.18, y + size * 0.5), pt(x - size * 0.18, y + size * 0.5)}, colour);
      break;
  }
}

// Text of height `h_mm` centred at (x, y) mm.
void draw_text(cv::Mat& img, const std::string& s, double x, double y, double h_mm, const cv::Scalar& colour,
               int thickness) {
  int base = 0;
  const cv::Size one = cv::getTextSize(s, cv::FONT_HERSHEY_TRIPLEX, 1.0, thickness, &base);
  const double scale = h_mm * kPixelsPerMm / one.height;
  const cv::Size sz = cv::getTextSize(s, cv::FONT_HERSHEY_TRIPLEX, scale, thickness, &base);
  cv::putText(img, s, cv::Point(px(x) - sz.width / 2, px(y) + sz.height / 2), cv::FONT_HERSHEY_TRIPLEX, scale, colour,
              thickness, cv::LINE_AA);
}

// The patterns printed in a court card's robe panels and bands, each as marks of one ink on a ground of
// another with contrast in the darkest channel (black on an ink or white, an ink or white on black, blue
// on white or light blue).
enum class Pattern { kSolid, kChecker, kDots, kStripes, kZigzag, kMeander, kPips, kLattice };
struct Print {
  Pattern pattern;
  cv::Scalar ground, mark;
  double step_mm;
};

Print random_print(Rng& rng, bool allow_solid) {
  static const std::array<Print, 16> prints{{
      {Pattern::kChecker, kYellow, kBlack, 1.6},   {Pattern::kChecker, kWhite, kBlack, 1.8},
      {Pattern::kChecker, kRed, kBlack, 1.7},      {Pattern::kDots, kWhite, kBlue, 1.9},
      {Pattern::kDots, kBlack, kYellow, 2.0},      {Pattern::kDots, kLightBlue, kBlack, 1.8},
      {Pattern::kStripes, kRed, kBlack, 2.2},      {Pattern::kStripes, kWhite, kBlue, 1.8},
      {Pattern::kZigzag, kYellow, kBlack, 2.4},    {Pattern::kZigzag, kRed, kBlack, 2.6},
      {Pattern::kMeander, kYellow, kBlack, 3.0},   {Pattern::kMeander, kBlack, kYellow, 3.0},
      {Pattern::kPips, kWhite, kBlack, 3.0},       {Pattern::kLattice, kWhite, kBlue, 2.6},
      {Pattern::kLattice, kLightBlue, kBlack, 2.8}, {Pattern::kPips, kYellow, kBlack, 3.2},
  }};
  static const std::array<Print, 3> solids{{{Pattern::kSolid, kRed, kRed, 1}, {Pattern::kSolid, kBlue, kBlue, 1},
                                            {Pattern::kSolid, kBlack, kBlack, 1}}};
  if (allow_solid && rng.index(4) == 0) return solids[static_cast<std::size_t>(rng.index(3))];
  return prints[static_cast<std::size_t>(rng.index(static_cast<int>(prints.size())))];
}

// The pattern drawn over the whole layer `img` (mm grid from the card's corner, turned by `angle` rad).
void draw_pattern(cv::Mat& img, const Print& p, double angle, Suit suit) {
  img.setTo(p.ground);
  if (p.pattern == Pattern::kSolid) return;
  const double s = p.step_mm, ca = std::cos(angle), sa = std::sin(angle);
  const double reach = std::hypot(kCardWidthMm, kCardHeightMm);
  const cv::Point2d c(kCardWidthMm / 2, kCardHeightMm / 2);
  // Pattern coordinates (u along, v across) to card mm.
  const auto at = [&](double u, double v) { return pt(c.x + ca * u - sa * v, c.y + sa * u + ca * v); };
  const int n = static_cast<int>(reach / s) + 2;
  for (int i = -n; i <= n; ++i) {
    for (int j = -n; j <= n; ++j) {
      const double u = i * s, v = j * s;
      switch (p.pattern) {
        case Pattern::kChecker:
          if ((i + j) % 2 == 0) fill(img, {at(u, v), at(u + s, v), at(u + s, v + s), at(u, v + s)}, p.mark);
          break;
        case Pattern::kDots:
          cv::circle(img, at(u + (j % 2 ? s / 2 : 0), v), px(0.27 * s), p.mark, cv::FILLED, cv::LINE_AA);
          break;
        case Pattern::kPips:
          if ((i + j) % 2 == 0) draw_pip(img, c.x + ca * u - sa * v, c.y + sa * u + ca * v, 0.55 * s, suit, p.mark);
          break;
        case Pattern::kLattice:
          if (j == -n) {
            cv::line(img, at(u - reach, -reach), at(u + reach, reach), p.mark, kFineLine, cv::LINE_AA);
            cv::line(img, at(u + reach, -reach), at(u - reach, reach), p.mark, kFineLine, cv::LINE_AA);
          }
          cv::circle(img, at(u, v), px(0.22 * s), p.mark, cv::FILLED, cv::LINE_AA);
          break;
        case Pattern::kStripes:
          if (i == -n) fill(img, {at(-reach, v), at(reach, v), at(reach, v + s / 2), at(-reach, v + s / 2)}, p.mark);
          break;
        case Pattern::kZigzag:
          if (j % 2 == 0)
            cv::line(img, at(u, v), at(u + s / 2, v + s * 0.7), p.mark, kKeyLine, cv::LINE_AA),
                cv::line(img, at(u + s / 2, v + s * 0.7), at(u + s, v), p.mark, kKeyLine, cv::LINE_AA);
          break;
        case Pattern::kMeander:
          // A Greek key: a hook of four strokes per step, one row in every two.
          if (j % 2 == 0)
            cv::polylines(img, std::vector<Polygon>{{at(u, v + 0.8 * s), at(u, v), at(u + 0.7 * s, v), at(u + 0.7 * s, v + 0.5 * s),
                                                     at(u + 0.35 * s, v + 0.5 * s)}},
                          false, p.mark, kKeyLine, cv::LINE_AA);
          break;
        case Pattern::kSolid: break;
      }
    }
  }
}

// A polygon printed with `print` (pattern clipped to it) and outlined by the key line.
void print_region(cv::Mat& img, const Polygon& region, const Print& print, double angle, Suit suit) {
  cv::Mat layer(img.size(), img.type());
  draw_pattern(layer, print, angle, suit);
  cv::Mat mask = cv::Mat::zeros(img.size(), CV_8UC1);
  cv::fillPoly(mask, std::vector<Polygon>{region}, cv::Scalar(255), cv::LINE_8);
  layer.copyTo(img, mask);
  outline(img, region);
}

// A jewel: a yellow disc with a red or blue stone and the key line.
void draw_jewel(cv::Mat& img, double x, double y, double r, Rng& rng) {
  cv::circle(img, pt(x, y), px(r), kYellow, cv::FILLED, cv::LINE_AA);
  cv::circle(img, pt(x, y), px(r), kBlack, kKeyLine, cv::LINE_AA);
  cv::circle(img, pt(x, y), px(r * 0.45), rng.index(2) ? kRed : kBlue, cv::FILLED, cv::LINE_AA);
}

// The figure's face, drawn as real cards draw it: white, its features in fine blue line.
void draw_head(cv::Mat& img, char rank, double hx, double hy, double hr, double look) {
  const cv::Scalar line = kBlue;
  cv::ellipse(img, pt(hx, hy), cv::Size(px(hr * 0.85), px(hr)), 0, 0, 360, kWhite, cv::FILLED, cv::LINE_AA);
  cv::ellipse(img, pt(hx, hy), cv::Size(px(hr * 0.85), px(hr)), 0, 0, 360, line, kFineLine, cv::LINE_AA);
  for (const double side : {-1.0, 1.0}) {
    const double ex = hx + side * hr * 0.36 + look * 0.5, ey = hy - hr * 0.12;
    cv::ellipse(img, pt(ex, ey), cv::Size(px(hr * 0.2), px(hr * 0.09)), 0, 0, 360, line, kFineLine, cv::LINE_AA);
    cv::circle(img, pt(ex + look * 0.35, ey), px(0.32), line, cv::FILLED, cv::LINE_AA);
    cv::line(img, pt(ex - hr * 0.22, ey - hr * 0.25), pt(ex + hr * 0.2, ey - hr * 0.3), line, kFineLine, cv::LINE_AA);
  }
  cv::polylines(img, std::vector<Polygon>{{pt(hx + look * 0.4, hy - hr * 0.05), pt(hx + look * 0.4 + 0.7, hy + hr * 0.32),
                                           pt(hx + look * 0.4 - 0.3, hy + hr * 0.4)}},
                false, line, kFineLine, cv::LINE_AA);
  cv::line(img, pt(hx - hr * 0.25, hy + hr * 0.6), pt(hx + hr * 0.25, hy + hr * 0.6), kRed, kKeyLine, cv::LINE_AA);
  if (rank == 'K') {
    // Moustache and a beard of blue curls.
    cv::ellipse(img, pt(hx - hr * 0.25, hy + hr * 0.5), cv::Size(px(hr * 0.3), px(hr * 0.12)), 0, 180, 360, line, kKeyLine, cv::LINE_AA);
    cv::ellipse(img, pt(hx + hr * 0.25, hy + hr * 0.5), cv::Size(px(hr * 0.3), px(hr * 0.12)), 0, 180, 360, line, kKeyLine, cv::LINE_AA);
    for (int k = -2; k <= 2; ++k)
      cv::ellipse(img, pt(hx + k * hr * 0.25, hy + hr * 1.05), cv::Size(px(hr * 0.16), px(hr * 0.22)), 0, 0, 360, line, kFineLine, cv::LINE_AA);
  }
}

// Hair beside the head: yellow locks with the key line and blue curls.
void draw_hair(cv::Mat& img, double hx, double hy, double hr, double length) {
  for (const double side : {-1.0, 1.0}) {
    const Polygon lock{pt(hx + side * hr * 0.7, hy - hr * 0.7), pt(hx + side * (hr + 1.8), hy - hr * 0.2),
                       pt(hx + side * (hr + 2.2), hy + length), pt(hx + side * hr * 0.8, hy + length * 0.8)};
    fill(img, lock, kYellow);
    outline(img, lock);
    for (double y = hy; y < hy + length - 0.5; y += 1.6)
      cv::ellipse(img, pt(hx + side * (hr + 1.1), y), cv::Size(px(0.8), px(0.6)), 0, 0, 360, kBlue, kFineLine, cv::LINE_AA);
  }
}

// The head-dress by rank: a crown with points (K), a crown with fleurons over a veil (Q), a cap with a
// leaf (J); its band printed with one of the patterns.
void draw_headdress(cv::Mat& img, char rank, double hx, double top, double hr, Rng& rng, Suit suit) {
  const double w = hr + 0.8;
  const Polygon band{pt(hx - w, top - 2.6), pt(hx + w, top - 2.6), pt(hx + w, top + 0.4), pt(hx - w, top + 0.4)};
  if (rank == 'K') {
    Polygon crown{pt(hx - w, top - 2.4)};
    for (int k = 0; k <= 4; ++k) {
      crown.push_back(pt(hx - w + (k + 0.0) * w / 2, top - 6.0));
      if (k < 4) crown.push_back(pt(hx - w + (k + 0.5) * w / 2, top - 3.6));
    }
    crown.push_back(pt(hx + w, top - 2.4));
    fill(img, {pt(hx - w * 0.8, top - 2.5), pt(hx - w * 0.6, top - 5.0), pt(hx + w * 0.6, top - 5.0), pt(hx + w * 0.8, top - 2.5)}, kRed);
    fill(img, crown, kYellow);
    outline(img, crown);
    for (int k = 0; k <= 4; ++k) cv::circle(img, pt(hx - w + k * w / 2, top - 6.0), px(0.5), kBlack, cv::FILLED, cv::LINE_AA);
  } else if (rank == 'Q') {
    for (int k = -1; k <= 1; ++k) {
      cv::circle(img, pt(hx + k * w * 0.65, top - 3.6), px(1.1), kYellow, cv::FILLED, cv::LINE_AA);
      cv::circle(img, pt(hx + k * w * 0.65, top - 3.6), px(1.1), kBlack, kKeyLine, cv::LINE_AA);
    }
  } else {
    const Polygon cap{pt(hx - w - 0.5, top), pt(hx - w + 0.8, top - 5.0), pt(hx + w - 0.8, top - 5.5), pt(hx + w + 0.5, top)};
    fill(img, cap, rng.index(2) ? kRed : kBlue);
    outline(img, cap);
    const double lx = hx + (rng.index(2) ? 1 : -1) * (w - 0.5);
    const Polygon leaf{pt(lx, top - 2), pt(lx + 2.2, top - 6.5), pt(lx, top - 9.0), pt(lx - 1.2, top - 5.5)};
    fill(img, leaf, kYellow);
    outline(img, leaf);
    cv::line(img, pt(lx, top - 2), pt(lx + 0.3, top - 8.0), kBlack, kFineLine, cv::LINE_AA);
  }
  print_region(img, band, random_print(rng, false), 0.0, suit);
}

// What the figure holds beside the head on side `side` (+1 right): a sword (K), a flower (Q), a halberd (J).
void draw_attribute(cv::Mat& img, char rank, double x, double hy, double mid, Rng& rng) {
  if (rank == 'K') {
    const Polygon blade{pt(x - 0.9, hy - 9.0), pt(x, hy - 10.5), pt(x + 0.9, hy - 9.0), pt(x + 0.9, mid - 4), pt(x - 0.9, mid - 4)};
    fill(img, blade, kWhite);
    outline(img, blade, kBlue, kFineLine);
    cv::line(img, pt(x, hy - 8.5), pt(x, mid - 5), kBlue, kFineLine, cv::LINE_AA);
    const Polygon hilt{pt(x - 3, mid - 4), pt(x + 3, mid - 4), pt(x + 3, mid - 2.8), pt(x - 3, mid - 2.8)};
    fill(img, hilt, kYellow);
    outline(img, hilt);
  } else if (rank == 'Q') {
    cv::line(img, pt(x, hy - 4), pt(x + rng.uniform(-1.5, 1.5), mid - 6), kBlack, kKeyLine, cv::LINE_AA);
    for (int k = 0; k < 6; ++k) {
      const double a = 2 * M_PI * k / 6;
      cv::circle(img, pt(x + 1.5 * std::cos(a), hy - 5 + 1.5 * std::sin(a)), px(1.0), kYellow, cv::FILLED, cv::LINE_AA);
      cv::circle(img, pt(x + 1.5 * std::cos(a), hy - 5 + 1.5 * std::sin(a)), px(1.0), kBlack, kFineLine, cv::LINE_AA);
    }
    cv::circle(img, pt(x, hy - 5), px(0.9), kRed, cv::FILLED, cv::LINE_AA);
    cv::circle(img, pt(x, hy - 5), px(0.9), kBlack, kFineLine, cv::LINE_AA);
  } else {
    const Polygon shaft{pt(x - 0.6, hy - 6), pt(x + 0.6, hy - 6), pt(x + 0.6, mid - 3), pt(x - 0.6, mid - 3)};
    print_region(img, shaft, {Pattern::kStripes, kYellow, kBlack, 1.6}, 0.6, Suit::kSpades);
    const Polygon head{pt(x, hy - 12), pt(x + 2.0, hy - 8.0), pt(x, hy - 6), pt(x - 2.0, hy - 8.0)};
    fill(img, head, kRed);
    outline(img, head);
  }
  // The hand that holds it.
  cv::ellipse(img, pt(x, hy + 4.5), cv::Size(px(1.8), px(1.3)), 0, 0, 360, kWhite, cv::FILLED, cv::LINE_AA);
  cv::ellipse(img, pt(x, hy + 4.5), cv::Size(px(1.8), px(1.3)), 0, 0, 360, kBlue, kFineLine, cv::LINE_AA);
  for (int k = -1; k <= 1; ++k) cv::line(img, pt(x - 1.2, hy + 4.5 + k * 0.6), pt(x + 1.2, hy + 4.5 + k * 0.6), kBlue, kFineLine, cv::LINE_AA);
}

// The upper half of the face (rows above the centre line): index, big pip, portrait frame, the figure in
// its robe of printed panels.
void draw_upper_half(cv::Mat& img, char rank, Suit suit, Rng& rng) {
  const cv::Scalar suit_colour = red(suit) ? kRed : kBlack;
  const std::string letter(1, rank);
  // Border and corner index.
  cv::rectangle(img, pt(1.2, 1.2), pt(kCardWidthMm - 1.2, kCardHeightMm - 1.2), kBlue, kFineLine, cv::LINE_AA);
  draw_text(img, letter, 5.3, 6.5, 5.5, suit_colour, 2);
  draw_pip(img, 5.3, 13.2, 4.2, suit, suit_colour);

  // Portrait frame: 10 .. 53 mm across, 3.5 mm from the top down to the centre line.
  const double fx0 = 10.0, fx1 = kCardWidthMm - 10.0, fy0 = 3.5, mid = kCardHeightMm / 2;
  cv::rectangle(img, pt(fx0, fy0), pt(fx1, mid), kBlue, kFineLine, cv::LINE_AA);

  // The figure: head position, size and gaze vary with the card; it holds its attribute on one side, the
  // big pip fills the other upper corner.
  const double hx = rng.uniform(26.0, 37.0), hy = rng.uniform(14.0, 17.0), hr = rng.uniform(4.3, 5.0);
  const double side = hx < kCardWidthMm / 2 ? 1.0 : -1.0, look = rng.uniform(-1.0, 1.0);
  draw_pip(img, hx - side * 15.0, fy0 + 6.5, 8.5, suit, suit_colour);

  // The robe: shoulders from below the head to the frame's sides, a central panel, two side panels and a
  // sash across, each printed with its own pattern.
  const double neck = hy + hr + 0.8, shoulder = neck + rng.uniform(3.0, 5.0);
  const double cx = hx + rng.uniform(-2.0, 2.0), cw = rng.uniform(3.5, 6.0);
  const Polygon left{pt(fx0 + 0.6, mid), pt(fx0 + 0.6, shoulder), pt(cx - cw - 3, neck), pt(cx - cw, neck), pt(cx - cw, mid)};
  const Polygon right{pt(cx + cw, mid), pt(cx + cw, neck), pt(cx + cw + 3, neck), pt(fx1 - 0.6, shoulder), pt(fx1 - 0.6, mid)};
  const Polygon centre{pt(cx - cw, neck), pt(cx + cw, neck), pt(cx + cw, mid), pt(cx - cw, mid)};
  print_region(img, left, random_print(rng, true), rng.uniform(0.0, M_PI), suit);
  print_region(img, right, random_print(rng, true), rng.uniform(0.0, M_PI), suit);
  print_region(img, centre, random_print(rng, false), rng.uniform(-0.3, 0.3), suit);
  // Edge bands beside the central panel.
  for (const double s : {-1.0, 1.0}) {
    const double x0 = cx + s * cw, x1 = x0 + s * 1.8;
    print_region(img, {pt(x0, neck + 1), pt(x1, neck + 1.5), pt(x1, mid), pt(x0, mid)}, random_print(rng, false), M_PI / 2, suit);
  }
  // The sash: a band from one side to the other at the card's own slope.
  const double y_left = rng.uniform(shoulder + 3, mid - 6), y_right = rng.uniform(shoulder + 3, mid - 6), sw = rng.uniform(2.8, 4.0);
  const Polygon sash{pt(fx0 + 0.6, y_left), pt(fx1 - 0.6, y_right), pt(fx1 - 0.6, y_right + sw), pt(fx0 + 0.6, y_left + sw)};
  print_region(img, sash, random_print(rng, false), std::atan2(y_right - y_left, fx1 - fx0 - 1.2), suit);
  // Jewels on the robe.
  const int jewels = 2 + rng.index(4);
  for (int k = 0; k < jewels; ++k) draw_jewel(img, rng.uniform(fx0 + 3, fx1 - 3), rng.uniform(shoulder + 1, mid - 2), rng.uniform(0.9, 1.5), rng);

  // Collar, hair, head and head-dress over the robe's top.
  const Polygon collar{pt(hx - 7.0, neck + 0.6), pt(hx - 4.0, neck - 1.8), pt(hx + 4.0, neck - 1.8), pt(hx + 7.0, neck + 0.6),
                       pt(hx + 4.5, neck + 2.6), pt(hx - 4.5, neck + 2.6)};
  if (rank == 'Q') {
    // The queen's veil falls behind her head to the shoulders.
    const double w = hr + 0.8, top = hy - hr;
    const Polygon veil{pt(hx - w - 1.5, top + 1), pt(hx - w, top - 3), pt(hx + w, top - 3), pt(hx + w + 1.5, top + 1),
                       pt(hx + w + 2.5, top + hr * 2.2), pt(hx - w - 2.5, top + hr * 2.2)};
    fill(img, veil, kLightBlue);
    outline(img, veil);
  } else {
    draw_hair(img, hx, hy, hr, rank == 'K' ? hr * 1.1 : hr * 1.3);
  }
  print_region(img, collar, random_print(rng, false), 0.0, suit);
  draw_head(img, rank, hx, hy, hr, look);
  draw_headdress(img, rank, hx, hy - hr, hr, rng, suit);
  draw_attribute(img, rank, hx + side * rng.uniform(9.5, 11.5), hy, mid, rng);
}

cv::Mat card_face(char rank, char suit_letter) {
  const Suit suit = suit_letter == 'H' ? Suit::kHearts : suit_letter == 'D' ? Suit::kDiamonds
                                                       : suit_letter == 'S' ? Suit::kSpades
                                                                            : Suit::kClubs;
  const std::string label{rank, suit_letter};
  Rng rng(fnv1a(label));
  cv::Mat img(kHeight, kWidth, CV_8UC3, kWhite);
  draw_upper_half(img, rank, suit, rng);
  // Point symmetry: the lower half is the upper half turned by 180 degrees.
  cv::Mat upper = img.rowRange(0, kHeight / 2), lower = img.rowRange(kHeight / 2, kHeight), turned;
  cv::flip(upper, turned, -1);
  turned.copyTo(lower);
  return img;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: generate_card_faces <output folder>\n";
    return 2;
  }
  const std::filesystem::path out = argv[1];
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    std::cerr << "generate_card_faces: cannot create " << out << ": " << ec.message() << "\n";
    return 1;
  }
  for (char suit : {'H', 'D', 'S', 'C'}) {
    for (char rank : {'K', 'Q', 'J'}) {
      const std::string label{rank, suit};
      const auto file = out / (label + ".png");
      // PNG compression level 9, no other options: the bytes depend only on the pixels and libpng/zlib.
      if (!cv::imwrite(file.string(), card_face(rank, suit), {cv::IMWRITE_PNG_COMPRESSION, 9})) {
        std::cerr << "generate_card_faces: cannot write " << file << "\n";
        return 1;
      }
    }
  }
  std::cout << "wrote 12 card faces (" << kWidth << " x " << kHeight << " px) into " << out << "\n";
  return 0;
}
