// gazestab check-system's judging (app/system_check.hpp) on injected readings: each must and
// should with a reading that fails it; the OS reads on a fake sysfs tree and on lo; and
// [loop] require_realtime refusing `gazestab run` when SCHED_FIFO is refused for real (a child
// without CAP_SYS_NICE, RLIMIT_RTPRIO 0).
#include <gtest/gtest.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <fstream>

#include "app/settings.hpp"
#include "app/system_check.hpp"
#include "common/read_text.hpp"

namespace gazestab::app {
namespace {

const std::filesystem::path kConfig = std::filesystem::path(GAZESTAB_SOURCE_DIR) / "config";

/// The robot's settings and readings of a system that has everything they need.
struct Fixture : ::testing::Test {
  Settings settings = load_settings(kConfig / "gazestab.toml");
  SystemReadings r = good_system();

  static SystemReadings good_system() {
    SystemReadings g;
    g.rt.fifo_error = 0;
    g.rt.mlock_error = 0;
    g.rt.cap_sys_nice = true;
    g.rt.cap_ipc_lock = true;
    g.kernel = {"6.12.0-rt", "#1 SMP PREEMPT_RT", true};
    g.cpus = {"0-3", "1"};
    g.can = hal::CanLinkInfo{true, true, true, "up", "can", 1'000'000, hal::CanControllerState::error_active};
    g.serial = hal::SerialDeviceInfo{true, 0, "ttyUSB0", 1};
    return g;
  }
  std::vector<CheckLine> lines() const { return check_system(settings, r); }
  std::string text() const { return render(lines()); }
};

TEST_F(Fixture, AGoodSystemMeetsEveryMustAndShould) {
  for (const auto& l : lines()) EXPECT_TRUE(l.ok) << l.text;
  EXPECT_TRUE(musts_met(lines()));
  EXPECT_NE(text().find("ok       SCHED_FIFO priority 80: permitted\n"), std::string::npos) << text();
  EXPECT_NE(text().find("ok       CAN can0: bitrate 1000000\n"), std::string::npos) << text();
}

TEST_F(Fixture, FifoRefusedByRlimitRtprio) {
  r.rt.fifo_error = EPERM;
  r.rt.cap_sys_nice = false;
  r.rt.rlimit_rtprio = 0;
  EXPECT_FALSE(musts_met(lines()));
  EXPECT_NE(text().find("MISSING  SCHED_FIFO priority 80: refused (Operation not permitted): RLIMIT_RTPRIO is 0 "
                        "and no CAP_SYS_NICE: LimitRTPRIO=80"),
            std::string::npos) << text();
}

TEST_F(Fixture, FifoRefusedForWantOfRuntime) {
  r.rt.fifo_error = EPERM;
  r.rt.cgroup_rt_runtime_us = 0;
  EXPECT_NE(text().find("CONFIG_RT_GROUP_SCHED with no runtime budget for this cgroup (cpu.rt_runtime_us 0)"),
            std::string::npos) << text();
  r.rt.sched_rt_runtime_us = 0;
  EXPECT_NE(text().find("kernel.sched_rt_runtime_us is 0"), std::string::npos) << text();
  EXPECT_FALSE(musts_met(lines()));
}

TEST_F(Fixture, MlockallRefusedOrBoundToRunOut) {
  r.rt.cap_ipc_lock = false;
  r.rt.rlimit_memlock = 8u << 20;
  EXPECT_FALSE(musts_met(lines()));
  EXPECT_NE(text().find("MISSING  mlockall: permitted now, but RLIMIT_MEMLOCK is 8388608 bytes and no "
                        "CAP_IPC_LOCK: LimitMEMLOCK=infinity"),
            std::string::npos) << text();
  r.rt.mlock_error = ENOMEM;
  EXPECT_NE(text().find("MISSING  mlockall: refused (Cannot allocate memory): RLIMIT_MEMLOCK"), std::string::npos) << text();
  r.rt.rlimit_memlock.reset();  // unlimited
  r.rt.mlock_error = 0;
  EXPECT_TRUE(musts_met(lines())) << text();
}

TEST_F(Fixture, NotAskedForIsNotAMust) {
  settings.rt.priority = 0;
  settings.rt.lock_memory = false;
  r.rt.fifo_error = EPERM;
  r.rt.mlock_error = EPERM;
  EXPECT_TRUE(musts_met(lines())) << text();
  EXPECT_NE(text().find("info     SCHED_FIFO: not asked for ([loop] priority = 0)"), std::string::npos);
}

TEST_F(Fixture, KernelWithoutPreemptRtIsAWarning) {
  r.kernel = {"6.1.0-28-arm64", "#1 SMP PREEMPT_DYNAMIC Debian", std::nullopt};
  EXPECT_TRUE(musts_met(lines()));
  EXPECT_NE(text().find("warning  kernel 6.1.0-28-arm64: not PREEMPT_RT (PREEMPT_DYNAMIC)"), std::string::npos) << text();
  r.kernel.version = "#1 SMP PREEMPT_RT Debian";
  EXPECT_NE(text().find("ok       kernel 6.1.0-28-arm64: PREEMPT_RT"), std::string::npos) << text();
}

TEST_F(Fixture, ACpuLatencyRequestRefusedIsAWarningNamingTheUdevRule) {
  EXPECT_NE(text().find("ok       CPU latency request 0 us: /dev/cpu_dma_latency writable\n"), std::string::npos) << text();
  r.cpu_latency_error = EACCES;
  EXPECT_TRUE(musts_met(lines()));
  EXPECT_NE(text().find("warning  CPU latency request: /dev/cpu_dma_latency not writable (Permission denied): "),
            std::string::npos) << text();
  EXPECT_NE(text().find("udev rule"), std::string::npos);
  settings.rt.max_cpu_latency_us = -1;
  EXPECT_NE(text().find("info     CPU latency request: not asked for ([loop] max_cpu_latency_us = -1)"), std::string::npos)
      << text();
}

TEST_F(Fixture, CpuOfflineIsMissingNotIsolatedAWarning) {
  r.cpus.isolated = "";
  EXPECT_TRUE(musts_met(lines()));
  EXPECT_NE(text().find("warning  CPU 1: not isolated (isolated: none): isolcpus=1"), std::string::npos) << text();
  r.cpus.online = "0";
  EXPECT_FALSE(musts_met(lines()));
  EXPECT_NE(text().find("MISSING  CPU 1: not online (online: 0)"), std::string::npos) << text();
}

TEST(CpuList, RangesAndSingles) {
  EXPECT_TRUE(cpu_listed("0-3,6,8-9", 2));
  EXPECT_TRUE(cpu_listed("0-3,6,8-9", 6));
  EXPECT_TRUE(cpu_listed("0-3,6,8-9", 9));
  EXPECT_FALSE(cpu_listed("0-3,6,8-9", 7));
  EXPECT_FALSE(cpu_listed("", 0));
}

TEST_F(Fixture, CanMissingDownWrongBitrateOrBusOff) {
  r.can->up = false;
  r.can->operstate = "down";
  EXPECT_FALSE(musts_met(lines()));
  EXPECT_NE(text().find("MISSING  CAN can0: down (operstate down): ip link set can0 up"), std::string::npos) << text();
  r.can = good_system().can;
  r.can->bitrate = 500'000;
  EXPECT_FALSE(musts_met(lines()));
  EXPECT_NE(text().find("MISSING  CAN can0: bitrate 500000 (the head's bus runs at 1000000)"), std::string::npos) << text();
  r.can = good_system().can;
  r.can->state = hal::CanControllerState::bus_off;
  EXPECT_FALSE(musts_met(lines()));
  EXPECT_NE(text().find("MISSING  CAN can0: state bus-off"), std::string::npos) << text();
  r.can->state = hal::CanControllerState::error_passive;
  EXPECT_TRUE(musts_met(lines()));
  EXPECT_NE(text().find("warning  CAN can0: state error-passive"), std::string::npos) << text();
  r.can = hal::CanLinkInfo{};
  EXPECT_FALSE(musts_met(lines()));
  EXPECT_NE(text().find("MISSING  CAN can0: no such interface"), std::string::npos) << text();
}

TEST_F(Fixture, VcanHasNoBitrateToCheck) {
  r.can = hal::CanLinkInfo{true, true, true, "unknown", "vcan", std::nullopt, std::nullopt};
  EXPECT_TRUE(musts_met(lines())) << text();
  EXPECT_NE(text().find("info     CAN can0: virtual (vcan)"), std::string::npos) << text();
}

TEST_F(Fixture, SerialMissingUnwritableOrSlowConverter) {
  settings.imu_port.port = "/dev/ttyUSB0";
  r.serial->latency_timer_ms = 16;
  EXPECT_TRUE(musts_met(lines()));
  EXPECT_NE(text().find("warning  serial /dev/ttyUSB0: USB latency timer 16 ms delays every gyro sample: install "
                        "the udev rule 60-gazestab-ftdi-latency.rules"),
            std::string::npos) << text();
  r.serial->access_error = EACCES;
  EXPECT_FALSE(musts_met(lines()));
  EXPECT_NE(text().find("MISSING  serial /dev/ttyUSB0: no read-write permission (Permission denied): add the "
                        "service user to group dialout"),
            std::string::npos) << text();
  r.serial = hal::SerialDeviceInfo{};
  EXPECT_NE(text().find("MISSING  serial /dev/ttyUSB0: no such device"), std::string::npos) << text();
}

TEST_F(Fixture, SimulatedHeadNeedsNoBus) {
  settings = load_settings(kConfig / "sim.toml");
  r.can.reset();
  r.serial.reset();
  EXPECT_NE(text().find("info     CAN and serial port: not used (transport = sim)"), std::string::npos) << text();
}

TEST(RealtimeRefusal, NamesWhatWasRefusedAndWhy) {
  hal::RtSettings rt;
  hal::RtProbe p;
  p.fifo_error = 0;
  p.mlock_error = 0;
  EXPECT_FALSE(realtime_refusal(rt, p));
  p.mlock_error = EPERM;
  p.rlimit_memlock = 65536;
  EXPECT_EQ(realtime_refusal(rt, p).value_or(""),
            "mlockall refused (Operation not permitted): RLIMIT_MEMLOCK is 65536 bytes and no CAP_IPC_LOCK: "
            "LimitMEMLOCK=infinity in the unit, or memlock unlimited in /etc/security/limits.conf");
  rt.lock_memory = false;
  EXPECT_FALSE(realtime_refusal(rt, p));
}

TEST(RealtimeRequirement, RobotRequiresItSimulatedHeadDoesNot) {
  EXPECT_TRUE(load_settings(kConfig / "gazestab.toml").rt.require_realtime);
  EXPECT_FALSE(load_settings(kConfig / "sim.toml").rt.require_realtime);
}

/// `gazestab run` in a child that may not have SCHED_FIFO: CAP_SYS_NICE out of its bounding set
/// (so not even root regains it at exec) and RLIMIT_RTPRIO 0. Its exit status and stderr.
std::pair<int, std::string> run_without_fifo(const std::filesystem::path& config) {
  const std::string err = std::filesystem::temp_directory_path() / ("system-check-" + std::to_string(::getpid()) + ".err");
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::prctl(PR_CAPBSET_DROP, 23 /* CAP_SYS_NICE */, 0, 0, 0);  // fails harmlessly without CAP_SETPCAP
    const rlimit none{0, 0};
    ::setrlimit(RLIMIT_RTPRIO, &none);
    const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, STDERR_FILENO);
    ::execl(GAZESTAB_EXE, GAZESTAB_EXE, "run", "--config", config.c_str(), "--duration", "0.2", nullptr);
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::string text = test::read_text(err);
  std::filesystem::remove(err);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text};
}

