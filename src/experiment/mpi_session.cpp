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
constexpr int kTagRecord = 1, kTagWork = 3;

void PollPause() { std::this_thread::sleep_for(std::chrono::milliseconds(1)); }
#endif

}  // namespace

#ifdef SAFELANE_WITH_MPI
struct MpiSession::PendingSend {
  std::string text;
  MPI_Request request = MPI_REQUEST_NULL;
};
#else
struct MpiSession::PendingSend {};
#endif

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
void MpiSession::ShareFailure(bool& failed) {
  int flag = failed ? 1 : 0;
  SAFELANE_MPI(Bcast)(&flag, 1, MPI_INT, 0, MPI_COMM_WORLD);
  failed = flag != 0;
  failure_shared_ = failed;  // every rank knows: all can finalise normally
}

void MpiSession::SendWork(int rank, int index) const {
  SAFELANE_MPI(Send)(&index, 1, MPI_INT, rank, kTagWork, MPI_COMM_WORLD);
}

bool MpiSession::TryReceiveWork(int& index) const {
  int flag = 0;
  SAFELANE_MPI(Iprobe)(0, kTagWork, MPI_COMM_WORLD, &flag, MPI_STATUS_IGNORE);
  if (!flag) return false;
  SAFELANE_MPI(Recv)(&index, 1, MPI_INT, 0, kTagWork, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return true;
}

int MpiSession::WaitWork() const {
  int index = kNoMoreWork;
  while (!TryReceiveWork(index)) PollPause();
  return index;
}

void MpiSession::FinishSends() {
  if (!pending_ || pending_->request == MPI_REQUEST_NULL) return;
  for (int done = 0;;) {
    SAFELANE_MPI(Test)(&pending_->request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    PollPause();
  }
}

void MpiSession::SendRecord(const std::string& text) {
  FinishSends();
  if (!pending_) pending_ = std::make_unique<PendingSend>();
  pending_->text = text;
  SAFELANE_MPI(Isend)(pending_->text.data(), static_cast<int>(pending_->text.size()), MPI_CHAR, 0, kTagRecord,
                      MPI_COMM_WORLD, &pending_->request);
}

bool MpiSession::TryReceiveRecord(std::string& text, int& from) const {
  MPI_Status st;
  int flag = 0;
  SAFELANE_MPI(Iprobe)(MPI_ANY_SOURCE, kTagRecord, MPI_COMM_WORLD, &flag, &st);
  if (!flag) return false;
  int n = 0;
  SAFELANE_MPI(Get_count)(&st, MPI_CHAR, &n);
  text.assign(static_cast<std::size_t>(n), '\0');
  SAFELANE_MPI(Recv)(text.data(), n, MPI_CHAR, st.MPI_SOURCE, kTagRecord, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  from = st.MPI_SOURCE;
  return true;
}

void MpiSession::WaitRecord(std::string& text, int& from) const {
  while (!TryReceiveRecord(text, from)) PollPause();
}
#else
// Without MPI the session has one rank and these are never called (size() == 1).
void MpiSession::ShareFailure(bool&) { throw std::logic_error("MpiSession::ShareFailure without MPI"); }
void MpiSession::SendWork(int, int) const { throw std::logic_error("MpiSession without MPI"); }
bool MpiSession::TryReceiveWork(int&) const { throw std::logic_error("MpiSession without MPI"); }
int MpiSession::WaitWork() const { throw std::logic_error("MpiSession without MPI"); }
void MpiSession::SendRecord(const std::string&) { throw std::logic_error("MpiSession without MPI"); }
void MpiSession::FinishSends() {}
bool MpiSession::TryReceiveRecord(std::string&, int&) const { throw std::logic_error("MpiSession without MPI"); }
void MpiSession::WaitRecord(std::string&, int&) const { throw std::logic_error("MpiSession without MPI"); }
#endif

}  // namespace safelane
