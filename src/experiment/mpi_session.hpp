#pragma once
// MPI for the duration of one Monte-Carlo sweep: initialised only when the process was started
// by an MPI launcher with several processes, so that an ordinary single-process run never
// touches MPI. Without SAFELANE_WITH_MPI a launch with several processes is refused (every
// process would run the whole sweep).
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace safelane {

class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

  /// Rank 0's `failed` (it failed before the start) to every rank. The episodes themselves are
  /// dealt by rank 0 (SendWork), so the other ranks need no list of them.
  void ShareFailure(bool& failed);
  // Dealing episodes on demand (the Monte-Carlo's MPI mode): rank 0 sends episode indices to
  // the other ranks, they send their records back. Waiting polls with a millisecond's sleep:
  // a blocking MPI call would spin a core in Open MPI's progress engine, taking it from a rank
  // that runs episodes on a machine with no core to spare.
  /// Rank 0: episode `index` (or kNoMoreWork) to `rank`.
  void SendWork(int rank, int index) const;
  /// Another rank: the next index rank 0 sent, if one has arrived (no wait).
  bool TryReceiveWork(int& index) const;
  /// Another rank: waits for the next index.
  int WaitWork() const;
  /// Another rank: a finished episode's record to rank 0, sent while this rank runs its next
  /// episode (a blocking send of a record beyond the eager limit would spin in the progress
  /// engine until rank 0, busy with an episode of its own, receives it). The previous record's
  /// send is completed first.
  void SendRecord(const std::string& text);
  /// Another rank: completes the last record's send (before the rank leaves the sweep).
  void FinishSends();
  /// Rank 0: a record from any rank, if one has arrived (no wait); `from` is its rank.
  bool TryReceiveRecord(std::string& text, int& from) const;
  /// Rank 0: waits for the next record.
  void WaitRecord(std::string& text, int& from) const;
  static constexpr int kNoMoreWork = -1;

 private:
  struct PendingSend;  ///< the record being sent (MPI request and buffer)
  std::unique_ptr<PendingSend> pending_;
  bool active_ = false;
  bool failure_shared_ = false;
  int rank_ = 0, size_ = 1;
};

}  // namespace safelane
