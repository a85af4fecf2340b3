#include "sim/imu_sim.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "xsens_mt/mt_frame.hpp"

namespace gazestab::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// t of sample n relative to the first one: n * period / 115200 s, exact in integer ns
/// (1e9 / 115200 = 78125 / 9).
std::int64_t sample_offset_ns(std::uint64_t n, std::uint16_t period) {
  // Exact for n < 1e11 samples (> 30 years at 100 Hz) without overflowing 64 bits.
  return static_cast<std::int64_t>(n * period * 78125ULL / 9ULL);
}

float saturate(double v, double range, bool& clipped) {
  if (v > range) {
    clipped = true;
    v = range;
  } else if (v < -range) {
    clipped = true;
    v = -range;
  }
  return static_cast<float>(v);
}

}  // namespace

ImuSim::ImuSim(const SimParams& params, std::mt19937_64& rng)
    : mode_(params.mt_output_mode),
      settings_(params.mt_output_settings),
      layout_(xsens::mtdata_layout(params.mt_output_mode, params.mt_output_settings)),
      frame_size_(xsens::frame_size(layout_.length)),
      start_ns_(params.start_time_ns),
      period_(params.mt_period),
      period_s_(static_cast<double>(params.mt_period) / xsens::PERIOD_CLOCK_HZ),
      proc_ns_(params.ideal ? 0 : std::llround(params.mt_processing_latency_s * 1e9)),
      extra_ns_(params.ideal ? 0 : std::llround(params.imu_extra_latency_s * 1e9)),
      serial_delay_(!params.ideal),
      bits_per_byte_(params.serial_bits_per_byte),
      baud_(params.serial_baud),
      range_(params.gyro_range_dps * kDeg) {
  // White noise: a one-sided density N (deg/s/sqrt(Hz)) sampled at f_s with the sensor's noise
  // band taken as the Nyquist band [0, f_s/2] gives sigma = N sqrt(f_s / 2) per sample.
  const double fs = 1.0 / period_s_;
  if (!params.ideal) {
    sigma_ = params.gyro_noise_density_dps_rthz * std::sqrt(fs / 2.0) * kDeg;
    // Random walk: b += w sqrt(dt) n, n ~ N(0,1); after T seconds the spread is w sqrt(T).
    walk_sigma_ = params.gyro_bias_walk_dps_rts * std::sqrt(period_s_) * kDeg;
    std::uniform_real_distribution<double> bias(-params.gyro_bias_max_dps * kDeg,
                                                params.gyro_bias_max_dps * kDeg);
    for (int k = 0; k < 3; ++k) bias0_(k) = bias(rng);
    std::uniform_int_distribution<std::int64_t> phase(0, sample_offset_ns(1, period_) - 1);
    phase_ns_ = phase(rng);
    if (params.imu_sample_phase_s) phase_ns_ = std::llround(*params.imu_sample_phase_s * 1e9);
    std::uniform_int_distribution<unsigned> counter(0, 0xFFFF);
    counter_ = static_cast<std::uint16_t>(counter(rng));
  }
  bias_ = bias0_;
  next_sample_ns_ = start_ns_ + phase_ns_;
}

std::int64_t ImuSim::byte_time_ns(std::size_t bytes) const noexcept {
  if (!serial_delay_) return 0;
  const std::uint64_t bits = std::uint64_t{bytes} * bits_per_byte_;
  return static_cast<std::int64_t>(bits * 1'000'000'000ULL / baud_);
}

std::int64_t ImuSim::byte_arrival_ns(const Frame& f, std::size_t j) const noexcept {
  return f.tx_start_ns + byte_time_ns(j + 1) + extra_ns_;
}

void ImuSim::sample(const ImuTruth& truth, std::mt19937_64& rng) noexcept {
  const std::int64_t t_s = next_sample_ns_;
  ++n_;
  next_sample_ns_ = start_ns_ + phase_ns_ + sample_offset_ns(n_, period_);

  // Bias walk first (the bias of this sample includes this period's increment), then noise.
  if (walk_sigma_ > 0.0) {
    for (int k = 0; k < 3; ++k) bias_(k) += walk_sigma_ * normal_(rng);
  }
  xsens::MtSample s;
  bool clipped = false;
  for (int k = 0; k < 3; ++k) {
    const double noise = sigma_ > 0.0 ? sigma_ * normal_(rng) : 0.0;
    const auto i = static_cast<std::size_t>(k);
    s.gyr[i] = saturate(truth.gyr_S(k) + bias_(k) + noise, range_, clipped);
    s.acc[i] = static_cast<float>(truth.acc_S(k));
    s.mag[i] = static_cast<float>(truth.mag_S(k));
  }
  if (clipped) ++stats_.saturated;
  s.temp = 25.0F;
  const Eigen::Matrix3d& R = truth.R_root_S;
  if (layout_.orientation == xsens::Orientation::quaternion) {
    const Eigen::Quaterniond q(R);
    s.quat = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()),
              static_cast<float>(q.z())};
  } else if (layout_.orientation == xsens::Orientation::euler) {
    // R = Rz(yaw) Ry(pitch) Rx(roll), degrees.
    s.euler = {static_cast<float>(std::atan2(R(2, 1), R(2, 2)) / kDeg),
               static_cast<float>(-std::asin(std::clamp(R(2, 0), -1.0, 1.0)) / kDeg),
               static_cast<float>(std::atan2(R(1, 0), R(0, 0)) / kDeg)};
  } else if (layout_.orientation == xsens::Orientation::matrix) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) s.matrix[static_cast<std::size_t>(3 * r + c)] = static_cast<float>(R(r, c));
    }
  }
  s.counter = counter_;
  counter_ = static_cast<std::uint16_t>(counter_ + 1U);  // [UM] p-27: wraps to 0
  ++stats_.samples;

  Frame* f = new_frame();
  if (f == nullptr) return;
  std::array<std::uint8_t, kMaxFrameBytes> payload{};
  const std::size_t len = xsens::encode_mtdata(s, layout_, payload);
  commit(*f,
         xsens::build_frame(xsens::Mid::MTData, std::span<const std::uint8_t>(payload.data(), len),
                            f->bytes),
         t_s + proc_ns_);
}

