#include <gtest/gtest.h>

#include <array>
#include <string>

#include "candump_format.hpp"

namespace gazestab::tools {
namespace {

TEST(CandumpFormat, ParsesCansendFrames) {
  hal::CanFrame f;
  ASSERT_TRUE(parse_frame("003#1CB0050100", f));
  EXPECT_EQ(f.id, 0x003U);
  EXPECT_EQ(f.dlc, 5);
  EXPECT_EQ(f.data[1], 0xB0);
  ASSERT_TRUE(parse_frame("003#1c.b0.05.01.00", f));
  EXPECT_EQ(frame_to_string(f), "003#1CB0050100");
  ASSERT_TRUE(parse_frame("7FF#", f));
  EXPECT_EQ(f.dlc, 0);
  for (const char* bad : {"", "003", "03#00", "800#00", "0003#00", "12345678#00", "003#1", "003#GG",
                          "003#R", "003#000102030405060708", "003##100"}) {
    EXPECT_FALSE(parse_frame(bad, f)) << bad;
  }
}

TEST(CandumpFormat, LogLineRoundTrip) {
  const std::string line = "(1436509052.249713) vcan0 111#E80300000000FFFF";
  LogLine l;
  ASSERT_TRUE(parse_log_line(line + "\n", l));
  EXPECT_EQ(l.iface_name(), "vcan0");
  EXPECT_EQ(l.frame.id, 0x111U);
  EXPECT_EQ(l.frame.dlc, 8);
  EXPECT_EQ(l.frame.rx_time_ns, 1436509052249713000LL);
  std::array<char, kLogLineMax> buf{};
  const auto n = print_log_line(l.frame, l.iface_name(), buf);
  EXPECT_EQ(std::string(buf.data(), n), line);
  // candump pads seconds to 10 digits; canplayer accepts what we print.
  l.frame.rx_time_ns = 1'000'500'000;
  EXPECT_EQ(std::string(buf.data(), print_log_line(l.frame, "can0", buf)), "(0000000001.000500) can0 111#E80300000000FFFF");
  for (const char* bad : {"111#00", "(1.5) vcan0 111#00", "(1.000000)vcan0 111#00", "(x.000000) vcan0 111#00",
                          "(1.000000) vcan0", "(1.000000) averyveryverylongname 111#00", "(-1.000000) v 1#00"}) {
    EXPECT_FALSE(parse_log_line(bad, l)) << bad;
  }
}

// fuzz_candump's finding: "\0an0" was taken as an interface whose name reads as "", which
// print_log_line then refuses (no round trip). Control characters are no interface name.
TEST(CandumpFormat, LogLineRefusesControlCharactersInTheInterface) {
  LogLine l;
  using namespace std::string_literals;
  for (const std::string& bad : {"(1436509052.251000) \0an0 113#0002"s,
                                "(1436509052.251000) \x01!can0 161#00"s,
                                "(1436509052.251000) can\t0 161#00"s}) {
    EXPECT_FALSE(parse_log_line(bad, l)) << bad;
  }
  EXPECT_TRUE(parse_log_line("(1436509052.251000) can0 113#0002", l));
}

TEST(CandumpFormat, PrintRefusesSmallBuffers) {
  hal::CanFrame f;
  f.id = 0x123;
  f.dlc = 8;
  std::array<char, 20> small{};
  EXPECT_EQ(print_frame(f, small), 0U);
  std::array<char, kFrameTextMax> ok{};
  EXPECT_EQ(print_frame(f, ok), 20U);
}

}  // namespace
}  // namespace gazestab::tools
