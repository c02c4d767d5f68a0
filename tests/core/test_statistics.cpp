// Quantile against closed-form values of definition 7 of Hyndman & Fan (1996): with n sorted
// values and h = q (n - 1), x_floor(h) + (h - floor(h)) (x_floor(h)+1 - x_floor(h)). The samples
// are chosen so that h and the results are exact in binary floating point where the checks use ==.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "safelane/core/statistics.hpp"

using namespace safelane;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

TEST_CASE("Quantile interpolates linearly between order statistics", "[unit][core]") {
  const std::vector<double> v = {40, 10, 50, 30, 20};  // sorted 10 20 30 40 50, n - 1 = 4
  for (NonFinite nf : {NonFinite::kDrop, NonFinite::kKeep}) {
    CHECK(Quantile(v, 0.0, nf, kNaN) == 10.0);    // minimum
    CHECK(Quantile(v, 1.0, nf, kNaN) == 50.0);    // maximum
    CHECK(Quantile(v, 0.5, nf, kNaN) == 30.0);    // h = 2: the middle order statistic
    CHECK(Quantile(v, 0.25, nf, kNaN) == 20.0);   // h = 1
    CHECK(Quantile(v, 0.125, nf, kNaN) == 15.0);  // h = 0.5: halfway between 10 and 20
    CHECK(Quantile(v, 0.875, nf, kNaN) == 45.0);  // h = 3.5
    CHECK(Quantile(v, 0.9375, nf, kNaN) == 47.5); // h = 3.75
  }
  // An even count: the median is the mean of the two middle values (numpy: 2.5).
  CHECK(Quantile({4, 1, 3, 2}, 0.5, NonFinite::kKeep, kNaN) == 2.5);
  // numpy.quantile(range(1, 11), 0.9) = 9.1: h = 8.1, 9 + 0.1 (10 - 9).
  CHECK(Quantile({1, 2, 3, 4, 5, 6, 7, 8, 9, 10}, 0.9, NonFinite::kKeep, kNaN) == Approx(9.1).epsilon(1e-15));
  // One value answers every q.
  for (double q : {0.0, 0.3, 1.0}) CHECK(Quantile({7}, q, NonFinite::kKeep, kNaN) == 7.0);
}

TEST_CASE("Quantile returns the caller's value for an empty sample", "[unit][core]") {
  CHECK(std::isnan(Quantile({}, 0.5, NonFinite::kKeep, kNaN)));
  CHECK(Quantile({}, 0.5, NonFinite::kKeep, 0.0) == 0.0);
  CHECK(Quantile({}, 0.99, NonFinite::kDrop, -1.0) == -1.0);
  // Every value dropped counts as empty.
  CHECK(Quantile({kNaN, kInf, -kInf}, 0.5, NonFinite::kDrop, 0.0) == 0.0);
}

TEST_CASE("Quantile drops or keeps non-finite values as asked", "[unit][core]") {
  const std::vector<double> v = {1, kNaN, 3, kInf, -kInf};
  CHECK(Quantile(v, 0.5, NonFinite::kDrop, kNaN) == 2.0);  // the median of {1, 3}
  CHECK(Quantile(v, 1.0, NonFinite::kDrop, kNaN) == 3.0);
  // kKeep: a NaN makes the answer NaN, whatever q.
  for (double q : {0.0, 0.5, 1.0}) CHECK(std::isnan(Quantile(v, q, NonFinite::kKeep, 0.0)));
  // kKeep: infinities are ranked; on an order statistic they are returned, beside one they win.
  const std::vector<double> w = {2, kInf, 1};  // sorted 1 2 inf
  CHECK(Quantile(w, 0.0, NonFinite::kKeep, kNaN) == 1.0);  // 1 + 0 * (2 - 1), not disturbed by the inf
  CHECK(Quantile(w, 0.5, NonFinite::kKeep, kNaN) == 2.0);  // h = 1 falls on 2; 0 * inf would be NaN
  CHECK(Quantile(w, 0.75, NonFinite::kKeep, kNaN) == kInf);
  CHECK(Quantile(w, 1.0, NonFinite::kKeep, kNaN) == kInf);
  CHECK(Quantile({-kInf, 1}, 0.5, NonFinite::kKeep, kNaN) == -kInf);
  CHECK(std::isnan(Quantile({-kInf, kInf}, 0.5, NonFinite::kKeep, 0.0)));
  CHECK(Quantile({-kInf, kInf}, 0.0, NonFinite::kKeep, 0.0) == -kInf);
}