ImuSim::Frame* ImuSim::new_frame() noexcept {
  if (count_ == kRingFrames) {
    ++stats_.dropped_frames;  // like a full receive buffer: the new frame is lost
    return nullptr;
  }
  return &ring_[(head_ + count_) % kRingFrames];
}

void ImuSim::commit(Frame& f, std::size_t size, std::int64_t t_ready_ns) noexcept {
  f.size = static_cast<std::uint16_t>(size);
  f.read = 0;
  // The line is a FIFO: a frame starts once ready, and not before the previous one ends.
  f.tx_start_ns = std::max(t_ready_ns, line_free_ns_);
  line_free_ns_ = f.tx_start_ns + byte_time_ns(size);
  ++count_;
}

void ImuSim::queue_message(std::uint8_t mid, std::span<const std::uint8_t> data,
                           std::int64_t t_ready_ns) noexcept {
  Frame* f = new_frame();
  if (f == nullptr) return;
  commit(*f, xsens::build_frame(xsens::BID_MASTER, mid, data, f->bytes), t_ready_ns);
}

void ImuSim::skip_samples_before(std::int64_t t_ns) noexcept {
  while (next_sample_ns_ < t_ns) {
    ++n_;
    next_sample_ns_ = start_ns_ + phase_ns_ + sample_offset_ns(n_, period_);
  }
}

bool ImuSim::reconfigure(std::uint16_t mode, std::uint32_t settings, std::uint16_t period,
                         std::int64_t t_ns) noexcept {
  const xsens::MtDataLayout layout = xsens::mtdata_layout(mode, settings);
  if (!layout.supported || !layout.gyr || layout.length + xsens::LEN_MSGHEADERCS > kMaxFrameBytes ||
      period < xsens::PERIOD_MIN || period > xsens::PERIOD_MAX) {
    return false;
  }
  const double old_period_s = period_s_;
  mode_ = mode;
  settings_ = settings;
  layout_ = layout;
  frame_size_ = xsens::frame_size(layout.length);
  period_ = period;
  period_s_ = static_cast<double>(period) / xsens::PERIOD_CLOCK_HZ;
  // Per-sample noise and walk scale with the rate.
  sigma_ *= std::sqrt(old_period_s / period_s_);
  walk_sigma_ *= std::sqrt(period_s_ / old_period_s);
  // The MTx's clock keeps its phase against ours: the grid restarts at t_ns + the phase.
  start_ns_ = t_ns;
  phase_ns_ %= sample_offset_ns(1, period_);
  n_ = 0;
  next_sample_ns_ = t_ns + phase_ns_;
  counter_ = 0;
  return true;
}

std::size_t ImuSim::read(std::int64_t now_ns, std::span<std::uint8_t> out) noexcept {
  std::size_t written = 0;
  while (count_ > 0 && written < out.size()) {
    Frame& f = ring_[head_];
    while (f.read < f.size && written < out.size() && byte_arrival_ns(f, f.read) <= now_ns) {
      out[written++] = f.bytes[f.read];
      ++f.read;
    }
    if (f.read < f.size) break;  // the rest has not arrived yet (or out is full)
    head_ = (head_ + 1) % kRingFrames;
    --count_;
  }
  stats_.bytes_read += written;
  return written;
}

std::int64_t ImuSim::next_byte_ns() const noexcept {
  if (count_ == 0) return std::numeric_limits<std::int64_t>::max();
  const Frame& f = ring_[head_];
  return byte_arrival_ns(f, f.read);
}

}  // namespace gazestab::sim
