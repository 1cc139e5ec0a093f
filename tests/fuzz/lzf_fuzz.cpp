// libFuzzer harness: the LZF decoder of binary_compressed PCD (lzf_decompress,
// engine/cloud_io.hpp). The first 4 bytes are the expected size (capped at 1 MiB), the rest the
// compressed data.
#include <cstring>

#include "fuzz_support.hpp"
#include "partgrasp/engine/cloud_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  std::uint32_t expected = 0;
  std::memcpy(&expected, data, 4);
  expected &= (1u << 20) - 1;
  partgrasp::fuzz::expect_result_or_typed_error([&] {
    partgrasp::lzf_decompress(partgrasp::fuzz::as_text(data + 4, size - 4), expected, "fuzz.pcd");
  });
  return 0;
}
