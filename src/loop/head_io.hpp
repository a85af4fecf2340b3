// The head as the controller sees it, in the ros2_control shape: read(now) -> HeadState,
// write(command). Everything about devices lives here and only here: draining the bus and the
// IMU byte stream (with each frame's and each gyro sample's own receive time), the MTx
// configuration state machine, the lifecycle of every head axis (enable -> velocity mode
// confirmed -> streaming, re-enabled with bounded retries; board_lifecycle.hpp), the pacing of
// the setup frames inside the cycle, the disable sequence at exit, and a counter per kind of
// failure. The transport is passed to each call (the lockstep tests wrap it to inject faults).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "icub_can/icub_can_codec.hpp"
#include "loop/board_lifecycle.hpp"
#include "loop/imu_input.hpp"
#include "loop/joint_feedback.hpp"
#include "loop/motion_plausibility.hpp"
#include "loop/transport.hpp"
#include "robot/joint_map.hpp"
#include "robot/robot_description.hpp"
#include "xsens_mt/mt_config.hpp"

namespace gazestab::loop {

/// Setup frames (enable sequences, mode queries) per cycle over the whole head. The boards
/// lose frames sent back to back (icub-main's SocketCan waits 1 ms per write, the firmware
/// docs say 1-2 ms): one per cycle keeps them a full period (10 ms at 100 Hz) apart; the six
/// axes' 4-frame sequences then take 24 cycles at start-up.
inline constexpr int kSetupFramesPerCycle = 1;
/// IMU bytes this long without one valid message among them: a garbled stream (a wrong baud
/// rate; an MTx sends at least 100 messages a second while measuring).
inline constexpr std::int64_t kImuGarbledNs = 1'000'000'000;

struct HeadIoParams {
  int command_divider = 1;             ///< VELOCITY_MOVE frames every N cycles
  double command_accel_deg_s2 = 0;     ///< VELOCITY_MOVE acceleration field (0: the boards' 1)
  int board_velocity_timeout_ms = 100;  ///< SET_VEL_TIMEOUT: the boards' watchdog
  std::int64_t encoder_timeout_ns = 50'000'000;
  std::int64_t imu_timeout_ns = 40'000'000;
  bool configure_imu = true;           ///< run the MT configuration sequence at start
  xsens::MtConfig imu{};
  double gyro_range_rad_s = 20.943951023931955;  ///< samples beyond it are rejected (MTx: 1200 deg/s)
  EncoderPlausibilityParams encoders{};
  BoardLifecycleParams boards{};
  int setup_frames_per_cycle = kSetupFramesPerCycle;
  /// A head joint group another host commanded (VELOCITY_MOVE / SET_CONTROL_MODE) is left alone
  /// until its frames stopped this long.
  std::int64_t foreign_command_quiet_ns = 2'000'000'000;
  MotionPlausibilityParams plausibility{};
};

/// The plausibility monitor's latest trip (trivially copyable, for the log).
struct ImplausibleMotion {
  std::uint32_t trips = 0;      ///< since start
  std::uint8_t head_joint = 0;  ///< the joint of the latest trip, head joint order
  float measured_deg_s = 0.0f;  ///< the encoders' filtered velocity then
  float expected_deg_s = 0.0f;  ///< what our commands should have given
};

/// The sensors' health for the log (trivially copyable, copied into the cycle report).
struct SensorHealth {
  std::uint16_t implausible_encoders = 0;  ///< bit index(joint): its positions are rejected
  std::uint32_t encoder_reanchors = 0;     ///< monotonic
  std::uint8_t reanchored_joint = 0;       ///< index of the latest re-anchored joint
  bool gyro_implausible = false;           ///< the latest gyro sample was rejected
  bool imu_port_open = true;
  bool imu_garbled = false;                ///< bytes but no valid message for kImuGarbledNs
  std::uint32_t imu_config_failures = 0;   ///< monotonic
  xsens::MtConfigurator::Step imu_failed_step = xsens::MtConfigurator::Step::idle;
  xsens::MtConfigurator::Failure imu_failure = xsens::MtConfigurator::Failure::none;
  std::uint8_t imu_device_error = 0;
  std::int64_t imu_retry_ns = 0;           ///< the back-off before the configuration restarts
};

/// What read() saw. Times are receive times on the loop's clock.
struct HeadState {
  std::int64_t t_ns = 0;   ///< the read time
  JointFeedback joints;    ///< positions and their receive times, board modes and faults, torso commands
  std::array<BoardLifecycle::State, kNumHeadJoints> boards{};  ///< head joint order
  /// Episodes each head axis gave up since it last streamed (0: none; it may be retrying).
  std::array<std::uint32_t, kNumHeadJoints> board_failures{};
  /// Another host commanded the group within the quiet time (by HeadGroup): we do not.
  std::array<bool, kNumHeadGroups> foreign{};
  /// A head joint did not move as commanded: its board is being re-enabled (scale check).
  bool implausible_motion = false;
  ImplausibleMotion implausible{};
  bool encoders_fresh = false;  ///< every joint's position younger than the encoder timeout
  Eigen::Vector3d w_S = Eigen::Vector3d::Zero();  ///< latest gyro sample, sensor frame, rad/s
  std::int64_t w_S_stamp_ns = kNever;  ///< when its last byte arrived
  std::uint32_t new_gyro_samples = 0;  ///< complete samples since the previous read
  bool imu_fresh = false;              ///< the latest sample is younger than the IMU timeout
  bool imu_configured = false;         ///< MT configuration done (or not run)
  bool imu_config_failed = false;
  bool bus_off = false;
  Eigen::Vector3d neck_sent_rad_s = Eigen::Vector3d::Zero();  ///< what the neck boards execute now
  std::uint32_t can_frames = 0;        ///< frames read this cycle
  SensorHealth sensors{};
  bool imu_ever_ready = false;         ///< configured and a sample arrived, at least once

