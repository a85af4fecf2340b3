#include "sim/sim_params.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "xsens_mt/mt_data.hpp"
#include "xsens_mt/mt_frame.hpp"
#include "xsens_mt/mt_protocol.hpp"

namespace gazestab::sim {
namespace {

std::string_view validate(const JointDynamics& d) {
  if (!(d.gain > 0.0 && std::isfinite(d.gain))) return "joint gain must be > 0";
  if (d.second_order) {
    if (!(d.Tw_s > 0.0) || !(d.zeta > 0.0)) return "second-order joint needs Tw > 0 and zeta > 0";
  } else if (!(d.tau_s > 0.0)) {
    return "first-order joint needs tau > 0";
  }
  if (!(d.dead_time_s >= 0.0) ||
      std::lround(d.dead_time_s * 1e3) > JointDynamics::kMaxDelaySteps) {
    return "joint dead time must be in [0, 64] ms";
  }
  return {};
}

}  // namespace

std::string_view validate(const SimParams& p) {
  for (const JointDynamics* d : {&p.neck, &p.eyes, &p.torso}) {
    if (const std::string_view e = validate(*d); !e.empty()) return e;
  }
  if (p.mt_period < xsens::PERIOD_MIN || p.mt_period > xsens::PERIOD_MAX) {
    return "mt_period must be in [225, 1152] (512 Hz .. 100 Hz)";
  }
  const xsens::MtDataLayout layout = xsens::mtdata_layout(p.mt_output_mode, p.mt_output_settings);
  if (!layout.supported || !layout.gyr) return "MT output must be a supported layout with gyro data";
  if (p.serial_baud == 0 || p.serial_bits_per_byte < 10 || p.serial_bits_per_byte > 12) {
    return "serial_baud must be > 0 and serial_bits_per_byte in [10, 12]";
  }
  // The serial line must carry one frame per period, or frames pile up and get dropped.
  const double frame_s = static_cast<double>(xsens::frame_size(layout.length)) *
                         p.serial_bits_per_byte / p.serial_baud;
  const double period_s = static_cast<double>(p.mt_period) / xsens::PERIOD_CLOCK_HZ;
  if (!p.ideal && frame_s >= period_s) {
    return "MT frame takes longer on the serial line than a sample period (raise the baud rate)";
  }
  if (!(p.mt_processing_latency_s >= 0.0) || !(p.gyro_noise_density_dps_rthz >= 0.0) ||
      !(p.gyro_bias_max_dps >= 0.0) || !(p.gyro_bias_walk_dps_rts >= 0.0) ||
      !(p.gyro_range_dps > 0.0)) {
    return "IMU latency, noise, bias and walk must be >= 0 and the range > 0";
  }
  if (!(p.calib_length_error_m >= 0.0) || !(p.calib_offset_error_deg >= 0.0)) {
    return "calibration error bounds must be >= 0";
  }
  if (!(p.imu_extra_latency_s >= 0.0 && p.imu_extra_latency_s <= 1.0)) {
    return "imu_extra_latency_s must be in [0, 1] s";
  }
  if (p.imu_sample_phase_s && !(*p.imu_sample_phase_s >= 0.0 && *p.imu_sample_phase_s < period_s)) {
    return "imu_sample_phase_s must be in [0, one MT sample period)";
  }
  return {};
}

SimParams draw_plant(SimParams p, double spread, std::uint64_t seed) {
  if (!(spread > 0.0)) return p;
  std::mt19937_64 rng(seed ^ 0x9E3779B97F4A7C15ULL);  // apart from the seed's other draws
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const auto relative = [&](double& x) { x *= 1.0 + spread * unit(rng); };
  const auto dead_time = [&](double& x) { x = std::max(0.0, x + spread * kSpreadDeadTimeS * unit(rng)); };
  for (JointDynamics* d : {&p.neck, &p.eyes}) {
    relative(d->gain);
    relative(d->Tw_s);
    relative(d->zeta);
    dead_time(d->dead_time_s);
  }
  relative(p.torso.tau_s);
  dead_time(p.torso.dead_time_s);
  p.imu_extra_latency_s = std::uniform_real_distribution<double>(0.0, kSpreadImuLatencyMaxS)(rng);
  return p;
}

}  // namespace gazestab::sim
