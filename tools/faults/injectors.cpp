#include "injectors.hpp"

#include <linux/can/error.h>

namespace gazestab::faults {

hal::CanFrame FrameGenerator::data(std::uint32_t id) {
  hal::CanFrame f{};
  f.id = id;
  f.dlc = 8;
  for (auto& b : f.data) b = static_cast<std::uint8_t>(rng_() & 0xFFU);
  return f;
}

hal::CanFrame FrameGenerator::any() {
  auto f = data(static_cast<std::uint32_t>(rng_() & 0x7FFU));
  f.dlc = static_cast<std::uint8_t>(rng_() % 9U);
  return f;
}

hal::CanFrame foreign_velocity_frame(const icub_can::JointCan& joint, std::uint8_t source, double deg_s) {
  auto f = icub_can::velocity_move(joint, deg_s, 1e6);
  f.id |= static_cast<std::uint32_t>(source & 0x0FU) << 4;
  return f;
}

int random_burst(BusView& bus, std::uint32_t seed, int n) {
  FrameGenerator frames(seed);
  int sent = 0;
  for (int i = 0; i < n; ++i) {
    sent += bus.send_waiting(frames.any()) ? 1 : 0;
    if (i % 64 == 63) bus.drain();
  }
  return sent;
}

int garbage_frames(BusView& bus, std::uint32_t seed, std::uint32_t id, int n, int gap_ms) {
  FrameGenerator frames(seed);
  int sent = 0;
  for (int i = 0; i < n; ++i) {
    sent += bus.send_waiting(frames.data(id)) ? 1 : 0;
    bus.wait_ms(gap_ms);
  }
  return sent;
}

int foreign_velocity(BusView& bus, const icub_can::JointCan& joint, std::uint8_t source, double deg_s, int n,
                     int gap_ms) {
  const auto f = foreign_velocity_frame(joint, source, deg_s);
  int sent = 0;
  for (int i = 0; i < n; ++i) {
    sent += bus.send_waiting(f) ? 1 : 0;
    bus.wait_ms(gap_ms);
  }
  return sent;
}

bool send_bus_error(BusView& bus, BusError e) {
  switch (e) {
    case BusError::error_passive: return bus.send_error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE);
    case BusError::bus_off: return bus.send_error_frame(CAN_ERR_BUSOFF, 0);
    case BusError::restarted: return bus.send_error_frame(CAN_ERR_RESTARTED, 0);
    case BusError::error_active: return bus.send_error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE);
  }
  return false;
}

}  // namespace gazestab::faults
