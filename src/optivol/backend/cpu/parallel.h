// The only place where per-frame loops go parallel (DESIGN.md §3, backend/cpu).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

namespace optivol {

// Calls fn(i) for i in [0, n) on up to `threads` threads (0: all cores). Work
// items are independent; which thread runs which item never changes a result.
void parallel_for(size_t n, int threads, const std::function<void(size_t)>& fn);

// fn(i) for i in [0, n) in parallel, in blocks of 4096 (for per-item work too
// small for one task each).
template <class Fn>
void parallel_blocks(size_t n, int threads, Fn&& fn) {
  parallel_for((n + 4095) / 4096, threads, [&](size_t blk) {
    const size_t end = (blk + 1) * 4096 < n ? (blk + 1) * 4096 : n;
    for (size_t i = blk * 4096; i < end; ++i) fn(i);
  });
}

int hardware_threads();

// Sorts (key, value) pairs by key, then value, in parallel (deterministic:
// the order is total).
void parallel_sort(std::vector<std::pair<uint64_t, uint32_t>>& items, int threads);

}  // namespace optivol