TEST_CASE("Quantile rejects q outside [0, 1]", "[unit][core]") {
  for (double q : {-0.01, 1.01, kNaN}) CHECK_THROWS_AS(Quantile({1, 2}, q, NonFinite::kKeep, 0.0), std::invalid_argument);
}

// Critical values of Student's t against tables (scipy.stats.t.ppf(0.5 + coverage / 2, dof),
// 1.10.1), across the closed form (odd and even dof), the switch to the expansion at 1000 and
// far above it. 1e-6 relative: the bisection stops at 1e-13, the expansion's error is < 1e-9.
TEST_CASE("StudentTCritical matches tabulated quantiles", "[unit][core]") {
  struct Case {
    int dof;
    double coverage, t;
  };
  const Case cases[] = {{1, 0.95, 12.706204736432095},  {2, 0.95, 4.302652729911275},  {3, 0.95, 3.182446305284263},
                        {4, 0.95, 2.7764451051977987},  {9, 0.95, 2.2621571627409915}, {30, 0.95, 2.0422724563012373},
                        {100, 0.95, 1.9839715184496334}, {1000, 0.95, 1.9623390808264074},
                        {1001, 0.95, 1.9623367052808787}, {5000, 0.95, 1.9604385517065075},
                        {100000, 0.95, 1.9599877075346093}, {1, 0.9, 6.313751514800932},
                        {4, 0.9, 2.13184678133629},      {1001, 0.9, 1.6463772921994675}};
  for (const Case& c : cases) {
    INFO("dof " << c.dof << ", coverage " << c.coverage);
    CHECK(StudentTCritical(c.dof, c.coverage) == Approx(c.t).epsilon(1e-6));
  }
  CHECK_THROWS_AS(StudentTCritical(0, 0.95), std::invalid_argument);
  CHECK_THROWS_AS(StudentTCritical(3, 1.0), std::invalid_argument);
}

TEST_CASE("bootstrap mean: the interval of a sample against the normal theory and its corner cases", "[statistics]") {
  // 400 values of a standard normal: the bootstrap interval of the mean is close to the normal
  // theory's mean -+ 1.96 s / sqrt(n). Tolerance 0.2 of the half-width: the Monte-Carlo error of
  // 4000 resamples on a quantile of the mean (about 2 %) plus the sample's own skewness.
  std::mt19937_64 rng(17);
  std::normal_distribution<double> z(0.0, 1.0);
  std::vector<double> v(400);
  for (double& x : v) x = z(rng);
  double m = 0.0, ss = 0.0;
  for (double x : v) m += x;
  m /= v.size();
  for (double x : v) ss += (x - m) * (x - m);
  const double half = 1.959964 * std::sqrt(ss / (v.size() - 1)) / std::sqrt(static_cast<double>(v.size()));
  const BootstrapInterval b = BootstrapMean(v, 0.95, 4000, 1);
  CHECK(b.count == 400);
  CHECK(b.mean == Approx(m).margin(1e-12));
  CHECK(b.lower == Approx(m - half).margin(0.2 * half));
  CHECK(b.upper == Approx(m + half).margin(0.2 * half));
  // Reproducible for a seed, different for another.
  const BootstrapInterval again = BootstrapMean(v, 0.95, 4000, 1), other = BootstrapMean(v, 0.95, 4000, 2);
  CHECK(again.lower == b.lower);
  CHECK(again.upper == b.upper);
  CHECK(other.lower != b.lower);
  // Non-finite values are left out; one value is its own interval; none gives NaN.
  const BootstrapInterval one = BootstrapMean({2.5, std::numeric_limits<double>::quiet_NaN()}, 0.95, 100, 1);
  CHECK(one.count == 1);
  CHECK(one.lower == 2.5);
  CHECK(one.upper == 2.5);
  CHECK(std::isnan(BootstrapMean({}, 0.95, 100, 1).mean));
  CHECK_THROWS_AS(BootstrapMean(v, 1.0, 100, 1), std::invalid_argument);
  CHECK_THROWS_AS(BootstrapMean(v, 0.95, 0, 1), std::invalid_argument);
}
