#pragma once
// Second-order forward-mode automatic differentiation: a scalar carrying its value, its
// gradient and its (symmetric, packed lower-triangular) Hessian with respect to N variables.
// One pass of a templated model on Dual2<N> gives exact first and second derivatives of
// every output; this is the "nested forward AD" of the MPC's Hessian of the Lagrangian, with
// the symmetric Hessian stored once (N (N+1) / 2 entries) and no heap allocation, which makes
// it several times cheaper than nesting Eigen's AutoDiffScalar. Private to the control module.
#include <Eigen/Core>
#include <cmath>

#include "safelane/dynamics/scalar.hpp"

namespace safelane::control_internal {

template <int N>
struct Dual2 {
  static constexpr int kHess = N * (N + 1) / 2;
  double v = 0.0;
  double g[N];
  double h[kHess];  ///< h[i (i + 1) / 2 + j] = d2 / dz_i dz_j for j <= i

  Dual2() : v(0.0) { Clear(); }
  struct Uninitialised {};
  /// For results whose every entry the caller writes (skips zeroing 1 + N + N (N+1)/2 doubles).
  explicit Dual2(Uninitialised) {}
  Dual2(double x) : v(x) { Clear(); }  // NOLINT: implicit, so models can write T(0.0) and mix doubles
  static Dual2 Variable(double x, int i) {
    Dual2 d(x);
    d.g[i] = 1.0;
    return d;
  }
  double value() const { return v; }
  bool IsConstant() const {
    for (int i = 0; i < N; ++i)
      if (g[i] != 0.0) return false;
    for (int i = 0; i < kHess; ++i)
      if (h[i] != 0.0) return false;
    return true;
  }
  void Clear() {
    for (int i = 0; i < N; ++i) g[i] = 0.0;
    for (int i = 0; i < kHess; ++i) h[i] = 0.0;
  }
  static constexpr int Index(int i, int j) { return i >= j ? i * (i + 1) / 2 + j : j * (j + 1) / 2 + i; }
  double Hessian(int i, int j) const { return h[Index(i, j)]; }

  Dual2& operator+=(const Dual2& b) {
    v += b.v;
    for (int i = 0; i < N; ++i) g[i] += b.g[i];
    for (int i = 0; i < kHess; ++i) h[i] += b.h[i];
    return *this;
  }
  Dual2& operator-=(const Dual2& b) {
    v -= b.v;
    for (int i = 0; i < N; ++i) g[i] -= b.g[i];
    for (int i = 0; i < kHess; ++i) h[i] -= b.h[i];
    return *this;
  }
  Dual2& operator+=(double b) {
    v += b;
    return *this;
  }
  Dual2& operator-=(double b) {
    v -= b;
    return *this;
  }
  Dual2& operator*=(double s) {
    v *= s;
    for (int i = 0; i < N; ++i) g[i] *= s;
    for (int i = 0; i < kHess; ++i) h[i] *= s;
    return *this;
  }
  Dual2& operator*=(const Dual2& b) { return *this = *this * b; }
  Dual2& operator/=(double s) { return *this *= (1.0 / s); }
  Dual2& operator/=(const Dual2& b) { return *this = *this / b; }

  friend Dual2 operator+(Dual2 a, const Dual2& b) { return a += b; }
  friend Dual2 operator-(Dual2 a, const Dual2& b) { return a -= b; }
  friend Dual2 operator+(Dual2 a, double b) { return a += b; }
  friend Dual2 operator+(double b, Dual2 a) { return a += b; }
  friend Dual2 operator-(Dual2 a, double b) { return a -= b; }
  friend Dual2 operator-(double b, const Dual2& a) {
    Dual2 r = -a;
    r.v += b;
    return r;
  }
  friend Dual2 operator-(const Dual2& a) {
    Dual2 r{Uninitialised{}};
    r.v = -a.v;
    for (int i = 0; i < N; ++i) r.g[i] = -a.g[i];
    for (int i = 0; i < kHess; ++i) r.h[i] = -a.h[i];
    return r;
  }
  friend Dual2 operator+(const Dual2& a) { return a; }
  friend Dual2 operator*(Dual2 a, double s) { return a *= s; }
  friend Dual2 operator*(double s, Dual2 a) { return a *= s; }
  friend Dual2 operator/(Dual2 a, double s) { return a *= (1.0 / s); }
  friend Dual2 operator*(const Dual2& a, const Dual2& b) {
    Dual2 r{Uninitialised{}};
    r.v = a.v * b.v;
    for (int i = 0; i < N; ++i) r.g[i] = a.v * b.g[i] + b.v * a.g[i];
    for (int i = 0, k = 0; i < N; ++i)
      for (int j = 0; j <= i; ++j, ++k) r.h[k] = a.v * b.h[k] + b.v * a.h[k] + a.g[i] * b.g[j] + a.g[j] * b.g[i];
    return r;
  }
  /// f(a) by the chain rule, given f, f' and f'' at a.v.
  friend Dual2 Chain(const Dual2& a, double f, double df, double d2f) {
    Dual2 r{Uninitialised{}};
    r.v = f;
    for (int i = 0; i < N; ++i) r.g[i] = df * a.g[i];
    for (int i = 0, k = 0; i < N; ++i)
      for (int j = 0; j <= i; ++j, ++k) r.h[k] = df * a.h[k] + d2f * a.g[i] * a.g[j];
    return r;
  }
  friend Dual2 operator/(const Dual2& a, const Dual2& b) {
    const double inv = 1.0 / b.v;
    return a * Chain(b, inv, -inv * inv, 2.0 * inv * inv * inv);
  }
  friend Dual2 operator/(double a, const Dual2& b) {
    const double inv = 1.0 / b.v;
    return Chain(b, a * inv, -a * inv * inv, 2.0 * a * inv * inv * inv);
  }

