// libFuzzer: the candump -L log reader and the cansend frame syntax (tools/common) on arbitrary
// text, one line per '\n'. Checks: no memory error or UB; whatever parses prints back to text that
// parses to the same frame and interface (print_* and parse_* are inverses).
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "candump_format.hpp"

using namespace gazestab;

namespace {

bool same(const hal::CanFrame& a, const hal::CanFrame& b) {
  return a.id == b.id && a.dlc == b.dlc && a.data == b.data && a.rx_time_ns == b.rx_time_ns;
}

void check_frame(std::string_view text) {
  hal::CanFrame frame;
  if (!tools::parse_frame(text, frame)) return;
  std::array<char, tools::kFrameTextMax> printed{};
  const std::size_t n = tools::print_frame(frame, printed);
  hal::CanFrame again;
  if (n == 0 || !tools::parse_frame({printed.data(), n}, again) || !same(frame, again)) std::abort();
}

bool same(const tools::TextFrame& a, const tools::TextFrame& b) {
  return a.can_id == b.can_id && a.dlc == b.dlc && a.data == b.data;
}

/// Every kind of frame text (extended, remote, error) prints back to a text of the same frame.
void check_frame_text(std::string_view text) {
  tools::TextFrame frame;
  if (tools::parse_frame_text(text, frame) != tools::TextError::none) return;
  std::array<char, tools::kFrameTextMax> printed{};
  const std::size_t n = tools::print_frame_text(frame, printed);
  tools::TextFrame again;
  if (n == 0 || tools::parse_frame_text({printed.data(), n}, again) != tools::TextError::none ||
      !same(frame, again)) {
    std::abort();
  }
}

void check_log_line(std::string_view line) {
  tools::LogLine parsed;
  if (!tools::parse_log_line(line, parsed)) return;
  if (parsed.frame.rx_time_ns < 0) std::abort();  // print_log_line's precondition
  std::array<char, tools::kLogLineMax + 1> printed{};
  const std::size_t n = tools::print_log_line(parsed.frame, parsed.iface_name(), printed);
  tools::LogLine again;
  if (n == 0 || !tools::parse_log_line({printed.data(), n}, again) ||
      !same(parsed.frame, again.frame) || parsed.iface_name() != again.iface_name()) {
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    const std::string_view line = text.substr(0, end);
    check_log_line(line);
    check_frame(line);
    check_frame_text(line);
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 1);
  }
  return 0;
}
