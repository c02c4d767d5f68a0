// See ipopt_clock.hpp for why the toolkit defines getrusage.
#include "control/ipopt_clock.hpp"

#include <cstring>
#include <ctime>

#if defined(__linux__) && defined(__GLIBC__) && defined(__LP64__)
#define SAFELANE_IPOPT_CLOCK 1
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace safelane::control_internal {
namespace {
thread_local int scope_depth = 0;
}  // namespace

IpoptClockScope::IpoptClockScope() { ++scope_depth; }
IpoptClockScope::~IpoptClockScope() { --scope_depth; }
bool IpoptClockScope::Active() { return scope_depth > 0; }

}  // namespace safelane::control_internal

#ifdef SAFELANE_IPOPT_CLOCK
// Interposes glibc's getrusage for the whole executable (the dynamic linker binds libipopt's
// reference to this definition, as it would an LD_PRELOADed one). Lives in the same object file
// as IpoptClockScope, so it is linked exactly when the MPC is.
extern "C" int getrusage(__rusage_who_t who, struct rusage* usage) noexcept {
  if (who == RUSAGE_SELF && usage != nullptr && safelane::control_internal::IpoptClockScope::Active()) {
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);  // vDSO: no system call
    std::memset(usage, 0, sizeof(*usage));
    usage->ru_utime.tv_sec = now.tv_sec;
    usage->ru_utime.tv_usec = now.tv_nsec / 1000;
    return 0;
  }
  return static_cast<int>(syscall(SYS_getrusage, who, usage));
}
#endif
