// libFuzzer harness: the pose file reader (parse_pose_text, pipeline/scan/scan_path.hpp), which
// read_pose_file runs on the file's bytes.
#include "fuzz_support.hpp"
#include "partgrasp/pipeline/scan/scan_path.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  partgrasp::fuzz::expect_result_or_typed_error(
      [&] { partgrasp::parse_pose_text(partgrasp::fuzz::as_text(data, size), "poses.txt"); });
  return 0;
}
