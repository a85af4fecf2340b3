// Monotonic timestamps in the loop: "never" as a time far enough in the past that
// `now - kNever` neither overflows nor looks fresh.
#pragma once

#include <cstdint>

namespace gazestab::loop {

inline constexpr std::int64_t kNever = INT64_MIN / 2;

}  // namespace gazestab::loop
