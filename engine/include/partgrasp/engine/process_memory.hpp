// This process's memory as Linux accounts it (/proc/self/smaps_rollup and /proc/self/status):
// what batch runs and benchmarks report. A memory-mapped dataset's pages count in `rss_mb` of
// every process that touched them, but only once in total `pss_mb` (each process is charged its
// share), and appear as `shared_mb` once a second process maps them.
#pragma once

#include <filesystem>

namespace partgrasp {

struct ProcessMemory {
  double rss_mb = 0;       // resident now
  double pss_mb = 0;       // proportional set size: shared pages divided among their sharers
  double shared_mb = 0;    // resident pages that another process maps too
  double private_mb = 0;   // resident pages only this process maps (heap, stacks, ...)
  double peak_rss_mb = 0;  // the most resident at any time (VmHWM)
};

// Zeros where /proc is unreadable (not Linux).
ProcessMemory process_memory();

// The same for the mappings of one file only (/proc/self/smaps), e.g. a memory-mapped dataset:
// its resident pages, and its share of them when other processes map it too. peak_rss_mb is 0.
ProcessMemory file_mapping_memory(const std::filesystem::path& file);

}  // namespace partgrasp
