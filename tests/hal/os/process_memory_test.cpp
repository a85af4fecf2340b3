#include "os/process_memory.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>

namespace gazestab::hal {
namespace {

TEST(ProcessMemory, StatusKibReadsTheNamedLine) {
  const char* status = "Name:\tgazestab\nVmHWM:\t    9316 kB\nVmRSS:\t    9012 kB\nVmRSSX:\t 1 kB\n";
  EXPECT_EQ(status_kib(status, "VmRSS"), 9012u);
  EXPECT_EQ(status_kib(status, "VmHWM"), 9316u);
  EXPECT_EQ(status_kib(status, "VmSwap"), std::nullopt);
  EXPECT_EQ(status_kib("VmRSS:\t kB\n", "VmRSS"), std::nullopt);
}

TEST(ProcessMemory, ResidentSetFromAFakeTreeAndThisProcess) {
  const auto root = std::filesystem::temp_directory_path() / "gazestab-process-memory-test";
  std::filesystem::create_directories(root / "proc/self");
  std::ofstream(root / "proc/self/status") << "VmHWM:\t 20 kB\nVmRSS:\t 10 kB\n";
  const ResidentSet fake = read_resident_set(root);
  std::filesystem::remove_all(root);
  EXPECT_EQ(fake.rss_kib, 10u);
  EXPECT_EQ(fake.hwm_kib, 20u);
  const ResidentSet self = read_resident_set();
  ASSERT_TRUE(self.rss_kib && self.hwm_kib);
  EXPECT_GT(*self.rss_kib, 0u);
  EXPECT_GE(*self.hwm_kib, *self.rss_kib);
}

TEST(ProcessMemory, FirstTouchOfFreshPagesCountsMinorFaults) {
  const PageFaults before = thread_page_faults();
  constexpr std::size_t kBytes = 64u << 20;  // above malloc's mmap threshold: fresh pages
  auto* bytes = static_cast<volatile char*>(std::malloc(kBytes));
  ASSERT_NE(bytes, nullptr);
  for (std::size_t i = 0; i < kBytes; i += 4096) bytes[i] = 1;
  const PageFaults after = thread_page_faults();
  std::free(const_cast<char*>(bytes));
  EXPECT_GE(after.minor - before.minor, 1000u);  // 16384 pages, fewer with huge pages
  EXPECT_GE(process_page_faults().minor, after.minor);
}

}  // namespace
}  // namespace gazestab::hal
