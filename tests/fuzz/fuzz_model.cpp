// libFuzzer harness: prediction model files (LoadModel). Two modes, by the first byte:
//  odd:  the bytes are the whole file (corrupt JSON, wrong format or version, bad checksum);
//  even: the bytes are the file's "content" object, which the harness wraps with the format,
//        version and the FNV-1a 64 checksum LoadModel expects, so that the fuzzer reaches the
//        architecture, normalisation and weight checks behind the checksum.
// Bad input must end in InputError; a model that loads must save and load again.
#include <cstdint>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "fuzz_support.hpp"
#include "safelane/core/checksum.hpp"
#include "safelane/core/error.hpp"
#include "safelane/prediction/model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace safelane;
  if (size < 1) return 0;
  std::string file(reinterpret_cast<const char*>(data + 1), size - 1);
  if ((data[0] & 1) == 0) {
    const nlohmann::json content = nlohmann::json::parse(file, nullptr, false);
    if (content.is_discarded()) return 0;
    const nlohmann::json wrapped = {{"format", PredictionModel::kFormat},
                                    {"format_version", PredictionModel::kFormatVersion},
                                    {"checksum_fnv1a64", Fnv1a64Hex(content.dump(), kModelFileFnvOffsetBasis)},
                                    {"content", content}};
    file = wrapped.dump();
  }
  const std::string& path = fuzz::WriteTemp("model", reinterpret_cast<const std::uint8_t*>(file.data()), file.size());
  try {
    const PredictionModel m = LoadModel(path);
    const std::string again = fuzz::TempPath("model") + ".saved";
    SaveModel(m, again);
    const PredictionModel m2 = LoadModel(again);
    std::remove(again.c_str());
    if (m2.name != m.name || m2.kind != m.kind) std::abort();
  } catch (const InputError&) {
  }
  return 0;
}