  bool all_boards_streaming() const noexcept;
  /// A head axis gave up an episode and has not streamed since (retried after a back-off).
  bool any_board_failed() const noexcept;
  bool any_foreign() const noexcept { return foreign[0] || foreign[1]; }
};

/// The head's velocity references, rad/s (neck pitch, roll, yaw; eyes tilt, version, vergence).
struct HeadCommand {
  Eigen::Vector3d q_N_dot = Eigen::Vector3d::Zero();
  Eigen::Vector3d q_E_dot = Eigen::Vector3d::Zero();
};

/// Failures and retries, one counter per kind; monotonic.
struct HeadIoCounters {
  std::uint64_t can_tx_full = 0;        ///< sends refused: TX queue full (retried or dropped)
  std::uint64_t can_tx_errors = 0;      ///< sends failed (interface down, invalid frame, ...)
  std::uint64_t can_rx_errors = 0;      ///< receive failed
  std::uint64_t can_rx_unstamped = 0;   ///< frames with no usable receive time: the read time is used
  std::uint64_t imu_read_errors = 0;
  std::uint64_t imu_write_errors = 0;   ///< MT configuration requests the port refused
  std::uint64_t board_retries = 0;      ///< enable sequences restarted, every head axis, every reason
  std::uint64_t boards_failed = 0;      ///< enable episodes that used up their retries (then back-off)
  std::uint64_t mode_queries = 0;       ///< GET_CONTROL_MODE sent (a STATUS report was missing)
  std::uint64_t board_handshake_timeouts = 0;  ///< GET_FIRMWARE_VERSION unanswered: asked again
  std::uint64_t board_confirm_timeouts = 0;    ///< velocity mode not confirmed: sequence re-sent
  /// Signs of a board reset that restarted the sequence: silence, a broadcast gap, a mode we did
  /// not command, an unsolicited firmware-version reply.
  std::uint64_t board_resets_detected = 0;
  std::uint64_t board_backoff_retries = 0;   ///< episodes started after a back-off
  std::uint64_t board_reenable_requests = 0;  ///< re-enables asked by the loop (plausibility)
  std::uint64_t board_reenables = 0;         ///< streaming reached again after a restart
  std::uint64_t torso_bcast_requests = 0;    ///< SET_BCAST_POLICY sent to a silent torso board
  std::uint64_t foreign_command_frames = 0;  ///< VELOCITY_MOVE / SET_CONTROL_MODE to a head joint from elsewhere
  std::uint64_t foreign_command_episodes = 0;  ///< a group taken over by another host (quiet -> commanded)
  std::uint64_t encoder_out_of_limits = 0;  ///< positions rejected: outside the limits + margin
  std::uint64_t encoder_jumps = 0;          ///< positions rejected: faster than the joint moves
  std::uint64_t encoder_reanchors = 0;      ///< jumps accepted after they settled
  std::uint64_t gyro_rejected = 0;          ///< gyro samples beyond the range or not finite
  std::uint64_t imu_bad_checksums = 0;      ///< MT frames whose checksum failed
  std::uint64_t imu_garbled = 0;            ///< episodes of bytes without a valid message
  std::uint64_t imu_config_failures = 0;    ///< MT configuration sequences that failed
  std::uint64_t imu_reconnects = 0;         ///< the IMU port opened again after a loss
  std::uint64_t implausible_motion_trips = 0;  ///< plausibility monitor trips (each re-enables a board)
};

/// One head axis' lifecycle for the log (trivially copyable).
struct BoardReport {
  BoardLifecycle::State state = BoardLifecycle::State::handshaking;
  BoardLifecycle::Restart last_restart = BoardLifecycle::Restart::none;
  std::uint32_t resets = 0;     ///< restarts for a sign of a reset or a request (not lost frames)
  std::uint32_t failures = 0;   ///< episodes given up since the axis last streamed
  std::uint32_t reenables = 0;  ///< streaming reached again after a restart
};
/// The report of one head axis' lifecycle.
BoardReport report_of(const BoardLifecycle& board) noexcept;

class HeadIo {
 public:
  static constexpr int kMaxFramesPerCycle = 256;
  static constexpr int kImuReadChunk = 256;
  static constexpr int kMaxImuReadsPerCycle = 16;
  /// A silent torso board is asked for its broadcasts at most this often.
  static constexpr std::int64_t kTorsoBcastRetryNs = 1'000'000'000;

