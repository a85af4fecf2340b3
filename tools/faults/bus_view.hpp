// The bus as a torso host sees it, for the fault tests (tests/app) and the soak driver
// (gazestab-faults soak): a SocketCAN socket that keeps every received frame with its kernel
// receive time, the daemon's head commands decoded from it, the torso host's VELOCITY_MOVE
// stream, and statistics of the commands per head joint.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "can/can_socket.hpp"
#include "robot/joint_map.hpp"
#include "robot/robot_description.hpp"

namespace gazestab::faults {

/// CLOCK_MONOTONIC seconds: the clock of CanFrame::rx_time_ns.
double monotonic_s();

/// The head joint of head index `i` (0 neck pitch .. 5 eyes vergence).
constexpr Joint head_joint_at(std::size_t i) { return static_cast<Joint>(kNumTorsoJoints + static_cast<int>(i)); }

struct Rx {
  hal::CanFrame f;
  double t = 0.0;  ///< kernel receive time, CLOCK_MONOTONIC s
};

/// A head joint command: VELOCITY_MOVE (deg/s) or SET_CONTROL_MODE (mode), from source 0.
struct HeadCmd {
  double t = 0.0;
  std::size_t joint = 0;  ///< head index
  bool velocity = false;
  double deg_s = 0.0;
  std::uint8_t mode = 0;
};
std::optional<HeadCmd> head_command(const JointMap& map, const Rx& r);

/// Class-0 frames (commands, replies) and the class-1 broadcasts of board 2 (aliveness): what
/// the daemon tests read; every frame received costs a slow guest.
inline constexpr std::array<hal::CanFilter, 2> kCommandsAndBoard2{hal::CanFilter{0x000, 0x700},
                                                                  hal::CanFilter{0x120, 0x7F0}};
/// Class-0 frames and the head boards' (1..3) POSITION broadcasts (class 1, type 1).
inline constexpr std::array<hal::CanFilter, 4> kCommandsAndHeadPositions{
    hal::CanFilter{0x000, 0x700}, hal::CanFilter{0x111, 0x7FF}, hal::CanFilter{0x121, 0x7FF},
    hal::CanFilter{0x131, 0x7FF}};

class BusView {
 public:
  /// Opens `iface` with a receive buffer for seconds of traffic and `filters`.
  bool open(const std::string& iface, std::span<const hal::CanFilter> filters, std::string& error);
  hal::IoResult send(const hal::CanFrame& f) { return socket_.send(f); }
  /// Sends, waiting up to `timeout_ms` (draining) while the TX queue is full.
  bool send_waiting(const hal::CanFrame& f, int timeout_ms = 2000);
  /// Writes a frame with CAN_ERR_FLAG | `error_class` (linux/can/error.h), data[1] = `controller`:
  /// vcan delivers it to the other sockets as an error frame.
  bool send_error_frame(std::uint32_t error_class, std::uint8_t controller);
  void drain();
  /// Drains for `ms`, or until `done()`; true if done.
  bool wait_ms(int ms, const std::function<bool()>& done = {});
  const std::vector<Rx>& log() const { return log_; }
  /// Forgets the frames received so far (a long run keeps only what it has not yet read).
  void clear_log() { log_.clear(); }
  std::vector<HeadCmd> head_commands(const JointMap& map, std::size_t from = 0) const;
  std::uint64_t rx_dropped() const { return socket_.status().rx_dropped; }
  int fd() const { return socket_.fd(); }

 private:
  hal::CanSocket socket_;
  std::vector<Rx> log_;
};

struct Span {
  double begin = 0.0;  ///< monotonic s of the first / last torso command of a stream
  double end = 0.0;
};

/// The torso host: every 10 ms (absolute deadlines) VELOCITY_MOVE(`torso`, deg_s(t)) if it has a
/// value (t in s since the start), draining the bus, for `seconds` or until `done()` (checked
/// every 100 ms).
using TorsoProfile = std::function<std::optional<double>(double t)>;
Span host_loop(BusView& bus, const icub_can::JointCan& torso, const TorsoProfile& deg_s, double seconds,
               const std::function<bool()>& done = {});
/// A constant torso velocity (nullopt: no torso commands).
TorsoProfile constant(std::optional<double> deg_s);

struct JointStats {
  int n = 0;
  double mean = 0.0;
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
  double largest() const { return n == 0 ? 0.0 : std::max(-min, max); }
};
using HeadStats = std::array<JointStats, kNumHeadJoints>;

/// VELOCITY_MOVE statistics per head joint over receive times [a, b].
HeadStats stats(const std::vector<HeadCmd>& cmds, double a, double b);
std::string describe(const HeadStats& s, double seconds);

/// First receive time >= `from` from which every VELOCITY_MOVE to every head joint is zero
/// (nullopt if commands are still non-zero at the end, or no zero frame came).
std::optional<double> zero_from(const std::vector<HeadCmd>& cmds, double from);
/// First receive time >= `from` of a non-zero VELOCITY_MOVE to a head joint.
std::optional<double> first_nonzero_from(const std::vector<HeadCmd>& cmds, double from);

}  // namespace gazestab::faults
