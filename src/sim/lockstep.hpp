// The loop in lockstep with the simulated head at simulated time: the same controller, transport
// and plant as `gazestab run` in sim mode, without the real-time schedule. Deterministic for a
// seed; used by the loop tests and the experiments (gazestab-sim). The controller enables the
// head boards itself from its first cycles, as in the daemon.
#pragma once

#include <cstdint>

#include "sim/sim_transport.hpp"
#include "loop/controller.hpp"

namespace gazestab::sim {

class LockstepSim {
 public:
  /// The first cycle runs this long after the plant's start. The results depend on the loop's
  /// phase against the 10 ms torso host and the IMU samples (iFB and fused in Exp B/C lose 3-4
  /// points of reduction with the cycles on the torso host's grid, i.e. at 0 instead of 24 ms):
  /// 24 ms is the phase every recorded result has, from when 24 enable frames were sent 1 ms
  /// apart before the first cycle.
  static constexpr std::int64_t kFirstCycleNs = 24'000'000;

  LockstepSim(const RobotDescription& robot, const loop::ControllerParams& params,
              const SimParams& sim_params, std::uint64_t seed, const TorsoScript& script);

  /// The safe stop at exit through the controller's I/O layer, frames 1 ms apart in simulated
  /// time (the daemon paces them 2 ms apart in real time). Not real-time safe (once).
  void shutdown();
  /// One controller period: the plant advances to t, the controller runs at t, t += period.
  const loop::CycleReport& step() noexcept { return step(transport_); }
  /// The same, with the controller seeing the plant through `via` (a decorator of transport(),
  /// e.g. one that injects faults).
  const loop::CycleReport& step(loop::Transport& via) noexcept;
  /// Steps until `t_s` (simulated seconds since start).
  void run_until(double t_s) noexcept;

  double time_s() const noexcept { return static_cast<double>(t_ns_) * 1e-9; }
  std::int64_t time_ns() const noexcept { return t_ns_; }
  std::int64_t period_ns() const noexcept { return period_ns_; }
  SimTransport& transport() noexcept { return transport_; }
  const SimHead& head() const noexcept { return transport_.head(); }
  loop::GazeController& controller() noexcept { return controller_; }

 private:
  SimTransport transport_;
  loop::GazeController controller_;
  std::int64_t period_ns_;
  std::int64_t t_ns_ = 0;
};

}  // namespace gazestab::sim
