#include "safelane/prediction/ngsim.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string_view>

#include "safelane/core/error.hpp"

namespace safelane {

namespace {

constexpr double kFeet_m = 0.3048;             // international foot
constexpr double kNoLeaderHeadway_s = 9999.0;  // NGSIM writes 9999.99 for "no leader"
constexpr std::size_t kMaxFields = 64;

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

// Calls on_line(line_number, text) for every line (without "\n" / "\r\n"), reading through one
// buffer of `buffer_bytes`; returns the number of bytes read.
template <typename OnLine>
std::size_t StreamLines(const std::string& path, std::size_t buffer_bytes, OnLine&& on_line) {
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
  if (!f) throw InputError(path, 0, "cannot open: " + std::string(std::strerror(errno)));
  buffer_bytes = std::max<std::size_t>(buffer_bytes, 4096);
  std::vector<char> buf(buffer_bytes);
  std::size_t keep = 0, total = 0;
  long line_no = 0;
  for (;;) {
    const std::size_t n = std::fread(buf.data() + keep, 1, buf.size() - keep, f.get());
    total += n;
    const std::size_t end = keep + n;
    const bool eof = n == 0;
    std::size_t start = 0;
    for (;;) {
      const void* nl = std::memchr(buf.data() + start, '\n', end - start);
      if (!nl) break;
      const std::size_t pos = static_cast<const char*>(nl) - buf.data();
      std::size_t len = pos - start;
      if (len && buf[start + len - 1] == '\r') --len;
      on_line(++line_no, std::string_view(buf.data() + start, len));
      start = pos + 1;
    }
    if (eof) {
      if (start < end) {  // last line without a newline
        std::size_t len = end - start;
        if (len && buf[start + len - 1] == '\r') --len;
        on_line(++line_no, std::string_view(buf.data() + start, len));
      }
      break;
    }
    keep = end - start;
    if (keep == buf.size()) throw InputError(path, line_no + 1, "line longer than the read buffer (" + std::to_string(buf.size()) + " bytes)");
    std::memmove(buf.data(), buf.data() + start, keep);
  }
  if (std::ferror(f.get())) throw InputError(path, 0, "read error");
  return total;
}

std::size_t SplitFields(std::string_view line, std::array<std::string_view, kMaxFields>& out) {
  std::size_t count = 0, start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    if (count == kMaxFields) return kMaxFields + 1;
    if (comma == std::string_view::npos) {
      out[count++] = line.substr(start);
      return count;
    }
    out[count++] = line.substr(start, comma - start);
    start = comma + 1;
  }
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '"')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '"')) s.remove_suffix(1);
  return s;
}

std::string Lower(std::string_view s) {
  std::string r(s);
  for (char& c : r) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return r;
}

bool ParseDouble(std::string_view s, double& v) {
  s = Trim(s);
  if (s.empty()) return false;
  if (s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(v);
}

bool ParseLong(std::string_view s, long& v) {
  s = Trim(s);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec == std::errc() && r.ptr == s.data() + s.size()) return true;
  double d = 0;  // some exports write ids as "12.0"
  if (ParseDouble(s, d) && d == std::floor(d) && std::abs(d) < 1e15) {
    v = static_cast<long>(d);
    return true;
  }
  return false;
}

// Column indices by (case-insensitive) name; -1 = absent.
struct Header {
  std::vector<std::string> names;
  int Find(const std::string& name) const {
    const std::string l = Lower(name);
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == l) return static_cast<int>(i);
    return -1;
  }
};

Header ParseHeader(const std::string& path, std::string_view line) {
  if (line.size() >= 3 && static_cast<unsigned char>(line[0]) == 0xEF) line.remove_prefix(3);  // UTF-8 BOM
  std::array<std::string_view, kMaxFields> f;
  const std::size_t n = SplitFields(line, f);
  if (n > kMaxFields) throw InputError(path, 1, "header has more than " + std::to_string(kMaxFields) + " columns");
  Header h;
  for (std::size_t i = 0; i < n; ++i) h.names.push_back(Lower(Trim(f[i])));
  return h;
}

