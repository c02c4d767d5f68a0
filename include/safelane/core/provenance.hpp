#pragma once
// The provenance of a result: what built this binary and what ran it. Every result file of the
// toolkit (simulate, benchmarks, analyze, evaluate, data sets, trained models) records this one
// block under the key "provenance", with the same fields, so that a result can be traced to its
// build and compared with another (scripts/compare_results.py ignores it; a report refuses to
// mix commits).
#include <string>

#include "safelane/core/fields.hpp"

namespace safelane {

struct Provenance {
  std::string version;            ///< safelane's version (CMake project version)
  std::string commit;             ///< git commit of the source tree at build time, "+dirty" if modified
  std::string build_type;         ///< CMake build type
  std::string compiler;           ///< compiler id and version
  std::string ipopt;              ///< solver versions the binary was built against
  std::string sundials;
  std::string nlopt;
  std::string eigen;
  std::string prediction_kernel;  ///< build of the float LSTM inference the process uses (nn.hpp); empty in a program without predictors
  std::string blas;               ///< BLAS library under MUMPS (LoadedBlasLibrary): MPC timings depend on it
  std::string machine;            ///< hostname, CPU model, core count (MachineDescription)

  /// Every field by name, once (safelane/core/fields.hpp): the one list of the block's keys,
  /// which its writers (src/core/provenance_json.hpp, the examples) use.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("version", s.version);
    v("commit", s.commit);
    v("build_type", s.build_type);
    v("compiler", s.compiler);
    v("ipopt", s.ipopt);
    v("sundials", s.sundials);
    v("nlopt", s.nlopt);
    v("eigen", s.eigen);
    v("prediction_kernel", s.prediction_kernel);
    v("blas", s.blas);
    v("machine", s.machine);
  }
};

/// The provenance of this process. `prediction_kernel` is passed in because the choice of the
/// LSTM inference build belongs to the prediction module, above core
/// (nn::simd::InferenceKernelDescription()).
Provenance CurrentProvenance(const std::string& prediction_kernel);

}  // namespace safelane
