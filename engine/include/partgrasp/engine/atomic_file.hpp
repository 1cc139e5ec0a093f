// Writing outputs so that nothing is half-written: data goes to a temporary file beside the
// target, is flushed, and is renamed over the target only when complete.
#pragma once

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <span>
#include <string_view>

namespace partgrasp {

// Calls `write(out)` on a stream to "<path>.tmp-<pid>-<n>", then renames it to `path`.
// If `write` throws or the stream fails, the temporary is removed, `path` is left as it was,
// and the exception propagates (stream failure: Error naming the path).
void write_atomically(const std::filesystem::path& path,
                      const std::function<void(std::ostream& out)>& write);

// The same for a ready byte buffer.
void write_file_atomically(const std::filesystem::path& path, std::span<const char> bytes);

// A temporary name beside `path` for writers that must produce a file themselves (e.g. an
// image encoder); rename with commit_temporary() or remove on failure.
std::filesystem::path temporary_path_for(const std::filesystem::path& path);
void commit_temporary(const std::filesystem::path& tmp, const std::filesystem::path& path);

// Creates `dir` and its parents when missing (an output folder). Throws Error "cannot create the
// folder DIR: REASON".
void make_output_folder(const std::filesystem::path& dir);

}  // namespace partgrasp
