#pragma once
// Cheap process clock for Ipopt's own timing statistics (private; docs/mpc.md, "Ipopt's task
// timers").
//
// Ipopt 3.11 times each of its internal tasks (IpTimedTask.hpp) and reads getrusage(RUSAGE_SELF)
// twice at every Start and End of a task, dozens of times per iteration. On the project's 2-core
// virtual machines each call is a system call of a few microseconds: perf attributes 15-17 % of a
// default-problem solve to it, more than all of the model evaluation. Ipopt 3.14 can switch these
// timers off (option timing_statistics); 3.11, the Debian 12 version, cannot. So while a thread is
// inside an IpoptClockScope, the process's getrusage answers that thread's RUSAGE_SELF queries from
// the vDSO monotonic clock (user time = monotonic time, system time 0, other fields 0) without a
// system call. Ipopt uses these figures only for its timing statistics and its max_cpu_time test;
// the toolkit uses neither (max_cpu_time stays at Ipopt's 1e6 s; the MPC's time limit is its own
// wall-clock deadline) and measures solve and evaluation time itself with steady_clock. Outside a
// scope, on other threads and for RUSAGE_CHILDREN / RUSAGE_THREAD, getrusage is the kernel's.
// Only on Linux with glibc; elsewhere the scope does nothing.

namespace safelane::control_internal {

class IpoptClockScope {
 public:
  IpoptClockScope();
  ~IpoptClockScope();
  IpoptClockScope(const IpoptClockScope&) = delete;
  IpoptClockScope& operator=(const IpoptClockScope&) = delete;
  /// Whether this thread is inside a scope (for tests).
  static bool Active();
};

}  // namespace safelane::control_internal
