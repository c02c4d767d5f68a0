#pragma once
// Scalar-generic math so that a model written once runs on double and on Eigen::AutoDiffScalar.
// Eigen's AutoDiff module defines abs, sqrt, sin, cos, tan, exp, log, tanh and atan2, but not
// atan: atan(x) = atan2(x, 1) covers it for every scalar type.
#include <cmath>

namespace safelane {

/// The value of a scalar, whatever its type (double or an AutoDiff scalar).
inline double ValueOf(double x) { return x; }
template <typename T>
double ValueOf(const T& x) { return ValueOf(x.value()); }

/// A scalar type that can apply a univariate function given its value and first two
/// derivatives at the argument's value (the chain rule in one step). Specialised by
/// second-order AD types, for which a function with closed-form derivatives (the tyre model)
/// is then one operation instead of one per elementary step; double and Eigen's AutoDiffScalar
/// evaluate the elementary steps.
template <typename T>
struct UnivariateChain {
  static constexpr bool kAvailable = false;
};

/// Whether a scalar is the constant 0 (value and every derivative) cheaply enough to test in a
/// model's hot path. A model may then skip operations whose result it knows exactly (cos 0 = 1,
/// sin 0 = 0): the same answer bit for bit, fewer operations. Specialised by the second-order
/// AD type of the MPC, whose derivative pass starts every step at heading 0 (control/dual2.hpp);
/// other AD types answer false (never skip).
template <typename T>
struct ConstantZeroTest {
  static bool Test(const T&) { return false; }
};
template <>
struct ConstantZeroTest<double> {
  static bool Test(double x) { return x == 0.0; }
};
template <typename T>
bool IsConstantZero(const T& x) {
  return ConstantZeroTest<T>::Test(x);
}

template <typename T>
T Atan(const T& x) {
  using std::atan2;
  if constexpr (UnivariateChain<T>::kAvailable) {
    // One chain-rule step: d/dx atan x = 1 / (1 + x^2), d2/dx2 = -2 x / (1 + x^2)^2.
    const double v = ValueOf(x), d = 1.0 / (1.0 + v * v);
    return UnivariateChain<T>::Apply(x, std::atan2(v, 1.0), d, -2.0 * v * d * d);
  } else {
    return atan2(x, T(1.0));
  }
}

/// C1 smoothstep on [0, 1]: 0 below 0, 1 above 1, 3s^2 - 2s^3 in between.
template <typename T>
T SmoothStep(const T& s) {
  if (ValueOf(s) <= 0.0) return T(0.0);
  if (ValueOf(s) >= 1.0) return T(1.0);
  return s * s * (3.0 - 2.0 * s);
}

}  // namespace safelane
