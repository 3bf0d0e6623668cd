// The bulk allocator (include/optivol/bulk_allocator.h).
#include "optivol/bulk_allocator.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "optivol/error.h"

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

// The memory limit (--memory-limit): a large array that would pass it is
// refused before any byte is taken, by an Error that names the scope's file
// and purpose, the bytes asked (whole 2 MiB pages), those held and the
// limit; arrays under it are counted while they live and released after.
TEST(MemoryLimit, RefusesAnArrayBeforeAllocatingAndNamesItsScope) {
  set_memory_limit(size_t(64) << 20);
  ASSERT_EQ(memory_in_use(), 0u);
  {
    std::vector<float, BulkAllocator<float>> held(size_t(8) << 20);  // 32 MiB
    EXPECT_EQ(memory_in_use(), size_t(32) << 20);
    const MemoryScope scope("head.nii", "its gradient volume");
    try {
      std::vector<uint32_t, BulkAllocator<uint32_t>> grad(size_t(10) << 20);  // 40 MiB
      ADD_FAILURE() << "40 MiB over 32 MiB held passed a 64 MiB limit";
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind("head.nii: needs 40.0 MiB more for its gradient volume", 0), 0u) << m;
      EXPECT_NE(m.find("memory limit of 64.0 MiB (32.0 MiB held already"), std::string::npos) << m;
    }
    EXPECT_EQ(memory_in_use(), size_t(32) << 20);  // nothing taken by the refused array
    // 31 MiB more rounds to 32 MiB of whole pages: exactly the limit, allowed.
    std::vector<uint8_t, BulkAllocator<uint8_t>> fits(size_t(31) << 20);
    EXPECT_EQ(memory_in_use(), size_t(64) << 20);
    // Small arrays (under 2 MiB) are not counted, nor refused.
    std::vector<uint8_t, BulkAllocator<uint8_t>> small(size_t(1) << 20);
    EXPECT_EQ(memory_in_use(), size_t(64) << 20);
    EXPECT_THROW(check_memory("mesh.msh", "its tetrahedra", 1), Error);
  }
  EXPECT_EQ(memory_in_use(), 0u);
  // Without a scope the message still says what was asked.
  try {
    std::vector<float, BulkAllocator<float>> a(size_t(20) << 20);
    ADD_FAILURE() << "80 MiB passed a 64 MiB limit";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("memory: needs 80.0 MiB more", 0), 0u) << e.what();
  }
  set_memory_limit(0);
  EXPECT_EQ(memory_limit(), physical_memory_bytes() / 4 * 3);
}

// --memory-limit's sizes: binary units, bytes, or a share of the machine.
TEST(MemoryLimit, ParsesSizesAndRefusesOthers) {
  EXPECT_EQ(parse_memory_size("8G", "f"), size_t(8) << 30);
  EXPECT_EQ(parse_memory_size("512M", "f"), size_t(512) << 20);
  EXPECT_EQ(parse_memory_size("1.5GiB", "f"), size_t(3) << 29);
  EXPECT_EQ(parse_memory_size("64K", "f"), size_t(64) << 10);
  EXPECT_EQ(parse_memory_size("1000000", "f"), size_t(1000000));
  EXPECT_NEAR(double(parse_memory_size("50%", "f")), double(physical_memory_bytes()) / 2, 1.0);
  for (const char* bad : {"", "abc", "-1G", "0", "5X", "G", "nan", "inf"}) {
    try {
      parse_memory_size(bad, "command line (--memory-limit)");
      ADD_FAILURE() << "'" << bad << "' was taken";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("command line (--memory-limit): ", 0), 0u) << e.what();
    }
  }
}

}  // namespace
}  // namespace optivol
