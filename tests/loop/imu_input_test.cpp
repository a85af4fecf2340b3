// The IMU stream's plausibility: gyro samples beyond the MTx's range or not finite are rejected
// (counted, never kept: the IMU goes stale), and a stream read at the wrong baud rate (bytes,
// only checksum failures) is recognised as garbled, while the right rate never is.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "loop/imu_input.hpp"
#include "uart_resample.hpp"
#include "xsens_mt/mt_frame.hpp"

namespace gazestab::loop {
namespace {

constexpr double kRange = 1200.0 * 3.14159265358979323846 / 180.0;
constexpr std::int64_t kMs = 1'000'000;

const xsens::MtDataLayout kLayout =
    xsens::mtdata_layout(xsens::OUTPUTMODE_CALIB, xsens::OUTPUTSETTINGS_TIMESTAMP_SAMPLECNT);

std::vector<std::uint8_t> mtdata(float gx, float gy, float gz, std::uint16_t counter) {
  xsens::MtSample sample;
  sample.gyr = {gx, gy, gz};
  sample.counter = counter;
  std::array<std::uint8_t, 128> payload{};
  const auto n = xsens::encode_mtdata(sample, kLayout, payload);
  std::vector<std::uint8_t> frame(xsens::MAXSHORTMSGLEN);
  frame.resize(xsens::build_frame(xsens::Mid::MTData, std::span(payload).first(n), frame));
  return frame;
}

void feed(ImuInput& imu, const std::vector<std::uint8_t>& bytes, std::int64_t t_ns) {
  imu.feed(bytes, t_ns, [](const xsens::MtMessage&) {});
}

TEST(ImuInput, SamplesBeyondTheRangeOrNotFiniteAreRejected) {
  ImuInput imu(kLayout, kRange);
  feed(imu, mtdata(0.1F, -0.2F, 0.3F, 0), 10 * kMs);
  ASSERT_EQ(imu.take_new_samples(), 1U);
  EXPECT_FALSE(imu.gyro_implausible());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const float edge = static_cast<float>(kRange) * 1.001F;
  std::uint16_t counter = 1;
  for (const auto& bad : {std::array{nan, 0.0F, 0.0F}, std::array{0.0F, inf, 0.0F},
                          std::array{0.0F, 0.0F, -inf}, std::array{1e9F, 0.0F, 0.0F},
                          std::array{0.0F, -edge, 0.0F}}) {
    feed(imu, mtdata(bad[0], bad[1], bad[2], counter), (10 + 10 * counter) * kMs);
    ++counter;
    EXPECT_TRUE(imu.gyro_implausible());
    EXPECT_EQ(imu.take_new_samples(), 0U);
  }
  EXPECT_EQ(imu.rejected_samples(), 5U);
  EXPECT_EQ(imu.w_S(), Eigen::Vector3f(0.1F, -0.2F, 0.3F).cast<double>());  // the last plausible one
  EXPECT_EQ(imu.stamp_ns(), 10 * kMs);                       // so the IMU goes stale
  EXPECT_FALSE(imu.fresh(100 * kMs, 40 * kMs));
  // Just inside the range is plausible again.
  const float inside = static_cast<float>(kRange) * 0.999F;
  feed(imu, mtdata(inside, -inside, 0.0F, counter), 200 * kMs);
  EXPECT_FALSE(imu.gyro_implausible());
  EXPECT_EQ(imu.take_new_samples(), 1U);
  EXPECT_EQ(imu.stamp_ns(), 200 * kMs);
}

/// One second of 100 Hz samples as the host reads them through `link`, fed chunk by chunk.
ImuInput read_through(const tools::UartLink& link) {
  ImuInput imu(kLayout, kRange);
  for (std::uint16_t k = 0; k < 120; ++k) {
    const auto sent = mtdata(0.01F * k, 0.0F, 0.0F, k);
    feed(imu, tools::uart_resample(sent, link), (10 * k) * kMs);
  }
  return imu;
}

TEST(ImuInput, AWrongBaudRateIsAGarbledStream) {
  const auto right = read_through({115200, 115200, 1});
  EXPECT_FALSE(right.garbled(1000 * kMs));
  EXPECT_EQ(right.parser_stats().bad_checksum, 0U);
  EXPECT_GT(right.parser_stats().frames, 100U);
  for (const std::uint32_t host : {9600U, 57600U, 230400U, 460800U}) {
    const auto wrong = read_through({115200, host, 1});
    EXPECT_TRUE(wrong.garbled(1000 * kMs)) << host;
    EXPECT_FALSE(wrong.garbled(1200 * kMs)) << host;  // only 1.19 s of bytes
  }
}

TEST(ImuInput, AValidMessageEndsTheGarbledEpisode) {
  ImuInput imu(kLayout, kRange);
  const std::vector<std::uint8_t> noise(50, 0x00);
  for (int k = 0; k <= 100; ++k) feed(imu, noise, (10 * k) * kMs);
  ASSERT_TRUE(imu.garbled(1000 * kMs));
  feed(imu, mtdata(0.0F, 0.0F, 0.0F, 0), 1010 * kMs);
  EXPECT_FALSE(imu.garbled(1 * kMs));
}

}  // namespace
}  // namespace gazestab::loop
