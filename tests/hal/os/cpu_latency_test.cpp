// The PM QoS request as the kernel reads it: one binary s32 written to the device, held open.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "os/cpu_latency.hpp"

namespace gazestab::hal {
namespace {

TEST(CpuLatencyRequest, WritesTheLatencyAsABinaryS32AndHoldsIt) {
  const std::string path = testing::TempDir() + "/cpu_dma_latency";
  std::ofstream(path).close();
  {
    CpuLatencyRequest request;
    ASSERT_TRUE(request.hold(25, path)) << request.error();
    EXPECT_TRUE(request.held());
    std::ifstream in(path, std::ios::binary);
    const std::vector<char> bytes{std::istreambuf_iterator<char>(in), {}};
    ASSERT_EQ(bytes.size(), sizeof(std::int32_t));
    std::int32_t written = -1;
    std::copy(bytes.begin(), bytes.end(), reinterpret_cast<char*>(&written));
    EXPECT_EQ(written, 25);
  }
  EXPECT_EQ(cpu_latency_access_error(path), 0);
  std::remove(path.c_str());
}

TEST(CpuLatencyRequest, ARefusalNamesTheDeviceAndTheErrno) {
  const std::string path = testing::TempDir() + "/no-such-dir/cpu_dma_latency";
  CpuLatencyRequest request;
  EXPECT_FALSE(request.hold(0, path));
  EXPECT_FALSE(request.held());
  EXPECT_EQ(request.error(), path + ": No such file or directory");
  EXPECT_NE(cpu_latency_access_error(path), 0);
}

}  // namespace
}  // namespace gazestab::hal
