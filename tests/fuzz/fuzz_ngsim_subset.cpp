// libFuzzer harness: ReadSubsetFile (one per-vehicle file of the metric US-101 subset) on
// arbitrary bytes; a malformed file must end in InputError. The first byte picks
// skip_malformed and the read buffer (4 KiB, its minimum, so that lines cross its end).
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "fuzz_support.hpp"
#include "safelane/core/error.hpp"
#include "safelane/prediction/ngsim.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace safelane;
  if (size < 1) return 0;
  SubsetReaderOptions o;
  o.skip_malformed = (data[0] & 1) != 0;
  o.max_messages = 3;
  o.buffer_bytes = 4096;
  const std::string& path = fuzz::WriteTemp("subset", data + 1, size - 1);
  try {
    ReadSubsetFile(path, o, [&](const NgsimRecord& rec) {
      if (!std::isfinite(rec.x_m) || !std::isfinite(rec.y_m) || !std::isfinite(rec.speed_mps) ||
          rec.lane < 1 || rec.lane > static_cast<int>(o.lane_boundaries_local_x_m.size()) + 1)
        std::abort();
    });
  } catch (const InputError&) {
  }
  return 0;
}
