// On the shared NGSIM US-101 subset ($SAFELANE_SHARED_DATA/ngsim-us101-subset/tracks, which
// .ci/run sets): the reader, the protocol and the shipped models. Unset variable = a user's
// clone: skipped with a message. Set but missing data = failure.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "safelane/prediction/dataset.hpp"
#include "safelane/prediction/evaluation.hpp"
#include "safelane/prediction/predictors.hpp"
#include "support/shared_data.hpp"

using namespace safelane;

namespace {
const Dataset& Data(const std::string& dir) {
  static const Dataset d = LoadDataset(dir);
  return d;
}
}  // namespace

TEST_CASE("NGSIM subset: 296 tracks, lane changes, windows, split", "[integration][prediction]") {
  SAFELANE_REQUIRE_SHARED_SUBSET(dir, "/tracks");
  const Dataset& d = Data(dir);
  CHECK(d.tracks.size() == 296);
  long left = 0, right = 0, rows = 0;
  int split_count[3] = {0, 0, 0};
  for (const auto& t : d.tracks) {
    rows += static_cast<long>(t.samples.size());
    split_count[static_cast<int>(t.split)]++;
    for (const auto& c : t.changes) (c.direction == Manoeuvre::kLeft ? left : right)++;
  }
  INFO("left " << left << ", right " << right);
  // README: 369 changes (234 left, 135 right) in the full 370-vehicle upload with the same
  // rule; these 296 vehicles hold most of them. Bounds, not exact: a loose plausibility check.
  CHECK(left > 150);
  CHECK(left < 260);
  CHECK(right > 80);
  CHECK(right < 160);
  CHECK(rows > 80000);  // ~171,000 rows at 10 Hz -> ~85,000 at 5 Hz
  CHECK(split_count[0] == 207);
  CHECK(split_count[1] == 30);
  CHECK(split_count[2] == 59);
}

TEST_CASE("Shipped models load by name and beat constant velocity on the test split", "[integration][prediction]") {
  SAFELANE_REQUIRE_SHARED_SUBSET(dir, "/tracks");
  const Dataset& d = Data(dir);
  const auto cv = Evaluate(ConstantVelocityPredictor(), d, static_cast<int>(Split::kTest));
  for (const char* name : {"lstm-ngsim", "nio-ngsim", "intention-ngsim"}) {
    INFO(name);
    const auto p = MakePredictor(name);
    const auto r = Evaluate(*p, d, static_cast<int>(Split::kTest));
    REQUIRE(r.rmse_m.size() == 5);
    CHECK(r.rmse_m[4] < cv.rmse_m[4]);
    if (std::string(name) == "lstm-ngsim")
      for (int h = 0; h < 5; ++h) CHECK(r.rmse_m[h] < cv.rmse_m[h]);
  }
}
