// libFuzzer harness: the scene file reader (parse_scene_json, pipeline/synth/scene.hpp), which
// read_scene_file runs on the file's bytes.
#include "fuzz_support.hpp"
#include "partgrasp/pipeline/synth/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  partgrasp::fuzz::expect_result_or_typed_error(
      [&] { partgrasp::parse_scene_json(partgrasp::fuzz::as_text(data, size), "scene.json"); });
  return 0;
}
