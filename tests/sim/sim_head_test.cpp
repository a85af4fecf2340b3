// The simulated head end to end: CAN round trip through the board emulator, encoders on the
// physical joints, external torso motion, IMU bytes (truth, noise, bias, latency, parsing),
// calibration error and determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "icub_can/icub_can_codec.hpp"
#include "kinematics/head_kinematics.hpp"
#include "sim/calibration_error.hpp"
#include "xsens_mt/mt_config.hpp"
#include "sim_test_support.hpp"

namespace gazestab::sim {
namespace {

using test::kDeg;
using test::robot_v2;

constexpr std::int64_t kMs = 1'000'000;

// ---- CAN: velocity mode round trip ----------------------------------------------------------

TEST(SimHead, VelocityModeRoundTripThroughCanFrames) {
  const RobotDescription& r = robot_v2();
  SimHead sim(r, test::ideal_params(), 1);
  const icub_can::JointCan& c = r.joint(Joint::neck_yaw).can;
  const int ny = index(Joint::neck_yaw);

  sim.can_send(icub_can::encode_set_control_mode(icub_can::axis_address(c), icub_can::ControlMode::velocity));
  EXPECT_EQ(sim.boards().mode(Joint::neck_yaw), icub_can::ControlMode::velocity);

  // Stream VELOCITY_MOVE 10 deg/s every 10 ms for 1 s (the host's 10 ms loop).
  const std::int16_t v_can = icub_can::velocity_to_can(10.0, c);
  const double v_quantised = icub_can::velocity_from_can(v_can, c);  // 29 LSB = 9.95 deg/s
  std::int64_t t = 0;
  std::vector<hal::CanFrame> frames;
  for (int k = 0; k < 100; ++k) {
    sim.can_send(icub_can::velocity_move(c, 10.0));
    t += 10 * kMs;
    sim.step_to(t);
    for (const hal::CanFrame& f : test::drain_can(sim)) frames.push_back(f);
  }
  EXPECT_EQ(sim.counters().can_rx_dropped, 0U);
  EXPECT_NEAR(sim.qdot()(ny) / kDeg, 0.978 * v_quantised, 1e-3);
  const double q_moving = sim.q()(ny) / kDeg;
  EXPECT_GT(q_moving, 8.0);

  // The boards broadcast the physical joint, quantised to whole ticks.
  bool saw = false;
  for (const hal::CanFrame& f : frames) {
    const auto pos = icub_can::decode_position(f);
    if (!pos || pos->address != c.address) continue;
    saw = true;
    EXPECT_LE(f.rx_time_ns, t);
  }
  ASSERT_TRUE(saw);
  const auto last = [&] {
    for (auto it = frames.rbegin(); it != frames.rend(); ++it) {
      if (const auto pos = icub_can::decode_position(*it); pos && pos->address == c.address) return *pos;
    }
    return icub_can::PositionBroadcast{};
  }();
  const double broadcast_deg = icub_can::ticks_to_deg(last.ticks[c.axis], c);
  EXPECT_NEAR(broadcast_deg, q_moving, 1.0 / 11.375 + 0.2);  // <= 1 tick + 5 ms of motion
  // ... which is not the firmware's desired position (K = 0.978 and the dead time make the
  // physical joint lag it).
  EXPECT_GT(sim.boards().position_deg(Joint::neck_yaw) - q_moving, 0.2);

  // Stop streaming: the 100 ms watchdog stops the reference, the joint settles.
  sim.step_to(t + 1500 * kMs);
  EXPECT_NEAR(sim.qdot()(ny), 0.0, 1e-9);
  EXPECT_EQ(sim.boards().velocity_deg_s(Joint::neck_yaw), 0.0);
  const double q_stopped = sim.q()(ny) / kDeg;
  sim.step_to(t + 2500 * kMs);
  EXPECT_NEAR(sim.q()(ny) / kDeg, q_stopped, 1e-9);
  // It moved on until the watchdog fired (100 ms after the last command at 990 ms, i.e. ~90 ms
  // after t), plus the lag the plant carried while moving: K v (Td + 2 zeta Tw).
  EXPECT_NEAR(q_stopped - q_moving, 0.978 * v_quantised * (0.0905 + 0.027 + 2 * 0.286 * 0.016), 0.03);
  // Other joints never moved.
  EXPECT_EQ(sim.q()(index(Joint::neck_pitch)), 0.0);
}

TEST(SimHead, FirmwareVersionRequestIsAnsweredAtOnce) {
  SimHead sim(robot_v2(), test::ideal_params(), 1);
  sim.step_to(3 * kMs);
  (void)test::drain_can(sim);
  sim.can_send(icub_can::encode_get_firmware_version({2, 0}));
  hal::CanFrame f;
  ASSERT_TRUE(sim.can_receive(f));
  const auto v = icub_can::decode_firmware_version_reply(f);
  ASSERT_TRUE(v.has_value());
  EXPECT_TRUE(v->ack);
  EXPECT_EQ(f.rx_time_ns, 3 * kMs);
}

// ---- External torso motion ------------------------------------------------------------------

TEST(SimHead, ExternalTorsoMotionMovesTheTorsoWithNoFramesOnTheBus) {
  const RobotDescription& r = robot_v2();
  SimHead sim(r, test::ideal_params(), 1);
  sim.set_external_torso_velocity(Eigen::Vector3d(20.0 * kDeg, 0.0, -10.0 * kDeg));
  std::vector<hal::CanFrame> frames;
  for (int k = 1; k <= 10; ++k) {
    sim.step_to(k * 100 * kMs);
    for (const hal::CanFrame& f : test::drain_can(sim)) frames.push_back(f);
  }
  EXPECT_EQ(sim.counters().can_sent, 0U);
  EXPECT_NEAR(sim.q()(index(Joint::torso_yaw)) / kDeg, 20.0, 0.05);
  EXPECT_NEAR(sim.q()(index(Joint::torso_pitch)) / kDeg, -10.0, 0.05);
  EXPECT_EQ(sim.q()(index(Joint::torso_roll)), 0.0);
  // The firmware knows nothing of it ...
  EXPECT_NEAR(sim.boards().position_deg(Joint::torso_yaw), 0.0, 1e-9);
  // ... but its encoders do.
  const icub_can::JointCan& c = r.joint(Joint::torso_yaw).can;
  double last_deg = 0.0;
  for (const hal::CanFrame& f : frames) {
    if (const auto pos = icub_can::decode_position(f); pos && pos->address == c.address) {
      last_deg = icub_can::ticks_to_deg(pos->ticks[c.axis], c);
    }
  }
  EXPECT_NEAR(last_deg, 20.0, 0.2);
}

// ---- IMU ------------------------------------------------------------------------------------

TEST(SimHead, IdealImuReadsTheTrueTorsoYawRateInTheSensorFrame) {
  const RobotDescription& r = robot_v2();
  const SimParams p = test::ideal_params();
  SimHead sim(r, p, 7);
  const double rate = 20.0 * kDeg;
  sim.set_external_torso_velocity(Eigen::Vector3d(rate, 0.0, 0.0));
  sim.step_to(500 * kMs);

  // Independent check of the truth: finite difference of the plant's IMU rotation.
  kin::HeadKinematicsData a;
  kin::HeadKinematicsData b;
  kin::JointVector q = sim.q();
  kin::compute(sim.plant_robot(), q, a);
  q(index(Joint::torso_yaw)) += rate * 1e-6;
  kin::compute(sim.plant_robot(), q, b);
  const Eigen::AngleAxisd d(a.R_root_imu.transpose() * b.R_root_imu);  // rotation in S
  const Eigen::Vector3d w_fd = d.axis() * d.angle() / 1e-6;
  EXPECT_NEAR((sim.imu_truth().gyr_S - w_fd).norm(), 0.0, 1e-6);

  // With torso pitch/roll and the neck at zero the v2 IMU axes are the root's (x back, y right,
  // z up) up to a rotation about z, so torso yaw turns about z_S alone. On this chain the
  // torso-yaw joint axis is -z_root: positive torso yaw turns the face toward the robot's
  // right, w_S = (0, 0, -rate).
  const Eigen::Vector3d w = sim.imu_truth().gyr_S;
  EXPECT_NEAR(w.z(), -rate, 1e-9);
  EXPECT_NEAR(w.head<2>().norm(), 0.0, 1e-9);
  EXPECT_LT(w_fd.z(), 0.0);

  // The bytes carry it exactly (ideal: no noise or bias), float precision.
  std::vector<std::uint8_t> bytes;
  test::drain_imu(sim, bytes);
  xsens::MtParserStats ps;
  const std::vector<xsens::MtSample> samples = test::parse_samples(bytes, p, &ps);
  ASSERT_EQ(samples.size(), 51U);  // 100 Hz, t = 0 .. 500 ms inclusive (no latency)
  EXPECT_EQ(ps.bad_checksum, 0U);
  EXPECT_EQ(ps.skipped_bytes, 0U);
  const xsens::MtSample& s = samples.back();
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(s.gyr[static_cast<std::size_t>(k)], w(k), 1e-6);
  // At rest upright the accelerometer reads +g along z_S (specific force).
  EXPECT_NEAR(s.acc[2], 9.81, 1e-3);
}

TEST(SimHead, ImuRateIsInTheSensorFrameAtATiltedPoseWithCalibrationError) {
  // Torso pitched, neck pitched and rolled: R_root_imu is far from a rotation about z, so a
  // root/sensor frame mix-up or a wrong joint axis shows. Calibration error on, noise off.
  SimParams p;
  p.gyro_noise_density_dps_rthz = 0.0;
  p.gyro_bias_max_dps = 0.0;
  p.gyro_bias_walk_dps_rts = 0.0;
  p.initial_q_deg = {0.0, 0.0, 15.0, 20.0, 10.0, -15.0, 0.0, 0.0, 5.0};
  SimHead sim(robot_v2(), p, 21);
  const Eigen::Vector3d rate(15.0 * kDeg, -10.0 * kDeg, 8.0 * kDeg);
  sim.set_external_torso_velocity(rate);
  sim.step_to(300 * kMs);
  kin::JointVector dq = kin::JointVector::Zero();
  dq.head<3>() = rate;
  kin::HeadKinematicsData a;
  kin::HeadKinematicsData b;
  const double h = 1e-6;
  kin::compute(sim.plant_robot(), sim.q(), a);
  kin::compute(sim.plant_robot(), (sim.q() + h * dq).eval(), b);
  const Eigen::AngleAxisd d(a.R_root_imu.transpose() * b.R_root_imu);
  const Eigen::Vector3d w_fd = d.axis() * d.angle() / h;
  EXPECT_NEAR((sim.imu_truth().gyr_S - w_fd).norm(), 0.0, 1e-6 * rate.norm());
  // The root-frame rate differs from the sensor-frame one at this pose.
  EXPECT_GT((sim.true_head_angular_velocity_root() - sim.imu_truth().gyr_S).norm(), 0.05 * rate.norm());
}

TEST(SimHead, GyroNoiseSigmaAndBiasOverALongRun) {
  const RobotDescription& r = robot_v2();
  SimParams p;  // all imperfections on
  SimHead sim(r, p, 42);
  std::vector<std::uint8_t> bytes;
  for (int s = 1; s <= 2000; ++s) {  // 200 s at rest, 20000 samples
    sim.step_to(static_cast<std::int64_t>(s) * 100 * kMs);
    test::drain_imu(sim, bytes);
  }
  xsens::MtDataStats ds;
  const std::vector<xsens::MtSample> samples = test::parse_samples(bytes, p, nullptr, &ds);
  ASSERT_GT(samples.size(), 19990U);
  EXPECT_EQ(ds.counter_gaps, 0U);
  EXPECT_EQ(sim.imu().stats().dropped_frames, 0U);

  // sigma = 0.1 deg/s/sqrt(Hz) * sqrt(100 Hz / 2) = 0.707 deg/s per sample. Successive
  // differences remove the bias and its slow walk: var(x_k - x_{k-1}) = 2 sigma^2.
  const double sigma = 0.1 * std::sqrt(50.0) * kDeg;
  EXPECT_NEAR(sim.imu().gyro_sigma(), sigma, 1e-12);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    double sum_d2 = 0.0;
    double sum = 0.0;
    for (std::size_t k = 1; k < samples.size(); ++k) {
      const double dlt = static_cast<double>(samples[k].gyr[axis]) - static_cast<double>(samples[k - 1].gyr[axis]);
      sum_d2 += dlt * dlt;
    }
    for (const auto& s : samples) sum += static_cast<double>(s.gyr[axis]);
    const double est = std::sqrt(sum_d2 / static_cast<double>(samples.size() - 1) / 2.0);
    EXPECT_NEAR(est / sigma, 1.0, 0.03) << "axis " << axis;
    // The mean is the bias: constant part plus a walk of 0.01 deg/s/sqrt(s) (<= ~0.3 deg/s here).
    const double mean = sum / static_cast<double>(samples.size());
    const auto ax = static_cast<int>(axis);
    EXPECT_LE(std::abs(sim.imu().constant_bias()(ax)), 1.0 * kDeg);
    EXPECT_NEAR(mean, sim.imu().constant_bias()(ax), 0.3 * kDeg) << "axis " << axis;
    EXPECT_GT(std::abs(mean), 0.0);
  }
}

TEST(SimImu, ConstantBiasIsUniformWithinOneDegPerSecond) {
  SimParams p;
  double sum2 = 0.0;
  double max_abs = 0.0;
  int n = 0;
  for (std::uint64_t seed = 0; seed < 400; ++seed) {
    std::mt19937_64 rng(seed);
    ImuSim imu(p, rng);
    for (int k = 0; k < 3; ++k) {
      const double b = imu.constant_bias()(k) / kDeg;
      sum2 += b * b;
      max_abs = std::max(max_abs, std::abs(b));
      ++n;
    }
  }
  EXPECT_LE(max_abs, 1.0);
  EXPECT_GT(max_abs, 0.95);
  EXPECT_NEAR(std::sqrt(sum2 / n), 1.0 / std::sqrt(3.0), 0.03);  // uniform(-1, 1): rms 0.577
}

TEST(SimImu, BytesArriveAtSampleTimePlusProcessingPlusSerialTime) {
  SimParams p;
  std::mt19937_64 rng(3);
  ImuSim imu(p, rng);
  ASSERT_EQ(imu.frame_bytes(), 43U);  // calibrated + counter
  const std::int64_t t_s = imu.next_sample_ns();
  ImuTruth truth;
  imu.sample(truth, rng);
  // 0.31 ms, then 10 bits per byte at 115200 baud: the whole frame at 0.31 + 3.7326 ms.
  const std::int64_t first = t_s + 310'000 + 86'805;
  const std::int64_t last = t_s + 310'000 + 3'732'638;
  EXPECT_EQ(imu.byte_time_ns(43), 3'732'638);
  std::array<std::uint8_t, 64> buf{};
  EXPECT_EQ(imu.read(first - 1, buf), 0U);
  EXPECT_EQ(imu.next_byte_ns(), first);
  EXPECT_EQ(imu.read(first, buf), 1U);
  EXPECT_EQ(buf[0], xsens::PREAMBLE);
  EXPECT_EQ(imu.read(last - 1, buf), 41U);
  EXPECT_EQ(imu.read(last, buf), 1U);
  EXPECT_EQ(imu.read(last + 100 * kMs, buf), 0U);
}

TEST(SimImu, ExtraLatencyDelaysEveryByteAndThePhaseSurvivesGoToMeasurement) {
  SimParams p;
  p.imu_sample_phase_s = 0.004;
  std::mt19937_64 rng(3);
  ImuSim plain(p, rng);
  p.imu_extra_latency_s = 0.016;
  std::mt19937_64 rng2(3);
  ImuSim late(p, rng2);
  EXPECT_EQ(plain.next_sample_ns(), 4 * kMs);
  ImuTruth truth;
  plain.sample(truth, rng);
  late.sample(truth, rng2);
  EXPECT_EQ(late.next_byte_ns() - plain.next_byte_ns(), 16 * kMs);
  // GoToMeasurement at 100 ms: the grid restarts at 100 ms + the phase, not at 100 ms.
  ASSERT_TRUE(plain.reconfigure(plain.output_mode(), plain.output_settings(), 1152, 100 * kMs));
  EXPECT_EQ(plain.next_sample_ns(), 104 * kMs);
}

TEST(SimImu, TheRandomSamplePhaseCoversTheWholePeriod) {
  SimParams p;
  std::int64_t lo = INT64_MAX;
  std::int64_t hi = 0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    std::mt19937_64 rng(seed);
    ImuSim imu(p, rng);
    ASSERT_TRUE(imu.reconfigure(imu.output_mode(), imu.output_settings(), 1152, 0));
    lo = std::min(lo, imu.next_sample_ns());
    hi = std::max(hi, imu.next_sample_ns());
  }
  EXPECT_LT(lo, kMs);
  EXPECT_GT(hi, 9 * kMs);
  EXPECT_LT(hi, 10 * kMs);
}