/// run_without_fifo on config/sim.toml with priority 80 and `require_realtime`.
std::pair<int, std::string> run_at_priority_80(bool require_realtime) {
  const auto config = kConfig / (".test-" + std::to_string(::getpid()) + "-require-rt.toml");
  std::ofstream(config) << "include = \"sim.toml\"\n[loop]\npriority = 80\nrequire_realtime = "
                        << (require_realtime ? "true" : "false") << "\n";
  auto result = run_without_fifo(config);
  std::filesystem::remove(config);
  return result;
}

TEST(RealtimeRequirement, RunRefusesToStartWithoutFifo) {
  const auto [status, err] = run_at_priority_80(true);
  EXPECT_EQ(status, kExitSystemRefused) << err;
  EXPECT_NE(err.find("gazestab: refused to start: SCHED_FIFO priority 80 refused (Operation not permitted): "
                     "RLIMIT_RTPRIO is 0 and no CAP_SYS_NICE: LimitRTPRIO=80"),
            std::string::npos) << err;
}

TEST(RealtimeRequirement, WithoutItRunGoesOnAsAnOrdinaryThread) {
  const auto [status, err] = run_at_priority_80(false);
  EXPECT_NE(status, kExitSystemRefused) << err;
  EXPECT_NE(err.find("refused (need CAP_SYS_NICE / LimitRTPRIO); running as an ordinary thread"), std::string::npos) << err;
}

