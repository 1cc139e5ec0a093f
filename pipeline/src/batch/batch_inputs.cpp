// The inputs of a batch: expanding globs and list files, sharding, and result names.
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>

#include <glob.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/pipeline/batch/batch_run.hpp"

namespace partgrasp {

namespace {

bool is_generated(const std::string& s) {
  return s.starts_with("builtin:") || s.starts_with("synth:");
}

bool is_glob(const std::string& s) {
  return s.find_first_of("*?[") != std::string::npos;
}

bool is_list_file(const std::string& s) {
  const std::string ext = format_extension(s);
  return ext == ".txt" || ext == ".list";
}

// Matches of a glob, sorted (glob(3) sorts by the locale's collation; C locale here).
std::vector<std::string> glob_matches(const std::string& pattern) {
  glob_t g{};
  const int rc = ::glob(pattern.c_str(), 0, nullptr, &g);
  std::vector<std::string> out;
  if (rc == 0)
    for (std::size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  ::globfree(&g);
  if (rc == GLOB_NOMATCH || (rc == 0 && out.empty()))
    throw InvalidInput("inputs '" + pattern + "': no file matches");
  if (rc != 0) throw InvalidInput("inputs '" + pattern + "': cannot read the folders it names");
  return out;
}

std::vector<std::string> list_file_entries(const std::string& path) {
  const std::string text = read_file_bytes(path);
  LineCursor lines(text, path);
  std::vector<std::string> out;
  std::string_view line;
  while (lines.next_content(line)) {
    while (!line.empty() && (line.back() == ' ' || line.back() == '\t')) line.remove_suffix(1);
    while (!line.empty() && (line.front() == ' ' || line.front() == '\t')) line.remove_prefix(1);
    out.emplace_back(line);
  }
  if (out.empty()) throw ParseError(path, 0, "the list names no input");
  return out;
}

// FNV-1a, 64 bits: a stable hash of the input's text (std::hash may differ between builds).
std::uint64_t fnv1a(std::string_view s) {
  std::uint64_t h = 14695981039346656037ull;
  for (char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace

std::vector<std::string> expand_batch_inputs(std::span<const std::string> patterns) {
  std::vector<std::string> inputs;
  for (const std::string& p : patterns) {
    if (is_generated(p) || (!is_glob(p) && !is_list_file(p))) {
      inputs.push_back(p);
    } else {
      const auto more = is_glob(p) ? glob_matches(p) : list_file_entries(p);
      inputs.insert(inputs.end(), more.begin(), more.end());
    }
  }
  if (inputs.empty()) throw InvalidInput("no inputs given");
  std::map<std::string, std::size_t> first;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const auto [at, added] = first.emplace(inputs[i], i);
    if (!added)
      throw InvalidInput("input '" + inputs[i] + "' is listed twice (entries " +
                         std::to_string(at->second + 1) + " and " + std::to_string(i + 1) + ")");
  }
  return inputs;
}

std::vector<std::string> shard_inputs(std::span<const std::string> inputs, int shard, int shards) {
  if (shards < 1 || shard < 0 || shard >= shards)
    throw InvalidInput("shard " + std::to_string(shard) + "/" + std::to_string(shards) +
                       ": expected I/N with 0 <= I < N");
  std::vector<std::string> out;
  for (std::size_t i = std::size_t(shard); i < inputs.size(); i += std::size_t(shards))
    out.push_back(inputs[i]);
  return out;
}

std::string batch_result_name(const std::string& input) {
  std::string stem = strip_compression_extension(input).filename().string();
  const std::string ext = format_extension(input);
  if (!ext.empty() && !is_generated(input) && stem.size() > ext.size())
    stem.resize(stem.size() - ext.size());
  if (is_generated(input)) stem = input;
  for (char& c : stem)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-') c = '_';
  if (stem.empty()) stem = "input";
  char hash[16];
  std::snprintf(hash, sizeof hash, "%08x", unsigned(fnv1a(input) & 0xffffffffu));
  return stem + "-" + hash;
}

}  // namespace partgrasp
