// The bulk allocator (include/optivol/bulk_allocator.h).
#include "optivol/bulk_allocator.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace optivol {
namespace {

// The VmFlags line of the mapping of /proc/self/smaps that holds address p
// ("" when it cannot be read).
std::string vm_flags_at(const void* p) {
  std::ifstream in("/proc/self/smaps");
  const uintptr_t a = reinterpret_cast<uintptr_t>(p);
  std::string line;
  bool inside = false;
  while (std::getline(in, line)) {
    uintptr_t lo = 0, hi = 0;
    char dash = 0;
    std::istringstream head(line);
    if (head >> std::hex >> lo >> dash >> hi && dash == '-') {
      inside = lo <= a && a < hi;
      continue;
    }
    if (inside && line.rfind("VmFlags:", 0) == 0) return line;
  }
  return "";
}

// A large array is 2 MiB-aligned and its mapping carries the huge-page
// advice ("hg" in the kernel's VmFlags; skipped where the kernel has no
// transparent huge pages, as madvise then fails); a small one is an ordinary
// allocation; both hold what is written to them.
TEST(BulkAllocator, LargeArraysAreHugePageAlignedAndAdvised) {
  std::vector<float, BulkAllocator<float>> big(3 * (kBulkHugeBytes / sizeof(float)) + 17);
  for (size_t i = 0; i < big.size(); ++i) big[i] = float(i % 1000);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(big.data()) % kBulkHugeBytes, 0u);
  double sum = 0;
  for (float x : big) sum += x;
  const size_t n = big.size();
  double expect = 0;
  for (size_t i = 0; i < n; ++i) expect += double(i % 1000);
  EXPECT_EQ(sum, expect);
  std::vector<uint8_t, BulkAllocator<uint8_t>> small(1000, 7);
  EXPECT_EQ(small[999], 7);
  std::ifstream thp("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string mode;
  std::getline(thp, mode);
  if (mode.empty() || mode.find("[never]") != std::string::npos)
    GTEST_SKIP() << "no transparent huge pages on this kernel";
  const std::string flags = vm_flags_at(big.data());
  ASSERT_FALSE(flags.empty()) << "no smaps entry for the array";
  EXPECT_NE(flags.find(" hg"), std::string::npos) << flags;
}

}  // namespace
}  // namespace optivol
