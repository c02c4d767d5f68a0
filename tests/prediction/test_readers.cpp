// Readers of both NGSIM formats on hand-made fixtures (tests/prediction/data): units, road
// frame, location filter, no-leader conventions, lanes from local_x, malformed lines reported
// with file and line, and bounded-buffer streaming.
#include <catch2/catch.hpp>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "safelane/core/error.hpp"
#include "safelane/prediction/ngsim.hpp"

using namespace safelane;

namespace {
const std::string kData = SAFELANE_TEST_DATA_DIR;
constexpr double kFoot_m = 0.3048;
// Fixture values are written with 3 decimals; conversions are exact up to double rounding.
constexpr double kExact = 1e-12;

std::vector<NgsimRecord> ReadOfficial(const std::string& file, OfficialReaderOptions o, ReadReport* rep = nullptr) {
  std::vector<NgsimRecord> out;
  const ReadReport r = ReadOfficialNgsim(kData + "/" + file, o, [&](const NgsimRecord& x) { out.push_back(x); });
  if (rep) *rep = r;
  return out;
}
}  // namespace

TEST_CASE("Official NGSIM reader: feet to metres, road frame, location filter", "[unit][prediction]") {
  ReadReport rep;
  const auto recs = ReadOfficial("official_small.csv", {}, &rep);
  REQUIRE(recs.size() == 3);
  CHECK(rep.lines == 5);
  CHECK(rep.filtered == 2);
  const NgsimRecord& r = recs[0];
  CHECK(r.vehicle_id == 7);
  CHECK(r.frame == 100);
  CHECK(r.x_m == Approx(100.0 * kFoot_m).epsilon(kExact));
  CHECK(r.y_m == Approx(-12.0 * kFoot_m).epsilon(kExact));  // y to the left = -Local_X
  CHECK(r.speed_mps == Approx(30.0 * kFoot_m).epsilon(kExact));
  CHECK(r.accel_mps2 == Approx(1.0 * kFoot_m).epsilon(kExact));
  CHECK(r.length_m == Approx(15.0 * kFoot_m).epsilon(kExact));
  CHECK(r.width_m == Approx(6.0 * kFoot_m).epsilon(kExact));
  CHECK(r.lane == 2);
  CHECK(r.preceding_id == 5);
  CHECK(r.following_id == 9);
  CHECK(r.gap_m == Approx(50.0 * kFoot_m).epsilon(kExact));
  CHECK(r.time_headway_s == Approx(1.67));
  // No leader: Preceding 0, Space_Headway 0, Time_Headway 9999.99 -> NaN
  CHECK(recs[2].preceding_id == 0);
  CHECK(std::isnan(recs[2].gap_m));
  CHECK(std::isnan(recs[2].time_headway_s));

  OfficialReaderOptions all;
  all.location = "";
  CHECK(ReadOfficial("official_small.csv", all).size() == 5);
  OfficialReaderOptions i80;
  i80.location = "I-80";  // case-insensitive
  const auto other = ReadOfficial("official_small.csv", i80);
  REQUIRE(other.size() == 2);
  CHECK(other[0].vehicle_id == 8);
}

TEST_CASE("Official NGSIM reader reports malformed lines with file and line", "[unit][prediction]") {
  try {
    ReadOfficial("official_malformed.csv", {});
    FAIL("no error for a malformed line");
  } catch (const InputError& e) {
    CHECK(e.line() == 4);
    CHECK_THAT(e.what(), Catch::Contains("official_malformed.csv:4") && Catch::Contains("Local_Y"));
  }
  OfficialReaderOptions skip;
  skip.skip_malformed = true;
  ReadReport rep;
  const auto recs = ReadOfficial("official_malformed.csv", skip, &rep);
  CHECK(recs.size() == 2);
  CHECK(rep.malformed == 2);
  REQUIRE(rep.messages.size() == 2);
  CHECK_THAT(rep.messages[1], Catch::Contains(":5:") && Catch::Contains("expected 19 fields, found 18"));
  CHECK_THROWS_AS(ReadOfficial("does_not_exist.csv", {}), InputError);
}

TEST_CASE("Readers stream through a small buffer with the same result", "[unit][prediction]") {
  OfficialReaderOptions tiny;
  tiny.buffer_bytes = 4096;  // the minimum: the fixture's lines still fit
  const auto a = ReadOfficial("official_small.csv", {});
  const auto b = ReadOfficial("official_small.csv", tiny);
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) CHECK(a[i].x_m == b[i].x_m);
}

