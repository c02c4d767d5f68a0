#include "experiment/shards.hpp"

#include <algorithm>

#include "safelane/core/error.hpp"

namespace safelane {

ShardSpec ShardSpec::Parse(const std::string& text, const std::string& field) {
  const std::size_t slash = text.find('/');
  auto number = [&](const std::string& s) {
    if (s.empty() || s.size() > 6 || !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; }))
      throw InvalidParameter(field, "expected I/N with integers 0 <= I < N, got '" + text + "'");
    return std::stoi(s);
  };
  if (slash == std::string::npos) throw InvalidParameter(field, "expected I/N (e.g. 0/4), got '" + text + "'");
  ShardSpec s;
  s.index = number(text.substr(0, slash));
  s.count = number(text.substr(slash + 1));
  if (s.count < 1 || s.count > 100000) throw InvalidParameter(field, "shard count N must be in [1, 100000], got '" + text + "'");
  if (s.index >= s.count) throw InvalidParameter(field, "shard index I must be < N, got '" + text + "'");
  return s;
}

std::vector<int> ShardSpec::Episodes(int items) const {
  std::vector<int> out;
  for (int i = index; i < items; i += count) out.push_back(i);
  return out;
}

ShardSpec ShardSet::Add(const std::string& file, const std::string& shard_text) {
  ShardSpec spec;
  try {
    spec = ShardSpec::Parse(shard_text, file + ": shard");
  } catch (const InvalidParameter& e) {
    throw InputError(file, 0, e.what());
  }
  if (first_file_.empty()) {
    first_file_ = file;
    count_ = spec.count;
  } else if (spec.count != count_) {
    throw InputError(file, 0, "is shard " + spec.ToString() + " but " + first_file_ + " is one of " +
                                  std::to_string(count_) + " shards");
  }
  if (files_.count(spec.index))
    throw InputError(file, 0, "shard " + spec.ToString() + " is given twice (also " + files_[spec.index] + ")");
  files_[spec.index] = file;
  return spec;
}

void ShardSet::CheckComplete() const {
  if (first_file_.empty()) throw InvalidParameter("SHARD", "no shard files given");
  for (int k = 0; k < count_; ++k)
    if (!files_.count(k))
      throw InputError(first_file_, 0, "shard " + std::to_string(k) + "/" + std::to_string(count_) + " is missing (" +
                                           std::to_string(files_.size()) + " of " + std::to_string(count_) +
                                           " shards given)");
}

}  // namespace safelane
