// The parallel layer on std::thread (backend/cpu/parallel.h), for the
// ThreadSanitizer build (the tsan preset, OPTIVOL_PARALLEL=threads): Debian's
// TBB is not built with TSan, whose reports on TBB's internals would hide
// the renderer's own; plain threads are instrumented through and through.
// Each call starts its threads and joins them (TSan sees every
// happens-before edge); items are taken from one atomic counter, so any
// item may run on any thread, as under TBB. Not for speed.
#include <algorithm>
#include <atomic>
#include <exception>
#include <latch>
#include <mutex>
#include <thread>

#include "optivol/backend/cpu/parallel.h"

namespace optivol {

int hardware_threads() { return int(std::max(1u, std::thread::hardware_concurrency())); }

void parallel_for(size_t n, int threads, const std::function<void(size_t)>& fn) {
  if (n == 0) return;
  const size_t t = std::min(n, size_t(threads > 0 ? threads : hardware_threads()));
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  // Every thread waits for the others before taking an item, so that short
  // loops too are shared out (one thread doing all the items would hide a
  // race from TSan).
  std::latch started{std::ptrdiff_t(t)};
  auto work = [&] {
    started.arrive_and_wait();
    for (size_t i; (i = next.fetch_add(1)) < n;) {
      try {
        fn(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = n;  // the others stop at their next item
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(t - 1);
  for (size_t k = 1; k < t; ++k) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

void parallel_sort(std::vector<std::pair<uint64_t, uint32_t>>& items, int) { std::sort(items.begin(), items.end()); }

}  // namespace optivol
