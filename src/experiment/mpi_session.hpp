#pragma once
// MPI for the duration of one Monte-Carlo sweep: initialised only when the process was started
// by an MPI launcher with several processes, so that an ordinary single-process run never
// touches MPI. Without SAFELANE_WITH_MPI a launch with several processes is refused (every
// process would run the whole sweep).
#include <functional>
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

  /// Rank 0's list (or `failed`: rank 0 failed before the start) to every rank.
  void Broadcast(std::vector<int>& todo, bool& failed);
  /// A record's text to rank 0, or (done) that this rank has sent all of its records.
  void Send(const std::string& text, bool done) const;
  /// Rank 0: receives records until every other rank said it is done (block) or none is waiting.
  void Receive(bool block, int& ranks_done, const std::function<void(const std::string&)>& on_record) const;

 private:
  bool active_ = false;
  bool failure_shared_ = false;
  int rank_ = 0, size_ = 1;
};

}  // namespace safelane
