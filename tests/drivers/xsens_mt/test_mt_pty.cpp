// The MT path end to end over a real pseudo-terminal: gazestab-mtx as a subprocess, its slave
// opened with hal/serial, the configuration state machine, samples carrying the given gyro.
// Also the serial port's error texts and recovery. Only generous timeouts, no timed assertions.
#include <gtest/gtest.h>
#include <time.h>
#include <unistd.h>

#include <sys/stat.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string>

#include "serial/serial_port.hpp"
#include "common/child_process.hpp"
#include "xsens_mt/mt_config.hpp"
#include "xsens_mt/mt_data.hpp"
#include "xsens_mt/mt_parser.hpp"

namespace gazestab::xsens {
namespace {

using Vec3 = std::array<float, 3>;
constexpr int LINE_TIMEOUT_MS = 10'000;
constexpr std::int64_t GENEROUS_NS = 20'000'000'000LL;

/// What gazestab-mtx sends for rates typed in deg/s: rad/s, computed as it does.
Vec3 rad_s(double x_deg_s, double y_deg_s, double z_deg_s) {
  constexpr double kRad = std::numbers::pi / 180.0;
  return {static_cast<float>(x_deg_s * kRad), static_cast<float>(y_deg_s * kRad), static_cast<float>(z_deg_s * kRad)};
}

std::int64_t now_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1'000'000'000LL + ts.tv_nsec;
}

/// A host talking to the emulator: port, parser, state machine, decoder.
class MtHost {
 public:
  explicit MtHost(const MtConfig& config)
      : configurator_(config), decoder_(mtdata_layout(config.output_mode, config.output_settings)) {}

  bool open(const std::string& path) {
    if (!port_.open(path, hal::SerialConfig{})) {
      ADD_FAILURE() << port_.error();
    }
    return port_.is_open();
  }

  bool configure() {
    configurator_.start();
    const std::int64_t give_up = now_ns() + GENEROUS_NS;
    while (configurator_.in_progress() && now_ns() < give_up) {
      const auto request = configurator_.poll(now_ns());
      if (!request.empty()) {
        EXPECT_EQ(port_.write(request).bytes, request.size());
      }
      // Stop draining once configured: at 400 Hz the MTData stream never leaves a gap.
      MtMessage message;
      while (configurator_.in_progress() && receive(message)) configurator_.on_message(message);
    }
    return configurator_.done();
  }

  /// Next decoded sample, false after the generous timeout.
  bool next_sample(MtSample& sample) {
    const std::int64_t give_up = now_ns() + GENEROUS_NS;
    MtMessage message;
    while (now_ns() < give_up) {
      if (receive(message) && decoder_.decode(message, sample) == MtDataDecoder::Result::sample) {
        return true;
      }
    }
    return false;
  }

  const MtConfigurator& configurator() const { return configurator_; }
  const MtDataDecoder& decoder() const { return decoder_; }
  const MtParser& parser() const { return parser_; }

 private:
  bool receive(MtMessage& message) {
    if (parser_.next(message)) return true;
    port_.wait_readable(10);
    std::array<std::uint8_t, 256> bytes{};
    const hal::SerialResult got = port_.read(bytes);
    EXPECT_FALSE(got.error()) << port_.error();
    EXPECT_EQ(parser_.feed(std::span(bytes).first(got.bytes)), got.bytes);
    return parser_.next(message);
  }

