// Simulated Xsens MTx: gyro error model (white noise, constant bias, bias random walk, range
// saturation) and the serial byte stream of MTData frames with processing latency and per-byte
// transmission time. Fixed-size, no heap after construction, no syscalls: time is passed in.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>
#include <random>
#include <span>

#include "sim/sim_params.hpp"
#include "xsens_mt/mt_data.hpp"

namespace gazestab::sim {

/// What a perfect sensor would measure at one instant, all in the sensor frame S (= the IMU
/// frame of the plant's kinematics, H_imu).
struct ImuTruth {
  Eigen::Vector3d gyr_S = Eigen::Vector3d::Zero();  ///< angular velocity, rad/s
  Eigen::Vector3d acc_S = Eigen::Vector3d::Zero();  ///< specific force (gravity included), m/s^2
  Eigen::Vector3d mag_S = Eigen::Vector3d::Zero();  ///< earth field, normalised a.u.
  Eigen::Matrix3d R_root_S = Eigen::Matrix3d::Identity();  ///< orientation (for orientation output)
};

struct ImuStats {
  std::uint64_t samples = 0;         ///< MTData frames generated
  std::uint64_t dropped_frames = 0;  ///< frames lost because the byte ring was full (reader too slow)
  std::uint64_t bytes_read = 0;      ///< bytes handed to the reader
  std::uint64_t saturated = 0;       ///< samples with a gyro axis clipped at the range
};

class ImuSim {
 public:
  static constexpr std::size_t kMaxFrameBytes = 128;  ///< largest MTx MTData frame is 87 bytes
  static constexpr std::size_t kRingFrames = 256;     ///< backlog: 2.56 s at 100 Hz, 0.5 s at 512 Hz

  /// Draws the per-run bias, the sampling phase and the counter start from `rng` (all zero in
  /// ideal mode). Not real-time. Precondition: validate(params) is empty.
  ImuSim(const SimParams& params, std::mt19937_64& rng);

  /// Time of the next sample to generate, ns (the caller's clock).
  std::int64_t next_sample_ns() const noexcept { return next_sample_ns_; }
  /// Generates the sample due at next_sample_ns() from `truth` and queues its frame bytes.
  /// Real-time safe.
  void sample(const ImuTruth& truth, std::mt19937_64& rng) noexcept;
  /// Skips the samples due before `t_ns` without generating them (device in Config state).
  void skip_samples_before(std::int64_t t_ns) noexcept;
  /// Restarts sampling with a new output mode, settings and period (GoToMeasurement): first
  /// sample at t_ns plus the sample phase, sample counter from 0. False (nothing changed) if the layout is not
  /// supported or carries no gyro data, or the period is out of range. Real-time safe.
  bool reconfigure(std::uint16_t mode, std::uint32_t settings, std::uint16_t period,
                   std::int64_t t_ns) noexcept;
  /// Queues a non-MTData message (an ack, an Error) on the line, ready at `t_ready_ns`.
  void queue_message(std::uint8_t mid, std::span<const std::uint8_t> data,
                     std::int64_t t_ready_ns) noexcept;
  std::uint16_t output_mode() const noexcept { return mode_; }
  std::uint32_t output_settings() const noexcept { return settings_; }
  std::uint16_t period() const noexcept { return period_; }

  /// Copies up to out.size() bytes that have arrived by `now_ns`; returns the count.
  std::size_t read(std::int64_t now_ns, std::span<std::uint8_t> out) noexcept;
  /// Arrival time of the next unread byte, or INT64_MAX if none is queued.
  std::int64_t next_byte_ns() const noexcept;

  /// Total gyro bias now (constant + walk), S frame, rad/s.
  const Eigen::Vector3d& gyro_bias() const noexcept { return bias_; }
  const Eigen::Vector3d& constant_bias() const noexcept { return bias0_; }
  /// Per-sample white-noise standard deviation, rad/s: density * sqrt(f_s / 2).
  double gyro_sigma() const noexcept { return sigma_; }
  /// Sample period, ns (rounded), and the stream latencies of the configured frame.
  double sample_period_s() const noexcept { return period_s_; }
  std::int64_t processing_latency_ns() const noexcept { return proc_ns_; }
  std::int64_t byte_time_ns(std::size_t bytes) const noexcept;  ///< serial time of `bytes`
  std::size_t frame_bytes() const noexcept { return frame_size_; }
  const xsens::MtDataLayout& layout() const noexcept { return layout_; }
  const ImuStats& stats() const noexcept { return stats_; }

 private:
  struct Frame {
    std::array<std::uint8_t, kMaxFrameBytes> bytes{};
    std::uint16_t size = 0;
    std::uint16_t read = 0;        ///< bytes already handed out
    std::int64_t tx_start_ns = 0;  ///< first bit on the line
  };
  std::int64_t byte_arrival_ns(const Frame& f, std::size_t j) const noexcept;
  /// The ring slot for a new frame, or nullptr (counted) when the ring is full.
  Frame* new_frame() noexcept;
  void commit(Frame& f, std::size_t size, std::int64_t t_ready_ns) noexcept;

  std::uint16_t mode_ = 0;
  std::uint32_t settings_ = 0;

  xsens::MtDataLayout layout_{};
  std::size_t frame_size_ = 0;
  std::int64_t start_ns_ = 0;
  std::int64_t phase_ns_ = 0;
  std::uint64_t n_ = 0;  ///< index of the next sample
  std::int64_t next_sample_ns_ = 0;
  std::uint16_t period_ = 1152;
  double period_s_ = 0.01;
  std::int64_t proc_ns_ = 0;
  std::int64_t extra_ns_ = 0;  ///< SimParams::imu_extra_latency_s
  bool serial_delay_ = true;
  std::uint32_t bits_per_byte_ = 10;
  std::uint32_t baud_ = 115200;
  double sigma_ = 0.0;
  double walk_sigma_ = 0.0;  ///< per sample, rad/s
  double range_ = 0.0;       ///< rad/s
  Eigen::Vector3d bias0_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d bias_ = Eigen::Vector3d::Zero();
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uint16_t counter_ = 0;
  std::int64_t line_free_ns_ = INT64_MIN;  ///< the serial line is busy until then

  std::array<Frame, kRingFrames> ring_{};
  std::size_t head_ = 0;   ///< oldest frame
  std::size_t count_ = 0;  ///< frames queued
  ImuStats stats_{};
};

}  // namespace gazestab::sim
