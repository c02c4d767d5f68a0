#pragma once
// Lateral tyre force models, templated on the scalar (double or AutoDiff).
// Sign convention: a positive slip angle alpha gives a positive lateral force.
#include <cmath>

#include "safelane/dynamics/scalar.hpp"
#include "safelane/dynamics/vehicle_parameters.hpp"

namespace safelane {

enum class TyreModel {
  kLinear,   ///< F = C_alpha alpha
  kFiala,    ///< brush model with a parabolic pressure distribution (Fiala 1954; Pacejka 2012, sec. 3.2)
  kPacejka,  ///< Magic Formula (Pacejka & Bakker 1992)
};

const char* ToString(TyreModel m);
TyreModel TyreModelFromString(const std::string& name);  ///< "linear" | "fiala" | "pacejka"

/// A function of one variable with its first and second derivatives.
struct UnivariateValue {
  double f = 0.0, df = 0.0, d2f = 0.0;
};

/// The Magic Formula F = D Fz sin(phi), phi = C atan(u), u = x - E (x - atan x), x = B alpha,
/// with dF/dalpha and d2F/dalpha2 in closed form:
///   u' = B (1 - E x^2 / (1 + x^2)),  u'' = -2 E B^2 x / (1 + x^2)^2,
///   phi' = C u' / (1 + u^2),         phi'' = C u'' / (1 + u^2) - 2 C u u'^2 / (1 + u^2)^2,
///   F' = D Fz cos(phi) phi',         F'' = D Fz (cos(phi) phi'' - sin(phi) phi'^2).
inline UnivariateValue MagicFormulaWithDerivatives(double alpha, double load_N, const TyreParameters& p) {
  const double x = p.B * alpha;
  const double ix = 1.0 / (1.0 + x * x);
  const double u = x - p.E * (x - std::atan(x));
  const double du = p.B * (1.0 - p.E * x * x * ix);
  const double d2u = -2.0 * p.E * p.B * p.B * x * ix * ix;
  const double iu = 1.0 / (1.0 + u * u);
  const double phi = p.C * std::atan(u);
  const double dphi = p.C * du * iu;
  const double d2phi = p.C * d2u * iu - 2.0 * p.C * u * du * du * iu * iu;
  const double peak = p.D * load_N, sp = std::sin(phi), cp = std::cos(phi);
  return {peak * sp, peak * cp * dphi, peak * (cp * d2phi - sp * dphi * dphi)};
}

template <typename T>
T LateralTyreForce(TyreModel model, const T& alpha, double load_N, const TyreParameters& p) {
  using std::abs;
  using std::sin;
  using std::tan;
  const double c_alpha = p.CorneringStiffnessPerLoad() * load_N;
  switch (model) {
    case TyreModel::kLinear:
      return c_alpha * alpha;
    case TyreModel::kFiala: {
      // F = C t - C^2/(3 mu Fz) |t| t + C^3/(27 mu^2 Fz^2) t^3 with t = tan(alpha), until full
      // sliding at |t| = 3 mu Fz / C, where F = mu Fz sign(alpha) (C1 there).
      const double mu_fz = p.D * load_N;
      const T t = tan(alpha);
      if (std::abs(ValueOf(t)) >= 3.0 * mu_fz / c_alpha) return T(ValueOf(t) > 0 ? mu_fz : -mu_fz);
      return c_alpha * t - c_alpha * c_alpha / (3.0 * mu_fz) * abs(t) * t +
             c_alpha * c_alpha * c_alpha / (27.0 * mu_fz * mu_fz) * t * t * t;
    }
    case TyreModel::kPacejka:
    default: {
      if constexpr (UnivariateChain<T>::kAvailable) {
        const UnivariateValue m = MagicFormulaWithDerivatives(ValueOf(alpha), load_N, p);
        return UnivariateChain<T>::Apply(alpha, m.f, m.df, m.d2f);
      } else {
        const T ba = p.B * alpha;
        return p.D * load_N * sin(p.C * Atan(T(ba - p.E * (ba - Atan(ba)))));
      }
    }
  }
}

}  // namespace safelane