int Require(const Header& h, const std::string& name, const std::string& path) {
  const int i = h.Find(name);
  if (i < 0) throw InputError(path, 1, "missing column '" + name + "'");
  return i;
}

// Collects malformed-line reports: throws the first unless skipping.
struct Malformed {
  const std::string& path;
  bool skip;
  std::size_t max_messages;
  ReadReport& report;
  void operator()(long line, const std::string& why) {
    if (!skip) throw InputError(path, line, why);
    ++report.malformed;
    if (report.messages.size() < max_messages) report.messages.push_back(path + ":" + std::to_string(line) + ": " + why);
  }
};

}  // namespace

int LaneFromLocalX(double local_x_m, const std::vector<double>& boundaries_m) {
  int lane = 1;
  for (double b : boundaries_m)
    if (local_x_m >= b) ++lane;
  return lane;
}

void SubsetReaderOptions::Validate(const std::string& prefix) const {
  for (std::size_t i = 0; i < lane_boundaries_local_x_m.size(); ++i) {
    detail::RequireFinite(lane_boundaries_local_x_m[i], prefix + ".lane_boundaries_local_x_m[" + std::to_string(i) + "]");
    if (i > 0 && !(lane_boundaries_local_x_m[i] > lane_boundaries_local_x_m[i - 1]))
      throw InvalidParameter(prefix + ".lane_boundaries_local_x_m", "must increase strictly");
  }
}

ReadReport ReadOfficialNgsim(const std::string& path, const OfficialReaderOptions& options, const NgsimRecordSink& sink) {
  ReadReport report;
  Malformed bad{path, options.skip_malformed, options.max_messages, report};
  const std::string want = Lower(options.location);
  Header h;
  struct Cols { int id, frame, lx, ly, len, wid, vel, acc, lane, pre, fol, gap, thw, loc; } c{};
  std::size_t needed = 0;
  std::array<std::string_view, kMaxFields> f;
  report.bytes = StreamLines(path, options.buffer_bytes, [&](long line_no, std::string_view line) {
    if (line_no == 1) {
      h = ParseHeader(path, line);
      c = {Require(h, "Vehicle_ID", path), Require(h, "Frame_ID", path), Require(h, "Local_X", path),
           Require(h, "Local_Y", path), h.Find("v_length"), h.Find("v_Width"), Require(h, "v_Vel", path),
           Require(h, "v_Acc", path), Require(h, "Lane_ID", path), h.Find("Preceding"), h.Find("Following"),
           h.Find("Space_Headway"), h.Find("Time_Headway"), h.Find("Location")};
      if (!want.empty() && c.loc < 0) throw InputError(path, 1, "missing column 'Location' (needed to select '" + options.location + "')");
      needed = h.names.size();
      return;
    }
    if (line.empty()) return;
    ++report.lines;
    const std::size_t n = SplitFields(line, f);
    if (n != needed) {
      bad(line_no, "expected " + std::to_string(needed) + " fields, found " + std::to_string(n > kMaxFields ? n - 1 : n));
      return;
    }
    if (!want.empty()) {
      const std::string_view loc = Trim(f[c.loc]);
      bool same = loc.size() == want.size();
      for (std::size_t i = 0; same && i < loc.size(); ++i)
        same = std::tolower(static_cast<unsigned char>(loc[i])) == want[i];
      if (!same) {
        ++report.filtered;
        return;
      }
    }
    NgsimRecord r;
    long id = 0, frame = 0, lane = 0;
    double lx = 0, ly = 0, v = 0, a = 0;
    if (!ParseLong(f[c.id], id)) return bad(line_no, "bad Vehicle_ID '" + std::string(f[c.id]) + "'");
    if (!ParseLong(f[c.frame], frame)) return bad(line_no, "bad Frame_ID '" + std::string(f[c.frame]) + "'");
    if (!ParseDouble(f[c.lx], lx)) return bad(line_no, "bad Local_X '" + std::string(f[c.lx]) + "'");
    if (!ParseDouble(f[c.ly], ly)) return bad(line_no, "bad Local_Y '" + std::string(f[c.ly]) + "'");
    if (!ParseDouble(f[c.vel], v)) return bad(line_no, "bad v_Vel '" + std::string(f[c.vel]) + "'");
    if (!ParseDouble(f[c.acc], a)) return bad(line_no, "bad v_Acc '" + std::string(f[c.acc]) + "'");
    if (!ParseLong(f[c.lane], lane)) return bad(line_no, "bad Lane_ID '" + std::string(f[c.lane]) + "'");
    r.vehicle_id = static_cast<int>(id);
    r.frame = frame;
    r.x_m = ly * kFeet_m;
    r.y_m = -lx * kFeet_m;
    r.speed_mps = v * kFeet_m;
    r.accel_mps2 = a * kFeet_m;
    r.lane = static_cast<int>(lane);
    double d = 0;
    long k = 0;
    if (c.len >= 0 && ParseDouble(f[c.len], d) && d > 0) r.length_m = d * kFeet_m;
    if (c.wid >= 0 && ParseDouble(f[c.wid], d) && d > 0) r.width_m = d * kFeet_m;
    if (c.pre >= 0 && ParseLong(f[c.pre], k)) r.preceding_id = static_cast<int>(k);
    if (c.fol >= 0 && ParseLong(f[c.fol], k)) r.following_id = static_cast<int>(k);
    if (c.gap >= 0) {
      if (!ParseDouble(f[c.gap], d)) return bad(line_no, "bad Space_Headway '" + std::string(f[c.gap]) + "'");
      if (d > 0) r.gap_m = d * kFeet_m;
    }
    if (c.thw >= 0) {
      if (!ParseDouble(f[c.thw], d)) return bad(line_no, "bad Time_Headway '" + std::string(f[c.thw]) + "'");
      if (d > 0 && d < kNoLeaderHeadway_s) r.time_headway_s = d;
    }
    ++report.records;
    sink(r);
  });
  if (h.names.empty()) throw InputError(path, 0, "empty file (no header)");
  return report;
}

