#pragma once
// Shards of a run split over processes or jobs (docs/scaling.md): shard I of N takes the items
// i with i mod N == I (episodes of a Monte-Carlo sweep, tracks of an evaluation), and the N shard
// files are checked as a set before they are merged. One mechanism for every sharded command.
#include <map>
#include <string>
#include <vector>

namespace safelane {

/// Shard I of N: the items i with i mod N == I (interleaved, so that every shard gets a
/// similar mix of the family and about the same run time).
struct ShardSpec {
  int index = 0;
  int count = 1;
  /// "I/N" with 0 <= I < N <= 100000; throws InvalidParameter(field) otherwise.
  static ShardSpec Parse(const std::string& text, const std::string& field = "--shard");
  bool Contains(int item) const { return item % count == index; }
  /// This shard's items among 0 .. items-1, ascending.
  std::vector<int> Episodes(int items) const;
  bool whole() const { return count == 1; }
  std::string ToString() const { return std::to_string(index) + "/" + std::to_string(count); }
};

/// The shard files given to a merge, checked as they are added: every file is shard I of the
/// same N, no I twice, and (Complete) none missing. Every problem is an InputError naming the
/// file. Whether the files belong to the same run (their identity) is the caller's check.
class ShardSet {
 public:
  /// Adds `file`, whose shard field reads `shard_text`; returns its spec.
  ShardSpec Add(const std::string& file, const std::string& shard_text);
  /// Throws when a shard of 0 .. N-1 has not been added.
  void CheckComplete() const;
  int count() const { return count_; }
  /// The first file added: what the others are compared with.
  const std::string& first_file() const { return first_file_; }

 private:
  std::map<int, std::string> files_;  ///< shard index -> file
  std::string first_file_;
  int count_ = 0;
};

}  // namespace safelane
