// The SPSC ring between the control loop and the log thread, with a real producer thread and a
// real consumer thread (tools/sanitize.sh runs it under TSan too): every record pushed arrives
// once, in order, and every refused push is counted as dropped; the capacity asked for is rounded
// up to a power of two.
#include <gtest/gtest.h>

#include <cstdint>
#include <thread>

#include "loop/spsc_ring.hpp"

namespace gazestab::loop {
namespace {

struct Record {
  std::uint64_t sequence = 0;
  std::uint64_t check = 0;  ///< ~sequence: a torn copy shows
};

TEST(SpscRing, TwoThreadsSeeEveryAcceptedRecordOnceInOrder) {
  constexpr std::uint64_t kRecords = 200'000;
  SpscRing<Record> ring(64);
  std::uint64_t refused = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kRecords; ++i) {
      while (!ring.push({i, ~i})) ++refused;  // full: the loop would drop it; here we retry
    }
  });
  std::uint64_t expected = 0;
  bool torn = false;
  bool out_of_order = false;
  Record r;
  while (expected < kRecords) {
    if (!ring.pop(r)) continue;
    torn = torn || r.check != ~r.sequence;
    out_of_order = out_of_order || r.sequence != expected;
    ++expected;
  }
  producer.join();
  EXPECT_FALSE(torn);
  EXPECT_FALSE(out_of_order);
  EXPECT_FALSE(ring.pop(r));
  EXPECT_EQ(ring.dropped(), refused);
}

TEST(SpscRing, HoldsItsCapacityRoundedUpToAPowerOfTwoThenDropsAndCounts) {
  SpscRing<Record> ring(100);
  ASSERT_EQ(ring.capacity(), 128u);
  for (std::uint64_t i = 0; i < 128; ++i) ASSERT_TRUE(ring.push({i, ~i}));
  EXPECT_FALSE(ring.push({128, ~std::uint64_t{128}}));
  EXPECT_EQ(ring.dropped(), 1u);
  Record r;
  ASSERT_TRUE(ring.pop(r));
  EXPECT_EQ(r.sequence, 0u);
  EXPECT_TRUE(ring.push({128, ~std::uint64_t{128}}));  // room again
}

}  // namespace
}  // namespace gazestab::loop
