// The IMU port as the daemon runs it: (re)opened by service() in an ordinary thread, the head
// I/O layer reading it and configuring each newly opened MTx. kFF runs with no port at all while
// iFB waits in configuring; an unplugged gazestab-mtx re-plugged at the same --link path is
// opened and configured again; a wrong baud rate is recognised. Generous timeouts only.
#include <gtest/gtest.h>
#include <time.h>
#include <unistd.h>

#include <chrono>

#include "app/imu_port.hpp"
#include "app/supervisor.hpp"
#include "app/settings.hpp"
#include "common/child_process.hpp"
#include "loop/head_io.hpp"
#include "os/clock.hpp"
#include "sim/lockstep.hpp"

namespace gazestab::app {
namespace {

constexpr int kLineTimeoutMs = 10'000;
constexpr std::int64_t kGenerousNs = 20'000'000'000LL;

Settings sim_settings() { return load_settings(GAZESTAB_SOURCE_DIR "/config/sim.toml"); }

/// The simulated head's bus with the IMU through a real port.
class PortTransport final : public loop::Transport {
 public:
  PortTransport(loop::Transport& can, ImuPort& imu) : can_(can), imu_(imu) {}
  hal::IoResult can_send(const hal::CanFrame& f) noexcept override { return can_.can_send(f); }
  loop::CanBatch can_receive_batch(std::span<hal::CanFrame> out) noexcept override {
    return can_.can_receive_batch(out);
  }
  const hal::CanBusStatus& can_status() const noexcept override { return can_.can_status(); }
  std::ptrdiff_t imu_read(std::span<std::uint8_t> out, std::int64_t& rx_ns) noexcept override {
    return imu_.read(out, rx_ns);
  }
  bool imu_write(std::span<const std::uint8_t> b) noexcept override { return imu_.write(b); }
  ImuLink imu_link() const noexcept override { return imu_.link(); }
  void service() override { imu_.service(); }
  void advance_to(std::int64_t t) noexcept override { can_.advance_to(t); }

 private:
  loop::Transport& can_;
  ImuPort& imu_;
};


TEST(ImuPort, KffRunsWithoutAPortWhileIfbWaitsConfiguring) {
  for (const auto source : {est::Source::kff, est::Source::ifb}) {
    auto s = sim_settings();
    s.controller.estimation.source = source;
    ImuPort port("/dev/gazestab-no-such-imu", hal::SerialConfig{});
    port.service();
    EXPECT_NE(port.last_error().find("no such"), std::string::npos) << port.last_error();
    sim::LockstepSim sim(s.robot, s.controller, to_sim_params(s, 0), 3, sim::TorsoScript{});
    PortTransport via(sim.transport(), port);
    for (int k = 0; k < 300; ++k) sim.step(via);
    const auto& r = sim.controller().report();
    EXPECT_FALSE(r.sensors.imu_port_open);
    if (source == est::Source::kff) {
      EXPECT_EQ(r.safe, loop::SafeReason::none);
      EXPECT_TRUE(sim.controller().imu_requirement_met());
    } else {
      EXPECT_EQ(r.phase, loop::Phase::configuring_imu);
      EXPECT_EQ(r.safe, loop::SafeReason::starting);
      EXPECT_EQ(r.sensors.imu_config_failures, 0U);  // nothing to configure yet
      EXPECT_EQ(sim.controller().counters().io.imu_write_errors, 0U);
      EXPECT_FALSE(sim.controller().imu_requirement_met());
    }
  }
}

/// HeadIo on the real clock against gazestab-mtx through `link`, the supervisor opening it.
struct Rig {
  Settings s = sim_settings();
  std::string link = "/tmp/gazestab-imu-port-" + std::to_string(::getpid());
  ImuPort port{link, hal::SerialConfig{}};
  sim::LockstepSim sim{s.robot, s.controller, to_sim_params(s, 0), 3, sim::TorsoScript{}};
  PortTransport via{sim.transport(), port};
  loop::HeadIo io{s.robot, loop::head_io_params(s.controller)};
  std::uint64_t samples = 0;

