#include "identification/log_space_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <thread>
#include <vector>

namespace twinrig::scenarios {

std::string identified_parameters_yaml(const std::vector<std::string>& comment, const std::string& section,
                                       const std::vector<IdentifiedParameter>& parameters) {
  std::ostringstream y;
  for (const std::string& c : comment) y << "# " << c << "\n";
  // The section's path as nested mappings.
  std::string indent;
  for (std::size_t at = 0, dot; at <= section.size(); at = dot + 1, indent += "  ") {
    dot = section.find('.', at);
    if (dot == std::string::npos) dot = section.size();
    y << indent << section.substr(at, dot - at) << ":\n";
  }
  char line[256];
  for (const IdentifiedParameter& p : parameters) {
    if (p.identifiable)
      std::snprintf(line, sizeof line, "%s: %.6g   # %s, +- %.3g (95 %%)\n", p.key.c_str(), p.value, p.unit.c_str(), p.half_width_95);
    else
      std::snprintf(line, sizeof line, "%s: %.6g   # %s, kept: not identifiable, %s\n", p.key.c_str(), p.value, p.unit.c_str(), p.why.c_str());
    y << indent << line;
  }
  return y.str();
}

LogSpaceFit::LogSpaceFit(Residuals residuals, Eigen::VectorXd lo, Eigen::VectorXd hi, double step)
    : residuals_(std::move(residuals)), lo_(std::move(lo)), hi_(std::move(hi)), step_(step) {}

namespace {

// f(i) for i in [0, n) on up to n threads (each call independent of the others).
template <class F>
void parallel_for(int n, F f) {
  const unsigned threads = std::max(1u, std::min<unsigned>(static_cast<unsigned>(std::max(n, 1)), std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  std::atomic<int> next{0};
  for (unsigned t = 0; t < threads; ++t)
    pool.emplace_back([&] {
      for (int i; (i = next++) < n;) f(i);
    });
  for (auto& t : pool) t.join();
}

}  // namespace

std::vector<double> LogSpaceFit::sums_of_squares(const std::vector<Eigen::VectorXd>& points) {
  const int n = static_cast<int>(points.size());
  std::vector<double> ssr(points.size(), std::numeric_limits<double>::infinity());
  parallel_for(n, [&](int i) {
    Eigen::VectorXd r;
    if (residuals_(points[static_cast<std::size_t>(i)], r)) ssr[static_cast<std::size_t>(i)] = r.squaredNorm();
  });
  evaluations_ += n;
  return ssr;
}

Eigen::MatrixXd LogSpaceFit::jacobian(const Eigen::VectorXd& at, const Eigen::VectorXd& r0) {
  const int n = static_cast<int>(at.size());
  Eigen::MatrixXd jac(r0.size(), n);
  std::vector<Eigen::VectorXd> cols(static_cast<std::size_t>(n));
  std::vector<char> ok(static_cast<std::size_t>(n), 0);
  // Each column its own evaluation (its own world): the same numbers whatever the threads.
  parallel_for(n, [&](int j) {
    Eigen::VectorXd step = at;
    step[j] += step_;
    const auto k = static_cast<std::size_t>(j);
    ok[k] = residuals_(step, cols[k]) && cols[k].size() == r0.size();
  });
  evaluations_ += n;
  for (int j = 0; j < n; ++j)
    jac.col(j) = ok[static_cast<std::size_t>(j)] ? Eigen::VectorXd((cols[static_cast<std::size_t>(j)] - r0) / step_) : Eigen::VectorXd::Zero(r0.size());
  return jac;
}

bool LogSpaceFit::minimise(Eigen::VectorXd& u, int max_evaluations, double min_relative_gain) {
  Eigen::VectorXd r, trial_r;
  if (lambda_ >= 1e8) lambda_ = 1e-3;  // the last call gave up at its damping: this one starts afresh
  ++evaluations_;
  if (!residuals_(u, r)) return false;
  double ssr = r.squaredNorm();
  for (int iteration = 0; iteration < 40 && evaluations_ < max_evaluations; ++iteration) {
    const Eigen::MatrixXd jac = jacobian(u, r);
    const Eigen::MatrixXd a = jac.transpose() * jac;
    const Eigen::VectorXd g = jac.transpose() * r;
    bool accepted = false;
    double moved = 0, gain = 0;
    while (lambda_ < 1e8 && evaluations_ < max_evaluations) {
      Eigen::MatrixXd damped = a;
      damped.diagonal() += lambda_ * a.diagonal().cwiseMax(1e-12);
      const Eigen::VectorXd trial = (u - damped.ldlt().solve(g)).cwiseMax(lo_).cwiseMin(hi_);
      ++evaluations_;
      if (residuals_(trial, trial_r) && trial_r.squaredNorm() < ssr) {
        moved = (trial - u).cwiseAbs().maxCoeff();
        gain = (ssr - trial_r.squaredNorm()) / ssr;
        u = trial, r = trial_r, ssr = trial_r.squaredNorm();
        lambda_ = std::max(lambda_ / 3, 1e-9);
        accepted = true;
        break;
      }
      lambda_ *= 4;
    }
    if (!accepted || moved < 1e-5 || gain < min_relative_gain) break;
  }
  return true;
}

Eigen::VectorXd LogSpaceFit::half_widths_95(const Eigen::VectorXd& u, const Eigen::VectorXd& r0, int channels, Eigen::VectorXd* information,
                                            double min_variance) {
  const Eigen::MatrixXd jac = jacobian(u, r0);
  // The residuals are not independent from sample to sample (a replay's drift): the covariance grows by
  // the integrated autocorrelation of each channel's residual series (summed while it stays above 0.05).
  double inflation = 1;
  for (int ch = 0; ch < channels; ++ch) {
    const Eigen::Index m = r0.size() / channels;
    Eigen::VectorXd x(m);
    for (Eigen::Index k = 0; k < m; ++k) x[k] = r0[channels * k + ch];
    x.array() -= x.mean();
    const double var = x.squaredNorm();
    if (var <= 0) continue;
    double tau = 1;
    for (Eigen::Index lag = 1; lag < m / 4; ++lag) {
      const double rho = x.head(m - lag).dot(x.tail(m - lag)) / var;
      if (rho < 0.05) break;
      tau += 2 * rho;
    }
    inflation = std::max(inflation, tau);
  }
  const Eigen::Index n = u.size();
  const double s2 =
      inflation * std::max(min_variance, r0.squaredNorm() / static_cast<double>(std::max<Eigen::Index>(1, r0.size() - n)));
  const Eigen::MatrixXd info = jac.transpose() * jac;
  const Eigen::MatrixXd cov = s2 * info.completeOrthogonalDecomposition().pseudoInverse();
  Eigen::VectorXd half(n);
  for (Eigen::Index j = 0; j < n; ++j)
    half[j] = info(j, j) > 0 ? 1.96 * std::sqrt(std::max(0.0, cov(j, j))) : std::numeric_limits<double>::infinity();
  if (information) *information = info.diagonal();
  return half;
}

}  // namespace twinrig::scenarios
