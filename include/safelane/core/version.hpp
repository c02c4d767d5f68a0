#pragma once
// What built this binary: recorded with every result file so that a result can be reproduced.
#include <string>

namespace safelane {

struct BuildInfo {
  std::string version;           ///< safelane's version (CMake project version)
  std::string commit;            ///< git commit of the source tree at build time, "+dirty" if modified
  std::string compiler;          ///< compiler id and version
  std::string build_type;        ///< CMake build type
  std::string ipopt_version;
  std::string sundials_version;
  std::string nlopt_version;
  std::string eigen_version;
};

const BuildInfo& GetBuildInfo();
/// Hostname, CPU model and core count of the machine running this process.
std::string MachineDescription();
/// The BLAS library that this process's calls to dgemm_ reach (MUMPS' under Ipopt; on Debian
/// the file behind the libblas.so.3 alternative), symbolic links resolved; "none loaded" if none.
/// MPC timings depend on it: OpenBLAS is slower than the reference BLAS on MUMPS' small fronts
/// (docs/mpc.md).
std::string LoadedBlasLibrary();

}  // namespace safelane
