#pragma once
// Readers for NGSIM vehicle trajectories (docs/data.md):
//  (a) the official export of the US DOT portal: one CSV for all locations, feet and ft/s,
//      columns Vehicle_ID, Frame_ID, ..., Local_X, Local_Y, v_length, v_Width, v_Vel, v_Acc,
//      Lane_ID, Preceding, Following, Space_Headway, Time_Headway, Location (any column order,
//      extra columns ignored), filtered by Location;
//  (b) the per-vehicle metric subset of ../shared/data/ngsim-us101-subset (one CSV per
//      vehicle, metres; no Lane_ID: the lane is recovered from local_x with configurable
//      boundaries).
// Both stream the file through a fixed-size buffer (memory bounded by the buffer, whatever
// the file size) and report a malformed line as InputError "file:line: why".
//
// Road frame (safelane's): x along the road = NGSIM Local_Y (front centre, direction of
// travel); y to the left = -Local_X (NGSIM Local_X grows to the right from the left edge of
// the section). NGSIM lane 1 is the leftmost lane; NgsimRecord::lane keeps NGSIM's numbering,
// so a lane change to a smaller lane number is a change to the left (+y).
#include <cstddef>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "safelane/core/geometry.hpp"

namespace safelane {

/// One row of either format, converted to SI units and the road frame.
struct NgsimRecord {
  int vehicle_id = 0;
  long frame = 0;            ///< NGSIM Frame_ID (0.1 s per frame)
  long long global_time_ms = -1;  ///< NGSIM Global_Time (epoch ms); -1 = not in the file
  double x_m = 0.0;          ///< along the road (NGSIM Local_Y), front centre
  double y_m = 0.0;          ///< to the left (-NGSIM Local_X)
  double speed_mps = 0.0;
  double accel_mps2 = 0.0;
  int lane = 0;              ///< NGSIM lane number (1 = leftmost); 0 = unknown
  int preceding_id = 0;      ///< leader id; 0 = none or not in the data
  int following_id = 0;      ///< follower id; 0 = none or not in the data
  double length_m = std::numeric_limits<double>::quiet_NaN();  ///< NaN = not in the data
  double width_m = std::numeric_limits<double>::quiet_NaN();   ///< NaN = not in the data
  double gap_m = std::numeric_limits<double>::quiet_NaN();     ///< front-to-front space headway; NaN = no leader
  double time_headway_s = std::numeric_limits<double>::quiet_NaN();  ///< NaN = no leader
};

/// What a read saw; malformed lines are listed (up to max_messages) when skipped.
struct ReadReport {
  long lines = 0;             ///< data lines read (without the header)
  long records = 0;           ///< records passed on
  long filtered = 0;          ///< lines of other locations
  long malformed = 0;         ///< lines skipped as malformed (only with skip_malformed)
  std::vector<std::string> messages;  ///< "file:line: why" of the first malformed lines
  std::size_t bytes = 0;      ///< bytes read
};

struct OfficialReaderOptions {
  /// Location to keep (case-insensitive: "us-101", "i-80", "lankershim", "peachtree"); empty = all.
  std::string location = "us-101";
  /// false: the first malformed line throws InputError; true: skip it and count it.
  bool skip_malformed = false;
  std::size_t max_messages = 20;
  std::size_t buffer_bytes = std::size_t(1) << 22;  ///< read buffer (the memory bound); 4 MiB
};

/// Lane boundaries of the metric subset, in NGSIM Local_X metres from the left edge; a
/// position left of the first boundary is lane 1. Defaults: the minima of the subset's lateral
/// histogram given in its README (12.5, 24.5, 35.5, 47.0, 58.5 ft).
struct SubsetReaderOptions {
  std::vector<double> lane_boundaries_local_x_m = {3.81, 7.47, 10.82, 14.33, 17.83};
  bool skip_malformed = false;
  std::size_t max_messages = 20;
  std::size_t buffer_bytes = std::size_t(1) << 20;
  void Validate(const std::string& prefix = "subset") const;
};

using NgsimRecordSink = std::function<void(const NgsimRecord&)>;

/// Streams the official export; calls `sink` for each record of the selected location.
ReadReport ReadOfficialNgsim(const std::string& path, const OfficialReaderOptions& options, const NgsimRecordSink& sink);
/// Streams one per-vehicle file of the metric subset.
ReadReport ReadSubsetFile(const std::string& path, const SubsetReaderOptions& options, const NgsimRecordSink& sink);
/// The *.csv files of a subset directory (or of its tracks/ folder when it holds none itself),
/// sorted by name; throws InputError if there are none.
std::vector<std::string> ListSubsetFiles(const std::string& dir);

/// Lane of a Local_X position with the given boundaries (1 = left of the first boundary).
int LaneFromLocalX(double local_x_m, const std::vector<double>& boundaries_m);

/// One vehicle's unbroken track (consecutive frames).
struct NgsimTrack {
  int vehicle_id = 0;
  VehicleGeometry geometry;  ///< from v_length/v_Width when known, else the default car
  std::vector<NgsimRecord> records;
};

/// Groups a record stream into tracks: a track ends when the vehicle id changes or a frame
/// is not the next one (a gap or a repeat starts a new track). Memory: one track.
class TrackAssembler {
 public:
  using TrackSink = std::function<void(NgsimTrack&&)>;
  explicit TrackAssembler(TrackSink sink, std::size_t min_records = 2) : sink_(std::move(sink)), min_records_(min_records) {}
  void Add(const NgsimRecord& r);
  void Finish();  ///< flushes the last track

 private:
  void Flush();
  TrackSink sink_;
  std::size_t min_records_;
  NgsimTrack current_;
};

/// Reads every track of a subset directory (296 files: about 171,000 records).
std::vector<NgsimTrack> ReadSubsetDirectory(const std::string& dir, const SubsetReaderOptions& options = {});
/// Reads every track of the selected location of an official export (all in memory).
std::vector<NgsimTrack> ReadOfficialTracks(const std::string& path, const OfficialReaderOptions& options = {});

}  // namespace safelane
