#include "sim/sim_head.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "icub_can/icub_can_codec.hpp"
#include "sim/calibration_error.hpp"

namespace gazestab::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kGravity = 9.81;  ///< m/s^2, root z is up

const SimParams& checked(const SimParams& p) {
  if (const std::string_view e = validate(p); !e.empty()) {
    throw std::invalid_argument("SimParams: " + std::string(e));
  }
  return p;
}

RobotDescription make_plant(const RobotDescription& nominal, const SimParams& p,
                            std::mt19937_64& rng) {
  RobotDescription plant = nominal;
  if (!p.ideal) {
    plant.kin = perturb_kinematics(nominal.kin, p.calib_length_error_m,
                                   p.calib_offset_error_deg * kDeg, rng);
  }
  return plant;
}

boards::EmulatorOptions emulator_options(const SimParams& p) {
  boards::EmulatorOptions o = p.boards;
  o.home_deg = p.initial_q_deg;
  return o;
}

}  // namespace

void imu_chain_velocity(const HeadKinematicsModel& model, const kin::TorsoChainMap& torso_map,
                        const kin::JointVector& q, const kin::JointVector& qdot,
                        Eigen::Matrix3d& R_root_imu, Eigen::Vector3d& x_imu,
                        Eigen::Vector3d& w_root) noexcept {
  Eigen::Matrix4d H = model.H0;
  Eigen::Matrix4d H_link;
  w_root.setZero();
  for (std::size_t k = 0; k < 6; ++k) {
    const int part = k < 3 ? static_cast<int>(torso_map[k]) : index(Joint::neck_pitch) + static_cast<int>(k - 3);
    // Joint k rotates about the z axis of the frame before it.
    w_root += H.block<3, 1>(0, 2) * qdot(part);
    kin::dh_transform(model.imu[k], q(part), H_link);
    H = (H * H_link).eval();
  }
  H = (H * model.imu_HN).eval();
  R_root_imu = H.block<3, 3>(0, 0);
  x_imu = H.block<3, 1>(0, 3);
}

SimHead::SimHead(const RobotDescription& nominal, const SimParams& params, std::uint64_t seed)
    : params_(checked(params)),
      nominal_(nominal),
      rng_(seed),
      plant_(make_plant(nominal, params_, rng_)),
      joints_(nominal, params),
      imu_(params, rng_),
      boards_(nominal, emulator_options(params)),
      map_(nominal),
      now_ns_(params.start_time_ns),
      t_phys_ns_(params.start_time_ns),
      mt_measurement_(params.mt_start_in_measurement),
      mt_mode_(params.mt_output_mode),
      mt_settings_(params.mt_output_settings),
      mt_period_(params.mt_period) {
  for (int i = 0; i < kNumJoints; ++i) {
    firmware_pos_(i) = boards_.position_deg(static_cast<Joint>(i)) * kDeg;
  }
  update_imu_truth();
  x_imu_hist_.fill(x_imu_hist_[0]);
  truth_.acc_S = truth_.R_root_S.transpose() * Eigen::Vector3d(0.0, 0.0, kGravity);
  generate_imu_samples();
}

// ---- controller side ------------------------------------------------------------------------

void SimHead::can_send(const hal::CanFrame& frame) noexcept {
  ++counters_.can_sent;
  boards_.receive(frame);
  drain_board_outputs();  // replies (firmware version, control mode), stamped now
}

bool SimHead::can_receive(hal::CanFrame& frame) noexcept {
  if (rx_count_ == 0) return false;
  frame = rx_[rx_head_];
  rx_head_ = (rx_head_ + 1) % kCanQueueCapacity;
  --rx_count_;
  ++counters_.can_delivered;
  return true;
}

std::size_t SimHead::imu_read(std::span<std::uint8_t> out) noexcept {
  return imu_.read(now_ns_, out);
}

bool SimHead::imu_write(std::span<const std::uint8_t> bytes) noexcept {
  bool all = true;
  while (!bytes.empty()) {
    const std::size_t taken = mt_host_parser_.feed(bytes);
    xsens::MtMessage m;
    while (mt_host_parser_.next(m)) mt_device_message(m);
    if (taken == 0) {
      all = false;
      break;
    }
    bytes = bytes.subspan(taken);
  }
  return all;
}

void SimHead::mt_device_message(const xsens::MtMessage& m) noexcept {
  using xsens::Mid;
  const std::int64_t ready = now_ns_ + imu_.processing_latency_ns();
  const auto reply = [&](std::span<const std::uint8_t> data) {
    imu_.queue_message(static_cast<std::uint8_t>(m.mid + 1U), data, ready);
  };
  std::array<std::uint8_t, 4> v{};
  switch (static_cast<Mid>(m.mid)) {
    case Mid::GoToConfig:
      mt_measurement_ = false;
      reply({});
      return;
    case Mid::GoToMeasurement: {
      // Sampling restarts once the ack is on the line, on a fresh grid with the new period.
      const std::int64_t t0 = ready + imu_.byte_time_ns(xsens::LEN_MSGHEADERCS);
      if (imu_.reconfigure(mt_mode_, mt_settings_, mt_period_, t0)) {
        mt_measurement_ = true;
        reply({});
      } else {
        const std::array<std::uint8_t, 1> code{0x21};  // ERROR_PARAMETERINVALID
        imu_.queue_message(xsens::to_byte(Mid::Error), code, ready);
      }
      return;
    }
    case Mid::ReqDID:
      xsens::put_u32_be(0x00300001U, std::span<std::uint8_t, 4>(v));  // an MTx DID
      reply(v);
      return;
    case Mid::ReqOutputMode:
    case Mid::ReqPeriod:
      if (m.data.size() == 2) {
        const auto value = xsens::get_u16_be(m.data.first<2>());
        (static_cast<Mid>(m.mid) == Mid::ReqOutputMode ? mt_mode_ : mt_period_) = value;
        reply({});
      } else if (m.data.empty()) {
        xsens::put_u16_be(static_cast<Mid>(m.mid) == Mid::ReqOutputMode ? mt_mode_ : mt_period_,
                          std::span<std::uint8_t, 2>(v.data(), 2));
        reply(std::span<const std::uint8_t>(v.data(), 2));
      } else {
        break;
      }
      return;
    case Mid::ReqOutputSettings:
      if (m.data.size() == 4) {
        mt_settings_ = xsens::get_u32_be(m.data.first<4>());
        reply({});
      } else if (m.data.empty()) {
        xsens::put_u32_be(mt_settings_, std::span<std::uint8_t, 4>(v));
        reply(v);
      } else {
        break;
      }
      return;
    default:
      break;
  }
  const std::array<std::uint8_t, 1> code{0x04};  // ERROR_MESSAGEINVALID
  imu_.queue_message(xsens::to_byte(Mid::Error), code, ready);
}