TEST(SimPlantDraw, EachParameterStaysWithinTheSpreadAndSeedsDiffer) {
  const SimParams nominal;
  EXPECT_EQ(draw_plant(nominal, 0.0, 5).neck.Tw_s, nominal.neck.Tw_s);
  double tw_lo = 1.0, tw_hi = 0.0, lat_hi = 0.0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    const SimParams p = draw_plant(nominal, 0.3, seed);
    for (const auto& [d, n] : {std::pair{p.neck, nominal.neck}, std::pair{p.eyes, nominal.eyes}}) {
      EXPECT_LE(std::abs(d.gain / n.gain - 1.0), 0.3);
      EXPECT_LE(std::abs(d.Tw_s / n.Tw_s - 1.0), 0.3);
      EXPECT_LE(std::abs(d.zeta / n.zeta - 1.0), 0.3);
      EXPECT_LE(std::abs(d.dead_time_s - n.dead_time_s), 0.3 * kSpreadDeadTimeS + 1e-12);
      EXPECT_GE(d.dead_time_s, 0.0);
    }
    EXPECT_LE(std::abs(p.torso.tau_s / nominal.torso.tau_s - 1.0), 0.3);
    EXPECT_TRUE(validate(p).empty()) << validate(p);
    tw_lo = std::min(tw_lo, p.neck.Tw_s / nominal.neck.Tw_s);
    tw_hi = std::max(tw_hi, p.neck.Tw_s / nominal.neck.Tw_s);
    lat_hi = std::max(lat_hi, p.imu_extra_latency_s);
    EXPECT_GE(p.imu_extra_latency_s, 0.0);
    EXPECT_LE(p.imu_extra_latency_s, kSpreadImuLatencyMaxS);
  }
  EXPECT_LT(tw_lo, 0.75);  // the draws reach toward both ends
  EXPECT_GT(tw_hi, 1.25);
  EXPECT_GT(lat_hi, 0.018);
  EXPECT_NE(draw_plant(nominal, 0.3, 1).neck.gain, draw_plant(nominal, 0.3, 2).neck.gain);
}

