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

// can-utils' notation for what hal::CanFrame cannot carry (lib.c parse_canframe/sprint_canframe).
TEST(CandumpFormat, ParsesExtendedRemoteAndErrorFramesAsSuch) {
  TextFrame f;
  ASSERT_EQ(parse_frame_text("1f334455#11.22", f), TextError::none);
  EXPECT_TRUE(f.extended());
  EXPECT_FALSE(f.remote() || f.error());
  EXPECT_EQ(f.id(), 0x1F334455U);
  EXPECT_EQ(f.dlc, 2);
  ASSERT_EQ(parse_frame_text("123#R3", f), TextError::none);
  EXPECT_TRUE(f.remote());
  EXPECT_FALSE(f.extended());
  EXPECT_EQ(f.id(), 0x123U);
  EXPECT_EQ(f.dlc, 3);
  ASSERT_EQ(parse_frame_text("00000123#r", f), TextError::none);
  EXPECT_TRUE(f.remote() && f.extended());
  EXPECT_EQ(f.dlc, 0);
  ASSERT_EQ(parse_frame_text("20000040#0000000000000000", f), TextError::none);
  EXPECT_TRUE(f.error());
  EXPECT_FALSE(f.extended());
  EXPECT_EQ(f.id(), 0x40U);  // CAN_ERR_BUSOFF
  hal::CanFrame data;
  for (const char* not_data : {"1F334455#11", "123#R3", "20000040#00"}) {
    EXPECT_FALSE(parse_frame(not_data, data)) << not_data;
  }
}

TEST(CandumpFormat, NamesWhyATextIsNoFrame) {
  TextFrame f;
  EXPECT_EQ(parse_frame_text("hello", f), TextError::no_delimiter);
  EXPECT_EQ(parse_frame_text("800#00", f), TextError::bad_id);
  EXPECT_EQ(parse_frame_text("12#00", f), TextError::bad_id);
  EXPECT_EQ(parse_frame_text("40000000#00", f), TextError::bad_id);  // an RTR flag in the digits
  EXPECT_EQ(parse_frame_text("123#0", f), TextError::bad_data);
  EXPECT_EQ(parse_frame_text("123#000102030405060708", f), TextError::bad_data);
  EXPECT_EQ(parse_frame_text("123#R9", f), TextError::bad_remote);
  EXPECT_EQ(parse_frame_text("123#R12", f), TextError::bad_remote);
  EXPECT_EQ(parse_frame_text("20000040#R", f), TextError::bad_remote);
  EXPECT_EQ(parse_frame_text("123##1AA", f), TextError::fd_frame);
  LogFields fields;
  EXPECT_EQ(split_log_line("(1.5) vcan0 123#00", fields), TextError::not_log_line);
  ASSERT_EQ(split_log_line("(0000000002.000001) can1 1F334455#1122\r\n", fields), TextError::none);
  EXPECT_EQ(fields.time_ns, 2'000'001'000);
  EXPECT_EQ(fields.iface, "can1");
  EXPECT_EQ(fields.frame, "1F334455#1122");
  for (const TextError e : {TextError::no_delimiter, TextError::bad_id, TextError::bad_data,
                            TextError::bad_remote, TextError::fd_frame, TextError::not_log_line}) {
    EXPECT_NE(describe(e), describe(TextError::none));
  }
}

TEST(CandumpFormat, PrintsEveryKindAsCandumpDoes) {
  for (const std::string text : {"003#1CB0050100", "7FF#", "1F334455#1122", "00000001#", "123#R",
                                 "123#R8", "1F334455#R2", "20000044#0010000000000A0B"}) {
    TextFrame f;
    ASSERT_EQ(parse_frame_text(text, f), TextError::none) << text;
    std::array<char, kFrameTextMax> buf{};
    EXPECT_EQ(std::string(buf.data(), print_frame_text(f, buf)), text);
  }
  TextFrame longest;
  ASSERT_EQ(parse_frame_text("1FFFFFFF#0001020304050607", longest), TextError::none);
  std::array<char, kFrameTextMax - 1> short_by_one{};
  EXPECT_EQ(print_frame_text(longest, short_by_one), 0U);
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
