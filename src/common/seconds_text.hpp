// A clock reading in ns as exact decimal seconds, "2756.085215284": how the timing log's anchor
// line and gazestab-imu dump's stamps write CLOCK_MONOTONIC and CLOCK_REALTIME (a double has too
// few digits for the wall clock's ns).
#pragma once

#include <fmt/format.h>

#include <cstdint>
#include <string>

namespace gazestab {

inline std::string seconds_text(std::int64_t ns) {
  return fmt::format("{}.{:09d}", ns / 1'000'000'000, ns % 1'000'000'000);
}

}  // namespace gazestab
