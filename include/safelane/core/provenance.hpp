#pragma once
// The provenance of a result: what built this binary and what ran it. Every result file of the
// toolkit (simulate, benchmarks, analyze, evaluate, data sets, trained models) records this one
// block under the key "provenance", with the same fields, so that a result can be traced to its
// build and compared with another (scripts/compare_results.py ignores it; a report refuses to
// mix commits).
#include <string>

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
};

/// The provenance of this process. `prediction_kernel` is passed in because the choice of the
/// LSTM inference build belongs to the prediction module, above core
/// (nn::simd::InferenceKernelDescription()).
Provenance CurrentProvenance(const std::string& prediction_kernel);

/// Calls visit(key, value) for every field: the one list
/// of the block's keys, which its writers (src/core/provenance_json.hpp, the examples) use.
template <typename Visitor>
void VisitFields(const Provenance& p, Visitor&& visit) {
  visit("version", p.version);
  visit("commit", p.commit);
  visit("build_type", p.build_type);
  visit("compiler", p.compiler);
  visit("ipopt", p.ipopt);
  visit("sundials", p.sundials);
  visit("nlopt", p.nlopt);
  visit("eigen", p.eigen);
  visit("prediction_kernel", p.prediction_kernel);
  visit("blas", p.blas);
  visit("machine", p.machine);
}

}  // namespace safelane
