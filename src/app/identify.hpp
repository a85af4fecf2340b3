// `gazestab identify`: the head's joint responses and the gyro's sensing latency measured on the
// configured transport (the simulated head or the robot: the same HeadIo and Transport path as
// the daemon), for the [estimation] model_* keys. The run: the boards enabled and the IMU
// configured as the daemon does; the head must be still, in a pose with room for +-5 deg per head
// joint inside its limits (less the stabilizer's position margin, vergence above its floor), and
// the torso still throughout; then each head joint in turn is excited by velocity pulses at its
// configured velocity limit (identification/excitation.hpp) while the other head joints are held
// at zero velocity, with the encoders and the gyro recorded at their receive times. Any fault
// (a board out of velocity mode, stale encoders or IMU, a joint outside its window, the torso
// moving, SIGINT) zeroes every reference and ends the run with the boards in position mode. The
// fits (identification/joint_identification.hpp) are then judged; a fit that cannot be trusted
// refuses the whole result and no file is written.
//
// `gazestab identify --torso`: the torso's response to a VELOCITY_MOVE (the boards' ramp at the
// move's acceleration, then first order: [estimation] model_torso_time_constant_s). The torso is
// another host's, so it is identified passively: the head boards enabled and held at zero
// velocity, the IMU not needed, for a fixed duration the torso's commands sniffed on the bus and
// its encoders recorded while its own host moves it (identification/torso_fit.hpp fits each
// joint). A joint its host did not move enough is left out; none moved, a combined time constant
// not known to 5 %, or a fit not trusted refuses the result. Faults as above (a held head joint
// drifting, stale encoders, bus-off, a board fault, SIGINT), and no torso command for
// kTorsoSilentS, end the run safely. With transport = "sim" the simulated torso host runs Exp A's
// waypoints (4 s after the start; one pass takes 24 s).
//
// Loop: kRateHz (commands every kCommandDivider cycles), its own, not [loop] rate_hz: the
// gyro's stamps are the loop's read times, so a fast loop keeps them within 1 ms. With
// transport = "sim" the loop runs on simulated time (no sleeping) and the simulated torso host
// is off.
#pragma once

#include <atomic>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/settings.hpp"
#include "robot/head_dynamics.hpp"
#include "loop/transport.hpp"
#include "identification/joint_identification.hpp"
#include "identification/torso_fit.hpp"

namespace gazestab::app {

/// The run stopped (a fault, an unsafe pose, a missing device) or the fit is not trusted.
class IdentifyRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct IdentifyReport {
  std::array<ident::JointIdentification, kNumHeadJoints> joints;  ///< head joint order
  ident::Estimate neck_gain, neck_natural_period_s, neck_damping, neck_dead_time_s;
  ident::Estimate eye_gain, eye_natural_period_s, eye_damping, eye_dead_time_s;
  ident::Estimate sensing_latency_s;
  std::vector<std::string> axes_differ;   ///< parameters whose axes disagree beyond their confidence
  std::vector<std::string> distrust;      ///< empty: trusted
};

inline constexpr double kIdentifyRateHz = 1000.0;
inline constexpr int kIdentifyCommandDivider = 5;  ///< 200 Hz commands: the encoders' 5 ms
/// A VELOCITY_MOVE acts from the boards' next 1 ms cycle: in the fitted delay, not in the plant's
/// dead time (the model's sensing latency carries it, InternalModelParams::sensing_latency_s).

/// Runs the experiment on `transport` and the fits. `simulated_time`: the transport is the
/// simulated head, its clock starting at 0 (no sleeping); else the monotonic clock, in real time.
/// Throws IdentifyRefused when the run cannot be done or completed safely; the report's
/// `distrust` lists what is not trusted.
IdentifyReport identify(const Settings& settings, loop::Transport& transport, bool simulated_time,
                        std::atomic<bool>& stop);

/// `gazestab identify`: the configured transport (the simulated torso host off), identify(), and
/// `out` written only when every fit is trusted (report.distrust empty). Throws IdentifyRefused
/// as identify() does (no file written).
IdentifyReport identify_to_file(const Settings& settings, const std::filesystem::path& out,
                                std::atomic<bool>& stop);

/// The output file: a header, `include` of the settings file (so the result is itself a complete
/// settings file), the [estimation] model_* keys, and [identification], the record of each fit.
std::string model_toml(const Settings& settings, const IdentifyReport& report,
                       const std::filesystem::path& out);

/// One line per joint and the model keys, for the terminal.
std::string describe(const IdentifyReport& report);

struct TorsoIdentifyReport {
  std::array<ident::TorsoJointIdentification, kNumTorsoJoints> joints;  ///< robot-part order
  ident::Estimate time_constant_s, dead_time_s, gain;  ///< the excited joints combined
  double duration_s = 0.0;              ///< recorded
  std::vector<std::string> left_out;    ///< joints not excited (the others were)
  std::vector<std::string> distrust;    ///< empty: trusted
};

/// One pass of Exp A's torso (24 s) after the simulated host's 4 s start and the boards' start-up.
inline constexpr double kIdentifyTorsoDurationS = 30.0;

/// Records the torso for duration_s on `transport` (its own host moving it) and fits it. Throws
/// IdentifyRefused when the run cannot be done or completed safely.
TorsoIdentifyReport identify_torso(const Settings& settings, loop::Transport& transport, bool simulated_time,
                                   double duration_s, std::atomic<bool>& stop);

/// `gazestab identify --torso`: the configured transport (the simulated torso host running Exp A),
/// identify_torso(), and `out` written only when trusted.
TorsoIdentifyReport identify_torso_to_file(const Settings& settings, const std::filesystem::path& out,
                                           double duration_s, std::atomic<bool>& stop);

/// The output file: as model_toml's, with [estimation] model_torso_time_constant_s and the record
/// ([identification] torso_*, [identification.torso_*]).
std::string torso_model_toml(const Settings& settings, const TorsoIdentifyReport& report,
                             const std::filesystem::path& out);

std::string describe(const TorsoIdentifyReport& report);

}  // namespace gazestab::app