ReadReport ReadSubsetFile(const std::string& path, const SubsetReaderOptions& options, const NgsimRecordSink& sink) {
  options.Validate();
  ReadReport report;
  Malformed bad{path, options.skip_malformed, options.max_messages, report};
  Header h;
  struct Cols { int id, frame, lx, ly, vel, acc, gap, thw, gt; } c{};
  std::size_t needed = 0;
  std::array<std::string_view, kMaxFields> f;
  report.bytes = StreamLines(path, options.buffer_bytes, [&](long line_no, std::string_view line) {
    if (line_no == 1) {
      h = ParseHeader(path, line);
      c = {Require(h, "Vehicle_ID", path), Require(h, "Frame_ID", path), Require(h, "local_x(m)", path),
           Require(h, "local_y(m)", path), Require(h, "v_Vel(m)", path), Require(h, "v_Acc(m)", path),
           h.Find("Space_Headway(m)"), h.Find("Time_Headway"), h.Find("Global_Time")};
      needed = h.names.size();
      return;
    }
    if (line.empty()) return;
    ++report.lines;
    const std::size_t n = SplitFields(line, f);
    if (n != needed) {
      bad(line_no, "expected " + std::to_string(needed) + " fields, found " + std::to_string(n > kMaxFields ? n - 1 : n));
      return;
    }
    NgsimRecord r;
    long id = 0, frame = 0;
    double lx = 0, ly = 0, v = 0, a = 0;
    if (!ParseLong(f[c.id], id)) return bad(line_no, "bad Vehicle_ID '" + std::string(f[c.id]) + "'");
    if (!ParseLong(f[c.frame], frame)) return bad(line_no, "bad Frame_ID '" + std::string(f[c.frame]) + "'");
    if (!ParseDouble(f[c.lx], lx)) return bad(line_no, "bad local_x(m) '" + std::string(f[c.lx]) + "'");
    if (!ParseDouble(f[c.ly], ly)) return bad(line_no, "bad local_y(m) '" + std::string(f[c.ly]) + "'");
    if (!ParseDouble(f[c.vel], v)) return bad(line_no, "bad v_Vel(m) '" + std::string(f[c.vel]) + "'");
    if (!ParseDouble(f[c.acc], a)) return bad(line_no, "bad v_Acc(m) '" + std::string(f[c.acc]) + "'");
    r.vehicle_id = static_cast<int>(id);
    r.frame = frame;
    if (c.gt >= 0) {
      long gt = 0;
      if (!ParseLong(f[c.gt], gt)) return bad(line_no, "bad Global_Time '" + std::string(f[c.gt]) + "'");
      r.global_time_ms = gt;
    }
    r.x_m = ly;
    r.y_m = -lx;
    r.speed_mps = v;
    r.accel_mps2 = a;
    r.lane = LaneFromLocalX(lx, options.lane_boundaries_local_x_m);
    double d = 0;
    if (c.gap >= 0) {
      if (!ParseDouble(f[c.gap], d)) return bad(line_no, "bad Space_Headway(m) '" + std::string(f[c.gap]) + "'");
      if (d > 0) r.gap_m = d;
    }
    if (c.thw >= 0) {
      if (!ParseDouble(f[c.thw], d)) return bad(line_no, "bad Time_Headway '" + std::string(f[c.thw]) + "'");
      if (d > 0 && d < kNoLeaderHeadway_s) r.time_headway_s = d;
    }
    ++report.records;
    sink(r);
  });
  if (h.names.empty()) throw InputError(path, 0, "empty file (no header)");
  return report;
}

