// Huge-page allocations of include/optivol/bulk_allocator.h.
#include "optivol/bulk_allocator.h"

#include <cstdlib>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace optivol {

namespace {
size_t rounded(size_t bytes) { return (bytes + kBulkHugeBytes - 1) & ~(kBulkHugeBytes - 1); }
}  // namespace

void* bulk_allocate(size_t bytes) {
  // Whole huge pages, so that the advice covers every byte.
  const size_t n = rounded(bytes);
  if (n < bytes) throw std::bad_alloc();
  void* p = std::aligned_alloc(kBulkHugeBytes, n);
  if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  // Advice only: where the kernel has no transparent huge pages it fails, and
  // the memory is ordinary pages.
  (void)madvise(p, n, MADV_HUGEPAGE);
#endif
  return p;
}

void bulk_free(void* p, size_t) noexcept { std::free(p); }

size_t physical_memory_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return size_t(1) << 36;
  return size_t(pages) * size_t(page);
}

}  // namespace optivol