  friend Dual2 sin(const Dual2& a) {
    const double s = std::sin(a.v), c = std::cos(a.v);
    return Chain(a, s, c, -s);
  }
  friend Dual2 cos(const Dual2& a) {
    const double s = std::sin(a.v), c = std::cos(a.v);
    return Chain(a, c, -s, -c);
  }
  friend Dual2 tan(const Dual2& a) {
    const double t = std::tan(a.v), d = 1.0 + t * t;
    return Chain(a, t, d, 2.0 * t * d);
  }
  friend Dual2 atan(const Dual2& a) {
    const double d = 1.0 / (1.0 + a.v * a.v);
    return Chain(a, std::atan(a.v), d, -2.0 * a.v * d * d);
  }
  /// atan2(y, x) = atan(y / x) up to a constant branch offset: same derivatives for x != 0.
  friend Dual2 atan2(const Dual2& y, const Dual2& x) {
    // Atan(y) = atan2(y, 1): with a constant x, skip the division (the models' hot path).
    const Dual2 q = x.IsConstant() ? y * (1.0 / x.v) : y / x;
    const double d = 1.0 / (1.0 + q.v * q.v);
    return Chain(q, std::atan2(y.v, x.v), d, -2.0 * q.v * d * d);  // one libm call, not atan then atan2
  }
  friend Dual2 sqrt(const Dual2& a) {
    const double s = std::sqrt(a.v);
    return Chain(a, s, 0.5 / s, -0.25 / (s * a.v));
  }
  friend Dual2 exp(const Dual2& a) {
    const double e = std::exp(a.v);
    return Chain(a, e, e, e);
  }
  friend Dual2 log(const Dual2& a) { return Chain(a, std::log(a.v), 1.0 / a.v, -1.0 / (a.v * a.v)); }
  friend Dual2 tanh(const Dual2& a) {
    const double t = std::tanh(a.v), d = 1.0 - t * t;
    return Chain(a, t, d, -2.0 * t * d);
  }
  friend Dual2 abs(const Dual2& a) { return a.v < 0.0 ? -a : a; }

  friend bool operator<(const Dual2& a, const Dual2& b) { return a.v < b.v; }
  friend bool operator>(const Dual2& a, const Dual2& b) { return a.v > b.v; }
  friend bool operator<=(const Dual2& a, const Dual2& b) { return a.v <= b.v; }
  friend bool operator>=(const Dual2& a, const Dual2& b) { return a.v >= b.v; }
};

}  // namespace safelane::control_internal

namespace safelane {
/// Dual2 applies a univariate function from its value and derivatives (scalar.hpp).
template <int N>
struct UnivariateChain<control_internal::Dual2<N>> {
  static constexpr bool kAvailable = true;
  static control_internal::Dual2<N> Apply(const control_internal::Dual2<N>& a, double f, double df, double d2f) {
    return Chain(a, f, df, d2f);
  }
};
/// Dual2 is the constant 0 when its value, gradient and Hessian all are.
template <int N>
struct ConstantZeroTest<control_internal::Dual2<N>> {
  static bool Test(const control_internal::Dual2<N>& a) { return a.v == 0.0 && a.IsConstant(); }
};
}  // namespace safelane

namespace Eigen {
template <int N>
struct NumTraits<safelane::control_internal::Dual2<N>> : GenericNumTraits<double> {
  using Real = safelane::control_internal::Dual2<N>;
  using NonInteger = Real;
  using Nested = Real;
  using Literal = Real;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 1,
    AddCost = N * (N + 3) / 2,
    MulCost = 2 * N * (N + 3) / 2,
  };
};
template <int N, typename BinaryOp>
struct ScalarBinaryOpTraits<safelane::control_internal::Dual2<N>, double, BinaryOp> {
  using ReturnType = safelane::control_internal::Dual2<N>;
};
template <int N, typename BinaryOp>
struct ScalarBinaryOpTraits<double, safelane::control_internal::Dual2<N>, BinaryOp> {
  using ReturnType = safelane::control_internal::Dual2<N>;
};
}  // namespace Eigen
