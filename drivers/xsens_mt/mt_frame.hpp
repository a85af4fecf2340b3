// Frame encoding for the Xsens MT protocol: checksum, frame builder, big-endian field access.
// Pure functions over caller buffers; real-time safe (no allocation, no I/O).
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>

#include "xsens_mt/mt_protocol.hpp"

namespace gazestab::xsens {

/// One message without its framing. `data` is a view (into a parser buffer, or the caller's).
struct MtMessage {
  std::uint8_t bid = 0;
  std::uint8_t mid = 0;
  std::span<const std::uint8_t> data;
};

/// CS = -(BID + MID + LEN [+ LENH + LENL] + sum DATA) mod 256 ([UM] p-31). `body` is the frame
/// without preamble and without checksum.
constexpr std::uint8_t checksum_of(std::span<const std::uint8_t> body) {
  unsigned sum = 0;
  for (const std::uint8_t byte : body) sum += byte;
  return static_cast<std::uint8_t>(0x100U - (sum & 0xFFU));
}

/// True when the bytes after the preamble, checksum included, sum to 0 mod 256.
constexpr bool checksum_valid(std::span<const std::uint8_t> body_with_cs) {
  std::uint8_t sum = 0;  // wraps mod 256 itself: the loop adds bytes, no widening
  for (const std::uint8_t byte : body_with_cs) sum = static_cast<std::uint8_t>(sum + byte);
  return sum == 0U;
}

/// Size of the whole frame for a payload of `data_len` bytes (extended header above 254).
constexpr std::size_t frame_size(std::size_t data_len) {
  return data_len + (data_len > MAXSHORTDATALEN ? LEN_MSGEXTHEADERCS : LEN_MSGHEADERCS);
}
static_assert(frame_size(0) == 5 && frame_size(254) == 259 && frame_size(255) == 262);

/// Writes PRE BID MID LEN DATA CS (extended length when data.size() > 254) into `out`.
/// Returns the frame size, or 0 when `out` is too small or data exceeds MAXDATALEN.
std::size_t build_frame(std::uint8_t bid, std::uint8_t mid, std::span<const std::uint8_t> data,
                        std::span<std::uint8_t> out);

/// build_frame with BID_MASTER, as every message to/from a single MTx.
inline std::size_t build_frame(Mid mid, std::span<const std::uint8_t> data,
                               std::span<std::uint8_t> out) {
  return build_frame(BID_MASTER, to_byte(mid), data, out);
}

// ---- Big-endian fields ([UM] p-39: all multi-byte data is big-endian, floats IEEE-754) -------

constexpr std::uint16_t get_u16_be(std::span<const std::uint8_t, 2> in) {
  return static_cast<std::uint16_t>((in[0] << 8U) | in[1]);
}
constexpr std::uint32_t get_u32_be(std::span<const std::uint8_t, 4> in) {
  return (std::uint32_t{in[0]} << 24U) | (std::uint32_t{in[1]} << 16U) |
         (std::uint32_t{in[2]} << 8U) | std::uint32_t{in[3]};
}
constexpr float get_f32_be(std::span<const std::uint8_t, 4> in) {
  return std::bit_cast<float>(get_u32_be(in));
}
constexpr void put_u16_be(std::uint16_t value, std::span<std::uint8_t, 2> out) {
  out[0] = static_cast<std::uint8_t>(value >> 8U);
  out[1] = static_cast<std::uint8_t>(value);
}
constexpr void put_u32_be(std::uint32_t value, std::span<std::uint8_t, 4> out) {
  out[0] = static_cast<std::uint8_t>(value >> 24U);
  out[1] = static_cast<std::uint8_t>(value >> 16U);
  out[2] = static_cast<std::uint8_t>(value >> 8U);
  out[3] = static_cast<std::uint8_t>(value);
}
constexpr void put_f32_be(float value, std::span<std::uint8_t, 4> out) {
  put_u32_be(std::bit_cast<std::uint32_t>(value), out);
}
static_assert(std::bit_cast<std::uint32_t>(9.81F) == 0x411CF5C3U, "[UM] p-39 example");

}  // namespace gazestab::xsens
