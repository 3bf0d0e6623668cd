// Huge-page allocations of include/optivol/bulk_allocator.h.
#include "optivol/bulk_allocator.h"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "optivol/error.h"

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace optivol {

namespace {
size_t rounded(size_t bytes) { return (bytes + kBulkHugeBytes - 1) & ~(kBulkHugeBytes - 1); }

std::atomic<size_t> g_in_use{0};
std::atomic<size_t> g_limit{0};  // 0: not set, the default
thread_local const MemoryScope* t_scope = nullptr;

// Whether `n` more bytes, `held` already, would pass `limit` (no overflow).
bool passes(size_t n, size_t held, size_t limit) { return n > limit || held > limit - n; }

[[noreturn]] void refuse(const std::string& source, const std::string& what, size_t bytes, size_t held, size_t limit) {
  fail(source.empty() ? std::string("memory") : source,
       "needs " + format_bytes(bytes) + " more" + (what.empty() ? std::string() : " for " + what) +
           ", which passes the memory limit of " + format_bytes(limit) + " (" + format_bytes(held) +
           " held already; --memory-limit raises it)");
}
}  // namespace

size_t memory_limit() {
  const size_t l = g_limit.load(std::memory_order_relaxed);
  return l ? l : physical_memory_bytes() / 4 * 3;
}
void set_memory_limit(size_t bytes) { g_limit = bytes; }
size_t memory_in_use() { return g_in_use.load(std::memory_order_relaxed); }

void check_memory(const std::string& source, const std::string& what, size_t bytes) {
  const size_t held = memory_in_use(), limit = memory_limit();
  if (passes(bytes, held, limit)) refuse(source, what, bytes, held, limit);
}

MemoryCharge::MemoryCharge(const std::string& source, const std::string& what, size_t bytes) {
  const size_t limit = memory_limit();
  size_t held = g_in_use.load(std::memory_order_relaxed);
  do {
    if (passes(bytes, held, limit)) refuse(source, what, bytes, held, limit);
  } while (!g_in_use.compare_exchange_weak(held, held + bytes, std::memory_order_relaxed));
  m_bytes = bytes;
}
MemoryCharge::~MemoryCharge() { set(0); }
MemoryCharge::MemoryCharge(const MemoryCharge& o) { set(o.m_bytes); }
MemoryCharge& MemoryCharge::operator=(const MemoryCharge& o) {
  if (this != &o) set(o.m_bytes);
  return *this;
}
MemoryCharge& MemoryCharge::operator=(MemoryCharge&& o) noexcept {
  if (this != &o) {
    set(0);
    m_bytes = o.m_bytes;
    o.m_bytes = 0;
  }
  return *this;
}
void MemoryCharge::set(size_t bytes) {
  if (bytes >= m_bytes)
    g_in_use.fetch_add(bytes - m_bytes, std::memory_order_relaxed);
  else
    g_in_use.fetch_sub(m_bytes - bytes, std::memory_order_relaxed);
  m_bytes = bytes;
}

MemoryScope::MemoryScope(std::string source, std::string what)
    : m_source(std::move(source)), m_what(std::move(what)), m_outer(t_scope) {
  t_scope = this;
}
MemoryScope::~MemoryScope() { t_scope = m_outer; }

std::string format_bytes(size_t bytes) {
  char b[64];
  const double x = double(bytes);
  if (bytes >= (size_t(1) << 30))
    std::snprintf(b, sizeof b, "%.1f GiB", x / double(size_t(1) << 30));
  else if (bytes >= (size_t(1) << 20))
    std::snprintf(b, sizeof b, "%.1f MiB", x / double(size_t(1) << 20));
  else
    std::snprintf(b, sizeof b, "%zu bytes", bytes);
  return b;
}

size_t parse_memory_size(const std::string& text, const std::string& where) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  const std::string unit = end ? std::string(end) : std::string();
  double scale = 0;
  if (unit.empty())
    scale = 1;
  else if (unit == "K" || unit == "k" || unit == "KiB")
    scale = 1024.0;
  else if (unit == "M" || unit == "MiB")
    scale = 1024.0 * 1024.0;
  else if (unit == "G" || unit == "GiB")
    scale = 1024.0 * 1024.0 * 1024.0;
  else if (unit == "T" || unit == "TiB")
    scale = 1024.0 * 1024.0 * 1024.0 * 1024.0;
  else if (unit == "%")
    scale = double(physical_memory_bytes()) / 100.0;
  if (text.empty() || end == text.c_str() || !(scale > 0) || !std::isfinite(v) || !(v > 0))
    fail(where, "expected a positive size such as 8G, 512M or 75% (of this machine's " +
                    format_bytes(physical_memory_bytes()) + "), got '" + text + "'");
  const double bytes = v * scale;
  if (!(bytes >= 1) || bytes > 1.8e19) fail(where, "the size '" + text + "' is out of range");
  return size_t(bytes);
}

void* bulk_allocate(size_t bytes) {
  // Whole huge pages, so that the advice covers every byte.
  const size_t n = rounded(bytes);
  if (n < bytes) throw std::bad_alloc();
  // Counted first, refused before any byte is taken.
  const size_t limit = memory_limit();
  size_t held = g_in_use.load(std::memory_order_relaxed);
  do {
    if (passes(n, held, limit))
      refuse(t_scope ? t_scope->m_source : std::string(), t_scope ? t_scope->m_what : std::string(), n, held, limit);
  } while (!g_in_use.compare_exchange_weak(held, held + n, std::memory_order_relaxed));
  void* p = std::aligned_alloc(kBulkHugeBytes, n);
  if (!p) {
    g_in_use.fetch_sub(n, std::memory_order_relaxed);
    throw std::bad_alloc();
  }
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  // Advice only: where the kernel has no transparent huge pages it fails, and
  // the memory is ordinary pages.
  (void)madvise(p, n, MADV_HUGEPAGE);
#endif
  return p;
}

void bulk_free(void* p, size_t bytes) noexcept {
  std::free(p);
  g_in_use.fetch_sub(rounded(bytes), std::memory_order_relaxed);
}

size_t physical_memory_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return size_t(1) << 36;
  return size_t(pages) * size_t(page);
}

}  // namespace optivol
