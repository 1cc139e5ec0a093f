#include "partgrasp/engine/process_memory.hpp"

#include <fstream>
#include <sstream>
#include <string>

namespace partgrasp {

namespace {

// Adds the kB values of the fields named in `fields` (e.g. "Rss:") from a /proc file.
template <typename OnField>
void read_kb_fields(const char* path, OnField on_field) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string name;
    double kb = 0;
    if (words >> name >> kb) on_field(name, kb / 1024.0);
  }
}

void add_field(ProcessMemory& m, const std::string& name, double mb) {
  if (name == "Rss:") m.rss_mb += mb;
  if (name == "Pss:") m.pss_mb += mb;
  if (name == "Shared_Clean:" || name == "Shared_Dirty:") m.shared_mb += mb;
  if (name == "Private_Clean:" || name == "Private_Dirty:") m.private_mb += mb;
}

}  // namespace

ProcessMemory process_memory() {
  ProcessMemory m;
  read_kb_fields("/proc/self/smaps_rollup",
                 [&](const std::string& name, double mb) { add_field(m, name, mb); });
  read_kb_fields("/proc/self/status", [&](const std::string& name, double mb) {
    if (name == "VmHWM:") m.peak_rss_mb = mb;
  });
  return m;
}

ProcessMemory file_mapping_memory(const std::filesystem::path& file) {
  ProcessMemory m;
  std::error_code ec;
  const std::string target = std::filesystem::weakly_canonical(file, ec).string();
  std::ifstream in("/proc/self/smaps");
  std::string line;
  bool inside = false;  // in the fields of a mapping of `target`
  while (std::getline(in, line)) {
    // A mapping's header: "start-end perms offset dev inode   path"; its fields: "Name:  N kB".
    std::istringstream words(line);
    std::string first;
    words >> first;
    if (!first.empty() && first.back() != ':') {
      std::string perms, offset, dev, inode, path;
      words >> perms >> offset >> dev >> inode;
      std::getline(words >> std::ws, path);
      inside = path == target;
      continue;
    }
    double kb = 0;
    if (inside && words >> kb) add_field(m, first, kb / 1024.0);
  }
  return m;
}

}  // namespace partgrasp
