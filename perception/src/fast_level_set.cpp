#include "twinrig/perception/fast_level_set.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace twinrig::perception {

namespace {

void require_level_set(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("FastLevelSetParams: " + what);
}

}  // namespace

FastLevelSet::FastLevelSet(const FastLevelSetParams& params) : params_(params) {
  require_level_set(params.data_iterations >= 0,
                    "data_iterations must be >= 0, got " + std::to_string(params.data_iterations));
  require_level_set(params.smoothing_iterations >= 0,
                    "smoothing_iterations must be >= 0, got " + std::to_string(params.smoothing_iterations));
  require_level_set(params.gaussian_size >= 1 && params.gaussian_size % 2 == 1,
                    "gaussian_size must be odd and >= 1, got " + std::to_string(params.gaussian_size));
  require_level_set(params.gaussian_sigma > 0.0 && std::isfinite(params.gaussian_sigma),
                    "gaussian_sigma must be finite and > 0, got " + std::to_string(params.gaussian_sigma));
  require_level_set(params.lambda1 > 0.0 && std::isfinite(params.lambda1),
                    "lambda1 must be finite and > 0, got " + std::to_string(params.lambda1));
  require_level_set(params.k > 0.0 && std::isfinite(params.k), "k must be finite and > 0, got " + std::to_string(params.k));
  require_level_set(params.max_outer_cycles >= 1,
                    "max_outer_cycles must be >= 1, got " + std::to_string(params.max_outer_cycles));

  // Gaussian window weights; only the sign of G * phi matters, so they are not normalised.
  const int n = params.gaussian_size;
  const int half = n / 2;
  gaussian_.resize(static_cast<std::size_t>(n) * n);
  for (int dy = -half; dy <= half; ++dy) {
    for (int dx = -half; dx <= half; ++dx) {
      gaussian_[static_cast<std::size_t>((dy + half) * n + dx + half)] =
          std::exp(-(dx * dx + dy * dy) / (2.0 * params.gaussian_sigma * params.gaussian_sigma));
    }
  }
}

void FastLevelSet::initialise(const Image<float>& image, const Image<std::uint8_t>& mask) {
  if (image.empty() || image.width <= 0 || image.height <= 0 || image.channels != 1) {
    throw std::invalid_argument("FastLevelSet::initialise: expected a non-empty single-channel image, got " +
                                std::to_string(image.width) + "x" + std::to_string(image.height) + "x" +
                                std::to_string(image.channels));
  }
  if (mask.width != image.width || mask.height != image.height || mask.channels != 1) {
    throw std::invalid_argument("FastLevelSet::initialise: mask is " + std::to_string(mask.width) + "x" +
                                std::to_string(mask.height) + "x" + std::to_string(mask.channels) +
                                ", expected " + std::to_string(image.width) + "x" +
                                std::to_string(image.height) + "x1");
  }
  width_ = image.width;
  height_ = image.height;
  image_ = image;
  phi_ = Image<std::int8_t>(width_, height_, 1, kPhiExterior);
  l_in_.clear();
  l_out_.clear();

  // phi from the mask: a pixel is on a list if a 4-neighbour lies on the other side (eq. 1, 2).
  const int n = width_ * height_;
  int nb[4];
  for (int idx = 0; idx < n; ++idx) {
    const bool inside = mask.data[static_cast<std::size_t>(idx)] != 0;
    bool boundary = false;
    const int count = neighbours(idx, nb);
    for (int i = 0; i < count; ++i) {
      if ((mask.data[static_cast<std::size_t>(nb[i])] != 0) != inside) {
        boundary = true;
        break;
      }
    }
    std::int8_t& p = phi_.data[static_cast<std::size_t>(idx)];
    if (inside) {
      p = boundary ? kPhiInnerList : kPhiInterior;
      if (boundary) l_in_.push_back(idx);
    } else {
      p = boundary ? kPhiOuterList : kPhiExterior;
      if (boundary) l_out_.push_back(idx);
    }
  }
  recompute_sums();
  scratch_.reserve(l_in_.size() + l_out_.size());
  list_value_.reserve(l_in_.size() + l_out_.size());
}

LevelSetRunStats FastLevelSet::segment(const Image<float>& image, const Image<std::uint8_t>& mask) {
  initialise(image, mask);
  return evolve();
}

