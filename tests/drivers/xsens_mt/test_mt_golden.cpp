// Every example frame of xsens-mt-protocol.md §1: the builder reproduces it byte for byte and the
// parser accepts it; the MTData example decodes to its documented values.
#include <gtest/gtest.h>

#include <array>
#include <cctype>
#include <string>
#include <string_view>

#include "test_helpers.hpp"
#include "xsens_mt/mt_data.hpp"
#include "xsens_mt/mt_frame.hpp"
#include "xsens_mt/mt_parser.hpp"

namespace gazestab::xsens {
namespace {

using test::hex;

struct Golden {
  std::string_view name;
  std::uint8_t bid;
  std::uint8_t mid;
  std::string_view data;
  std::string_view frame;
};

constexpr Golden GOLDEN[] = {
    {"GoToConfig", 0xFF, 0x30, "", "FA FF 30 00 D1"},
    {"GoToConfigAck", 0xFF, 0x31, "", "FA FF 31 00 D0"},
    {"GoToMeasurement", 0xFF, 0x10, "", "FA FF 10 00 F1"},
    {"GoToMeasurementAck", 0xFF, 0x11, "", "FA FF 11 00 F0"},
    {"WakeUpAck", 0xFF, 0x3F, "", "FA FF 3F 00 C2"},
    {"ReqDID", 0xFF, 0x00, "", "FA FF 00 00 01"},
    {"ReqProductCode", 0xFF, 0x1C, "", "FA FF 1C 00 E5"},
    {"ReqFWRev", 0xFF, 0x12, "", "FA FF 12 00 EF"},
    {"ReqConfiguration", 0xFF, 0x0C, "", "FA FF 0C 00 F5"},
    {"ReqDataLength", 0xFF, 0x0A, "", "FA FF 0A 00 F7"},
    {"InitBus", 0xFF, 0x02, "", "FA FF 02 00 FF"},
    {"ReqOutputMode", 0xFF, 0xD0, "", "FA FF D0 00 31"},
    {"ReqOutputSettings", 0xFF, 0xD2, "", "FA FF D2 00 2F"},
    {"ReqPeriod", 0xFF, 0x04, "", "FA FF 04 00 FD"},
    {"ReqBaudrate", 0xFF, 0x18, "", "FA FF 18 00 E9"},
    {"SetOutputMode 0x0002", 0xFF, 0xD0, "00 02", "FA FF D0 02 00 02 2D"},
    {"SetOutputMode 0x0006", 0xFF, 0xD0, "00 06", "FA FF D0 02 00 06 29"},
    {"SetOutputSettings 0x0", 0xFF, 0xD2, "00 00 00 00", "FA FF D2 04 00 00 00 00 2B"},
    {"SetOutputSettings 0x1", 0xFF, 0xD2, "00 00 00 01", "FA FF D2 04 00 00 00 01 2A"},
    {"SetOutputSettings 0x4", 0xFF, 0xD2, "00 00 00 04", "FA FF D2 04 00 00 00 04 27"},
    {"SetOutputSettings 0x5", 0xFF, 0xD2, "00 00 00 05", "FA FF D2 04 00 00 00 05 26"},
    {"SetOutputSettings 0x51", 0xFF, 0xD2, "00 00 00 51", "FA FF D2 04 00 00 00 51 DA"},
    {"SetPeriod 1152", 0xFF, 0x04, "04 80", "FA FF 04 02 04 80 77"},
    {"SetPeriod 576", 0xFF, 0x04, "02 40", "FA FF 04 02 02 40 B9"},
    {"SetPeriod 225", 0xFF, 0x04, "00 E1", "FA FF 04 02 00 E1 1A"},
    {"SetOutputSkipFactor 0", 0xFF, 0xD4, "00 00", "FA FF D4 02 00 00 2B"},
    {"SetOutputSkipFactor 0xFFFF", 0xFF, 0xD4, "FF FF", "FA FF D4 02 FF FF 2D"},
    {"SetBaudrate 115k2", 0xFF, 0x18, "02", "FA FF 18 01 02 E6"},
    {"SetBaudrate 921k6", 0xFF, 0x18, "80", "FA FF 18 01 80 68"},
    {"SetBaudrateAck", 0xFF, 0x19, "", "FA FF 19 00 E8"},
    {"ReqData", 0xFF, 0x34, "", "FA FF 34 00 CD"},
    {"ReqData BID_MT", 0x01, 0x34, "", "FA 01 34 00 CB"},
    {"Reset", 0xFF, 0x40, "", "FA FF 40 00 C1"},
    {"SetErrorMode 1", 0xFF, 0xDA, "00 01", "FA FF DA 02 00 01 24"},
    {"MTData calib+counter", 0xFF, 0x32,
     "00000000 00000000 411CF5C3 3C23D70A BCA3D70A 3F000000 3E99999A 3DCCCCCD BF4CCCCD 04D2",
     "FA FF 32 26 00000000 00000000 411CF5C3 3C23D70A BCA3D70A 3F000000 3E99999A 3DCCCCCD "
     "BF4CCCCD 04D2 AF"},
};

class XsensGoldenFrame : public ::testing::TestWithParam<Golden> {};

TEST_P(XsensGoldenFrame, BuilderReproducesTheDocumentedBytes) {
  const Golden& golden = GetParam();
  std::array<std::uint8_t, MAXSHORTMSGLEN> out{};
  const auto data = hex(golden.data);
  const std::size_t size = build_frame(golden.bid, golden.mid, data, out);
  EXPECT_EQ(std::vector(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(size)),
            hex(golden.frame));
}

TEST_P(XsensGoldenFrame, ParserAcceptsItWithItsMidAndData) {
  const Golden& golden = GetParam();
  MtParser parser;
  const auto frame = hex(golden.frame);
  ASSERT_EQ(parser.feed(frame), frame.size());
  MtMessage message;
  ASSERT_TRUE(parser.next(message));
  EXPECT_EQ(message.bid, golden.bid);
  EXPECT_EQ(message.mid, golden.mid);
  EXPECT_EQ(std::vector(message.data.begin(), message.data.end()), hex(golden.data));
  EXPECT_FALSE(parser.next(message));
  EXPECT_EQ(parser.stats().frames, 1U);
  EXPECT_EQ(parser.stats().skipped_bytes, 0U);
}

std::string test_name(const ::testing::TestParamInfo<Golden>& param_info) {
  std::string name;
  for (const char c : param_info.param.name) {
    if (std::isalnum(static_cast<unsigned char>(c)) != 0) name += c;
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(Doc, XsensGoldenFrame, ::testing::ValuesIn(GOLDEN), test_name);

TEST(XsensGoldenMtData, ExampleDecodesToItsValues) {
  const auto frame = hex(GOLDEN[std::size(GOLDEN) - 1].frame);
  const std::span data = std::span(frame).subspan(LEN_MSGHEADER, 0x26);
  MtSample sample;
  ASSERT_TRUE(decode_mtdata(data, mtdata_layout(0x0002, 0x00000001), sample));
  EXPECT_EQ(sample.acc, (std::array{0.0F, 0.0F, 9.81F}));
  EXPECT_EQ(sample.gyr, (std::array{0.01F, -0.02F, 0.5F}));
  EXPECT_EQ(sample.mag, (std::array{0.3F, 0.1F, -0.8F}));
  EXPECT_EQ(sample.counter, 1234);
}

TEST(XsensGoldenMtData, EncodeReproducesTheExamplePayload) {
  const auto frame = hex(GOLDEN[std::size(GOLDEN) - 1].frame);
  MtSample sample;
  sample.acc = {0.0F, 0.0F, 9.81F};
  sample.gyr = {0.01F, -0.02F, 0.5F};
  sample.mag = {0.3F, 0.1F, -0.8F};
  sample.counter = 1234;
  std::array<std::uint8_t, 64> payload{};
  const std::size_t size = encode_mtdata(sample, mtdata_layout(0x0002, 0x00000001), payload);
  ASSERT_EQ(size, 0x26U);
  EXPECT_TRUE(std::equal(payload.begin(), payload.begin() + 0x26,
                         frame.begin() + static_cast<std::ptrdiff_t>(LEN_MSGHEADER)));
}

TEST(XsensGoldenFrameBuilder, GenericAckChecksum) {
  // "Ack with no data: FA FF <MID+1> 00 <(-(0xFF+MID+1))&0xFF>"
  for (unsigned mid = 0; mid < 0xFF; ++mid) {
    std::array<std::uint8_t, 5> out{};
    ASSERT_EQ(build_frame(BID_MASTER, static_cast<std::uint8_t>(mid + 1), {}, out), 5U);
    EXPECT_EQ(out[4], static_cast<std::uint8_t>(-(0xFF + mid + 1) & 0xFF));
  }
}

TEST(XsensGoldenFrameBuilder, ExtendedLengthAboveMaxShortDataLen) {
  std::vector<std::uint8_t> data(300, 0xAB);
  std::vector<std::uint8_t> out(frame_size(data.size()));
  ASSERT_EQ(build_frame(Mid::MTData, data, out), 307U);
  EXPECT_EQ(out[3], EXTLENCODE);
  EXPECT_EQ(out[4], 0x01);
  EXPECT_EQ(out[5], 0x2C);
  EXPECT_TRUE(checksum_valid(std::span(out).subspan(1)));
  MtParser parser;
  parser.feed(out);
  MtMessage message;
  ASSERT_TRUE(parser.next(message));
  EXPECT_EQ(message.data.size(), 300U);
  EXPECT_EQ(message.data[299], 0xAB);
}

// The sum is mod 256 however many times the bytes wrap it (checksum_valid adds in a uint8_t).
TEST(XsensGoldenChecksum, IsTheByteSumModulo256) {
  std::vector<std::uint8_t> body(1000, 0xFF);  // 255000 = 0x3E418: 0x18 mod 256
  EXPECT_FALSE(checksum_valid(body));
  body.back() = static_cast<std::uint8_t>(0xFF - 0x18);  // 0x3E400: 0 mod 256
  EXPECT_TRUE(checksum_valid(body));
  body.front() = 0xFE;
  EXPECT_FALSE(checksum_valid(body));
  EXPECT_TRUE(checksum_valid(std::vector<std::uint8_t>{0x80, 0x80}));
  EXPECT_FALSE(checksum_valid(std::vector<std::uint8_t>{0x80, 0x7F}));
}

TEST(XsensGoldenFrameBuilder, RefusesTooSmallBufferAndTooLongData) {
  std::array<std::uint8_t, 4> small{};
  EXPECT_EQ(build_frame(Mid::GoToConfig, {}, small), 0U);
  std::vector<std::uint8_t> huge(MAXDATALEN + 1);
  std::vector<std::uint8_t> out(MAXMSGLEN + 8);
  EXPECT_EQ(build_frame(Mid::MTData, huge, out), 0U);
}

TEST(XsensGoldenError, ErrorMessageDecodesWithItsText) {
  MtParser parser;
  std::array<std::uint8_t, 8> frame{};
  const std::array<std::uint8_t, 1> code{0x04};
  parser.feed(std::span(frame).first(build_frame(Mid::Error, code, frame)));
  MtMessage message;
  ASSERT_TRUE(parser.next(message));
  ASSERT_EQ(error_code_of(message), 0x04);
  EXPECT_EQ(error_text(0x04), "The message is invalid or not implemented");
  EXPECT_EQ(error_text(0x03), "Period sent is invalid");
  EXPECT_EQ(error_text(0x20), "Baud rate does not comply with valid range");
  EXPECT_EQ(error_text(0x77), "unknown error code");
}

}  // namespace
}  // namespace gazestab::xsens
