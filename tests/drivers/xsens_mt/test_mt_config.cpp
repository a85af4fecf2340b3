// The configuration state machine: the request sequence and its acks, retries on timeout,
// failure on a device error code, and config validation.
#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "test_helpers.hpp"
#include "xsens_mt/mt_config.hpp"
#include "xsens_mt/mt_parser.hpp"

namespace gazestab::xsens {
namespace {

using Step = MtConfigurator::Step;
constexpr std::int64_t MS = 1'000'000;

std::vector<std::uint8_t> bytes(std::span<const std::uint8_t> span) { return {span.begin(), span.end()}; }

MtMessage ack(std::uint8_t mid) { return {BID_MASTER, static_cast<std::uint8_t>(mid + 1), {}}; }

TEST(XsensMtConfigurator, SendsTheSequenceAndAdvancesOnEachAck) {
  MtConfig config;
  config.output_mode = 0x0006;
  config.output_settings = 0x00000005;
  config.period = PERIOD_200HZ;
  MtConfigurator configurator(config);
  configurator.start();
  const std::vector<std::vector<std::uint8_t>> expected = {
      test::hex("FA FF 30 00 D1"), test::hex("FA FF D0 02 00 06 29"),
      test::hex("FA FF D2 04 00 00 00 05 26"), test::hex("FA FF 04 02 02 40 B9"),
      test::hex("FA FF 10 00 F1")};
  std::int64_t now = 0;
  for (const auto& frame : expected) {
    const auto sent = bytes(configurator.poll(now));
    ASSERT_EQ(sent, frame) << step_name(configurator.step());
    EXPECT_TRUE(configurator.poll(now + MS).empty()) << "no resend before the timeout";
    configurator.on_message(ack(frame[2]));
    now += MS;
  }
  EXPECT_TRUE(configurator.done());
  EXPECT_TRUE(configurator.poll(now).empty());
  EXPECT_EQ(configurator.stats().sent, 5U);
  EXPECT_EQ(configurator.stats().timeouts, 0U);
}

TEST(XsensMtConfigurator, IgnoresStreamingDataAndWrongAcks) {
  MtConfigurator configurator(MtConfig{});
  configurator.start();
  ASSERT_FALSE(configurator.poll(0).empty());
  configurator.on_message({BID_MASTER, to_byte(Mid::MTData), {}});
  configurator.on_message(ack(to_byte(Mid::GoToMeasurement)));
  EXPECT_EQ(configurator.step(), Step::go_to_config);
  EXPECT_EQ(configurator.stats().ignored, 2U);
}

TEST(XsensMtConfigurator, RetriesOnTimeoutThenSucceeds) {
  MtConfig config;
  config.retries = 2;
  config.timeout_ns = 100 * MS;
  MtConfigurator configurator(config);
  configurator.start();
  const auto first = bytes(configurator.poll(0));
  EXPECT_TRUE(configurator.poll(99 * MS).empty());
  EXPECT_EQ(bytes(configurator.poll(100 * MS)), first);
  EXPECT_EQ(bytes(configurator.poll(200 * MS)), first);
  configurator.on_message(ack(to_byte(Mid::GoToConfig)));
  EXPECT_EQ(configurator.step(), Step::set_output_mode);
  EXPECT_EQ(configurator.stats().timeouts, 2U);
  EXPECT_EQ(configurator.stats().sent, 3U);
}

TEST(XsensMtConfigurator, FailsWithTimeoutWhenRetriesAreExhausted) {
  MtConfig config;
  config.retries = 1;
  config.timeout_ns = 10 * MS;
  MtConfigurator configurator(config);
  configurator.start();
  EXPECT_FALSE(configurator.poll(0).empty());
  EXPECT_FALSE(configurator.poll(10 * MS).empty());
  EXPECT_TRUE(configurator.poll(20 * MS).empty());
  EXPECT_TRUE(configurator.failed());
  EXPECT_EQ(configurator.failure(), MtConfigurator::Failure::timeout);
  EXPECT_EQ(configurator.failed_step(), Step::go_to_config);
}

TEST(XsensMtConfigurator, FailsWithTheDeviceErrorCodeAndText) {
  MtConfigurator configurator(MtConfig{});
  configurator.start();
  for (const Mid mid : {Mid::GoToConfig, SetOutputMode, SetOutputSettings}) {
    ASSERT_EQ(configurator.poll(0)[2], to_byte(mid));
    configurator.on_message(ack(to_byte(mid)));
  }
  ASSERT_EQ(configurator.poll(0)[2], to_byte(SetPeriod));
  const std::array<std::uint8_t, 1> code{0x03};
  configurator.on_message({BID_MASTER, to_byte(Mid::Error), code});
  EXPECT_TRUE(configurator.failed());
  EXPECT_EQ(configurator.failure(), MtConfigurator::Failure::device_error);
  EXPECT_EQ(configurator.failed_step(), Step::set_period);
  EXPECT_EQ(configurator.device_error(), 0x03);
  EXPECT_EQ(configurator.failure_text(), "Period sent is invalid");
  EXPECT_TRUE(configurator.poll(1000 * MS).empty());
}

TEST(XsensMtConfigurator, InvalidConfigFailsAtStart) {
  MtConfig config;
  config.period = 100;
  MtConfigurator configurator(config);
  configurator.start();
  EXPECT_TRUE(configurator.failed());
  EXPECT_EQ(configurator.failure(), MtConfigurator::Failure::invalid_config);
  EXPECT_NE(configurator.failure_text().find("period"), std::string_view::npos);
  EXPECT_TRUE(validate(MtConfig{}).empty());
  config.period = PERIOD_512HZ;
  config.output_mode = OUTPUTMODE_RAW;
  EXPECT_FALSE(validate(config).empty());
}

TEST(XsensMtConfigurator, RestartAfterFailureBeginsAgainAtGoToConfig) {
  MtConfig config;
  config.retries = 0;
  MtConfigurator configurator(config);
  configurator.start();
  configurator.poll(0);
  configurator.poll(config.timeout_ns);
  ASSERT_TRUE(configurator.failed());
  configurator.start();
  EXPECT_EQ(bytes(configurator.poll(0)), test::hex("FA FF 30 00 D1"));
}

TEST(XsensMtConfigurator, AFailedSequenceIsRetriedWithADoublingBackOff) {
  MtConfig config;
  config.retries = 0;
  config.timeout_ns = 10 * MS;
  config.retry_backoff_ns = 100 * MS;
  config.retry_backoff_max_ns = 250 * MS;
  MtConfigurator configurator(config);
  configurator.start();
  std::int64_t now = 0;
  std::vector<std::int64_t> restarts;  // when GoToConfig went out again
  for (; now <= 2000 * MS; now += MS) {
    const auto sent = configurator.poll(now);
    if (!sent.empty() && now > 0) restarts.push_back(now);
  }
  // Fails 10 ms after each GoToConfig; back-offs 100, 200, 250, 250 ... ms (measured from the poll
  // after the failure, 1 ms later).
  ASSERT_GE(restarts.size(), 4U);
  EXPECT_EQ(restarts[0], 111 * MS);
  EXPECT_EQ(restarts[1] - restarts[0], 211 * MS);
  EXPECT_EQ(restarts[2] - restarts[1], 261 * MS);
  EXPECT_EQ(restarts[3] - restarts[2], 261 * MS);
  EXPECT_EQ(configurator.stats().failures, restarts.size() + 1);
  EXPECT_EQ(configurator.failed_step(), Step::go_to_config);
  // A retry that is acknowledged completes, and start() (a reconnect) begins from the first back-off.
  while (configurator.poll(now).empty()) now += MS;
  for (const Mid mid : {Mid::GoToConfig, SetOutputMode, SetOutputSettings, SetPeriod, Mid::GoToMeasurement}) {
    configurator.on_message(ack(to_byte(mid)));
    configurator.poll(now);
  }
  EXPECT_TRUE(configurator.done());
  configurator.start();
  EXPECT_EQ(configurator.backoff_ns(), 100 * MS);
}

TEST(XsensMtConfigurator, AnInvalidConfigIsNeverRetried) {
  MtConfig config;
  config.period = 100;
  MtConfigurator configurator(config);
  configurator.start();
  for (std::int64_t now = 0; now < 100'000 * MS; now += 100 * MS) EXPECT_TRUE(configurator.poll(now).empty());
  EXPECT_TRUE(configurator.failed());
  EXPECT_EQ(configurator.stats().failures, 1U);
}

}  // namespace
}  // namespace gazestab::xsens
