// MTData layouts (xsens-mt-protocol.md §3 table), round trips, length mismatch and counter gaps.
#include <gtest/gtest.h>

#include <array>

#include "test_helpers.hpp"
#include "xsens_mt/mt_data.hpp"

namespace gazestab::xsens {
namespace {

struct LayoutRow {
  std::uint16_t mode;
  std::uint32_t settings;
  std::size_t length;
};

TEST(XsensMtDataLayout, LengthsOfTheDocumentedConfigurations) {
  constexpr LayoutRow ROWS[] = {
      {0x0002, 0x00000000, 36}, {0x0002, 0x00000001, 38}, {0x0006, 0x00000001, 54},
      {0x0006, 0x00000005, 50}, {0x0006, 0x00000004, 48}, {0x0006, 0x00000009, 74},
      {0x0002, 0x00000051, 14}, {0x0004, 0x00000001, 18}, {0x0003, 0x00000001, 42},
      {0x0002, 0x00000031, 14}, {0x000A, 0x00000400, 38},
  };
  for (const LayoutRow& row : ROWS) {
    const MtDataLayout layout = mtdata_layout(row.mode, row.settings);
    EXPECT_TRUE(layout.supported) << row.mode << "/" << row.settings;
    EXPECT_EQ(layout.length, row.length) << row.mode << "/" << row.settings;
  }
}

TEST(XsensMtDataLayout, UnsupportedModesAreRefused) {
  EXPECT_FALSE(mtdata_layout(OUTPUTMODE_RAW, 0).supported);
  EXPECT_FALSE(mtdata_layout(0, 0).supported);
  EXPECT_FALSE(mtdata_layout(OUTPUTMODE_CALIB, 0x00000300).supported);  // double
  EXPECT_FALSE(mtdata_layout(OUTPUTMODE_ORIENT, 0x0000000C).supported);  // reserved orient mode
}

TEST(XsensMtDataDecode, GyroOnlyOffsets) {
  // gyrX 0, gyrY 4, gyrZ 8, counter @12 (§3 table)
  const auto data = test::hex("3F800000 40000000 C0400000 FFFF");
  MtSample sample;
  ASSERT_TRUE(decode_mtdata(data, mtdata_layout(0x0002, 0x00000051), sample));
  EXPECT_EQ(sample.gyr, (std::array{1.0F, 2.0F, -3.0F}));
  EXPECT_EQ(sample.counter, 0xFFFF);
}

TEST(XsensMtDataDecode, TemperatureComesFirst) {
  // temp, gyr, mag, counter (acc disabled)
  const auto data = test::hex("41C80000 00000000 00000000 411CF5C3 0000 0000 0000 0000 0000 0000 0001");
  MtSample sample;
  ASSERT_TRUE(decode_mtdata(data, mtdata_layout(0x0003, 0x00000011), sample));  // no acc
  EXPECT_EQ(sample.temp, 25.0F);
  EXPECT_EQ(sample.gyr[2], 9.81F);
  EXPECT_EQ(sample.counter, 1);
}

TEST(XsensMtDataDecode, FixedPoint1220) {
  // 1.5 * 2^20 = 0x00180000, -0.25 * 2^20 = 0xFFFC0000
  const auto data = test::hex("00180000 FFFC0000 00000000");
  MtSample sample;
  ASSERT_TRUE(decode_mtdata(data, mtdata_layout(0x0002, 0x00000150), sample));
  EXPECT_EQ(sample.gyr, (std::array{1.5F, -0.25F, 0.0F}));
}

TEST(XsensMtDataDecode, RoundTripEveryOrientation) {
  for (const std::uint32_t settings : {0x1U, 0x5U, 0x9U, 0x101U}) {
    const MtDataLayout layout = mtdata_layout(0x0007, settings);
    MtSample in;
    in.temp = 21.5F;
    in.acc = {1, 2, 3};
    in.gyr = {0.25F, -0.5F, 0.125F};
    in.mag = {0.5F, 0.25F, -1};
    in.quat = {1, 0, 0, 0};
    in.euler = {10, -20, 30};
    in.matrix = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    in.counter = 4242;
    std::array<std::uint8_t, 128> payload{};
    ASSERT_EQ(encode_mtdata(in, layout, payload), layout.length);
    MtSample out;
    ASSERT_TRUE(decode_mtdata(std::span(payload).first(layout.length), layout, out));
    EXPECT_EQ(out.gyr, in.gyr);
    EXPECT_EQ(out.temp, in.temp);
    EXPECT_EQ(out.counter, in.counter);
    EXPECT_EQ(out.quat, layout.orientation == Orientation::quaternion ? in.quat : MtSample{}.quat);
    EXPECT_EQ(out.euler, layout.orientation == Orientation::euler ? in.euler : MtSample{}.euler);
    EXPECT_EQ(out.matrix, layout.orientation == Orientation::matrix ? in.matrix : MtSample{}.matrix);
  }
}

MtMessage mtdata_message(std::span<const std::uint8_t> data) {
  return {BID_MASTER, to_byte(Mid::MTData), data};
}

TEST(XsensMtDataDecoder, LengthMismatchIsCountedNotDecoded) {
  MtDataDecoder decoder(mtdata_layout(0x0002, 0x00000001));
  const std::array<std::uint8_t, 36> short_payload{};
  MtSample sample;
  sample.counter = 77;
  EXPECT_EQ(decoder.decode(mtdata_message(short_payload), sample), MtDataDecoder::Result::bad_length);
  EXPECT_EQ(sample.counter, 77);
  EXPECT_EQ(decoder.stats().length_mismatch, 1U);
  EXPECT_EQ(decoder.stats().samples, 0U);
}

TEST(XsensMtDataDecoder, CounterGapsAcrossThe16BitWrap) {
  const MtDataLayout layout = mtdata_layout(0x0002, 0x00000051);
  MtDataDecoder decoder(layout);
  MtSample sample;
  for (const int counter : {65533, 65534, 65535, 0, 1, 4, 5}) {
    sample.counter = static_cast<std::uint16_t>(counter);
    std::array<std::uint8_t, 14> payload{};
    encode_mtdata(sample, layout, payload);
    ASSERT_EQ(decoder.decode(mtdata_message(payload), sample), MtDataDecoder::Result::sample);
  }
  EXPECT_EQ(decoder.stats().samples, 7U);
  EXPECT_EQ(decoder.stats().counter_gaps, 1U);
  EXPECT_EQ(decoder.stats().lost_samples, 2U);
}

TEST(XsensMtDataDecoder, ErrorMessagesAreCountedWithTheirCode) {
  MtDataDecoder decoder(mtdata_layout(0x0002, 0x00000001));
  const std::array<std::uint8_t, 1> code{0x18};
  MtSample sample;
  EXPECT_EQ(decoder.decode({BID_MASTER, to_byte(Mid::Error), code}, sample),
            MtDataDecoder::Result::device_error);
  EXPECT_EQ(decoder.stats().device_errors, 1U);
  EXPECT_EQ(decoder.stats().last_error_code, 0x18);
  EXPECT_EQ(decoder.decode({BID_MASTER, to_byte(Mid::GoToConfigAck), {}}, sample),
            MtDataDecoder::Result::other);
  EXPECT_EQ(decoder.stats().other_messages, 1U);
}

}  // namespace
}  // namespace gazestab::xsens
