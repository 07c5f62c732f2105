// Generates the court-card faces models/textures/cards/<label>.png (K, Q, J of hearts, diamonds, spades
// and clubs: KH, QH, JH, KD, ..., JC) used as card textures in models/parallel_manipulator.xml and as the
// reference images of the card database (perception/card_recognition.hpp).
//
// Each face is 63 x 88 mm (the poker size) at kPixelsPerMm, drawn with OpenCV: a white card with a thin
// border, corner indices (rank letter over a suit pip in the suit's colour) at top left, a framed portrait
// with a crowned / capped figure, robe bands and ornaments. As on real court cards the face is point
// symmetric: only the upper half is drawn, the lower half is the upper half turned by 180 degrees (so the
// index also appears turned at bottom right). The artwork's random choices come from a generator seeded by
// a hash of the label, so every card has its own ornaments (two cards do not share features beyond the
// rank letter, the pips and the border) and every run draws the same pixels.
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

// Colours (BGR) of the classic court-card palette.
const cv::Scalar kWhite(246, 248, 250), kBlack(25, 25, 25), kRed(40, 30, 200), kBlue(170, 70, 30),
    kYellow(40, 195, 240), kSkin(170, 205, 240), kGreen(60, 130, 40), kGrey(120, 120, 120);

int px(double mm) { return static_cast<int>(std::lround(mm * kPixelsPerMm)); }
cv::Point pt(double x_mm, double y_mm) { return {px(x_mm), px(y_mm)}; }

enum class Suit { kHearts, kDiamonds, kSpades, kClubs };
bool red(Suit s) { return s == Suit::kHearts || s == Suit::kDiamonds; }

