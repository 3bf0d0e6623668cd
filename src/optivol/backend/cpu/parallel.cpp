#include "optivol/backend/cpu/parallel.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <map>
#include <memory>
#include <mutex>

namespace optivol {

int hardware_threads() { return tbb::this_task_arena::max_concurrency(); }

namespace {
// Runs fn in an arena of `threads` workers: the caller's own arena for 0
// (all of the machine, or the arena a caller is already in), else one arena
// per thread count, made on first use and kept (an arena's creation and its
// workers' joining cost more than a small frame).
template <class Fn>
void in_arena(int threads, Fn&& fn) {
  if (threads <= 0) {
    fn();
    return;
  }
  static std::mutex mutex;
  static std::map<int, std::unique_ptr<tbb::task_arena>> arenas;
  tbb::task_arena* arena;
  {
    std::lock_guard<std::mutex> lock(mutex);
    std::unique_ptr<tbb::task_arena>& a = arenas[threads];
    if (!a) a = std::make_unique<tbb::task_arena>(threads);
    arena = a.get();
  }
  arena->execute(fn);
}
}  // namespace

void parallel_for(size_t n, int threads, const std::function<void(size_t)>& fn) {
  in_arena(threads, [&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) fn(i);
    });
  });
}

void parallel_sort(std::vector<std::pair<uint64_t, uint32_t>>& items, int threads) {
  in_arena(threads, [&] { tbb::parallel_sort(items.begin(), items.end()); });
}

}  // namespace optivol
