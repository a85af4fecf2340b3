// Decoding of SocketCAN error frames (CAN_ERR_FLAG) into CanBusStatus. Pure functions, no
// system calls: unit-testable without a bus. Bit meanings from <linux/can/error.h>.
#pragma once

#include <array>
#include <cstdint>

#include "can/can_frame.hpp"

namespace gazestab::hal {

/// Linux SocketCAN can_id flag and error-class bits (values of <linux/can.h> and
/// <linux/can/error.h>, repeated here so protocol code need not include kernel headers;
/// can_socket.cpp static_asserts that they match).
namespace can_err {
inline constexpr std::uint32_t kEffFlag = 0x80000000U;      ///< CAN_EFF_FLAG (29-bit identifier)
inline constexpr std::uint32_t kRtrFlag = 0x40000000U;      ///< CAN_RTR_FLAG (remote request)
inline constexpr std::uint32_t kErrFlag = 0x20000000U;      ///< CAN_ERR_FLAG
inline constexpr std::uint32_t kEffMask = 0x1FFFFFFFU;      ///< CAN_EFF_MASK
inline constexpr std::uint32_t kErrMask = 0x1FFFFFFFU;      ///< CAN_ERR_MASK
inline constexpr std::uint32_t kTxTimeout = 0x00000001U;    ///< CAN_ERR_TX_TIMEOUT
inline constexpr std::uint32_t kLostArb = 0x00000002U;      ///< CAN_ERR_LOSTARB
inline constexpr std::uint32_t kCrtl = 0x00000004U;         ///< CAN_ERR_CRTL, data[1]
inline constexpr std::uint32_t kProt = 0x00000008U;         ///< CAN_ERR_PROT, data[2..3]
inline constexpr std::uint32_t kTrx = 0x00000010U;          ///< CAN_ERR_TRX, data[4]
inline constexpr std::uint32_t kAck = 0x00000020U;          ///< CAN_ERR_ACK
inline constexpr std::uint32_t kBusOff = 0x00000040U;       ///< CAN_ERR_BUSOFF
inline constexpr std::uint32_t kBusError = 0x00000080U;     ///< CAN_ERR_BUSERROR
inline constexpr std::uint32_t kRestarted = 0x00000100U;    ///< CAN_ERR_RESTARTED
// data[1] bits when kCrtl is set
inline constexpr std::uint8_t kCrtlRxOverflow = 0x01U;      ///< CAN_ERR_CRTL_RX_OVERFLOW
inline constexpr std::uint8_t kCrtlTxOverflow = 0x02U;      ///< CAN_ERR_CRTL_TX_OVERFLOW
inline constexpr std::uint8_t kCrtlRxWarning = 0x04U;       ///< CAN_ERR_CRTL_RX_WARNING
inline constexpr std::uint8_t kCrtlTxWarning = 0x08U;       ///< CAN_ERR_CRTL_TX_WARNING
inline constexpr std::uint8_t kCrtlRxPassive = 0x10U;       ///< CAN_ERR_CRTL_RX_PASSIVE
inline constexpr std::uint8_t kCrtlTxPassive = 0x20U;       ///< CAN_ERR_CRTL_TX_PASSIVE
inline constexpr std::uint8_t kCrtlActive = 0x40U;          ///< CAN_ERR_CRTL_ACTIVE
}  // namespace can_err

/// Applies one received error frame to `status`. `can_id` is the raw SocketCAN can_id (with
/// CAN_ERR_FLAG set; the class bits are in CAN_ERR_MASK), `data` its 8 payload bytes.
/// - counts it in error_frames;
/// - CAN_ERR_BUSOFF sets bus_off; CAN_ERR_RESTARTED clears bus_off and error_passive;
/// - CAN_ERR_CRTL: RX/TX_PASSIVE set error_passive, CRTL_ACTIVE clears it; overflow or
///   warning bits (or an unspecified controller problem) set controller_problem.
/// Returns false (and changes nothing) if CAN_ERR_FLAG is not set. Real-time safe.
bool apply_error_frame(std::uint32_t can_id, const std::array<std::uint8_t, 8>& data,
                       CanBusStatus& status) noexcept;

/// True for a frame a CanSocket can carry: 11-bit id, dlc 0..8. Real-time safe.
constexpr bool is_valid_frame(const CanFrame& frame) noexcept {
  return frame.id <= 0x7FFU && frame.dlc <= 8U;
}

/// Nanoseconds since the epoch from a seconds/nanoseconds pair (SO_TIMESTAMPNS). Pure.
constexpr std::int64_t to_ns(std::int64_t sec, std::int64_t nsec) noexcept {
  return sec * 1'000'000'000 + nsec;
}

}  // namespace gazestab::hal