TEST_CASE("Subset reader: metres, lanes from local_x, empty optional fields", "[unit][prediction]") {
  std::vector<NgsimRecord> recs;
  const ReadReport rep = ReadSubsetFile(kData + "/subset/1002.csv", {}, [&](const NgsimRecord& r) { recs.push_back(r); });
  REQUIRE(recs.size() == 3);
  CHECK(rep.records == 3);
  CHECK(recs[0].vehicle_id == 1002);
  CHECK(recs[0].frame == 2463);
  CHECK(recs[0].x_m == Approx(12.4035396));
  CHECK(recs[0].y_m == Approx(-15.387618));
  CHECK(recs[0].speed_mps == Approx(11.490984));
  CHECK(recs[0].lane == 5);  // 14.33 <= 15.39 < 17.83
  CHECK(recs[2].lane == 1);  // 3.5 < 3.81
  CHECK(recs[0].gap_m == Approx(14.935812));
  CHECK(std::isnan(recs[2].gap_m));           // Space_Headway 0 = no leader
  CHECK(std::isnan(recs[2].time_headway_s));  // 9999.99 = no leader
  CHECK(std::isnan(recs[0].length_m));        // not in this format

  SubsetReaderOptions custom;
  custom.lane_boundaries_local_x_m = {16.0};
  recs.clear();
  ReadSubsetFile(kData + "/subset/1002.csv", custom, [&](const NgsimRecord& r) { recs.push_back(r); });
  CHECK(recs[0].lane == 1);
  SubsetReaderOptions bad;
  bad.lane_boundaries_local_x_m = {5.0, 4.0};
  CHECK_THROWS_AS(bad.Validate(), InvalidParameter);

  const auto tracks = ReadSubsetDirectory(kData + "/subset");
  REQUIRE(tracks.size() == 1);
  CHECK(tracks[0].records.size() == 3);
}

TEST_CASE("Subset reader reports malformed lines with file and line", "[unit][prediction]") {
  const std::string file = kData + "/subset_malformed/1003.csv";
  try {
    ReadSubsetFile(file, {}, [](const NgsimRecord&) {});
    FAIL("no error for a malformed line");
  } catch (const InputError& e) {
    CHECK(e.line() == 3);
    CHECK_THAT(e.what(), Catch::Contains("1003.csv:3"));
  }
  CHECK(LaneFromLocalX(3.80, {3.81, 7.47}) == 1);
  CHECK(LaneFromLocalX(3.81, {3.81, 7.47}) == 2);
  CHECK(LaneFromLocalX(9.0, {3.81, 7.47}) == 3);
  CHECK_THROWS_AS(ListSubsetFiles(kData + "/no_such_dir"), InputError);
}

TEST_CASE("A subset directory may be given by its root, the folder holding tracks/", "[unit][prediction]") {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / ("safelane-subset-root-" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "tracks");
  CHECK_THROWS_WITH(ListSubsetFiles(root.string()), Catch::Contains("no .csv track files"));  // tracks/ empty
  fs::copy_file(kData + "/subset/1002.csv", root / "tracks" / "1002.csv");
  const std::vector<std::string> files = ListSubsetFiles(root.string());
  REQUIRE(files.size() == 1);
  CHECK(fs::path(files[0]) == root / "tracks" / "1002.csv");
  CHECK(ReadSubsetDirectory(root.string()).size() == 1);
  fs::remove_all(root);
}

TEST_CASE("Track assembler splits on a new vehicle or a frame gap", "[unit][prediction]") {
  std::vector<NgsimTrack> tracks;
  TrackAssembler a([&](NgsimTrack&& t) { tracks.push_back(std::move(t)); }, 1);
  auto rec = [](int id, long frame) {
    NgsimRecord r;
    r.vehicle_id = id;
    r.frame = frame;
    return r;
  };
  for (long f : {1, 2, 3, 5, 6}) a.Add(rec(1, f));
  a.Add(rec(2, 7));
  a.Finish();
  REQUIRE(tracks.size() == 3);
  CHECK(tracks[0].records.size() == 3);
  CHECK(tracks[1].records.size() == 2);
  CHECK(tracks[2].vehicle_id == 2);
}