TEST(SystemProbe, ReadsCpusAndTheLatencyTimerBelowARoot) {
  const auto root = std::filesystem::temp_directory_path() / ("probe-root-" + std::to_string(::getpid()));
  std::filesystem::create_directories(root / "sys/devices/system/cpu");
  std::ofstream(root / "sys/devices/system/cpu/online") << "0-3\n";
  std::ofstream(root / "sys/devices/system/cpu/isolated") << "\n";
  const auto cpus = hal::read_cpus(root);
  EXPECT_EQ(cpus.online, "0-3");
  EXPECT_EQ(cpus.isolated, "");
  // /dev/null stands for the port: its name is the tty the latency timer is looked up by.
  std::filesystem::create_directories(root / "sys/bus/usb-serial/devices/null");
  std::ofstream(root / "sys/bus/usb-serial/devices/null/latency_timer") << "16\n";
  const auto serial = hal::read_serial_device("/dev/null", root);
  EXPECT_TRUE(serial.exists);
  EXPECT_EQ(serial.tty, "null");
  EXPECT_EQ(serial.latency_timer_ms, 16);
  EXPECT_FALSE(hal::read_serial_device("/dev/no-such-port", root).exists);
  std::filesystem::remove_all(root);
}

TEST(SystemProbe, LoopbackIsNoCanInterface) {
  const auto lo = hal::read_can_link("lo");
  EXPECT_TRUE(lo.exists);
  EXPECT_FALSE(lo.is_can);
  EXPECT_TRUE(lo.up);
  EXPECT_FALSE(hal::read_can_link("nosuchcan9").exists);
}

}  // namespace
}  // namespace gazestab::app