TEST(SimImu, IdealModeHasNoLatencyNoiseOrBias) {
  std::mt19937_64 rng(3);
  ImuSim imu(test::ideal_params(), rng);
  EXPECT_EQ(imu.next_sample_ns(), 0);
  EXPECT_EQ(imu.gyro_sigma(), 0.0);
  EXPECT_EQ(imu.constant_bias().norm(), 0.0);
  ImuTruth truth;
  truth.gyr_S = Eigen::Vector3d(0.1, -0.2, 0.3);
  imu.sample(truth, rng);
  std::array<std::uint8_t, 64> buf{};
  EXPECT_EQ(imu.read(0, buf), 43U);
}

TEST(SimHead, MtBytesArriveWithTheLatencyThroughSimHead) {
  SimParams p;
  SimHead sim(robot_v2(), p, 11);
  const std::int64_t latency = sim.imu().processing_latency_ns() + sim.imu().byte_time_ns(43);
  // Find the first sample time from the first complete frame: step in 0.1 ms increments.
  std::vector<std::uint8_t> bytes;
  std::int64_t t_complete = -1;
  for (std::int64_t t = 100'000; t < 30 * kMs; t += 100'000) {
    sim.step_to(t);
    test::drain_imu(sim, bytes);
    if (bytes.size() >= 43) {
      t_complete = t;
      break;
    }
  }
  ASSERT_GT(t_complete, 0);
  // The first sample lies in [0, 10 ms) (random phase); its last byte lands within 0.1 ms
  // after sample + latency, and never before.
  EXPECT_GE(t_complete, latency);
  EXPECT_LT(t_complete, 10 * kMs + latency + 100'000);
  EXPECT_EQ(test::parse_samples(bytes, p).size(), 1U);
}

TEST(SimHead, RefusesASerialLineTooSlowForTheRate) {
  SimParams p;
  p.mt_period = xsens::PERIOD_512HZ;  // 43 bytes at 115200 take 3.7 ms > 1.95 ms
  EXPECT_THROW(SimHead(robot_v2(), p, 1), std::invalid_argument);
  p.serial_baud = 460800;
  SimHead sim(robot_v2(), p, 1);
  std::vector<std::uint8_t> bytes;
  for (int k = 1; k <= 10; ++k) {
    sim.step_to(k * 100 * kMs);
    test::drain_imu(sim, bytes);
  }
  EXPECT_NEAR(static_cast<double>(test::parse_samples(bytes, p).size()), 512.0, 2.0);
}

// ---- Calibration error ----------------------------------------------------------------------

TEST(SimHead, CalibrationErrorIsWithinItsBoundsAndZeroWhenIdeal) {
  const RobotDescription& r = robot_v2();
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    SimHead sim(r, SimParams{}, seed);
    const KinematicsDifference d = difference(sim.plant_model(), r.kin);
    EXPECT_LE(d.max_length_m, 1e-3);
    EXPECT_GT(d.max_length_m, 0.5e-3);  // 26 draws: the largest is near the bound
    EXPECT_LE(d.max_offset_rad, 0.5 * kDeg);
    EXPECT_GT(d.max_offset_rad, 0.2 * kDeg);
    EXPECT_EQ(d.max_alpha_rad, 0.0);
    // Shared links stay consistent: the IMU chain rides on the same torso/neck joints.
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_EQ(sim.plant_model().imu[k].A, sim.plant_model().torso[k].A);
      EXPECT_EQ(sim.plant_model().imu[k].offset, sim.plant_model().torso[k].offset);
    }
    EXPECT_EQ(sim.plant_model().imu[5].offset, sim.plant_model().neck[2].offset);
    EXPECT_EQ(sim.plant_model().left_eye[0].offset, sim.plant_model().right_eye[0].offset);
  }
  SimHead ideal(r, test::ideal_params(), 5);
  const KinematicsDifference d = difference(ideal.plant_model(), r.kin);
  EXPECT_EQ(d.max_length_m, 0.0);
  EXPECT_EQ(d.max_offset_rad, 0.0);
  // The true fixation point therefore differs from the nominal one (non-ideal) ...
  SimHead real(r, SimParams{}, 5);
  kin::HeadKinematicsData nominal;
  kin::compute(r, real.q(), nominal);
  EXPECT_GT((real.true_fixation_point() - nominal.x_fp).norm(), 1e-4);
  // ... and equals it when ideal.
  EXPECT_NEAR((ideal.true_fixation_point() - nominal.x_fp).norm(), 0.0, 1e-12);
}