  void cycle() {
    const auto now = hal::monotonic_ns();
    samples += io.read(via, now).new_gyro_samples;
    io.write(via, loop::HeadCommand{}, now);
    hal::sleep_until_ns(now + 10'000'000);
  }
  /// Cycles until `done` or the generous timeout.
  template <typename Done>
  bool run_until(Done done) {
    const auto give_up = hal::monotonic_ns() + kGenerousNs;
    while (!done()) {
      if (hal::monotonic_ns() > give_up) return false;
      cycle();
    }
    return true;
  }
};

std::unique_ptr<test::ChildProcess> start_mtx(const std::vector<std::string>& extra) {
  std::vector<std::string> argv{GAZESTAB_MTX_EXE};
  argv.insert(argv.end(), extra.begin(), extra.end());
  auto mtx = std::make_unique<test::ChildProcess>(argv, test::piped());
  std::string path;
  EXPECT_TRUE(mtx->read_line(path, kLineTimeoutMs));
  return mtx;
}

TEST(ImuPort, AReplugAtTheSamePathIsOpenedAndConfiguredAgain) {
  Rig rig;
  const Supervisor supervisor(rig.via, std::chrono::milliseconds(20));
  auto mtx = start_mtx({"--link", rig.link, "--gyro", "5.7", "0", "0"});  // deg/s: 0.1 rad/s
  ASSERT_TRUE(rig.run_until([&] { return rig.io.imu_configurator().done() && rig.samples > 10; }));
  EXPECT_EQ(rig.port.link().opens, 1U);
  mtx->stop();  // unplugged
  ASSERT_TRUE(rig.run_until([&] { return !rig.io.state().sensors.imu_port_open; }));
  mtx = start_mtx({"--link", rig.link, "--gyro", "11.5", "0", "0"});  // re-plugged, 0.2 rad/s
  ASSERT_TRUE(rig.run_until([&] { return rig.io.state().w_S.x() > 0.15; }));
  EXPECT_TRUE(rig.io.imu_configurator().done());
  EXPECT_EQ(rig.port.link().opens, 2U);
  EXPECT_EQ(rig.io.counters().imu_reconnects, 1U);
  EXPECT_EQ(rig.io.imu_configurator().stats().failures, 0U);
  mtx->stop();
}

TEST(ImuPort, AWrongBaudRateIsNamedAndTheConfigurationRetried) {
  Rig rig;
  rig.s.controller.imu.timeout_ns = 50'000'000;
  rig.s.controller.imu.retries = 0;
  rig.s.controller.imu.retry_backoff_ns = 100'000'000;
  loop::HeadIo io{rig.s.robot, loop::head_io_params(rig.s.controller)};
  const Supervisor supervisor(rig.via, std::chrono::milliseconds(20));
  auto mtx = start_mtx({"--link", rig.link, "--measuring", "--baud-mismatch", "115200:57600"});
  const auto give_up = hal::monotonic_ns() + kGenerousNs;
  while (!(io.state().sensors.imu_garbled && io.counters().imu_config_failures >= 2)) {
    ASSERT_LT(hal::monotonic_ns(), give_up);
    const auto now = hal::monotonic_ns();
    io.read(rig.via, now);
    io.write(rig.via, loop::HeadCommand{}, now);
    hal::sleep_until_ns(now + 10'000'000);
  }
  EXPECT_EQ(io.counters().imu_garbled, 1U);  // one episode, however long
  EXPECT_EQ(io.imu().parser_stats().frames, 0U);
  EXPECT_EQ(io.state().sensors.imu_failed_step, xsens::MtConfigurator::Step::go_to_config);
  EXPECT_EQ(io.state().sensors.imu_failure, xsens::MtConfigurator::Failure::timeout);
  mtx->stop();
}

}  // namespace
}  // namespace gazestab::app
