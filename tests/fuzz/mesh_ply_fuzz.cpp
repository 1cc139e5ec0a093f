// libFuzzer harness: the PLY mesh reader (parse_mesh, engine/mesh_io.hpp) on arbitrary bytes.
#include "fuzz_support.hpp"
#include "partgrasp/engine/mesh_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  partgrasp::fuzz::expect_result_or_typed_error(
      [&] { partgrasp::parse_mesh(partgrasp::fuzz::as_text(data, size), ".ply", "fuzz.ply"); });
  return 0;
}
