// Hostile bus traffic for the fault tests and the soak, each from a fixed seed so that a
// failure replays: a random burst (cangen -g 0 -I r -L r -D r), garbage POSITION broadcasts
// (cangen -I 131 -L 8 -D r), another host's VELOCITY_MOVE to a head joint, error frames.
#pragma once

#include <cstdint>
#include <random>

#include "bus_view.hpp"
#include "icub_can/icub_can_codec.hpp"

namespace gazestab::faults {

/// Random frames from a fixed seed.
class FrameGenerator {
 public:
  explicit FrameGenerator(std::uint32_t seed) : rng_(seed) {}
  /// Random 11-bit id, length 0..8, random data.
  hal::CanFrame any();
  /// 8 random data bytes with id `id`.
  hal::CanFrame data(std::uint32_t id);

 private:
  std::mt19937 rng_;
};

/// VELOCITY_MOVE to `joint` at `deg_s` from CAN source address `source` (another host).
hal::CanFrame foreign_velocity_frame(const icub_can::JointCan& joint, std::uint8_t source, double deg_s);

/// `n` frames of random 11-bit id, length 0..8 and data, back to back (waiting while the TX
/// queue is full). Returns how many went out.
int random_burst(BusView& bus, std::uint32_t seed, int n);
/// `n` 8-byte frames of random data with id `id` (0x131: board 3's POSITION broadcast, the
/// eyes), `gap_ms` apart.
int garbage_frames(BusView& bus, std::uint32_t seed, std::uint32_t id, int n, int gap_ms);
/// `n` VELOCITY_MOVE frames to `joint` at `deg_s` from CAN source address `source` (another
/// host), `gap_ms` apart.
int foreign_velocity(BusView& bus, const icub_can::JointCan& joint, std::uint8_t source, double deg_s, int n,
                     int gap_ms);

/// The controller states an error frame reports (linux/can/error.h classes).
enum class BusError { error_passive, bus_off, restarted, error_active };
bool send_bus_error(BusView& bus, BusError e);

}  // namespace gazestab::faults