LevelSetRunStats FastLevelSet::track(const Image<float>& next_image) {
  if (width_ == 0) throw std::logic_error("FastLevelSet::track: called before initialise()");
  if (next_image.width != width_ || next_image.height != height_ || next_image.channels != 1) {
    throw std::invalid_argument("FastLevelSet::track: next image is " + std::to_string(next_image.width) +
                                "x" + std::to_string(next_image.height) + "x" +
                                std::to_string(next_image.channels) + ", expected " +
                                std::to_string(width_) + "x" + std::to_string(height_) + "x1");
  }
  image_ = next_image;
  recompute_sums();
  return evolve();
}

LevelSetRunStats FastLevelSet::evolve() {
  LevelSetRunStats stats;
  if (width_ == 0) return stats;
  for (int cycle = 0; cycle < params_.max_outer_cycles; ++cycle) {
    ++stats.outer_cycles;
    // Cycle one: data speed, leaving early once eq. 6 holds.
    bool stop = false;
    for (int i = 0; i < params_.data_iterations; ++i) {
      stats.switches += data_iteration();
      ++stats.data_iterations;
      if (stop_condition_holds()) {
        stop = true;
        break;
      }
    }
    // Cycle two: smoothing.
    for (int i = 0; i < params_.smoothing_iterations; ++i) {
      stats.switches += smoothing_iteration();
      ++stats.smoothing_iterations;
    }
    if (stop) {
      stats.converged = true;
      break;
    }
  }
  return stats;
}

int FastLevelSet::data_iteration() {
  int switches = 0;
  // Hui et al.: F_ext is computed for both lists at the start of the iteration, i.e. with the means
  // as they are now; the running sums still follow every switch for the next iteration.
  const double c1 = inside_mean();
  const double c2 = outside_mean();

  // L_out: the object grows where F > 0.
  scratch_.clear();
  for (const int idx : l_out_) {
    if (speed_with(idx, c1, c2) > 0.0) {
      switch_in(idx, scratch_);
      ++switches;
    } else {
      scratch_.push_back(idx);
    }
  }
  l_out_.swap(scratch_);
  drop_redundant_in();

  // L_in: the object shrinks where F < 0.
  scratch_.clear();
  for (const int idx : l_in_) {
    if (speed_with(idx, c1, c2) < 0.0) {
      switch_out(idx, scratch_);
      ++switches;
    } else {
      scratch_.push_back(idx);
    }
  }
  l_in_.swap(scratch_);
  drop_redundant_out();

  notify(LevelSetCycle::kData, switches);
  return switches;
}

int FastLevelSet::smoothing_iteration() {
  int switches = 0;

  // L_out: G * phi for the whole list first, then switch_in where it is negative.
  list_value_.clear();
  for (const int idx : l_out_) list_value_.push_back(smoothed_phi(idx));
  scratch_.clear();
  for (std::size_t i = 0; i < l_out_.size(); ++i) {
    if (list_value_[i] < 0.0) {
      switch_in(l_out_[i], scratch_);
      ++switches;
    } else {
      scratch_.push_back(l_out_[i]);
    }
  }
  l_out_.swap(scratch_);
  drop_redundant_in();

  // L_in: G * phi for the whole list first, then switch_out where it is positive.
  list_value_.clear();
  for (const int idx : l_in_) list_value_.push_back(smoothed_phi(idx));
  scratch_.clear();
  for (std::size_t i = 0; i < l_in_.size(); ++i) {
    if (list_value_[i] > 0.0) {
      switch_out(l_in_[i], scratch_);
      ++switches;
    } else {
      scratch_.push_back(l_in_[i]);
    }
  }
  l_in_.swap(scratch_);
  drop_redundant_out();

  notify(LevelSetCycle::kSmoothing, switches);
  return switches;
}

bool FastLevelSet::stop_condition_holds() const {
  const double c1 = inside_mean();
  const double c2 = outside_mean();
  for (const int idx : l_out_) {
    if (speed_with(idx, c1, c2) > 0.0) return false;
  }
  for (const int idx : l_in_) {
    if (speed_with(idx, c1, c2) < 0.0) return false;
  }
  return true;
}

