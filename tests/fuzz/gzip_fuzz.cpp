// libFuzzer harness: gzip input (gunzip_bytes, engine/file_bytes.hpp) with a small inflation
// limit, and what it inflates to read as an OFF mesh, as read_mesh("x.off.gz") does.
#include "fuzz_support.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/engine/mesh_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  partgrasp::fuzz::expect_result_or_typed_error([&] {
    const std::string text =
        partgrasp::gunzip_bytes(partgrasp::fuzz::as_text(data, size), "fuzz.off.gz", 1u << 24);
    partgrasp::parse_mesh(text, ".off", "fuzz.off.gz");
  });
  return 0;
}
