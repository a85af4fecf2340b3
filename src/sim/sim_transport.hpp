// The simulated head in-process, behind the same Transport the robot uses: the controller's
// frames go to the emulated boards, their broadcasts and the MTx bytes come back. A torso
// "other host" can command the torso over the same virtual bus (the controller sees those
// VELOCITY_MOVE frames, as on the robot), and an external agent can push the torso unseen.
#pragma once

#include <array>
#include <optional>

#include "icub_can/icub_can_codec.hpp"
#include "robot/joint_map.hpp"
#include "loop/transport.hpp"
#include "sim/torso_motion.hpp"
#include "sim/sim_head.hpp"

namespace gazestab::sim {

struct TorsoScript {
  bool self_motion = false;          ///< Exp A waypoints, commanded on the bus at 100 Hz
  bool loop = true;                  ///< repeat the waypoints
  double push_amplitude_deg = 0.0;   ///< Exp B external push, 0 = none
  std::uint64_t push_seed = 0;
  /// The torso starts moving this long after the start: the stabilizer calibrates the gyro
  /// bias at rest first (300 samples at 100 Hz).
  double start_delay_s = 4.0;
};

class SimTransport final : public loop::Transport {
 public:
  static constexpr double kTorsoSpeedDegS = 20.0;
  static constexpr double kTorsoPauseS = 0.5;
  static constexpr double kTorsoAccelDegS2 = 1000.0;
  static constexpr std::int64_t kTorsoPeriodNs = 10'000'000;  ///< the torso host's rate

  SimTransport(const RobotDescription& nominal, const SimParams& params, std::uint64_t seed,
               const TorsoScript& script);

  hal::IoResult can_send(const hal::CanFrame& frame) noexcept override;
  /// The other host's frames first, then the boards' (each queue in its own order).
  loop::CanBatch can_receive_batch(std::span<hal::CanFrame> out) noexcept override;
  const hal::CanBusStatus& can_status() const noexcept override { return status_; }
  /// The bytes that arrived by the latest advance_to() time, stamped with that time.
  std::ptrdiff_t imu_read(std::span<std::uint8_t> out, std::int64_t& rx_time_ns) noexcept override;
  bool imu_write(std::span<const std::uint8_t> bytes) noexcept override;
  void advance_to(std::int64_t t_ns) noexcept override;

  const SimHead& head() const noexcept { return head_; }
  SimHead& head() noexcept { return head_; }
  /// A frame another host puts on the bus at `t_ns` (its receive time for the controller): the
  /// boards execute it and the controller receives it, as every node sees every frame. The
  /// controller's own frames (can_send) are not received back, as on SocketCAN
  /// (CAN_RAW_RECV_OWN_MSGS off).
  void send_from_other_host(hal::CanFrame frame, std::int64_t t_ns) noexcept;
  const motion::WaypointTorso& torso_host() const noexcept { return torso_; }

 private:
  void torso_host_cycle(std::int64_t t_ns) noexcept;

  SimHead head_;
  JointMap map_;
  TorsoScript script_;
  motion::WaypointTorso torso_;
  motion::RandomPush push_;
  std::int64_t start_ns_;
  std::int64_t next_torso_ns_;
  std::int64_t now_ns_;  ///< the latest advance_to() time
  motion::TorsoDeg torso_q_deg_{};  ///< the torso host's own integrated position
  bool torso_enabled_ = false;
  hal::CanBusStatus status_{};
  /// Frames the torso host put on the bus, for the controller to receive (every node sees
  /// every frame). Fixed capacity; overflow counted in status_.rx_dropped.
  std::array<hal::CanFrame, 64> host_frames_{};
  std::size_t host_head_ = 0;
  std::size_t host_count_ = 0;
};

}  // namespace gazestab::sim
