// The text formats of linux-can/can-utils, shared by the gazestab tools (like can-utils' lib.h).
// The grammar is can-utils' parse_canframe() / sprint_canframe() (lib.c), read strictly.
//
// Frame (cansend's argument, the last field of a candump -L line):
//   <frame>  ::= <id> '#' ( <data> | 'R' [<dlc>] )
//   <id>     ::= 3 hex digits: an 11-bit ID (000..7FF)
//              | 8 hex digits: a 29-bit extended ID (00000000..1FFFFFFF), or, with CAN_ERR_FLAG
//                (0x20000000) set, an error frame whose class bits are the rest (2xxxxxxx)
//   <data>   ::= 0..8 bytes, each 2 hex digits, optionally separated by '.'
//   'R' [<dlc>] a remote request (RTR) of DLC 0..8 (one digit; absent = 0); no error frame is one
//   e.g. "003#1CB0050100", "003#1C.B0.05.01.00", "123#" (DLC 0), "1F334455#1122",
//   "123#R3", "20000040#0000000000000000" (bus-off). Hex is case-insensitive.
//   Never accepted: CAN FD "123##1..." (the iCub buses are classical CAN).
//
// Log line (candump -L writes it, canplayer reads it):
//   <logline> ::= '(' <sec> '.' <usec> ')' ' ' <iface> ' ' <frame>
//   <sec>     ::= decimal seconds (candump prints 10 digits, zero padded)
//   <usec>    ::= exactly 6 decimal digits
//   <iface>   ::= 1..15 characters, no blanks or control characters (IFNAMSIZ-1)
//   e.g. "(1436509052.249713) vcan0 111#E80300000000FFFF"
//
// The control path's hal::CanFrame carries 11-bit data frames only: parse_frame / parse_log_line
// give those; parse_frame_text / split_log_line take every kind above (gazestab-can decode).
// print_* write upper-case hex, no separators, as candump does, and NUL-terminate.
// parse_* and print_* never allocate and are the inverses of each other.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "can/can_error.hpp"
#include "can/can_frame.hpp"

namespace gazestab::tools {

inline constexpr std::size_t kIfaceMax = 15;                     ///< IFNAMSIZ - 1
inline constexpr std::size_t kFrameTextMax = 8 + 1 + 2 * 8 + 1;  ///< "1FFFFFFF#" + 16 hex + NUL
inline constexpr std::size_t kLogLineMax = 1 + 20 + 1 + 6 + 2 + kIfaceMax + 1 + kFrameTextMax;

/// A parsed candump -L line. frame.rx_time_ns = sec * 1e9 + usec * 1e3.
struct LogLine {
  std::array<char, kIfaceMax + 1> iface{};
  hal::CanFrame frame{};
  std::string_view iface_name() const { return {iface.data()}; }
};

/// A frame as the text can carry it: can_id with SocketCAN's flags (can_err::kEffFlag, kRtrFlag,
/// kErrFlag; hal/can/can_error.hpp), as in <linux/can.h>'s struct can_frame.
struct TextFrame {
  std::uint32_t can_id = 0;
  std::uint8_t dlc = 0;  ///< data bytes; the requested DLC of a remote request
  std::array<std::uint8_t, 8> data{};

  bool extended() const { return (can_id & hal::can_err::kEffFlag) != 0U; }
  bool remote() const { return (can_id & hal::can_err::kRtrFlag) != 0U; }
  bool error() const { return (can_id & hal::can_err::kErrFlag) != 0U; }
  /// The identifier without flags; an error frame's class bits.
  std::uint32_t id() const { return can_id & hal::can_err::kEffMask; }
};

/// Why a text is not a frame or not a log line.
enum class TextError : std::uint8_t {
  none,
  no_delimiter,   ///< no '#'
  bad_id,         ///< not 3 or 8 hex digits, or out of range
  bad_data,       ///< odd or non-hex digits, more than 8 bytes
  bad_remote,     ///< 'R' followed by anything but one DLC digit 0..8, or an error frame's RTR
  fd_frame,       ///< '##': CAN FD
  not_log_line,   ///< no "(sec.usec) iface " prefix, or a malformed one
};
/// e.g. "CAN FD frame (the iCub buses are classical CAN)".
std::string_view describe(TextError e);

/// "1F334455#1122" -> frame. TextError::none on success (out untouched otherwise).
TextError parse_frame_text(std::string_view text, TextFrame& out);
/// True for an 11-bit data frame, the only kind hal::CanFrame carries.
inline bool is_data_frame(const TextFrame& f) { return !f.extended() && !f.remote() && !f.error(); }
/// f as a hal::CanFrame (rx_time_ns 0); f must satisfy is_data_frame().
hal::CanFrame to_can_frame(const TextFrame& f);
/// frame -> candump's text in out (NUL-terminated). Returns the length, 0 if out is too small.
std::size_t print_frame_text(const TextFrame& f, std::span<char> out);

/// A candump -L line's fields: its time (sec * 1e9 + usec * 1e3), interface and frame text.
struct LogFields {
  std::int64_t time_ns = 0;
  std::string_view iface;
  std::string_view frame;
};
/// Splits "(0000000001.000500) vcan0 003#0902" (trailing blanks / '\n' / '\r' ignored) without
/// parsing the frame: TextError::not_log_line if the prefix is malformed.
TextError split_log_line(std::string_view line, LogFields& out);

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
