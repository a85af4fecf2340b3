// The simulated iCub head plant: the motor-board firmware (tools/boards BoardEmulator) drives
// physical joints with identified dynamics; the encoders the boards broadcast read the physical
// joints; an Xsens MTx on the head streams MTData bytes with noise, bias and serial latency; the
// plant's kinematics carry a seeded calibration error against the controller's description.
//
// One implementation for the daemon's in-process sim mode (real time: step_to(now) each cycle)
// and the experiments (lockstep at simulated time). Deterministic for a seed: every random draw
// comes from one std::mt19937_64, in an order that does not depend on how step_to() is chunked.
// No heap after construction, no syscalls (time is passed in), no exceptions after construction.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <random>
#include <span>

#include "robot/joint_map.hpp"
#include "sim/board_emulator.hpp"
#include "can/can_frame.hpp"
#include "robot/robot_description.hpp"
#include "kinematics/head_kinematics.hpp"
#include "sim/imu_sim.hpp"
#include "xsens_mt/mt_parser.hpp"
#include "sim/joint_plant.hpp"
#include "sim/sim_params.hpp"

namespace gazestab::sim {

struct SimCounters {
  std::uint64_t steps = 0;            ///< 1 ms physics steps taken
  std::uint64_t can_sent = 0;         ///< frames the controller sent (can_send)
  std::uint64_t can_delivered = 0;    ///< frames handed to the controller (can_receive)
  std::uint64_t can_rx_dropped = 0;   ///< board frames lost: receive queue full
};

class SimHead {
 public:
  static constexpr std::size_t kCanQueueCapacity = 1024;  ///< ~0.9 s of broadcasts

  /// Builds the plant from the controller's nominal description. Draws, in this order from
  /// mt19937_64(seed): the calibration error, then the IMU's bias, sample phase and counter.
  /// Throws std::invalid_argument if validate(params) fails. Not real-time safe.
  SimHead(const RobotDescription& nominal, const SimParams& params, std::uint64_t seed);

  // ---- The controller's side (real-time safe) -------------------------------------------------
  /// A frame from the controller onto the bus: polling commands are executed by the boards at
  /// once (replies become receivable now); they act on the joints from the next 1 ms step.
  void can_send(const hal::CanFrame& frame) noexcept;
  /// Pops the oldest frame the boards sent (rx_time_ns = the board cycle that sent it, caller's
  /// clock); false if none.
  bool can_receive(hal::CanFrame& frame) noexcept;
  /// Copies MT bytes that have arrived by now (the last step_to time); returns the count.
  std::size_t imu_read(std::span<std::uint8_t> out) noexcept;
  /// Bytes from the host to the MTx (the daemon's configuration sequence). The device answers
  /// in the MT byte stream (processing latency + serial time): GoToConfig stops the stream,
  /// SetOutputMode / SetOutputSettings / SetPeriod (or their LEN-0 requests) store / report a
  /// value, GoToMeasurement applies them and restarts sampling (counter from 0), ReqDID answers
  /// a DID; anything else gets Error 0x04. False if bytes had to be refused (parser full).
  bool imu_write(std::span<const std::uint8_t> bytes) noexcept;
  bool imu_measuring() const noexcept { return mt_measurement_; }
  /// Advances the physics in 1 ms steps up to t_ns (caller's clock) and sets now = t_ns.
  /// A t_ns earlier than now is ignored.
  void step_to(std::int64_t t_ns) noexcept;

  // ---- The experiment's side -------------------------------------------------------------------
  /// Torso moved by an external agent, added to the torso joints' velocity after their dynamics
  /// (no frame on the bus; the encoders see it). Robot-part order yaw, roll, pitch; rad/s.
  void set_external_torso_velocity(const Eigen::Vector3d& v_rad_s) noexcept { external_ = v_rad_s; }
  const Eigen::Vector3d& external_torso_velocity() const noexcept { return external_; }
  /// Power-cycles the motor boards (BoardEmulator::reset): silent for `silence_ms`, then back
  /// at power-on, with the firmware's velocity shift and timeout if `firmware_defaults`.
  void reset_boards(bool firmware_defaults, std::uint32_t silence_ms) noexcept {
    boards_.reset(firmware_defaults, silence_ms);
  }

