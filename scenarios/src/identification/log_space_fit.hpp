#pragma once
// The least-squares fit every `twinrig identify` uses: Levenberg-Marquardt on weighted residuals over the
// parameters' logarithms within bounds, the Jacobian by forward differences evaluated in parallel, and 95 %
// intervals from s^2 (J^T J)^-1 with s^2 inflated by the residuals' autocorrelation (a replay's error is
// not white). docs/tuning.md.
#include <Eigen/Core>
#include <functional>

namespace twinrig::scenarios {

class LogSpaceFit {
 public:
  /// Residuals at log-parameters `u` (false: the model failed there, e.g. a replay diverged). Called from
  /// several threads at once: it must not share mutable state between calls.
  using Residuals = std::function<bool(const Eigen::VectorXd& u, Eigen::VectorXd& residuals)>;

  /// `lo`, `hi`: bounds of the log-parameters; `step`: forward-difference step in log units.
  LogSpaceFit(Residuals residuals, Eigen::VectorXd lo, Eigen::VectorXd hi, double step);

  /// Levenberg-Marquardt from `u` (updated in place) until no step improves, the steps stall, 40
  /// iterations or `max_evaluations` residual evaluations in all (counted across calls).
  /// @returns false when the residuals fail at the start.
  bool minimise(Eigen::VectorXd& u, int max_evaluations);

  /// The Jacobian of the residuals `r0` at `u` (a column of zeros where the model fails).
  Eigen::MatrixXd jacobian(const Eigen::VectorXd& u, const Eigen::VectorXd& r0);

  /// 95 % half widths in log units at `u` from the residuals `r0` (interleaved over `channels` series for
  /// the autocorrelation); info(j, j) <= 0 gives infinity. Also returns the information diagonal.
  Eigen::VectorXd half_widths_95(const Eigen::VectorXd& u, const Eigen::VectorXd& r0, int channels, Eigen::VectorXd* information = nullptr);

  int evaluations() const { return evaluations_; }

 private:
  Residuals residuals_;
  Eigen::VectorXd lo_, hi_;
  double step_;
  double lambda_ = 1e-3;
  int evaluations_ = 0;
};

}  // namespace twinrig::scenarios
