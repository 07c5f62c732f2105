#pragma once
// The least-squares fit every `twinrig identify` uses: Levenberg-Marquardt on weighted residuals over the
// parameters' logarithms within bounds, the Jacobian by forward differences evaluated in parallel, and 95 %
// intervals from s^2 (J^T J)^-1 with s^2 inflated by the residuals' autocorrelation (a replay's error is
// not white). docs/tuning.md.
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

namespace twinrig::scenarios {

/// A fitted parameter as `twinrig identify` reports it.
struct IdentifiedParameter {
  std::string key;            ///< under the section identified (task.pneumatics, task.material)
  std::string unit;
  double nominal = 0;         ///< the scenario's value, where the fit started
  double value = 0;
  double half_width_95 = 0;   ///< 95 % confidence half-width (residuals' Jacobian); 0 when not identifiable
  bool identifiable = true;
  std::string why;            ///< why the log cannot tell it, when not identifiable
};

/// An overlay `run --overlay` takes: `comment` lines (each given without '#'), then `section` (a dotted
/// key, e.g. task.pneumatics) with each parameter's value and a comment with its interval or why it was kept.
std::string identified_parameters_yaml(const std::vector<std::string>& comment, const std::string& section,
                                       const std::vector<IdentifiedParameter>& parameters);

class LogSpaceFit {
 public:
  /// Residuals at log-parameters `u` (false: the model failed there, e.g. a replay diverged). Called from
  /// several threads at once: it must not share mutable state between calls.
  using Residuals = std::function<bool(const Eigen::VectorXd& u, Eigen::VectorXd& residuals)>;

  /// `lo`, `hi`: bounds of the log-parameters; `step`: forward-difference step in log units.
  LogSpaceFit(Residuals residuals, Eigen::VectorXd lo, Eigen::VectorXd hi, double step);

  /// Levenberg-Marquardt from `u` (updated in place) until no step improves, the steps stall, a step
  /// lowers the sum of squares by less than `min_relative_gain` of it, 40 iterations or `max_evaluations`
  /// residual evaluations in all (counted across calls).
  /// @returns false when the residuals fail at the start.
  bool minimise(Eigen::VectorXd& u, int max_evaluations, double min_relative_gain = 0.0);

  /// The residuals' sum of squares at each point (infinity where the model fails), evaluated in parallel.
  std::vector<double> sums_of_squares(const std::vector<Eigen::VectorXd>& points);

  /// The Jacobian of the residuals `r0` at `u` (a column of zeros where the model fails).
  Eigen::MatrixXd jacobian(const Eigen::VectorXd& u, const Eigen::VectorXd& r0);

  /// 95 % half widths in log units at `u` from the residuals `r0` (interleaved over `channels` series for
  /// the autocorrelation); info(j, j) <= 0 gives infinity. Also returns the information diagonal.
  /// `min_variance`: the residuals' variance is taken as at least this (a noise-free log still has its
  /// sensors' resolution: 1 when the residuals are in units of it).
  Eigen::VectorXd half_widths_95(const Eigen::VectorXd& u, const Eigen::VectorXd& r0, int channels, Eigen::VectorXd* information = nullptr,
                                 double min_variance = 0.0);

  int evaluations() const { return evaluations_; }

 private:
  Residuals residuals_;
  Eigen::VectorXd lo_, hi_;
  double step_;
  double lambda_ = 1e-3;
  int evaluations_ = 0;
};

}  // namespace twinrig::scenarios
