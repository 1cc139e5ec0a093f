// The one process-wide setting: how many threads parallel work may use (architecture.md §9).
// Results never depend on it.
#pragma once

namespace partgrasp {

// 0 = all cores. Installs a tbb::global_control for the rest of the process (replacing any
// earlier one). Throws InvalidInput for a negative count.
void set_thread_count(int threads);
// The count in force: the last value set, or the number of cores.
int thread_count();

}  // namespace partgrasp
