#include "app/daemon.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <optional>

#include "app/control_server.hpp"
#include "app/cycle_log.hpp"
#include "app/hardware_transport.hpp"
#include "app/service_notifier.hpp"
#include "app/supervisor.hpp"
#include "app/system_check.hpp"
#include "common/message.hpp"
#include "sim/sim_transport.hpp"
#include "os/clock.hpp"
#include "os/cpu_latency.hpp"

namespace gazestab::app {
namespace {

/// The boards drop frames sent back to back (icub-main's SocketCan waits 1 ms per write).
constexpr std::int64_t kSetupFrameSpacingNs = 2 * hal::kNsPerMs;
/// How often the supervisor tries to (re)open a closed or lost IMU port.
constexpr auto kSupervisorPeriod = std::chrono::milliseconds(200);

/// The safe stop at exit through the controller's I/O layer (which counts each send's result).
void shut_down(loop::GazeController& controller, loop::Transport& transport) {
  for (bool more = true; more;) {
    transport.advance_to(hal::monotonic_ns());
    more = controller.shutdown_step(transport);
    hal::sleep_until_ns(hal::monotonic_ns() + kSetupFrameSpacingNs);
  }
}

/// The process's and the calling thread's page faults at one moment.
struct FaultMarks {
  hal::PageFaults process;
  hal::PageFaults thread;
  static FaultMarks now() noexcept { return {hal::process_page_faults(), hal::thread_page_faults()}; }
};

hal::PageFaults since(const hal::PageFaults& from, const hal::PageFaults& to) noexcept {
  return {to.minor - from.minor, to.major - from.major};
}

}  // namespace

std::unique_ptr<loop::Transport> make_transport(const Settings& settings, std::int64_t start_ns) {
  if (settings.transport == TransportKind::hardware) {
    return std::make_unique<HardwareTransport>(settings);
  }
  sim::TorsoScript script;
  script.self_motion = settings.sim.torso_motion == "exp_a";
  return std::make_unique<sim::SimTransport>(settings.robot, to_sim_params(settings, start_ns),
                                        settings.sim.seed, script);
}

RunResult run_daemon(const Settings& settings, const RunOptions& options, std::atomic<bool>& stop) {
  if (settings.rt.require_realtime) {
    if (const auto why = realtime_refusal(settings.rt, hal::probe_realtime(settings.rt))) throw RealtimeRefused(*why);
  }
  hal::use_one_malloc_arena();  // before the log's, the control socket's and the supervisor's threads
  RunResult result;
  const auto transport = make_transport(settings, hal::monotonic_ns());
  loop::GazeController controller(settings.robot, settings.controller);
  const double rate = settings.controller.rate_hz;
  const ClockAnchor anchor{hal::realtime_ns(), hal::monotonic_ns()};
  CycleLog log(settings.log, anchor,
               fmt::format("settings {} fnv1a64 {:016x}", settings.file.string(), settings.digest),
               settings.log.summary_period_s, options.print_summary_lines, settings.controller.estimation.source,
               static_cast<std::size_t>(std::ceil(settings.log.buffer_s * rate)), !settings.control.socket.empty());

  // The head boards are enabled by the controller's I/O layer from the first cycles, paced
  // inside the cycle (loop/head_io.hpp).
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / rate));
  loop::ControlChannel control({true, settings.controller.estimation.source, 0, 0,
                                loop::ControlRequest::depth_in_mm(settings.controller.stabilization.depth_m)});
  std::optional<ControlServer> server;
  if (!settings.control.socket.empty()) server.emplace(settings.control.socket, control, log, period_ns);

  hal::RtReport& rt = result.rt;
  hal::lock_process_memory(settings.rt, rt);
  hal::CpuLatencyRequest cpu_latency;
  if (settings.rt.max_cpu_latency_us >= 0 && !cpu_latency.hold(settings.rt.max_cpu_latency_us)) {
    rt.warnings.push_back("CPU latency request refused (idle states may add to wake-ups): " + cpu_latency.error());
  }
  rt.cpu_latency_held = cpu_latency.held();
  const Supervisor supervisor(*transport, kSupervisorPeriod);

  const std::uint64_t max_cycles =
      options.duration_s ? static_cast<std::uint64_t>(std::llround(*options.duration_s * rate)) : 0;
  // The service manager hears READY=1 and WATCHDOG=1 while this counter moves.
  std::atomic<std::uint32_t> cycles_done{0};
  ServiceNotifier notifier(hal::NotifySocket::from_environment(), hal::watchdog_interval_us(), cycles_done);
  // Page faults from the first second on (one getrusage pair then, in the control thread).
  const auto first_second = static_cast<std::uint64_t>(std::llround(rate));
  std::optional<FaultMarks> at_1s;
  auto body = [&](const loop::CycleClock& clock) {
    if (!at_1s && clock.index >= first_second) at_1s = FaultMarks::now();
    cycles_done.store(static_cast<std::uint32_t>(clock.index + 1), std::memory_order_relaxed);
    transport->advance_to(clock.wake_ns);
    control.apply(controller);  // the operator's commands take effect at the cycle boundary
    LogRecord record;
    record.report = controller.cycle(*transport, clock.wake_ns);
    control.publish(controller);
    record.wake_latency_ns = static_cast<std::int32_t>(clock.wake_ns - clock.deadline_ns);
    record.compute_ns = static_cast<std::int32_t>(hal::monotonic_ns() - clock.wake_ns);
    record.overruns = result.timing.overruns;
    log.push(record);
  };
  hal::run_rt_thread(settings.rt, rt, [&] {
    // What the OS refused (memory lock, SCHED_FIFO, affinity) is said once, before the first cycle.
    for (const auto& warning : rt.warnings) say_to_stderr(Priority::warning, "gazestab: warning: {}", warning);
    const std::int64_t wall0 = hal::monotonic_ns(), cpu0 = hal::thread_cpu_ns();
    loop::run_fixed_rate(period_ns, stop, max_cycles, result.timing, body);
    result.loop_cpu_ns = hal::thread_cpu_ns() - cpu0;
    result.loop_wall_ns = hal::monotonic_ns() - wall0;
    if (at_1s) {
      const FaultMarks end = FaultMarks::now();
      result.memory.process_faults_after_1s = since(at_1s->process, end.process);
      result.memory.control_faults_after_1s = since(at_1s->thread, end.thread);
    }
  });
  result.memory.resident = hal::read_resident_set();
  result.memory.control_stack_used_bytes = rt.stack_used_bytes;
  result.memory.control_stack_prefaulted_bytes = settings.rt.prefault_stack_bytes;
  notifier.stopping();
  server.reset();

  shut_down(controller, *transport);
  log.stop();
  result.counters = controller.counters();
  result.can = transport->can_status();
  result.log_dropped = log.dropped();
  result.final_phase = controller.phase();
  result.imu_requirement_met = controller.imu_requirement_met();
  return result;
}

}  // namespace gazestab::app