  hal::SerialPort port_;
  MtParser parser_{MAXSHORTDATALEN};
  MtConfigurator configurator_;
  MtDataDecoder decoder_;
};

TEST(XsensMtPty, ConfiguresTheEmulatorAndReceivesTheGivenGyro) {
  gazestab::test::ChildProcess mtx({GAZESTAB_MTX, "--gyro", "14.5", "-30", "90"}, gazestab::test::piped());  // deg/s
  std::string path;
  ASSERT_TRUE(mtx.read_line(path, LINE_TIMEOUT_MS));
  MtConfig config;
  config.period = PERIOD_400HZ;
  MtHost host(config);
  ASSERT_TRUE(host.open(path));
  ASSERT_TRUE(host.configure()) << host.configurator().failure_text();
  MtSample sample;
  for (int i = 0; i < 50; ++i) {
    ASSERT_TRUE(host.next_sample(sample));
    EXPECT_EQ(sample.gyr, rad_s(14.5, -30.0, 90.0));
    EXPECT_EQ(sample.acc, (Vec3{0.0F, 0.0F, 9.81F}));
  }
  EXPECT_EQ(host.decoder().stats().counter_gaps, 0U);
  EXPECT_EQ(host.parser().stats().bad_checksum, 0U);
}

std::string fmt_line(const std::array<double, 3>& gyr_deg_s) {
  std::array<char, 96> line{};
  std::snprintf(line.data(), line.size(), "0 %.17g %.17g %.17g\n", gyr_deg_s[0], gyr_deg_s[1], gyr_deg_s[2]);
  return line.data();
}

TEST(XsensMtPty, GyroStreamedThroughAPipeReachesTheSamples) {
  gazestab::test::ChildProcess mtx({GAZESTAB_MTX, "--gyro-file", "-"}, gazestab::test::piped());
  std::string path;
  ASSERT_TRUE(mtx.read_line(path, LINE_TIMEOUT_MS));
  MtConfig config;
  config.output_settings = OUTPUTSETTINGS_TIMESTAMP_SAMPLECNT | OUTPUTSETTINGS_CALIBMODE_GYR;
  MtHost host(config);
  ASSERT_TRUE(host.open(path));
  ASSERT_TRUE(host.configure()) << host.configurator().failure_text();
  for (const std::array<double, 3>& deg_s : {std::array{5.5, 11.0, 17.25}, std::array{-57.0, -114.0, -171.5}}) {
    const Vec3 gyr = rad_s(deg_s[0], deg_s[1], deg_s[2]);
    ASSERT_TRUE(mtx.write_stdin(fmt_line(deg_s)));
    MtSample sample;
    do {
      ASSERT_TRUE(host.next_sample(sample));
    } while (sample.gyr != gyr);
  }
}

TEST(XsensMtPty, CorruptedFramesAreCountedAndTheRestDecoded) {
  gazestab::test::ChildProcess mtx({GAZESTAB_MTX, "--gyro", "60", "120", "180", "--corrupt-every", "4"}, gazestab::test::piped());
  std::string path;
  ASSERT_TRUE(mtx.read_line(path, LINE_TIMEOUT_MS));
  MtConfig config;
  config.output_mode = OUTPUTMODE_CALIB | OUTPUTMODE_ORIENT;
  config.output_settings = OUTPUTSETTINGS_TIMESTAMP_SAMPLECNT | OUTPUTSETTINGS_ORIENTMODE_EULER;
  MtHost host(config);
  ASSERT_TRUE(host.open(path));
  ASSERT_TRUE(host.configure()) << host.configurator().failure_text();
  MtSample sample;
  for (int i = 0; i < 30; ++i) {
    ASSERT_TRUE(host.next_sample(sample));
    EXPECT_EQ(sample.gyr, rad_s(60.0, 120.0, 180.0));
  }
  // Frames 4, 8, .., 36 of the first 39 were damaged: one lost sample per gap.
  EXPECT_EQ(host.decoder().stats().counter_gaps, 9U);
  EXPECT_EQ(host.decoder().stats().lost_samples, 9U);
  EXPECT_GE(host.parser().stats().bad_checksum, 9U);
}

TEST(XsensMtPty, NonFiniteAndHugeGyroValuesAreSentAsGiven) {
  gazestab::test::ChildProcess mtx({GAZESTAB_MTX, "--gyro-file", "-"}, gazestab::test::piped());
  std::string path;
  ASSERT_TRUE(mtx.read_line(path, LINE_TIMEOUT_MS));
  MtConfig config;
  MtHost host(config);
  ASSERT_TRUE(host.open(path));
  ASSERT_TRUE(host.configure()) << host.configurator().failure_text();
  ASSERT_TRUE(mtx.write_stdin("0 nan -inf 1e9\n"));
  MtSample sample;
  do {
    ASSERT_TRUE(host.next_sample(sample));
  } while (!std::isnan(sample.gyr[0]));
  EXPECT_TRUE(std::isinf(sample.gyr[1]) && sample.gyr[1] < 0.0F);
  EXPECT_EQ(sample.gyr[2], rad_s(0.0, 0.0, 1e9)[2]);
}

TEST(XsensMtPty, LinkPointsAtThePtyAndGoesAtExit) {
  const std::string link = "/tmp/gazestab-mtx-link-" + std::to_string(::getpid());
  gazestab::test::ChildProcess mtx({GAZESTAB_MTX, "--link", link}, gazestab::test::piped());
  std::string path;
  ASSERT_TRUE(mtx.read_line(path, LINE_TIMEOUT_MS));
  std::array<char, 256> target{};
  const ssize_t n = ::readlink(link.c_str(), target.data(), target.size() - 1);
  ASSERT_GT(n, 0);
  EXPECT_EQ(std::string(target.data(), static_cast<std::size_t>(n)), path);
  EXPECT_EQ(mtx.stop(), 0);
  struct stat st {};
  EXPECT_NE(::lstat(link.c_str(), &st), 0) << link << " left behind";
}

TEST(XsensMtPty, ABaudMismatchLeavesNoValidMessage) {
  gazestab::test::ChildProcess mtx({GAZESTAB_MTX, "--measuring", "--baud-mismatch", "115200:57600"},
                                   gazestab::test::piped());
  std::string path;
  ASSERT_TRUE(mtx.read_line(path, LINE_TIMEOUT_MS));
  hal::SerialPort port;
  ASSERT_TRUE(port.open(path, hal::SerialConfig{})) << port.error();
  MtParser parser(MAXSHORTDATALEN);
  std::size_t received = 0;
  while (received < 2000) {  // 2000 bytes: some 90 MTData frames at the MTx's rate
    ASSERT_TRUE(port.wait_readable(LINE_TIMEOUT_MS));
    std::array<std::uint8_t, 256> bytes{};
    const auto got = port.read(bytes);
    ASSERT_FALSE(got.error());
    received += got.bytes;
    parser.feed_all(std::span(bytes).first(got.bytes), [](const MtMessage&) {});
  }
  EXPECT_EQ(parser.stats().frames, 0U);
  // The same emulator at the right rate: every sample arrives (the control).
  gazestab::test::ChildProcess right({GAZESTAB_MTX, "--measuring"}, gazestab::test::piped());
  ASSERT_TRUE(right.read_line(path, LINE_TIMEOUT_MS));
  MtHost host(MtConfig{});
  ASSERT_TRUE(host.open(path));
  MtSample sample;
  EXPECT_TRUE(host.next_sample(sample));
}

TEST(XsensSerialPort, MissingDeviceHasAClearError) {
  hal::SerialPort port;
  EXPECT_FALSE(port.open("/dev/gazestab-no-such-tty", hal::SerialConfig{}));
  EXPECT_NE(port.error().find("no such device"), std::string::npos) << port.error();
}

TEST(XsensSerialPort, PermissionDeniedHasAClearError) {
  // Root ignores file permissions, so the open is tried by a child that dropped to nobody.
  const std::string path = "/tmp/gazestab-xsens-no-permission-" + std::to_string(::getpid());
  std::FILE* file = std::fopen(path.c_str(), "w");
  ASSERT_NE(file, nullptr);
  std::fclose(file);
  ::chmod(path.c_str(), 0);
  EXPECT_EXIT(
      {
        if (::geteuid() == 0 && ::setuid(65534) != 0) std::_Exit(2);
        hal::SerialPort port;
        const bool opened = port.open(path, hal::SerialConfig{});
        std::fprintf(stderr, "%s\n", port.error().c_str());
        std::_Exit(!opened && port.error().find("permission denied") != std::string::npos ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "permission denied");
  ::unlink(path.c_str());
}

TEST(XsensSerialPort, UnsupportedBaudIsRefused) {
  hal::SerialPort port;
  hal::SerialConfig config;
  config.baud = 14400;
  EXPECT_FALSE(port.open("/dev/null", config));
  EXPECT_NE(port.error().find("unsupported"), std::string::npos);
}

TEST(XsensSerialPort, HangupIsADisconnectAndReopenRecovers) {
  hal::PseudoTerminal pty;
  ASSERT_TRUE(pty.open()) << pty.error();
  hal::SerialPort port;
  ASSERT_TRUE(port.open(pty.slave_path(), hal::SerialConfig{})) << port.error();
  std::array<std::uint8_t, 16> buffer{};
  EXPECT_EQ(port.read(buffer).status, hal::SerialResult::Status::nothing);

  port.close();
  ASSERT_TRUE(port.reopen()) << port.error();
  const std::array<std::uint8_t, 3> hello{0xFA, 0xFF, 0x30};
  ASSERT_TRUE(pty.write(hello).ok());
  ASSERT_TRUE(port.wait_readable(LINE_TIMEOUT_MS));
  const hal::SerialResult got = port.read(buffer);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got.bytes, 3U);

  pty.close();  // the device goes away
  ASSERT_TRUE(port.wait_readable(LINE_TIMEOUT_MS));
  EXPECT_TRUE(port.read(buffer).error());
  EXPECT_TRUE(port.disconnected());
  EXPECT_NE(port.error().find("disconnected"), std::string::npos) << port.error();
  EXPECT_FALSE(port.reopen());
}

}  // namespace
}  // namespace gazestab::xsens
