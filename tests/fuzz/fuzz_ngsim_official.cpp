// libFuzzer harness: ReadOfficialNgsim (the US DOT export reader) on arbitrary bytes. A
// malformed file must end in InputError; anything else escaping (another exception, a crash,
// a sanitizer report, a leak) is a finding. The first byte picks the options (location filter,
// skip_malformed, read buffer at its 4 KiB minimum so that lines cross the buffer's end).
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "fuzz_support.hpp"
#include "safelane/core/error.hpp"
#include "safelane/prediction/ngsim.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace safelane;
  if (size < 1) return 0;
  OfficialReaderOptions o;
  o.location = (data[0] & 1) ? "" : "us-101";
  o.skip_malformed = (data[0] & 2) != 0;
  o.max_messages = 3;
  o.buffer_bytes = 4096;
  const std::string& path = fuzz::WriteTemp("official", data + 1, size - 1);
  try {
    long records = 0;
    const ReadReport r = ReadOfficialNgsim(path, o, [&](const NgsimRecord& rec) {
      // Every record passed on is finite in its required fields.
      if (!std::isfinite(rec.x_m) || !std::isfinite(rec.y_m) || !std::isfinite(rec.speed_mps) ||
          !std::isfinite(rec.accel_mps2))
        std::abort();
      ++records;
    });
    if (r.records != records || r.messages.size() > o.max_messages) std::abort();
    if ((data[0] & 4) != 0) {
      TrackAssembler a([](NgsimTrack&& t) {
        if (t.records.size() < 2) std::abort();
      });
      ReadOfficialNgsim(path, o, [&](const NgsimRecord& rec) { a.Add(rec); });
      a.Finish();
    }
  } catch (const InputError&) {
  }
  return 0;
}
