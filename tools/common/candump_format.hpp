// The text formats of linux-can/can-utils, shared by the gazestab tools (like can-utils' lib.h).
// Classical CAN data frames with 11-bit IDs only (the iCub buses use nothing else).
//
// Frame (cansend's argument, the last field of a candump -L line):
//   <frame>  ::= <id> '#' <data>
//   <id>     ::= 3 hex digits (SFF, 000..7FF)
//   <data>   ::= 0..8 bytes, each 2 hex digits, optionally separated by '.'
//   e.g. "003#1CB0050100", "003#1C.B0.05.01.00", "123#" (DLC 0). Hex is case-insensitive.
//   Not accepted (parse returns false): 8-digit EFF IDs, RTR "123#R", CAN FD "123##1...".
//
// Log line (candump -L writes it, canplayer reads it):
//   <logline> ::= '(' <sec> '.' <usec> ')' ' ' <iface> ' ' <frame>
//   <sec>     ::= decimal seconds (candump prints 10 digits, zero padded)
//   <usec>    ::= exactly 6 decimal digits
//   <iface>   ::= 1..15 characters, no blanks or control characters (IFNAMSIZ-1)
//   e.g. "(1436509052.249713) vcan0 111#E80300000000FFFF"
//
// print_* write upper-case hex, no separators, as candump does, and NUL-terminate.
// parse_* and print_* never allocate and are the inverses of each other.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include "can/can_frame.hpp"

namespace gazestab::tools {

inline constexpr std::size_t kIfaceMax = 15;                     ///< IFNAMSIZ - 1
inline constexpr std::size_t kFrameTextMax = 3 + 1 + 2 * 8 + 1;  ///< "7FF#" + 16 hex + NUL
inline constexpr std::size_t kLogLineMax = 1 + 20 + 1 + 6 + 2 + kIfaceMax + 1 + kFrameTextMax;

/// A parsed candump -L line. frame.rx_time_ns = sec * 1e9 + usec * 1e3.
struct LogLine {
  std::array<char, kIfaceMax + 1> iface{};
  hal::CanFrame frame{};
  std::string_view iface_name() const { return {iface.data()}; }
};

/// "003#1CB0050100" -> frame (id, dlc, data; rx_time_ns untouched). False on any grammar error.
bool parse_frame(std::string_view text, hal::CanFrame& out);
/// frame -> "003#1CB0050100" in out (NUL-terminated). Returns the length, 0 if out is too small
/// or the frame is not an SFF data frame.
std::size_t print_frame(const hal::CanFrame& f, std::span<char> out);
/// "(0000000001.000500) vcan0 003#0902" -> LogLine. Trailing blanks / '\n' / '\r' are ignored.
bool parse_log_line(std::string_view line, LogLine& out);
/// frame (time from rx_time_ns, must be >= 0) -> "(0000000001.000500) vcan0 003#0902".
std::size_t print_log_line(const hal::CanFrame& f, std::string_view iface, std::span<char> out);

/// Convenience for the command lines (allocates; not for real-time paths).
std::string frame_to_string(const hal::CanFrame& f);

}  // namespace gazestab::tools
