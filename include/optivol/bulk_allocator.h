// The allocator of optivol's large arrays (volumes, gradient volumes, float
// copies, macrocell structures, images): new elements are left
// uninitialised (their writer fills them all, in parallel, so a zero-fill
// would touch and page-fault the whole array on one thread first), and an
// allocation of 2 MiB or more is 2 MiB-aligned and advised for transparent
// huge pages (Linux madvise(MADV_HUGEPAGE)). The first touch of fresh memory
// is a page fault per page: 4 KiB pages cost about 2 ms per MiB on this
// project's VMs (a 140 MB gradient volume 0.28 s), huge pages about 0.07 ms
// (docs/performance.md).
#pragma once

#include <cstddef>
#include <memory>
#include <new>
#include <string>

namespace optivol {

// Bytes from which an allocation takes huge pages.
constexpr size_t kBulkHugeBytes = size_t(2) << 20;
// This machine's physical memory in bytes (64 GiB when the system does not
// say): the bound against which volumes, payloads and images are refused
// before they are allocated.
size_t physical_memory_bytes();

// The memory limit (`--memory-limit`, docs/reliability.md): the bytes that
// optivol's large arrays may hold together, every allocation of this
// allocator of kBulkHugeBytes or more counted (payloads, float copies,
// gradient volumes, pre-classification, vicinity and macrocell volumes), and
// what check_memory is told of (meshes). An allocation that would pass it is
// refused before any byte is taken, by an Error naming the file and what it
// was for (MemoryScope), the bytes asked, those held and the limit. Default:
// 3/4 of physical_memory_bytes().
size_t memory_limit();
void set_memory_limit(size_t bytes);  // 0: the default again
// Bytes the counted arrays hold now.
size_t memory_in_use();
// Throws (naming `source`, `what`) when `bytes` more would pass the limit;
// for data that is not in BulkAllocator arrays, checked before allocating.
void check_memory(const std::string& source, const std::string& what, size_t bytes);
// Data outside BulkAllocator arrays (a mesh's points, tetrahedra, fields and
// adjacency; a mesh renderer's records and BVH) counted in memory_in_use()
// while the charge lives: made with a check against the limit (refused as
// check_memory refuses), released when destroyed. set() recounts without a
// check (what was built, once its size is known); a copy counts again.
class MemoryCharge {
 public:
  MemoryCharge() = default;
  MemoryCharge(const std::string& source, const std::string& what, size_t bytes);
  ~MemoryCharge();
  MemoryCharge(const MemoryCharge& o);
  MemoryCharge& operator=(const MemoryCharge& o);
  MemoryCharge(MemoryCharge&& o) noexcept : m_bytes(o.m_bytes) { o.m_bytes = 0; }
  MemoryCharge& operator=(MemoryCharge&& o) noexcept;
  void set(size_t bytes);
  size_t bytes() const { return m_bytes; }

 private:
  size_t m_bytes = 0;
};
// Names the file and the purpose of the large arrays allocated on this
// thread while it lives (innermost scope wins) in the limit's error.
class MemoryScope {
 public:
  MemoryScope(std::string source, std::string what);
  ~MemoryScope();
  MemoryScope(const MemoryScope&) = delete;
  MemoryScope& operator=(const MemoryScope&) = delete;

 private:
  std::string m_source, m_what;
  const MemoryScope* m_outer;
  friend void* bulk_allocate(size_t);
};
// "1.5 GiB", "12.0 MiB", "800 bytes".
std::string format_bytes(size_t bytes);
// Parses a size for --memory-limit: "8G", "512M", "64K", "1000000" bytes,
// or "75%" of the machine's memory; throws naming `where`.
size_t parse_memory_size(const std::string& text, const std::string& where);

// Allocates and frees `bytes` (>= kBulkHugeBytes) 2 MiB-aligned, advised for
// huge pages, counted against memory_limit().
void* bulk_allocate(size_t bytes);
void bulk_free(void* p, size_t bytes) noexcept;

template <class T>
struct BulkAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = BulkAllocator<U>;
  };
  BulkAllocator() noexcept = default;
  template <class U>
  BulkAllocator(const BulkAllocator<U>&) noexcept {}
  T* allocate(size_t n) {
    if (n * sizeof(T) < kBulkHugeBytes) return std::allocator<T>::allocate(n);
    if (n > size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
    return static_cast<T*>(bulk_allocate(n * sizeof(T)));
  }
  void deallocate(T* p, size_t n) noexcept {
    if (n * sizeof(T) < kBulkHugeBytes) return std::allocator<T>::deallocate(p, n);
    bulk_free(p, n * sizeof(T));
  }
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... A>
  void construct(U* p, A&&... a) {
    ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
};
template <class T, class U>
bool operator==(const BulkAllocator<T>&, const BulkAllocator<U>&) noexcept {
  return true;
}

}  // namespace optivol
