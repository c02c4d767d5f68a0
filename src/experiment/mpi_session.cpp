#include "experiment/mpi_session.hpp"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <thread>

#ifdef SAFELANE_WITH_MPI
#include <mpi.h>
// The profiling names (PMPI_*, part of the MPI standard) on purpose: Ipopt's sequential MUMPS
// (libdmumps_seq, linked before libmpi) exports dummy C symbols MPI_Init etc., which would
// otherwise be called instead of OpenMPI's. Only libmpi defines the PMPI_* names.
#define SAFELANE_MPI(fn) PMPI_##fn
#endif

namespace safelane {

namespace {

/// Launched by mpirun/mpiexec (OpenMPI, MPICH or a PMIx launcher) with more than one process?
int LauncherWorldSize() {
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"})
    if (const char* v = std::getenv(var)) return std::max(1, std::atoi(v));
  return std::getenv("PMIX_RANK") ? 2 : 1;
}

#ifdef SAFELANE_WITH_MPI
constexpr int kTagRecord = 1, kTagDone = 2;
#endif

}  // namespace

MpiSession::MpiSession() {
#ifdef SAFELANE_WITH_MPI
  if (LauncherWorldSize() > 1) {
    SAFELANE_MPI(Init)(nullptr, nullptr);
    active_ = true;
    SAFELANE_MPI(Comm_rank)(MPI_COMM_WORLD, &rank_);
    SAFELANE_MPI(Comm_size)(MPI_COMM_WORLD, &size_);
  }
#else
  if (LauncherWorldSize() > 1)
    throw std::runtime_error(
        "started by an MPI launcher with several processes, but this safelane was built without MPI "
        "(configure with -DSAFELANE_WITH_MPI=ON and Debian's libopenmpi-dev): every process would run the whole sweep");
#endif
}

MpiSession::~MpiSession() {
#ifdef SAFELANE_WITH_MPI
  if (!active_) return;
  // A failure in the middle of the sweep: peers may wait for this rank, so stop them all.
  if (std::uncaught_exceptions() > 0 && !failure_shared_) SAFELANE_MPI(Abort)(MPI_COMM_WORLD, 1);
  SAFELANE_MPI(Finalize)();
#endif
}

#ifdef SAFELANE_WITH_MPI
void MpiSession::Broadcast(std::vector<int>& todo, bool& failed) {
  int n = failed ? -1 : static_cast<int>(todo.size());
  SAFELANE_MPI(Bcast)(&n, 1, MPI_INT, 0, MPI_COMM_WORLD);
  failed = n < 0;
  failure_shared_ = failed;  // every rank knows: all can finalise normally
  if (failed) return;
  todo.resize(static_cast<std::size_t>(n));
  if (n > 0) SAFELANE_MPI(Bcast)(todo.data(), n, MPI_INT, 0, MPI_COMM_WORLD);
}

void MpiSession::Send(const std::string& text, bool done) const {
  SAFELANE_MPI(Send)(text.data(), static_cast<int>(text.size()), MPI_CHAR, 0, done ? kTagDone : kTagRecord,
                     MPI_COMM_WORLD);
}

void MpiSession::Receive(bool block, int& ranks_done, const std::function<void(const std::string&)>& on_record) const {
  while (ranks_done < size_ - 1) {
    MPI_Status st;
    int flag = 0;
    SAFELANE_MPI(Iprobe)(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (!flag && !block) return;
    if (!flag) {
      // Waiting for the other ranks: MPI_Probe would poll in a loop on a core (Open MPI's
      // progress engine spins), taking it from a rank that still runs episodes on a machine
      // with no core to spare. A millisecond's sleep between polls costs nothing against
      // episodes of seconds.
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    int n = 0;
    SAFELANE_MPI(Get_count)(&st, MPI_CHAR, &n);
    std::string buf(static_cast<std::size_t>(n), '\0');
    SAFELANE_MPI(Recv)(buf.data(), n, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (st.MPI_TAG == kTagDone)
      ++ranks_done;
    else
      on_record(buf);
  }
}
#else
// Without MPI the session has one rank and these are never called (size() == 1).
void MpiSession::Broadcast(std::vector<int>&, bool&) { throw std::logic_error("MpiSession::Broadcast without MPI"); }
void MpiSession::Send(const std::string&, bool) const { throw std::logic_error("MpiSession::Send without MPI"); }
void MpiSession::Receive(bool, int&, const std::function<void(const std::string&)>&) const {
  throw std::logic_error("MpiSession::Receive without MPI");
}
#endif

}  // namespace safelane