std::vector<std::string> ListSubsetFiles(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir, 0, "not a directory");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".csv") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  // The subset's own root (README.md beside tracks/) is what users pass first.
  const fs::path tracks = fs::path(dir) / "tracks";
  if (files.empty() && fs::is_directory(tracks, ec)) return ListSubsetFiles(tracks.string());
  if (files.empty()) throw InputError(dir, 0, "no .csv track files (nor a tracks/ folder holding them)");
  return files;
}

void TrackAssembler::Add(const NgsimRecord& r) {
  if (!current_.records.empty()) {
    const NgsimRecord& last = current_.records.back();
    if (r.vehicle_id != last.vehicle_id || r.frame != last.frame + 1) Flush();
  }
  if (current_.records.empty()) {
    current_.vehicle_id = r.vehicle_id;
    current_.geometry = VehicleGeometry{};
    if (std::isfinite(r.length_m)) current_.geometry.length_m = r.length_m;
    if (std::isfinite(r.width_m)) current_.geometry.width_m = r.width_m;
  }
  current_.records.push_back(r);
}

void TrackAssembler::Flush() {
  if (current_.records.size() >= min_records_) sink_(std::move(current_));
  current_ = NgsimTrack{};
}

void TrackAssembler::Finish() {
  if (!current_.records.empty()) Flush();
}

std::vector<NgsimTrack> ReadSubsetDirectory(const std::string& dir, const SubsetReaderOptions& options) {
  std::vector<NgsimTrack> tracks;
  TrackAssembler assembler([&](NgsimTrack&& t) { tracks.push_back(std::move(t)); });
  for (const auto& file : ListSubsetFiles(dir)) {
    ReadSubsetFile(file, options, [&](const NgsimRecord& r) { assembler.Add(r); });
    assembler.Finish();
  }
  return tracks;
}

std::vector<NgsimTrack> ReadOfficialTracks(const std::string& path, const OfficialReaderOptions& options) {
  std::vector<NgsimTrack> tracks;
  TrackAssembler assembler([&](NgsimTrack&& t) { tracks.push_back(std::move(t)); });
  ReadOfficialNgsim(path, options, [&](const NgsimRecord& r) { assembler.Add(r); });
  assembler.Finish();
  return tracks;
}

}  // namespace safelane
