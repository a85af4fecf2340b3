#include "candump_format.hpp"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstdio>

namespace gazestab::tools {
namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

/// All of s as hex digits (at most 8) into v.
bool parse_hex(std::string_view s, std::uint32_t& v) {
  v = 0;
  for (char c : s) {
    const int d = hex_value(c);
    if (d < 0) return false;
    v = (v << 4) | static_cast<std::uint32_t>(d);
  }
  return true;
}

/// "123" -> 0x123; "1F334455" -> 0x1F334455 | EFF; "20000040" -> an error frame's id.
TextError parse_can_id(std::string_view s, std::uint32_t& can_id) {
  std::uint32_t v = 0;
  if ((s.size() != 3 && s.size() != 8) || !parse_hex(s, v)) return TextError::bad_id;
  if (s.size() == 3) {
    if (v > 0x7FFU) return TextError::bad_id;
    can_id = v;
  } else if ((v & ~hal::can_err::kEffMask) == 0U) {
    can_id = v | hal::can_err::kEffFlag;
  } else if ((v & ~(hal::can_err::kErrMask | hal::can_err::kErrFlag)) == 0U) {
    can_id = v;  // CAN_ERR_FLAG set: parse_canframe() takes it for an error frame, not EFF
  } else {
    return TextError::bad_id;
  }
  return TextError::none;
}

/// "R" or "R3" after the '#'.
TextError parse_remote(std::string_view s, TextFrame& f) {
  if (f.error() || s.size() > 2) return TextError::bad_remote;
  const int dlc = s.size() == 2 ? hex_value(s[1]) : 0;
  if (dlc < 0 || dlc > 8) return TextError::bad_remote;
  f.can_id |= hal::can_err::kRtrFlag;
  f.dlc = static_cast<std::uint8_t>(dlc);
  return TextError::none;
}

bool parse_data(std::string_view s, TextFrame& f) {
  std::uint8_t n = 0;
  std::size_t i = 0;
  while (i < s.size()) {
    if (s[i] == '.') {
      ++i;
      continue;
    }
    if (n == 8 || i + 1 >= s.size()) return false;
    const int hi = hex_value(s[i]);
    const int lo = hex_value(s[i + 1]);
    if (hi < 0 || lo < 0) return false;
    f.data[n++] = static_cast<std::uint8_t>((hi << 4) | lo);
    i += 2;
  }
  f.dlc = n;
  return true;
}

/// Parses all of s as an unsigned decimal.
bool parse_decimal(std::string_view s, std::int64_t& v) {
  if (s.empty() || s.front() == '-' || s.front() == '+') return false;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && end == s.data() + s.size();
}

std::string_view trim_end(std::string_view s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) {
    s.remove_suffix(1);
  }
  return s;
}

}  // namespace

std::string_view describe(TextError e) {
  switch (e) {
    case TextError::none: return "a frame";
    case TextError::no_delimiter: return "no '#' (neither a candump -L line nor ID#DATA)";
    case TextError::bad_id: return "bad CAN ID (3 hex digits up to 7FF, or 8 up to 1FFFFFFF or an error frame's 2xxxxxxx)";
    case TextError::bad_data: return "bad data (pairs of hex digits, at most 8 bytes)";
    case TextError::bad_remote: return "bad remote request (R or R0..R8, never on an error frame)";
    case TextError::fd_frame: return "CAN FD frame (the iCub buses are classical CAN)";
    case TextError::not_log_line: return "malformed candump -L prefix (\"(sec.usec) iface \")";
  }
  return "unknown";
}

TextError parse_frame_text(std::string_view text, TextFrame& out) {
  const auto hash = text.find('#');
  if (hash == std::string_view::npos) return TextError::no_delimiter;
  TextFrame f;
  if (const TextError e = parse_can_id(text.substr(0, hash), f.can_id); e != TextError::none) return e;
  const auto body = text.substr(hash + 1);
  if (!body.empty() && body.front() == '#') return TextError::fd_frame;
  if (!body.empty() && (body.front() == 'R' || body.front() == 'r')) {
    if (const TextError e = parse_remote(body, f); e != TextError::none) return e;
  } else if (!parse_data(body, f)) {
    return TextError::bad_data;
  }
  out = f;
  return TextError::none;
}