  // ---- True state (for experiments, tests and the camera renderer) ----------------------------
  std::int64_t now_ns() const noexcept { return now_ns_; }
  std::int64_t physics_time_ns() const noexcept { return t_phys_ns_; }  ///< last 1 ms step
  /// True joint angles (rad) and velocities (rad/s), robot-part order.
  const kin::JointVector& q() const noexcept { return joints_.q(); }
  const kin::JointVector& qdot() const noexcept { return joints_.qdot(); }
  /// The plant's description: the nominal one with the calibration error in `kin`.
  const RobotDescription& plant_robot() const noexcept { return plant_; }
  const HeadKinematicsModel& plant_model() const noexcept { return plant_.kin; }
  const RobotDescription& nominal_robot() const noexcept { return nominal_; }
  /// kin::compute on the plant model at the true joint angles (cached per physics step).
  const kin::HeadKinematicsData& true_kinematics() const noexcept;
  const Eigen::Matrix4d& true_left_camera_pose() const noexcept { return true_kinematics().H_left; }
  const Eigen::Vector3d& true_fixation_point() const noexcept { return true_kinematics().x_fp; }
  /// What a perfect IMU reads now (sensor frame, rad/s etc.), at the last physics step.
  const ImuTruth& imu_truth() const noexcept { return truth_; }
  /// The head's angular velocity in the root frame, rad/s.
  const Eigen::Vector3d& true_head_angular_velocity_root() const noexcept { return w_root_; }

  const ImuSim& imu() const noexcept { return imu_; }
  const boards::BoardEmulator& boards() const noexcept { return boards_; }
  const JointPlant& joints() const noexcept { return joints_; }
  const SimParams& params() const noexcept { return params_; }
  const SimCounters& counters() const noexcept { return counters_; }

 private:
  void physics_step() noexcept;
  void board_cycle() noexcept;
  void drain_board_outputs() noexcept;
  void push_rx(const hal::CanFrame& f) noexcept;
  void update_imu_truth() noexcept;
  void generate_imu_samples() noexcept;
  void mt_device_message(const xsens::MtMessage& m) noexcept;

  SimParams params_;
  RobotDescription nominal_;
  std::mt19937_64 rng_;  // before plant_ and imu_: they draw from it at construction
  RobotDescription plant_;
  JointPlant joints_;
  ImuSim imu_;
  boards::BoardEmulator boards_;
  JointMap map_;

  std::int64_t now_ns_ = 0;
  std::int64_t t_phys_ns_ = 0;
  Eigen::Vector3d external_ = Eigen::Vector3d::Zero();
  JointPlant::Vector9d reference_ = JointPlant::Vector9d::Zero();      ///< rad/s, to the joints
  JointPlant::Vector9d firmware_pos_ = JointPlant::Vector9d::Zero();   ///< rad, last board cycle

  xsens::MtParser mt_host_parser_{xsens::MAXSHORTDATALEN};  ///< host -> device bytes
  bool mt_measurement_ = true;
  std::uint16_t mt_mode_ = 0;       ///< stored settings, applied at GoToMeasurement
  std::uint32_t mt_settings_ = 0;
  std::uint16_t mt_period_ = 0;

  ImuTruth truth_{};
  Eigen::Vector3d w_root_ = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector3d, 3> x_imu_hist_{};  ///< IMU origin at steps k, k-1, k-2 (root, m)

  mutable kin::HeadKinematicsData kin_{};
  mutable bool kin_valid_ = false;

  std::array<hal::CanFrame, kCanQueueCapacity> rx_{};
  std::size_t rx_head_ = 0;
  std::size_t rx_count_ = 0;
  SimCounters counters_{};
};

/// Angular velocity of the IMU frame in the root frame from the IMU chain's joint axes:
/// w_root = sum_k z_{k-1} qdot_k over torso (chain order, mapped) and neck links, and the IMU
/// pose. Real-time safe.
void imu_chain_velocity(const HeadKinematicsModel& model, const kin::TorsoChainMap& torso_map,
                        const kin::JointVector& q, const kin::JointVector& qdot,
                        Eigen::Matrix3d& R_root_imu, Eigen::Vector3d& x_imu,
                        Eigen::Vector3d& w_root) noexcept;

}  // namespace gazestab::sim
