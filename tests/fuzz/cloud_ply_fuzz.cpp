// libFuzzer harness: the PLY cloud reader (parse_cloud, engine/cloud_io.hpp) on arbitrary bytes,
// with the options that reach the most code: missing normals allowed, invalid points skipped.
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  partgrasp::fuzz::parse_cloud_varied(data, size, ".ply", "fuzz.ply");
  return 0;
}
