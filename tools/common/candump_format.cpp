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

bool parse_id(std::string_view s, std::uint32_t& id) {
  if (s.size() != 3) return false;
  id = 0;
  for (char c : s) {
    const int v = hex_value(c);
    if (v < 0) return false;
    id = (id << 4) | static_cast<std::uint32_t>(v);
  }
  return id <= 0x7FF;
}

bool parse_data(std::string_view s, hal::CanFrame& f) {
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

bool parse_frame(std::string_view text, hal::CanFrame& out) {
  const auto hash = text.find('#');
  if (hash == std::string_view::npos) return false;
  hal::CanFrame f = out;
  f.data = {};
  if (!parse_id(text.substr(0, hash), f.id) || !parse_data(text.substr(hash + 1), f)) return false;
  out = f;
  return true;
}

std::size_t print_frame(const hal::CanFrame& f, std::span<char> out) {
  if (f.id > 0x7FF || f.dlc > 8 || out.size() < 4U + 2U * f.dlc + 1U) return 0;
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::size_t n = 0;
  out[n++] = kHex[(f.id >> 8) & 0xFU];
  out[n++] = kHex[(f.id >> 4) & 0xFU];
  out[n++] = kHex[f.id & 0xFU];
  out[n++] = '#';
  for (std::size_t i = 0; i < f.dlc; ++i) {
    out[n++] = kHex[f.data[i] >> 4];
    out[n++] = kHex[f.data[i] & 0xFU];
  }
  out[n] = '\0';
  return n;
}

bool parse_log_line(std::string_view line, LogLine& out) {
  line = trim_end(line);
  if (line.size() < 2 || line.front() != '(') return false;
  const auto close = line.find(") ");
  const auto dot = line.find('.');
  if (close == std::string_view::npos || dot == std::string_view::npos || dot > close) return false;
  std::int64_t sec = 0;
  std::int64_t usec = 0;
  const auto usec_text = line.substr(dot + 1, close - dot - 1);
  if (!parse_decimal(line.substr(1, dot - 1), sec) || usec_text.size() != 6 ||
      !parse_decimal(usec_text, usec) || sec > INT64_MAX / 1'000'000'000 - 1) {
    return false;
  }
  const auto rest = line.substr(close + 2);
  const auto blank = rest.find(' ');
  if (blank == std::string_view::npos || blank == 0 || blank > kIfaceMax) return false;
  const auto iface = rest.substr(0, blank);
  if (std::any_of(iface.begin(), iface.end(), [](char c) { return c < '!' || c == '\x7F'; })) {
    return false;  // a NUL would cut iface_name() short, a control character is no name
  }
  LogLine l;
  if (!parse_frame(rest.substr(blank + 1), l.frame)) return false;
  std::copy_n(rest.data(), blank, l.iface.begin());
  l.frame.rx_time_ns = sec * 1'000'000'000 + usec * 1'000;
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
