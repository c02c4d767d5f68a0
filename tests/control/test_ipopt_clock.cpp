// The cheap clock for Ipopt's task timers (src/control/ipopt_clock.hpp): getrusage answers
// RUSAGE_SELF from the monotonic clock only on a thread inside an IpoptClockScope, and is the
// kernel's everywhere else.
#include <catch2/catch.hpp>

#include <thread>

#include "control/ipopt_clock.hpp"
#include "control/nmpc_problems.hpp"

#if defined(__linux__) && defined(__GLIBC__) && defined(__LP64__)
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <ctime>

using safelane::control_internal::IpoptClockScope;

namespace {

double Seconds(const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); }

double MonotonicSeconds() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// The kernel always reports a resident set of a running process (the stand-in reports 0).
bool LooksLikeKernelFigures(const rusage& u) { return u.ru_maxrss > 0; }

}  // namespace

TEST_CASE("getrusage outside a scope is the kernel's", "[control][ipopt_clock]") {
  REQUIRE_FALSE(IpoptClockScope::Active());
  rusage before{}, ours{}, kernel{};
  REQUIRE(syscall(SYS_getrusage, RUSAGE_SELF, &before) == 0);
  REQUIRE(getrusage(RUSAGE_SELF, &ours) == 0);
  REQUIRE(syscall(SYS_getrusage, RUSAGE_SELF, &kernel) == 0);
  CHECK(LooksLikeKernelFigures(ours));
  // The peak resident set only grows, and may between two calls (it did under ASan): the
  // interposed reading must lie between the kernel's readings just before and just after.
  CHECK(before.ru_maxrss <= ours.ru_maxrss);
  CHECK(ours.ru_maxrss <= kernel.ru_maxrss);
  // CPU time only grows, and this process has run for far less than the monotonic clock's age.
  CHECK(Seconds(ours.ru_utime) <= Seconds(kernel.ru_utime));
  CHECK(Seconds(kernel.ru_utime) < MonotonicSeconds());
}

TEST_CASE("getrusage inside a scope answers RUSAGE_SELF from the monotonic clock", "[control][ipopt_clock]") {
  // The clock is read between the two readings here; 1 us is timeval's resolution.
  constexpr double kResolution_s = 1e-6;
  const IpoptClockScope scope;
  REQUIRE(IpoptClockScope::Active());
  const double before = MonotonicSeconds();
  rusage u{};
  u.ru_maxrss = 12345;
  REQUIRE(getrusage(RUSAGE_SELF, &u) == 0);
  const double after = MonotonicSeconds();
  CHECK(Seconds(u.ru_utime) >= before - kResolution_s);
  CHECK(Seconds(u.ru_utime) <= after + kResolution_s);
  CHECK(Seconds(u.ru_stime) == 0.0);
  CHECK(u.ru_maxrss == 0);

  SECTION("RUSAGE_CHILDREN and RUSAGE_THREAD still go to the kernel") {
    rusage t{};
    REQUIRE(getrusage(RUSAGE_THREAD, &t) == 0);
    CHECK(LooksLikeKernelFigures(t));
    rusage c{};
    REQUIRE(getrusage(RUSAGE_CHILDREN, &c) == 0);
    rusage kc{};
    REQUIRE(syscall(SYS_getrusage, RUSAGE_CHILDREN, &kc) == 0);
    CHECK(c.ru_maxrss == kc.ru_maxrss);
  }
  SECTION("another thread is not affected") {
    bool other_active = true;
    rusage o{};
    std::thread([&] {
      other_active = IpoptClockScope::Active();
      getrusage(RUSAGE_SELF, &o);
    }).join();
    CHECK_FALSE(other_active);
    CHECK(LooksLikeKernelFigures(o));
  }
  SECTION("scopes nest") {
    { const IpoptClockScope inner; }
    CHECK(IpoptClockScope::Active());
  }
}

TEST_CASE("an MPC solve leaves no scope behind", "[control][ipopt_clock]") {
  safelane::MpcScenario sc = safelane::NmpcReferenceScenario();
  auto mpc = safelane::MakeMpc(sc, sc.settings);
  const safelane::MpcSolution sol = mpc->Solve(0.0, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles);
  CHECK(safelane::IsSolved(sol.stats.status));
  CHECK_FALSE(IpoptClockScope::Active());
  rusage u{};
  REQUIRE(getrusage(RUSAGE_SELF, &u) == 0);
  CHECK(LooksLikeKernelFigures(u));
}
#endif
