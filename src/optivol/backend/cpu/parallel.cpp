#include "optivol/backend/cpu/parallel.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

namespace optivol {

int hardware_threads() { return tbb::this_task_arena::max_concurrency(); }

void parallel_for(size_t n, int threads, const std::function<void(size_t)>& fn) {
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) fn(i);
    });
  });
}

void parallel_sort(std::vector<std::pair<uint64_t, uint32_t>>& items, int threads) {
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] { tbb::parallel_sort(items.begin(), items.end()); });
}

}  // namespace optivol