std::size_t print_frame_text(const TextFrame& f, std::span<char> out) {
  if (f.dlc > 8) return 0;
  std::array<char, kFrameTextMax> text{};
  std::size_t n = 0;
  const auto put = [&](std::string_view piece) {
    std::copy(piece.begin(), piece.end(), text.begin() + static_cast<std::ptrdiff_t>(n));
    n += piece.size();
  };
  std::array<char, 10> id{};
  const bool long_id = f.extended() || f.error();
  const std::uint32_t shown = f.error() ? f.can_id & (hal::can_err::kErrMask | hal::can_err::kErrFlag) : f.id();
  std::snprintf(id.data(), id.size(), long_id ? "%08X#" : "%03X#", static_cast<unsigned>(shown));
  put(id.data());
  if (f.remote()) {
    put("R");
    if (f.dlc != 0) put(std::string_view(&"012345678"[f.dlc], 1));
  } else {
    static constexpr char kHex[] = "0123456789ABCDEF";
    for (std::size_t i = 0; i < f.dlc; ++i) {
      const char byte[2] = {kHex[f.data[i] >> 4], kHex[f.data[i] & 0xFU]};
      put({byte, 2});
    }
  }
  if (out.size() < n + 1) return 0;
  std::copy_n(text.begin(), n, out.begin());
  out[n] = '\0';
  return n;
}

TextError split_log_line(std::string_view line, LogFields& out) {
  line = trim_end(line);
  if (line.size() < 2 || line.front() != '(') return TextError::not_log_line;
  const auto close = line.find(") ");
  const auto dot = line.find('.');
  if (close == std::string_view::npos || dot == std::string_view::npos || dot > close) return TextError::not_log_line;
  std::int64_t sec = 0;
  std::int64_t usec = 0;
  const auto usec_text = line.substr(dot + 1, close - dot - 1);
  if (!parse_decimal(line.substr(1, dot - 1), sec) || usec_text.size() != 6 ||
      !parse_decimal(usec_text, usec) || sec > INT64_MAX / 1'000'000'000 - 1) {
    return TextError::not_log_line;
  }
  const auto rest = line.substr(close + 2);
  const auto blank = rest.find(' ');
  if (blank == std::string_view::npos || blank == 0 || blank > kIfaceMax) return TextError::not_log_line;
  const auto iface = rest.substr(0, blank);
  if (std::any_of(iface.begin(), iface.end(), [](char c) { return c < '!' || c == '\x7F'; })) {
    return TextError::not_log_line;  // a NUL would cut iface_name() short, a control character is no name
  }
  out = {sec * 1'000'000'000 + usec * 1'000, iface, rest.substr(blank + 1)};
  return TextError::none;
}

hal::CanFrame to_can_frame(const TextFrame& f) {
  hal::CanFrame out;
  out.id = f.can_id;
  out.dlc = f.dlc;
  out.data = f.data;
  return out;
}

bool parse_frame(std::string_view text, hal::CanFrame& out) {
  TextFrame t;
  if (parse_frame_text(text, t) != TextError::none || !is_data_frame(t)) return false;
  const std::int64_t kept = out.rx_time_ns;
  out = to_can_frame(t);
  out.rx_time_ns = kept;
  return true;
}

std::size_t print_frame(const hal::CanFrame& f, std::span<char> out) {
  if (f.id > 0x7FF) return 0;
  return print_frame_text(TextFrame{f.id, f.dlc, f.data}, out);
}

bool parse_log_line(std::string_view line, LogLine& out) {
  LogFields fields;
  LogLine l;
  if (split_log_line(line, fields) != TextError::none || !parse_frame(fields.frame, l.frame)) return false;
  std::copy(fields.iface.begin(), fields.iface.end(), l.iface.begin());
  l.frame.rx_time_ns = fields.time_ns;
  out = l;
  return true;
}

std::size_t print_log_line(const hal::CanFrame& f, std::string_view iface, std::span<char> out) {
  if (f.rx_time_ns < 0 || iface.empty() || iface.size() > kIfaceMax) return 0;
  const auto sec = static_cast<unsigned long long>(f.rx_time_ns / 1'000'000'000);
  const auto usec = static_cast<unsigned long long>((f.rx_time_ns % 1'000'000'000) / 1'000);
  const int head = std::snprintf(out.data(), out.size(), "(%010llu.%06llu) %.*s ", sec, usec,
                                 static_cast<int>(iface.size()), iface.data());
  if (head < 0 || static_cast<std::size_t>(head) >= out.size()) return 0;
  const auto n = print_frame(f, out.subspan(static_cast<std::size_t>(head)));
  return n == 0 ? 0 : static_cast<std::size_t>(head) + n;
}

std::string frame_to_string(const hal::CanFrame& f) {
  std::array<char, kFrameTextMax> buf{};
  return std::string(buf.data(), print_frame(f, buf));
}

}  // namespace gazestab::tools
