#pragma once
// The process-wide Ipopt lock (private). Ipopt 3.11 with MUMPS is not thread-safe, not even
// with a mutex around each solve (TOOLCHAIN.md): whoever creates an IpoptApplication must hold
// this lock from before creating it until after destroying it. NonlinearMpc does; code that
// drives Ipopt directly (tests) must do the same.
#include <mutex>

namespace safelane::control_internal {

std::recursive_mutex& IpoptProcessMutex();

/// In a child process just forked (one thread, which will make its own controllers): makes the
/// lock a fresh, unlocked mutex. Held in the parent when it forked (a controller alive on any of
/// its threads, e.g. a Python safelane.Mpc), its copy would otherwise never be released in the
/// child. RunInWorkers calls it in every worker.
void ResetIpoptProcessMutexInForkedChild();

/// Ipopt's name of an ApplicationReturnStatus value.
const char* IpoptStatusName(int status);

}  // namespace safelane::control_internal