int FastLevelSet::neighbours(int idx, int (&out)[4]) const {
  const int u = idx % width_;
  const int v = idx / width_;
  int n = 0;
  if (u > 0) out[n++] = idx - 1;
  if (u + 1 < width_) out[n++] = idx + 1;
  // Rows: theta wraps around in the log-polar domain when asked to.
  if (v > 0) {
    out[n++] = idx - width_;
  } else if (params_.wrap_rows && height_ > 1) {
    out[n++] = idx + (height_ - 1) * width_;
  }
  if (v + 1 < height_) {
    out[n++] = idx + width_;
  } else if (params_.wrap_rows && height_ > 1) {
    out[n++] = u;
  }
  return n;
}

double FastLevelSet::speed_with(int idx, double c1, double c2) const {
  // Hui et al., eq. 3: F_ext = -lambda1 (I - c1)^2 + k lambda1 (I - c2)^2.
  const double intensity = image_.data[static_cast<std::size_t>(idx)];
  const double d1 = intensity - c1;
  const double d2 = intensity - c2;
  return params_.lambda1 * (-d1 * d1 + params_.k * d2 * d2);
}

double FastLevelSet::speed_at(int idx) const { return speed_with(idx, inside_mean(), outside_mean()); }

double FastLevelSet::smoothed_phi(int idx) const {
  // Gaussian-weighted sum of phi over the window; pixels beyond the border are left out and rows
  // wrap when wrap_rows is set.
  const int half = params_.gaussian_size / 2;
  const int n = params_.gaussian_size;
  const int u = idx % width_;
  const int v = idx / width_;
  double sum = 0.0;
  for (int dy = -half; dy <= half; ++dy) {
    int row = v + dy;
    if (row < 0 || row >= height_) {
      if (!params_.wrap_rows) continue;
      row = ((row % height_) + height_) % height_;
    }
    for (int dx = -half; dx <= half; ++dx) {
      const int col = u + dx;
      if (col < 0 || col >= width_) continue;
      sum += gaussian_[static_cast<std::size_t>((dy + half) * n + dx + half)] * phi_.at(col, row);
    }
  }
  return sum;
}

void FastLevelSet::switch_in(int idx, std::vector<int>& new_out) {
  // x moves from L_out to L_in (the caller leaves it out of the rebuilt L_out); its exterior
  // neighbours join L_out.
  phi_.data[static_cast<std::size_t>(idx)] = kPhiInnerList;
  l_in_.push_back(idx);
  const double intensity = image_.data[static_cast<std::size_t>(idx)];
  sum_in_ += intensity;
  sum_out_ -= intensity;
  ++count_in_;
  --count_out_;
  int nb[4];
  const int count = neighbours(idx, nb);
  for (int i = 0; i < count; ++i) {
    std::int8_t& p = phi_.data[static_cast<std::size_t>(nb[i])];
    if (p == kPhiExterior) {
      p = kPhiOuterList;
      new_out.push_back(nb[i]);
    }
  }
}

void FastLevelSet::switch_out(int idx, std::vector<int>& new_in) {
  // x moves from L_in to L_out (the caller leaves it out of the rebuilt L_in); its interior
  // neighbours join L_in.
  phi_.data[static_cast<std::size_t>(idx)] = kPhiOuterList;
  l_out_.push_back(idx);
  const double intensity = image_.data[static_cast<std::size_t>(idx)];
  sum_in_ -= intensity;
  sum_out_ += intensity;
  --count_in_;
  ++count_out_;
  int nb[4];
  const int count = neighbours(idx, nb);
  for (int i = 0; i < count; ++i) {
    std::int8_t& p = phi_.data[static_cast<std::size_t>(nb[i])];
    if (p == kPhiInterior) {
      p = kPhiInnerList;
      new_in.push_back(nb[i]);
    }
  }
}

void FastLevelSet::drop_redundant_in() {
  // An L_in pixel with no phi > 0 neighbour becomes interior.
  scratch_.clear();
  int nb[4];
  for (const int idx : l_in_) {
    bool keep = false;
    const int count = neighbours(idx, nb);
    for (int i = 0; i < count && !keep; ++i) keep = phi_.data[static_cast<std::size_t>(nb[i])] > 0;
    if (keep) {
      scratch_.push_back(idx);
    } else {
      phi_.data[static_cast<std::size_t>(idx)] = kPhiInterior;
    }
  }
  l_in_.swap(scratch_);
}

