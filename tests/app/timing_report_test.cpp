#include "app/timing_report.hpp"

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

namespace gazestab::app {
namespace {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

loop::LoopTiming sample_timing() {
  loop::LoopTiming t;
  for (const std::int64_t ns : {2'500, 2'900, 3'100, 12'000'000}) t.wakeup.record_ns(ns);  // the last overflows
  for (const std::int64_t ns : {800, 900, 1'400, 1'600}) t.compute.record_ns(ns);
  t.cycles = 4;
  return t;
}

TEST(CyclictestHistogram, OneLinePerBinThenCyclictestsTrailers) {
  const auto lines = lines_of(cyclictest_histogram(sample_timing()));
  ASSERT_EQ(lines.size(), 2u + 10000u + 5u);
  EXPECT_EQ(lines[1], "# Histogram");
  EXPECT_EQ(lines[2 + 0], "000000 000000 000002");  // bin 0: two compute samples below 1 us
  EXPECT_EQ(lines[2 + 1], "000001 000000 000002");
  EXPECT_EQ(lines[2 + 2], "000002 000002 000000");
  EXPECT_EQ(lines[2 + 3], "000003 000001 000000");
  EXPECT_EQ(lines[2 + 9999], "009999 000000 000000");
  EXPECT_EQ(lines[10002], "# Total: 000000003 000000004");
  EXPECT_EQ(lines[10003], "# Min Latencies: 00002 00000");
  EXPECT_EQ(lines[10004], "# Avg Latencies: 03002 00001");  // (2.5 + 2.9 + 3.1 + 12000) / 4 us
  EXPECT_EQ(lines[10005], "# Max Latencies: 12000 00001");
  EXPECT_EQ(lines[10006], "# Histogram Overflows: 00001 00000");
}

TEST(BenchJson, SaysWhereItRanBesideTheTiming) {
  RunResult r;
  r.timing = sample_timing();
  r.loop_wall_ns = 2'000'000'000;
  r.loop_cpu_ns = 50'000'000;
  r.rt.fifo = true;
  const BenchContext context{R"(gazestab bench-loop --json "a b.json")", 4000.0,
                             hal::KernelInfo{"6.18.0", "#1 SMP PREEMPT_DYNAMIC", std::nullopt}};
  const std::string json = bench_json(r, context);
  for (const char* part : {R"("mean": 3002.1)", R"("cpu_share": 0.02500)", R"("sched_fifo": true)",
                           R"("mlockall": false)", R"("rate_hz": 4000)", R"("kernel_release": "6.18.0")",
                           R"("preemption": "PREEMPT_DYNAMIC")",
                           R"("command_line": "gazestab bench-loop --json \"a b.json\"")", R"("cycles": 4)"}) {
    EXPECT_NE(json.find(part), std::string::npos) << part << " not in " << json;
  }
}

}  // namespace
}  // namespace gazestab::app
