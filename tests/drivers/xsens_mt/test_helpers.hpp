// Helpers shared by the Xsens tests: hex parsing and running a parser over a byte stream.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "xsens_mt/mt_parser.hpp"

namespace gazestab::xsens::test {

/// "FA FF 30 00 D1" or "FAFF3000D1" -> bytes (spaces ignored).
inline std::vector<std::uint8_t> hex(std::string_view text) {
  std::vector<std::uint8_t> bytes;
  int high = -1;
  for (const char c : text) {
    if (c == ' ') continue;
    const int nibble = (c >= '0' && c <= '9') ? c - '0' : (c | 0x20) - 'a' + 10;
    if (high < 0) {
      high = nibble;
    } else {
      bytes.push_back(static_cast<std::uint8_t>(high * 16 + nibble));
      high = -1;
    }
  }
  return bytes;
}

/// A received message with its payload copied out of the parser buffer.
struct OwnedMessage {
  std::uint8_t mid = 0;
  std::vector<std::uint8_t> data;
};

/// Drains every message the parser holds.
inline void drain(MtParser& parser, std::vector<OwnedMessage>& out) {
  MtMessage message;
  while (parser.next(message)) {
    out.push_back({message.mid, {message.data.begin(), message.data.end()}});
  }
}

}  // namespace gazestab::xsens::test