// ---- Determinism ----------------------------------------------------------------------------

struct Streams {
  std::vector<std::uint8_t> imu;
  std::vector<hal::CanFrame> can;
};

Streams run(std::uint64_t seed, std::int64_t chunk_ns) {
  const RobotDescription& r = robot_v2();
  SimHead sim(r, SimParams{}, seed);
  const icub_can::JointCan& c = r.joint(Joint::eyes_version).can;
  sim.can_send(icub_can::encode_set_control_mode(icub_can::axis_address(c), icub_can::ControlMode::velocity));
  sim.set_external_torso_velocity(Eigen::Vector3d(0.0, 5.0 * kDeg, 0.0));
  Streams out;
  std::int64_t next_cmd = 0;
  for (std::int64_t t = chunk_ns; t <= 2000 * kMs; t += chunk_ns) {
    while (next_cmd <= t && next_cmd < 1000 * kMs) {  // commands on a 10 ms grid
      sim.step_to(next_cmd);
      sim.can_send(icub_can::velocity_move(c, 15.0));
      next_cmd += 10 * kMs;
    }
    sim.step_to(t);
    test::drain_imu(sim, out.imu);
    for (const hal::CanFrame& f : test::drain_can(sim)) out.can.push_back(f);
  }
  sim.step_to(2000 * kMs);  // the same end whatever the chunk
  test::drain_imu(sim, out.imu);
  for (const hal::CanFrame& f : test::drain_can(sim)) out.can.push_back(f);
  return out;
}