void SimHead::step_to(std::int64_t t_ns) noexcept {
  if (t_ns <= now_ns_) return;
  while (t_phys_ns_ + kStepNs <= t_ns) physics_step();
  now_ns_ = t_ns;
}

// ---- one 1 ms step --------------------------------------------------------------------------

void SimHead::physics_step() noexcept {
  JointPlant::Vector9d external = JointPlant::Vector9d::Zero();
  external.head<3>() = external_;
  joints_.step(reference_, external);
  t_phys_ns_ += kStepNs;
  ++counters_.steps;
  kin_valid_ = false;
  board_cycle();
  update_imu_truth();
  generate_imu_samples();
}

void SimHead::board_cycle() noexcept {
  boards_.step_1ms();
  // The firmware reference: how far each axis' desired position moved this cycle (velocity
  // modes: desired_vel >> shift exactly, sub-tick remainder included; direct mode: the jump).
  for (int i = 0; i < kNumJoints; ++i) {
    const double pos = boards_.position_deg(static_cast<Joint>(i)) * kDeg;
    reference_(i) = (pos - firmware_pos_(i)) / kStepS;
    firmware_pos_(i) = pos;
  }
  drain_board_outputs();
}

void SimHead::drain_board_outputs() noexcept {
  for (hal::CanFrame f : boards_.outputs()) {
    // The emulator's boards report their desired position (its joints follow it exactly); in
    // the plant the encoders read the physical joints: rewrite POSITION broadcasts with the
    // true angles, quantised to whole ticks by the encoder factor.
    if (auto pos = icub_can::decode_position(f)) {
      for (std::uint8_t axis = 0; axis < 2; ++axis) {
        if (const auto j = map_.joint_at({pos->address, axis})) {
          pos->ticks[axis] = icub_can::deg_to_ticks(joints_.q()(index(*j)) / kDeg, map_.can(*j));
        }
      }
      f = icub_can::encode_position(*pos);
    }
    f.rx_time_ns = t_phys_ns_ > now_ns_ ? t_phys_ns_ : now_ns_;
    push_rx(f);
  }
  boards_.clear_outputs();
}

void SimHead::push_rx(const hal::CanFrame& f) noexcept {
  if (rx_count_ == kCanQueueCapacity) {
    ++counters_.can_rx_dropped;
    return;
  }
  rx_[(rx_head_ + rx_count_) % kCanQueueCapacity] = f;
  ++rx_count_;
}

void SimHead::update_imu_truth() noexcept {
  Eigen::Vector3d x_imu;
  imu_chain_velocity(plant_.kin, plant_.torso_chain_from_part, joints_.q(), joints_.qdot(),
                     truth_.R_root_S, x_imu, w_root_);
  const Eigen::Matrix3d R_T = truth_.R_root_S.transpose();
  truth_.gyr_S = R_T * w_root_;
  // Specific force: linear acceleration of the IMU origin (second difference over the last two
  // steps) minus gravity, in S. The root is inertial (the robot stands still).
  x_imu_hist_[2] = x_imu_hist_[1];
  x_imu_hist_[1] = x_imu_hist_[0];
  x_imu_hist_[0] = x_imu;
  const Eigen::Vector3d a_root = (x_imu_hist_[0] - 2.0 * x_imu_hist_[1] + x_imu_hist_[2]) / (kStepS * kStepS);
  truth_.acc_S = R_T * (a_root + Eigen::Vector3d(0.0, 0.0, kGravity));
  const double incl = params_.mag_inclination_deg * kDeg;
  truth_.mag_S = R_T * Eigen::Vector3d(-std::cos(incl), 0.0, -std::sin(incl));
}

void SimHead::generate_imu_samples() noexcept {
  // Zero-order hold: a sample due in [t_k, t_k + 1 ms) reads the state of step k. Generated as
  // soon as step k exists; its bytes only become readable at sample time + latency.
  if (!mt_measurement_) {
    imu_.skip_samples_before(t_phys_ns_ + kStepNs);  // Config state: no output
    return;
  }
  while (imu_.next_sample_ns() < t_phys_ns_ + kStepNs) imu_.sample(truth_, rng_);
}

const kin::HeadKinematicsData& SimHead::true_kinematics() const noexcept {
  if (!kin_valid_) {
    kin::compute(plant_, joints_.q(), kin_);
    kin_valid_ = true;
  }
  return kin_;
}

}  // namespace gazestab::sim
