#include "sim/lockstep.hpp"

#include <cmath>

#include "os/clock.hpp"

namespace gazestab::sim {

LockstepSim::LockstepSim(const RobotDescription& robot, const loop::ControllerParams& params,
                         const SimParams& sim_params, std::uint64_t seed,
                         const TorsoScript& script)
    : transport_(robot, sim_params, seed, script),
      controller_(robot, params),
      period_ns_(static_cast<std::int64_t>(std::llround(1e9 / params.rate_hz))),
      t_ns_(sim_params.start_time_ns + kFirstCycleNs) {}

void LockstepSim::shutdown() {
  transport_.advance_to(t_ns_);
  while (controller_.shutdown_step(transport_)) {
    t_ns_ += hal::kNsPerMs;
    transport_.advance_to(t_ns_);
  }
}

const loop::CycleReport& LockstepSim::step(loop::Transport& via) noexcept {
  via.advance_to(t_ns_);
  const auto& report = controller_.cycle(via, t_ns_);
  t_ns_ += period_ns_;
  return report;
}

void LockstepSim::run_until(double t_s) noexcept {
  while (time_s() < t_s) step();
}

}  // namespace gazestab::sim