bool same_frames(const std::vector<hal::CanFrame>& a, const std::vector<hal::CanFrame>& b) {
  if (a.size() != b.size()) {
    ADD_FAILURE() << "frame counts " << a.size() << " vs " << b.size();
    return false;
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].id != b[i].id || a[i].dlc != b[i].dlc || a[i].data != b[i].data ||
        a[i].rx_time_ns != b[i].rx_time_ns) {
      ADD_FAILURE() << "frame " << i << " id " << a[i].id << " vs " << b[i].id << " t "
                    << a[i].rx_time_ns << " vs " << b[i].rx_time_ns;
      return false;
    }
  }
  return true;
}

TEST(SimHead, SameSeedGivesIdenticalStreamsWhateverTheStepping) {
  const Streams a = run(99, 10 * kMs);
  const Streams b = run(99, 10 * kMs);
  const Streams c = run(99, 7 * kMs);  // different chunking, same commands at the same times
  const Streams d = run(100, 10 * kMs);
  ASSERT_GT(a.imu.size(), 150U * 43U);
  EXPECT_EQ(a.imu, b.imu);
  EXPECT_TRUE(same_frames(a.can, b.can));
  EXPECT_EQ(a.imu, c.imu);
  EXPECT_TRUE(same_frames(a.can, c.can));
  EXPECT_NE(a.imu, d.imu);
}

}  // namespace
}  // namespace gazestab::sim

