// The sensor lines of the log thread: each fault said once when it starts (and once when it
// ends), however many cycles it lasts, with the exact texts the fault-injection tests look for.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "app/cycle_log.hpp"

namespace gazestab::app {
namespace {

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

/// The log's stdout for `reports`, one record each, 10 ms apart.
std::string log_of(const std::vector<loop::CycleReport>& reports, est::Source source,
                   double summary_period_s = 60.0, bool print_summaries = false) {
  testing::internal::CaptureStdout();
  {
    CycleLog log(TimingLogSettings{}, ClockAnchor{}, "", summary_period_s, print_summaries, source,
                 reports.size(), false);  // room for every record: none dropped
    std::int64_t t = 0;
    for (auto r : reports) {
      r.t_ns = t += 10'000'000;
      r.configured = source;  // as the controller reports it
      LogRecord record;
      record.report = r;
      log.push(record);
    }
    log.stop();
  }
  return testing::internal::GetCapturedStdout();
}

loop::CycleReport running() {
  loop::CycleReport r;
  r.phase = loop::Phase::running;
  r.safe = loop::SafeReason::none;
  r.source = est::Source::kff;
  return r;
}

TEST(CycleLog, AnImplausibleEncoderIsSaidOnceNamingTheJointAndItsRecovery) {
  std::vector<loop::CycleReport> reports(5, running());
  auto bad = running();
  bad.safe = loop::SafeReason::implausible_encoders;
  bad.sensors.implausible_encoders = 1U << index(Joint::eyes_version);
  reports.insert(reports.end(), 50, bad);
  auto anchored = bad;
  anchored.sensors.encoder_reanchors = 1;
  anchored.sensors.reanchored_joint = static_cast<std::uint8_t>(index(Joint::eyes_version));
  anchored.q_deg[static_cast<std::size_t>(index(Joint::eyes_version))] = -12.5F;
  reports.insert(reports.end(), 20, anchored);
  auto healed = running();
  healed.sensors.encoder_reanchors = 1;
  reports.insert(reports.end(), 5, healed);
  const auto out = log_of(reports, est::Source::kff);
  EXPECT_EQ(count(out, "gazestab: encoder eyes_version: positions implausible (outside the limits or jumping), rejected\n"), 1U) << out;
  EXPECT_EQ(count(out, "gazestab: every velocity reference zero: encoder positions implausible (outside the limits or jumping)\n"), 1U);
  EXPECT_EQ(count(out, "gazestab: encoder eyes_version: re-anchored at -12.50 deg (a jump that stayed consistent for the settle time)\n"), 1U);
  EXPECT_EQ(count(out, "gazestab: encoder eyes_version: positions plausible again\n"), 1U);
  EXPECT_EQ(count(out, "gazestab: stabilizing (kff)\n"), 2U);
}

TEST(CycleLog, AGuardRetryIsSaidOnceAndAnEarlyOneSaysWhy) {
  std::vector<loop::CycleReport> reports(3, running());
  auto tripped = running();
  tripped.guard.state = est::GuardState::fallen_back;
  tripped.guard.trips = 1;
  tripped.guard.horizon_scale = 0.0;
  reports.insert(reports.end(), 10, tripped);
  auto early = tripped;
  early.guard.state = est::GuardState::watching;
  early.guard.retries = 1;
  early.guard.rearms = 1;
  early.guard.horizon_scale = 0.25;
  reports.insert(reports.end(), 10, early);
  auto later = early;
  later.guard.retries = 2;
  reports.insert(reports.end(), 10, later);
  const auto out = log_of(reports, est::Source::ifb);
  EXPECT_EQ(count(out, "gazestab: stability guard: the neck is in a limit cycle (trip 1)"), 1U) << out;
  EXPECT_EQ(count(out, "gazestab: stability guard: retry 1 with the latency horizon x0.25 (early: the sensing "
                       "latency has settled away from the trip's)\n"),
            1U) << out;
  EXPECT_EQ(count(out, "gazestab: stability guard: retry 2 with the latency horizon x0.25\n"), 1U) << out;
}

// A board resetting every 100 ms for 70 s: three lines per minute and board, and one with the count
// of the rest, never a line per reset (the soak's episodes of a board re-enabled once a second).
TEST(CycleLog, ABoardThatKeepsResettingIsSaidAtMostThreeTimesAMinute) {
  std::vector<loop::CycleReport> reports(7000, running());
  for (std::size_t i = 0; i < reports.size(); ++i) {
    auto& board = reports[i].boards[static_cast<std::size_t>(index(Joint::neck_yaw) - kNumTorsoJoints)];
    board.resets = static_cast<std::uint32_t>((i + 1) / 10);
    board.last_restart = loop::BoardLifecycle::Restart::broadcast_gap;
  }
  const auto out = log_of(reports, est::Source::kff);
  EXPECT_EQ(count(out, "gazestab: head board neck_yaw: its broadcasts stopped and came again (reset): re-enabling\n"), 6U) << out;
  EXPECT_EQ(count(out, "gazestab: head board neck_yaw: 597 more events within 60 s of its last lines, not said one by one"), 1U) << out;
  EXPECT_EQ(count(out, "gazestab: head board neck_yaw: 97 more events within 60 s of its last lines"), 1U) << out;
  EXPECT_EQ(count(out, "head board neck_pitch"), 0U);
}

TEST(LineRateLimit, ABurstPerWindowThenTheCountOnceTheWindowEnds) {
  LineRateLimit limit;
  constexpr std::int64_t kS = 1'000'000'000;
  EXPECT_TRUE(limit.allow(5 * kS));
  EXPECT_TRUE(limit.allow(6 * kS));
  EXPECT_TRUE(limit.allow(7 * kS));
  EXPECT_FALSE(limit.allow(8 * kS));
  EXPECT_FALSE(limit.allow(64 * kS));
  EXPECT_EQ(limit.take_suppressed(64 * kS), 0U);  // the window (from 5 s) lasts until 65 s
  EXPECT_EQ(limit.take_suppressed(65 * kS), 2U);
  EXPECT_EQ(limit.take_suppressed(66 * kS), 0U);
  EXPECT_TRUE(limit.allow(66 * kS));
}

TEST(CycleLog, ImuFaultsAreSaidOncePerEpisode) {
  std::vector<loop::CycleReport> reports;
  auto r = running();
  r.sensors.imu_port_open = false;
  reports.insert(reports.end(), 30, r);
  r.sensors.imu_port_open = true;
  reports.insert(reports.end(), 5, r);
  for (std::uint32_t failure = 1; failure <= 2; ++failure) {
    r.sensors.imu_config_failures = failure;
    r.sensors.imu_failed_step = xsens::MtConfigurator::Step::set_period;
    r.sensors.imu_failure = xsens::MtConfigurator::Failure::timeout;
    r.sensors.imu_retry_ns = 2'000'000'000LL * failure;
    reports.insert(reports.end(), 10, r);
  }
  r.sensors.imu_garbled = true;
  reports.insert(reports.end(), 200, r);
  r.sensors.imu_garbled = false;
  r.sensors.gyro_implausible = true;
  reports.insert(reports.end(), 20, r);
  r.sensors.gyro_implausible = false;
  reports.insert(reports.end(), 2, r);
  const auto out = log_of(reports, est::Source::ifb);
  EXPECT_EQ(count(out, "gazestab: IMU: port not open; waiting for it (ifb needs it)\n"), 1U) << out;
  EXPECT_EQ(count(out, "gazestab: IMU: port open\n"), 1U);
  EXPECT_EQ(count(out, "gazestab: IMU: configuration failed at SetPeriod: no acknowledge before timeout (all retries used) (failure 1); retrying in 2.0 s\n"), 1U);
  EXPECT_EQ(count(out, "(failure 2); retrying in 4.0 s\n"), 1U);
  EXPECT_EQ(count(out, "gazestab: IMU: bytes arrive but only checksum failures, no valid message for 1 s: is the baud rate ([imu] baud) the MTx's?\n"), 1U);
  EXPECT_EQ(count(out, "gazestab: IMU: valid messages again\n"), 1U);
  EXPECT_EQ(count(out, "gazestab: IMU: gyro sample rejected (beyond the range or not finite); the IMU counts as stale\n"), 1U);
  EXPECT_EQ(count(out, "gazestab: IMU: gyro samples plausible again\n"), 1U);
}

TEST(CycleLog, ASummaryLineEachPeriodAndNoneWithPeriodZero) {
  const std::vector<loop::CycleReport> reports(350, running());  // 3.5 s
  const auto every_second = log_of(reports, est::Source::kff, 1.0, true);
  EXPECT_EQ(count(every_second, "\nt "), 3U) << every_second;
  const auto off = log_of(reports, est::Source::kff, 0.0, true);
  EXPECT_EQ(count(off, "\nt "), 0U) << off;
  EXPECT_EQ(count(off, "gazestab: stabilizing (kff)\n"), 1U) << "the event lines stay";
}

}  // namespace
}  // namespace gazestab::app