  /// Builds the workspaces. Not real-time safe (construction).
  HeadIo(const RobotDescription& robot, const HeadIoParams& params);

  /// Drains the bus and the IMU stream, feeds the MT configurator its replies and runs each
  /// head axis' lifecycle on what the bus said. Real-time safe: no heap, only the transport's
  /// non-blocking calls.
  const HeadState& read(Transport& transport, std::int64_t now_ns) noexcept;
  /// The velocity references (when the command divider says so; returns whether they went
  /// out), then at most setup_frames_per_cycle setup frames and the MT configuration's next
  /// request. Every send's result is counted; a refused setup frame stays pending. Real-time safe.
  bool write(Transport& transport, const HeadCommand& command, std::int64_t now_ns) noexcept;
  /// The safe state at exit, one frame per call: VELOCITY_MOVE 0 then SET_CONTROL_MODE position
  /// for every head joint. Returns false when all are out; the caller paces the calls (1-2 ms
  /// apart). Not real-time: called once, after the loop.
  bool shutdown_step(Transport& transport) noexcept;
  /// Disabled (false): zero references to every head joint at the next write, then each board
  /// to position mode, one per setup slot, as at exit; then nothing is sent to them, the bus and
  /// the IMU are still read, and the boards' lifecycles wait (their position mode is ours).
  /// Enabled again: every board's enable sequence is run again. Real-time safe.
  void set_enabled(bool enabled) noexcept;
  bool enabled() const noexcept { return enabled_; }
  /// Runs the MT configuration from now on when it was not (a source that needs the IMU chosen
  /// at run time); true if it started one. Real-time safe.
  bool start_imu_configuration() noexcept;

  const HeadState& state() const noexcept { return state_; }
  const HeadIoCounters& counters() const noexcept { return counters_; }
  const BoardLifecycle& board(int head_joint) const noexcept {
    return boards_[static_cast<std::size_t>(head_joint)];
  }
  /// The head axes' changes() summed: it moves whenever a board's report or counts do.
  std::uint32_t board_changes() const noexcept;
  const ImuInput& imu() const noexcept { return imu_; }
  const xsens::MtConfigurator& imu_configurator() const noexcept { return imu_config_; }

