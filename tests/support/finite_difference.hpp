#pragma once
// Central finite differences for derivative tests, with the step and tolerance derived from
// double precision rather than tuned: shared by every module's tests.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

namespace safelane::test {

/// Step for central differences: h = eps^(1/3) max(1, |x|) balances the O(h^2) truncation
/// error against the O(eps/h) rounding error (Nocedal & Wright, Numerical Optimization, 8.1).
inline double CentralStep(double x) {
  return std::cbrt(std::numeric_limits<double>::epsilon()) * std::max(1.0, std::abs(x));
}

/// With that step the error of a central difference is O(eps^(2/3)) ~ 4e-11 relative to the
/// function's scale; 1e-6 leaves room for third derivatives up to ~1e4 times the value while
/// still catching any wrong term (a wrong derivative is off by O(1)).
constexpr double kCentralDifferenceTolerance = 1e-6;

/// Jacobian of f: R^n -> R^m at x by central differences.
inline Eigen::MatrixXd CentralDifferenceJacobian(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f,
                                                 const Eigen::VectorXd& x) {
  const Eigen::VectorXd f0 = f(x);
  Eigen::MatrixXd J(f0.size(), x.size());
  for (int j = 0; j < x.size(); ++j) {
    const double h = CentralStep(x(j));
    Eigen::VectorXd xp = x, xm = x;
    xp(j) += h;
    xm(j) -= h;
    J.col(j) = (f(xp) - f(xm)) / (2.0 * h);
  }
  return J;
}

/// Largest elementwise error |A - N| / max(1, |N|) (absolute near zero, relative elsewhere).
inline double MaxScaledError(const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& numeric) {
  double worst = 0.0;
  for (int i = 0; i < analytic.rows(); ++i)
    for (int j = 0; j < analytic.cols(); ++j)
      worst = std::max(worst, std::abs(analytic(i, j) - numeric(i, j)) / std::max(1.0, std::abs(numeric(i, j))));
  return worst;
}

/// An r x c matrix of independent U(-scale, scale) entries: the inputs and weights of gradient
/// checks, drawn from the test's seeded generator.
inline Eigen::MatrixXd RandomUniformMatrix(Eigen::Index r, Eigen::Index c, std::mt19937_64& rng, double scale = 1.0) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Eigen::MatrixXd m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = u(rng);
  return m;
}

}  // namespace safelane::test
