#include "os/process_memory.hpp"

#include <sys/resource.h>

#include <charconv>
#include <fstream>
#include <sstream>
#include <string>

namespace gazestab::hal {
namespace {

PageFaults faults_of(int who) noexcept {
  rusage usage{};
  if (::getrusage(who, &usage) != 0) return {};
  return {static_cast<std::uint64_t>(usage.ru_minflt), static_cast<std::uint64_t>(usage.ru_majflt)};
}

}  // namespace

std::optional<std::uint64_t> status_kib(std::string_view status, std::string_view key) {
  // Lines "VmRSS:\t    5120 kB".
  for (std::size_t at = 0; at < status.size();) {
    const std::size_t end = std::min(status.find('\n', at), status.size());
    const std::string_view line = status.substr(at, end - at);
    at = end + 1;
    if (!line.starts_with(key) || line.size() <= key.size() || line[key.size()] != ':') continue;
    const std::size_t digits = line.find_first_of("0123456789", key.size());
    if (digits == std::string_view::npos) return std::nullopt;
    std::uint64_t kib = 0;
    const auto [ptr, ec] = std::from_chars(line.data() + digits, line.data() + line.size(), kib);
    if (ec != std::errc{}) return std::nullopt;
    return kib;
  }
  return std::nullopt;
}

ResidentSet read_resident_set(const std::filesystem::path& root) {
  std::ifstream in(root / "proc/self/status");
  std::stringstream text;
  text << in.rdbuf();
  const std::string status = text.str();
  return {status_kib(status, "VmRSS"), status_kib(status, "VmHWM")};
}

PageFaults process_page_faults() noexcept { return faults_of(RUSAGE_SELF); }
PageFaults thread_page_faults() noexcept { return faults_of(RUSAGE_THREAD); }

}  // namespace gazestab::hal
