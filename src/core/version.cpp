#include "safelane/core/version.hpp"

#include <dlfcn.h>

#include <Eigen/Core>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <unistd.h>

namespace safelane {
namespace detail {
extern const char* const kGitCommit;  // generated at build time (cmake/WriteCommit.cmake)
}

namespace {
#define SAFELANE_STR2(x) #x
#define SAFELANE_STR(x) SAFELANE_STR2(x)
std::string Compiler() {
#if defined(__clang__)
  return "clang " __clang_version__;
#elif defined(__GNUC__)
  return "g++ " SAFELANE_STR(__GNUC__) "." SAFELANE_STR(__GNUC_MINOR__) "." SAFELANE_STR(__GNUC_PATCHLEVEL__);
#else
  return "unknown";
#endif
}
}  // namespace

const BuildInfo& GetBuildInfo() {
  static const BuildInfo info = [] {
    BuildInfo b;
    b.version = SAFELANE_VERSION_STRING;
    b.commit = detail::kGitCommit;
    b.compiler = Compiler();
    b.build_type = SAFELANE_BUILD_TYPE;
    b.ipopt_version = SAFELANE_IPOPT_VERSION;
    b.sundials_version = SAFELANE_SUNDIALS_VERSION;
    b.nlopt_version = SAFELANE_NLOPT_VERSION;
    b.eigen_version = SAFELANE_STR(EIGEN_WORLD_VERSION) "." SAFELANE_STR(EIGEN_MAJOR_VERSION) "." SAFELANE_STR(EIGEN_MINOR_VERSION);
    return b;
  }();
  return info;
}

std::string MachineDescription() {
  char host[256] = {0};
  if (gethostname(host, sizeof(host) - 1) != 0) host[0] = '\0';
  std::string cpu = "unknown cpu";
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) cpu = line.substr(colon + 2);
      break;
    }
  }
  std::ostringstream os;
  os << (host[0] ? host : "unknown-host") << ", " << cpu << ", " << std::thread::hardware_concurrency() << " cores";
  return os.str();
}

std::string LoadedBlasLibrary() {
  // The library that the process's global symbol lookup gives for dgemm_, as MUMPS' calls
  // resolve: with Debian's alternatives both the reference BLAS and OpenBLAS (through the
  // liblapack.so.3 alternative) can be loaded at once, so the maps alone do not tell.
  void* dgemm = ::dlsym(RTLD_DEFAULT, "dgemm_");
  Dl_info info{};
  if (dgemm == nullptr || ::dladdr(dgemm, &info) == 0 || info.dli_fname == nullptr) return "none loaded";
  std::error_code ec;
  const std::filesystem::path real = std::filesystem::canonical(info.dli_fname, ec);  // through the alternative's links
  return ec ? std::string(info.dli_fname) : real.string();
}

}  // namespace safelane
