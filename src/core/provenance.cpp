#include "safelane/core/provenance.hpp"

#include "safelane/core/version.hpp"

namespace safelane {

Provenance CurrentProvenance(const std::string& prediction_kernel) {
  const BuildInfo& b = GetBuildInfo();
  Provenance p;
  p.version = b.version;
  p.commit = b.commit;
  p.build_type = b.build_type;
  p.compiler = b.compiler;
  p.ipopt = b.ipopt_version;
  p.sundials = b.sundials_version;
  p.nlopt = b.nlopt_version;
  p.eigen = b.eigen_version;
  p.prediction_kernel = prediction_kernel;
  p.blas = LoadedBlasLibrary();
  p.machine = MachineDescription();
  return p;
}

}  // namespace safelane