// ---- MT configuration through the daemon's configurator -------------------------------------

namespace gazestab::sim {
namespace {

TEST(SimHead, TheDaemonsMtConfiguratorConfiguresTheSimulatedMtx) {
  SimParams p;
  p.mt_start_in_measurement = false;
  SimHead sim(robot_v2(), p, 8);
  xsens::MtConfig cfg;
  cfg.period = xsens::PERIOD_200HZ;
  cfg.output_settings = xsens::OUTPUTSETTINGS_TIMESTAMP_SAMPLECNT | xsens::OUTPUTSETTINGS_CALIBMODE_GYR;
  xsens::MtConfigurator conf(cfg);
  conf.start();
  xsens::MtParser parser;
  std::array<std::uint8_t, 256> buf{};
  std::int64_t t = 0;
  std::vector<std::uint8_t> bytes;
  // Nothing streams in Config state.
  sim.step_to(50 * kMs);
  EXPECT_EQ(sim.imu_read(buf), 0U);
  t = 50 * kMs;
  while (!conf.done() && !conf.failed() && t < 2000 * kMs) {
    const auto tx = conf.poll(t);
    if (!tx.empty()) {
      ASSERT_TRUE(sim.imu_write(tx));
    }
    t += kMs;
    sim.step_to(t);
    const std::size_t n = sim.imu_read(buf);
    parser.feed(std::span<const std::uint8_t>(buf.data(), n));
    xsens::MtMessage m;
    while (parser.next(m)) conf.on_message(m);
  }
  ASSERT_TRUE(conf.done()) << conf.failure_text();
  EXPECT_EQ(conf.stats().timeouts, 0U);
  EXPECT_TRUE(sim.imu_measuring());
  EXPECT_EQ(sim.imu().frame_bytes(), 19U);  // gyro only + counter
  const std::int64_t t_done = t;
  for (int k = 1; k <= 10; ++k) {
    sim.step_to(t_done + k * 100 * kMs);
    test::drain_imu(sim, bytes);
  }
  SimParams as_configured = p;
  as_configured.mt_output_settings = cfg.output_settings;
  const std::vector<xsens::MtSample> samples = test::parse_samples(bytes, as_configured);
  EXPECT_NEAR(static_cast<double>(samples.size()), 200.0, 2.0);  // 200 Hz for 1 s
  ASSERT_FALSE(samples.empty());
  // The noise follows the rate: 0.1 * sqrt(200 / 2) = 1 deg/s.
  EXPECT_NEAR(sim.imu().gyro_sigma(), 1.0 * kDeg, 1e-12);
}

TEST(SimHead, UnknownMtRequestGetsError4) {
  SimHead sim(robot_v2(), test::ideal_params(), 8);
  std::array<std::uint8_t, 8> frame{};
  const std::size_t n = xsens::build_frame(xsens::Mid::ReqFWRev, {}, frame);
  ASSERT_TRUE(sim.imu_write(std::span<const std::uint8_t>(frame.data(), n)));
  sim.step_to(kMs / 2);
  std::vector<std::uint8_t> bytes;
  test::drain_imu(sim, bytes);
  xsens::MtParser parser;
  parser.feed(bytes);
  xsens::MtMessage m;
  bool error4 = false;
  while (parser.next(m)) error4 = error4 || xsens::error_code_of(m) == std::uint8_t{0x04};
  EXPECT_TRUE(error4);
}

}  // namespace
}  // namespace gazestab::sim
