// Chooses, once per process, the build of the float LSTM inference (safelane/prediction/nn.hpp):
// the AVX2/FMA module (src/prediction/simd/) on a CPU with AVX2 and FMA, else the portable code
// compiled into the library. The default build targets plain x86-64 (SSE2) so that its results
// are the same on every machine; this keeps the one hot loop of the predictors fast anyway.
// SAFELANE_SIMD=generic forces the portable code (results then do not depend on the CPU).
#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "safelane/prediction/nn.hpp"

namespace safelane::nn::simd {

namespace {

struct Choice {
  LstmInferFloatFn fn = nullptr;
  std::string description;
};

std::string ExecutableDir() {
  std::vector<char> buf(4096);
  const ssize_t n = ::readlink("/proc/self/exe", buf.data(), buf.size() - 1);
  if (n <= 0) return {};
  std::string path(buf.data(), static_cast<std::size_t>(n));
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash);
}

Choice Choose() {
  Choice c;
  if (const char* env = std::getenv("SAFELANE_SIMD"); env && std::string(env) == "generic") {
    c.description = "portable (SAFELANE_SIMD=generic)";
    return c;
  }
#if defined(SAFELANE_SIMD_MODULE) && (defined(__x86_64__) || defined(__i386__))
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) {
    c.description = "portable (the CPU has no AVX2/FMA)";
    return c;
  }
  // Next to the executable as installed or in the build tree (bin/../lib/safelane), then the
  // install and build folders recorded at build time.
  std::vector<std::string> candidates;
  const std::string exe_dir = ExecutableDir();
  if (!exe_dir.empty()) candidates.push_back(exe_dir + "/../lib/safelane/" SAFELANE_SIMD_MODULE);
  candidates.push_back(SAFELANE_SIMD_INSTALL_DIR "/" SAFELANE_SIMD_MODULE);
  candidates.push_back(SAFELANE_SIMD_BUILD_DIR "/" SAFELANE_SIMD_MODULE);
  for (const std::string& path : candidates) {
    void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) continue;
    if (void* sym = ::dlsym(handle, "safelane_lstm_infer_f32")) {
      c.fn = reinterpret_cast<LstmInferFloatFn>(sym);
      c.description = "avx2+fma (" + path + ")";
      return c;  // the module stays loaded for the life of the process
    }
    ::dlclose(handle);
  }
  c.description = "portable (module " SAFELANE_SIMD_MODULE " not found)";
#else
  c.description = "portable (built without the AVX2 module)";
#endif
  return c;
}

const Choice& Chosen() {
  static const Choice c = Choose();
  return c;
}

}  // namespace

LstmInferFloatFn LstmInferFloatKernel() { return Chosen().fn; }
const std::string& InferenceKernelDescription() { return Chosen().description; }

}  // namespace safelane::nn::simd