 private:
  void drain_can(Transport& transport, std::int64_t now_ns) noexcept;
  void drain_imu(Transport& transport, std::int64_t now_ns) noexcept;
  /// Configures a newly (re)opened IMU port; copies the sensors' health into the state.
  void watch_imu_link(Transport& transport) noexcept;
  void update_sensor_health() noexcept;
  void update_boards(std::int64_t now_ns) noexcept;
  void update_foreign(std::int64_t now_ns) noexcept;
  /// The boards' counts summed into counters_, when a board changed since the last time.
  void count_boards() noexcept;
  /// The plausibility monitor on this cycle's encoders and the references of the last one.
  void check_motion() noexcept;
  bool foreign_joint(int head_joint) const noexcept {
    return state_.foreign[static_cast<std::size_t>(head_group(head_joint))];
  }
  void send_references(Transport& transport, const HeadCommand& command) noexcept;
  void send_setup_frames(Transport& transport, std::int64_t now_ns) noexcept;
  /// The torso is another host's: we only listen. A torso board silent for the encoder timeout
  /// (its broadcasts turned off by a stray SET_BCAST_POLICY, or never on) is sent SET_BCAST_POLICY
  /// again, nothing else: without its encoders nothing can be stabilized.
  void request_torso_broadcasts(Transport& transport, std::int64_t now_ns) noexcept;
  /// While disabled: the zero references, then the position-mode frames (setup slots).
  void park(Transport& transport) noexcept;
  hal::CanFrame position_mode_frame(int head_joint) const noexcept;
  hal::CanFrame setup_frame(int head_joint, BoardLifecycle::Frame frame) const noexcept;
  /// Sends one frame and counts a refusal or a failure; true if it went out.
  bool send(Transport& transport, const hal::CanFrame& frame) noexcept;
  /// Counts a send's refusal or failure; true if the frame went out.
  bool went_out(hal::IoResult result) noexcept;

  HeadIoParams params_;
  JointMap map_;
  FrameDecoder frames_;
  EncoderPlausibility encoders_;
  ImuInput imu_;
  std::uint32_t imu_opens_ = 0;
  xsens::MtConfigurator imu_config_;
  std::array<BoardLifecycle, kNumHeadJoints> boards_;
  MotionPlausibility plausibility_;
  std::array<double, kNumHeadJoints> sent_deg_s_{};  ///< the references the boards execute
  /// Each head joint's VELOCITY_MOVE (its address, command_accel_deg_s2 in its units), speed 0.
  std::array<hal::CanFrame, kNumHeadJoints> velocity_move_{};
  std::array<hal::CanFrame, kNumHeadJoints> tx_frames_{};  ///< the cycle's VELOCITY_MOVE batch
  std::array<double, kNumHeadJoints> velocity_factor_{};  ///< icub_can::velocity_factor of each joint
  int implausible_joint_ = MotionPlausibility::kNone;  ///< tripped, its board not streaming yet
  HeadState state_{};
  HeadIoCounters counters_{};
  std::uint32_t counted_changes_ = 0;  ///< board_changes() when counters_ last summed the boards
  std::uint64_t write_index_ = 0;
  int next_setup_joint_ = 0;  ///< round-robin start of the setup slots
  int shutdown_next_ = 0;
  bool enabled_ = true;
  int park_next_ = 0;  ///< 0: zero references due; 1 + i: head joint i's position mode next
  struct TorsoBoard {
    Joint joint = Joint::torso_yaw;  ///< one of its joints
    std::int64_t asked_ns = kNever;  ///< its last SET_BCAST_POLICY (the first write's time before any)
  };
  std::array<TorsoBoard, kNumTorsoJoints> torso_boards_{};
  int num_torso_boards_ = 0;
  std::array<hal::CanFrame, kMaxFramesPerCycle> rx_frames_{};  ///< the cycle's batch, drain_can
};

}  // namespace gazestab::loop
