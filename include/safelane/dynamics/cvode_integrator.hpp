#pragma once
// The plant integrator: SUNDIALS CVODE (Hindmarsh et al., ACM TOMS 31(3), 2005) with BDF or
// Adams-Moulton, dense direct linear solver and a finite-difference Jacobian. Every CVODE
// flag becomes a status and a message; exceptions from the right-hand side never cross CVODE
// (they are caught and reported as a failed right-hand side).
#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include "safelane/core/fields.hpp"

namespace safelane {

struct CvodeOptions {
  enum class Method { kBdf, kAdams };
  Method method = Method::kBdf;
  double relative_tolerance = 1e-8;
  double absolute_tolerance = 1e-9;
  long max_steps = 100000;          ///< per Integrate() call
  double max_step_s = 0.0;          ///< 0 = no limit
  void Validate(const std::string& prefix = "cvode") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v.Enum("method", s.method,
           FieldEnumNames<CvodeOptions::Method>{{"bdf", CvodeOptions::Method::kBdf}, {"adams", CvodeOptions::Method::kAdams}});
    v("relative_tolerance", s.relative_tolerance);
    v("absolute_tolerance", s.absolute_tolerance);
    v("max_steps", s.max_steps);
    v("max_step_s", s.max_step_s);
  }
};

struct CvodeResult {
  bool ok = false;
  int flag = 0;               ///< the CVODE return flag (CV_SUCCESS = 0)
  std::string message;        ///< CVODE's flag name and what it means
  double t_reached_s = 0.0;   ///< where integration stopped
  long steps = 0;             ///< internal steps taken (cumulative)
  long rhs_evaluations = 0;   ///< right-hand side calls (cumulative)
};

/// Right-hand side x' = f(t, x); throwing is allowed and becomes a failed result.
using OdeRhs = std::function<void(double t_s, const Eigen::VectorXd& x, Eigen::VectorXd& xdot)>;

class CvodeIntegrator {
 public:
  CvodeIntegrator(int dimension, OdeRhs rhs, const CvodeOptions& options = {});
  ~CvodeIntegrator();
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  /// (Re)starts the integration at (t0, x0): call it after a discontinuity (a new input).
  void Reset(double t0_s, const Eigen::VectorXd& x0);
  /// Integrates from the current time to t1 and returns the state there in x.
  CvodeResult Integrate(double t1_s, Eigen::VectorXd& x);
  double time_s() const;
  int dimension() const { return dimension_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int dimension_;
};

/// Human-readable meaning of a CVODE return flag.
std::string CvodeFlagMessage(int flag);

/// Integrates model.Derivative(x, u) with u held constant from 0 to duration_s with CVODE.
template <typename Model>
CvodeResult IntegrateModel(const Model& model, typename Model::template State<double>& x,
                           const typename Model::template Input<double>& u, double duration_s,
                           const CvodeOptions& options = {}) {
  CvodeIntegrator integ(
      Model::kStates,
      [&](double, const Eigen::VectorXd& xs, Eigen::VectorXd& xdot) {
        xdot = model.template Derivative<double>(xs, u);
      },
      options);
  Eigen::VectorXd xv = x;
  integ.Reset(0.0, xv);
  CvodeResult res = integ.Integrate(duration_s, xv);
  x = xv;
  return res;
}

}  // namespace safelane
