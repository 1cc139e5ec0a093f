#include "partgrasp/engine/threads.hpp"

#include <memory>
#include <mutex>
#include <string>

#include <tbb/global_control.h>
#include <tbb/info.h>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {
namespace {
// The one global besides nothing: the process's thread limit (architecture.md §9).
std::mutex g_mutex;
std::unique_ptr<tbb::global_control> g_control;
int g_threads = 0;
}  // namespace

void set_thread_count(int threads) {
  if (threads < 0)
    throw InvalidInput("threads: " + std::to_string(threads) + ", expected >= 0 (0 = all cores)");
  std::lock_guard lock(g_mutex);
  g_control.reset();
  g_threads = threads;
  if (threads > 0)
    g_control = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                      std::size_t(threads));
}

int thread_count() {
  std::lock_guard lock(g_mutex);
  return g_threads > 0 ? g_threads : tbb::info::default_concurrency();
}

}  // namespace partgrasp