void FastLevelSet::drop_redundant_out() {
  // An L_out pixel with no phi < 0 neighbour becomes exterior.
  scratch_.clear();
  int nb[4];
  for (const int idx : l_out_) {
    bool keep = false;
    const int count = neighbours(idx, nb);
    for (int i = 0; i < count && !keep; ++i) keep = phi_.data[static_cast<std::size_t>(nb[i])] < 0;
    if (keep) {
      scratch_.push_back(idx);
    } else {
      phi_.data[static_cast<std::size_t>(idx)] = kPhiExterior;
    }
  }
  l_out_.swap(scratch_);
}

void FastLevelSet::recompute_sums() {
  sum_in_ = sum_out_ = 0.0;
  count_in_ = count_out_ = 0;
  for (std::size_t i = 0; i < phi_.data.size(); ++i) {
    if (phi_.data[i] < 0) {
      sum_in_ += image_.data[i];
      ++count_in_;
    } else {
      sum_out_ += image_.data[i];
      ++count_out_;
    }
  }
}

void FastLevelSet::notify(LevelSetCycle cycle, int switches) const {
  if (callback_) callback_(*this, cycle, switches);
}

double FastLevelSet::inside_mean() const {
  if (count_in_ > 0) return sum_in_ / static_cast<double>(count_in_);
  return count_out_ > 0 ? sum_out_ / static_cast<double>(count_out_) : 0.0;
}

double FastLevelSet::outside_mean() const {
  if (count_out_ > 0) return sum_out_ / static_cast<double>(count_out_);
  return count_in_ > 0 ? sum_in_ / static_cast<double>(count_in_) : 0.0;
}

std::vector<Eigen::Vector2i> FastLevelSet::l_in_points() const {
  std::vector<Eigen::Vector2i> out;
  out.reserve(l_in_.size());
  for (const int idx : l_in_) out.emplace_back(idx % width_, idx / width_);
  return out;
}

std::vector<Eigen::Vector2i> FastLevelSet::l_out_points() const {
  std::vector<Eigen::Vector2i> out;
  out.reserve(l_out_.size());
  for (const int idx : l_out_) out.emplace_back(idx % width_, idx / width_);
  return out;
}

std::vector<Eigen::Vector2d> FastLevelSet::zero_crossings() const {
  std::vector<Eigen::Vector2d> out;
  out.reserve(l_in_.size() * 2);
  int nb[4];
  for (const int idx : l_in_) {
    const int u = idx % width_;
    const int v = idx / width_;
    const int count = neighbours(idx, nb);
    for (int i = 0; i < count; ++i) {
      if (phi_.data[static_cast<std::size_t>(nb[i])] <= 0) continue;
      const int nu = nb[i] % width_;
      int nv = nb[i] / width_;
      // Across the theta wrap, put the neighbour one row beyond the edge it touches.
      if (nv - v > 1) nv -= height_;
      if (v - nv > 1) nv += height_;
      double mv = 0.5 * (v + nv);
      if (mv < 0.0) mv += height_;
      out.emplace_back(0.5 * (u + nu), mv);
    }
  }
  return out;
}

Image<std::uint8_t> FastLevelSet::region_mask() const {
  Image<std::uint8_t> mask(width_, height_, 1, 0);
  for (std::size_t i = 0; i < phi_.data.size(); ++i) mask.data[i] = phi_.data[i] < 0 ? 255 : 0;
  return mask;
}

double FastLevelSet::chan_vese_energy() const {
  // Exact means of the current region, then the two sums of squares.
  double s_in = 0, s_out = 0;
  long n_in = 0, n_out = 0;
  for (std::size_t i = 0; i < phi_.data.size(); ++i) {
    if (phi_.data[i] < 0) {
      s_in += image_.data[i];
      ++n_in;
    } else {
      s_out += image_.data[i];
      ++n_out;
    }
  }
  const double c1 = n_in > 0 ? s_in / n_in : 0.0;
  const double c2 = n_out > 0 ? s_out / n_out : 0.0;
  double e_in = 0, e_out = 0;
  for (std::size_t i = 0; i < phi_.data.size(); ++i) {
    const double d = image_.data[i] - (phi_.data[i] < 0 ? c1 : c2);
    (phi_.data[i] < 0 ? e_in : e_out) += d * d;
  }
  return params_.lambda1 * (e_in + params_.k * e_out);
}

}  // namespace twinrig::perception