// A suit pip of height `size` mm centred at (x, y) mm, upright.
void draw_pip(cv::Mat& img, double x, double y, double size, Suit suit, const cv::Scalar& colour) {
  const double r = size * 0.27;
  const auto fill = [&](std::vector<cv::Point> poly) { cv::fillPoly(img, std::vector<std::vector<cv::Point>>{poly}, colour, cv::LINE_AA); };
  switch (suit) {
    case Suit::kHearts:
      cv::circle(img, pt(x - r, y - size * 0.18), px(r), colour, cv::FILLED, cv::LINE_AA);
      cv::circle(img, pt(x + r, y - size * 0.18), px(r), colour, cv::FILLED, cv::LINE_AA);
      fill({pt(x - 2 * r, y - size * 0.12), pt(x + 2 * r, y - size * 0.12), pt(x, y + size * 0.5)});
      break;
    case Suit::kDiamonds:
      fill({pt(x, y - size * 0.5), pt(x + size * 0.36, y), pt(x, y + size * 0.5), pt(x - size * 0.36, y)});
      break;
    case Suit::kSpades:
      cv::circle(img, pt(x - r, y + size * 0.1), px(r), colour, cv::FILLED, cv::LINE_AA);
      cv::circle(img, pt(x + r, y + size * 0.1), px(r), colour, cv::FILLED, cv::LINE_AA);
      fill({pt(x - 2 * r, y + size * 0.04), pt(x + 2 * r, y + size * 0.04), pt(x, y - size * 0.5)});
      fill({pt(x, y + size * 0.1), pt(x + size * 0.18, y + size * 0.5), pt(x - size * 0.18, y + size * 0.5)});
      break;
    case Suit::kClubs:
      cv::circle(img, pt(x, y - size * 0.22), px(r), colour, cv::FILLED, cv::LINE_AA);
      cv::circle(img, pt(x - size * 0.26, y + size * 0.08), px(r), colour, cv::FILLED, cv::LINE_AA);
      cv::circle(img, pt(x + size * 0.26, y + size * 0.08), px(r), colour, cv::FILLED, cv::LINE_AA);
      fill({pt(x, y - size * 0.05), pt(x + size * 0.18, y + size * 0.5), pt(x - size * 0.18, y + size * 0.5)});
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

// One random ornament of size ~s mm at (x, y) mm.
void draw_ornament(cv::Mat& img, Rng& rng, double x, double y, double s, Suit suit, const cv::Scalar& suit_colour) {
  const std::array<cv::Scalar, 5> palette{kRed, kBlue, kYellow, kBlack, kGreen};
  const cv::Scalar c = palette[static_cast<std::size_t>(rng.index(5))];
  switch (rng.index(7)) {
    case 0: cv::circle(img, pt(x, y), px(s / 2), c, cv::FILLED, cv::LINE_AA); break;
    case 1: cv::circle(img, pt(x, y), px(s / 2), c, std::max(1, px(0.5)), cv::LINE_AA); break;
    case 2: {
      std::vector<cv::Point> d{pt(x, y - s / 2), pt(x + s / 3, y), pt(x, y + s / 2), pt(x - s / 3, y)};
      cv::fillPoly(img, std::vector<std::vector<cv::Point>>{d}, c, cv::LINE_AA);
      break;
    }
    case 3: cv::rectangle(img, pt(x - s / 2, y - s / 3), pt(x + s / 2, y + s / 3), c, cv::FILLED, cv::LINE_AA); break;
    case 4: {
      std::vector<cv::Point> t{pt(x - s / 2, y + s / 3), pt(x + s / 2, y + s / 3), pt(x + rng.uniform(-s, s) / 3, y - s / 2)};
      cv::fillPoly(img, std::vector<std::vector<cv::Point>>{t}, c, cv::LINE_AA);
      break;
    }
    case 5: draw_pip(img, x, y, s, suit, suit_colour); break;
    default: {
      // A small flower: a ring of petals around a contrasting centre.
      const int petals = 4 + rng.index(3);
      for (int k = 0; k < petals; ++k) {
        const double a = 2 * M_PI * k / petals;
        cv::circle(img, pt(x + 0.3 * s * std::cos(a), y + 0.3 * s * std::sin(a)), px(s / 5), c, cv::FILLED, cv::LINE_AA);
      }
      cv::circle(img, pt(x, y), px(s / 6), c == kYellow ? kRed : kYellow, cv::FILLED, cv::LINE_AA);
    }
  }
}

// The upper half of the face (rows above the centre line): index, portrait frame, figure, ornaments.
void draw_upper_half(cv::Mat& img, char rank, Suit suit, Rng& rng) {
  const cv::Scalar suit_colour = red(suit) ? kRed : kBlack;
  const std::string letter(1, rank);
  // Border and corner index.
  cv::rectangle(img, pt(1.5, 1.5), pt(kCardWidthMm - 1.5, kCardHeightMm - 1.5), kGrey, 1, cv::LINE_AA);
  draw_text(img, letter, 5.5, 7.0, 6.0, suit_colour, 2);
  draw_pip(img, 5.5, 14.5, 4.5, suit, suit_colour);

  // Portrait frame: 11 .. 52 mm across, 6 mm from the top down to the centre line.
  const double fx0 = 11.0, fx1 = kCardWidthMm - 11.0, fy0 = 6.0, mid = kCardHeightMm / 2;
  cv::rectangle(img, pt(fx0, fy0), pt(fx1, mid), suit_colour, std::max(1, px(0.6)), cv::LINE_AA);
  cv::rectangle(img, pt(fx0 + 1.2, fy0 + 1.2), pt(fx1 - 1.2, mid), kBlue, 1, cv::LINE_AA);

  // The figure: head position and robe colours vary with the card.
  const double hx = rng.uniform(27.0, 36.0), hy = rng.uniform(17.5, 20.0), hr = rng.uniform(4.2, 5.2);
  const cv::Scalar robe = rng.index(2) == 0 ? kRed : kBlue, robe2 = robe == kRed ? kBlue : kRed;
  // Shoulders and robe from below the head to the centre line.
  std::vector<cv::Point> body{pt(fx0 + 2, mid), pt(fx0 + 2, hy + hr + 6), pt(hx - 9, hy + hr + 1.5), pt(hx + 9, hy + hr + 1.5),
                              pt(fx1 - 2, hy + hr + 6), pt(fx1 - 2, mid)};
  cv::fillPoly(img, std::vector<std::vector<cv::Point>>{body}, robe, cv::LINE_AA);
  // Robe bands: stripes of the other colours with ornaments on them.
  const int bands = 2 + rng.index(3);
  for (int b = 0; b < bands; ++b) {
    const double y0 = hy + hr + 7 + b * (mid - hy - hr - 7) / bands;
    const double h = rng.uniform(1.5, 3.0);
    cv::rectangle(img, pt(fx0 + 2, y0), pt(fx1 - 2, y0 + h), b % 2 ? kYellow : robe2, cv::FILLED, cv::LINE_AA);
  }
  // Collar.
  cv::ellipse(img, pt(hx, hy + hr + 1.0), cv::Size(px(6.5), px(2.2)), 0, 0, 360, kYellow, cv::FILLED, cv::LINE_AA);
  cv::ellipse(img, pt(hx, hy + hr + 1.0), cv::Size(px(6.5), px(2.2)), 0, 0, 360, kBlack, 1, cv::LINE_AA);
  // Head and face.
  cv::circle(img, pt(hx, hy), px(hr), kSkin, cv::FILLED, cv::LINE_AA);
  cv::circle(img, pt(hx, hy), px(hr), kBlack, 1, cv::LINE_AA);
  cv::circle(img, pt(hx - hr * 0.38, hy - hr * 0.1), px(0.5), kBlack, cv::FILLED, cv::LINE_AA);
  cv::circle(img, pt(hx + hr * 0.38, hy - hr * 0.1), px(0.5), kBlack, cv::FILLED, cv::LINE_AA);
  cv::line(img, pt(hx, hy), pt(hx - 0.6, hy + hr * 0.35), kBlack, 1, cv::LINE_AA);
  cv::line(img, pt(hx - hr * 0.3, hy + hr * 0.55), pt(hx + hr * 0.3, hy + hr * 0.55), kRed, 1, cv::LINE_AA);
  // Head-dress by rank: a spiked crown (K), a diadem with jewels and long hair (Q), a cap with a feather (J).
  const double top = hy - hr;
  if (rank == 'K') {
    std::vector<cv::Point> crown{pt(hx - hr, top + 1), pt(hx - hr, top - 4.5), pt(hx - hr / 2, top - 2), pt(hx, top - 5.5),
                                 pt(hx + hr / 2, top - 2), pt(hx + hr, top - 4.5), pt(hx + hr, top + 1)};
    cv::fillPoly(img, std::vector<std::vector<cv::Point>>{crown}, kYellow, cv::LINE_AA);
    cv::polylines(img, std::vector<std::vector<cv::Point>>{crown}, true, kBlack, 1, cv::LINE_AA);
    cv::circle(img, pt(hx, top - 1), px(0.9), kRed, cv::FILLED, cv::LINE_AA);
    // Beard.
    std::vector<cv::Point> beard{pt(hx - hr * 0.8, hy + hr * 0.4), pt(hx + hr * 0.8, hy + hr * 0.4), pt(hx, hy + hr * 1.5)};
    cv::fillPoly(img, std::vector<std::vector<cv::Point>>{beard}, kYellow, cv::LINE_AA);
    // Sword raised beside the head.
    const double sx = hx + (hx < 31.5 ? 9.0 : -9.0);
    cv::line(img, pt(sx, top - 3), pt(sx, mid - 2), kGrey, std::max(1, px(0.8)), cv::LINE_AA);
    cv::line(img, pt(sx - 2.5, hy + 6), pt(sx + 2.5, hy + 6), kBlack, std::max(1, px(0.8)), cv::LINE_AA);
  } else if (rank == 'Q') {
    cv::ellipse(img, pt(hx, hy), cv::Size(px(hr + 1.8), px(hr + 1.2)), 0, 180, 360, kYellow, std::max(1, px(1.6)), cv::LINE_AA);
    cv::ellipse(img, pt(hx, top - 0.5), cv::Size(px(hr * 0.9), px(2.0)), 0, 180, 360, kYellow, cv::FILLED, cv::LINE_AA);
    for (int k = -2; k <= 2; ++k) cv::circle(img, pt(hx + k * hr * 0.4, top - 1.2), px(0.6), k % 2 ? kBlue : kRed, cv::FILLED, cv::LINE_AA);
    // A flower held up.
    const double fxp = hx + (hx < 31.5 ? 8.5 : -8.5);
    cv::line(img, pt(fxp, hy - 2), pt(fxp, hy + 10), kGreen, std::max(1, px(0.6)), cv::LINE_AA);
    for (int k = 0; k < 5; ++k) {
      const double a = 2 * M_PI * k / 5;
      cv::circle(img, pt(fxp + 1.3 * std::cos(a), hy - 3 + 1.3 * std::sin(a)), px(0.9), kRed, cv::FILLED, cv::LINE_AA);
    }
  } else {
    cv::rectangle(img, pt(hx - hr, top - 3.0), pt(hx + hr, top + 1.0), robe2, cv::FILLED, cv::LINE_AA);
    cv::rectangle(img, pt(hx - hr - 1.0, top + 0.2), pt(hx + hr + 1.0, top + 1.4), kBlack, cv::FILLED, cv::LINE_AA);
    cv::ellipse(img, pt(hx + hr * 0.6, top - 4.0), cv::Size(px(1.2), px(3.5)), 30, 0, 360, kGreen, cv::FILLED, cv::LINE_AA);
    // Halberd.
    const double sx = hx + (hx < 31.5 ? 9.0 : -9.0);
    cv::line(img, pt(sx, top - 2), pt(sx, mid - 2), kBlack, std::max(1, px(0.6)), cv::LINE_AA);
    std::vector<cv::Point> blade{pt(sx, top - 3), pt(sx + 2.5, top - 1), pt(sx + 2.5, top + 2), pt(sx, top + 1)};
    cv::fillPoly(img, std::vector<std::vector<cv::Point>>{blade}, kGrey, cv::LINE_AA);
  }
  // The card's own ornaments on the robe and in the frame corners.
  const int count = 10 + rng.index(5);
  for (int k = 0; k < count; ++k) {
    const double x = rng.uniform(fx0 + 4, fx1 - 4), y = rng.uniform(hy + hr + 6, mid - 2.5);
    draw_ornament(img, rng, x, y, rng.uniform(2.2, 4.5), suit, suit_colour);
  }
  // A pip of the suit in the free upper corner of the frame.
  const double pip_x = hx < 31.5 ? fx1 - 5.0 : fx0 + 5.0;
  draw_pip(img, pip_x, fy0 + 5.5, 5.5, suit, suit_colour);
  draw_ornament(img, rng, hx < 31.5 ? fx0 + 4.5 : fx1 - 4.5, fy0 + 4.5, 3.5, suit, suit_colour);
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
