// The version line every program prints for --version: "gazestab-kin 0.1.0 (git 265e92a1b2c3)".
// The numbers come from the header cmake/Version.cmake generates at configure time (target
// gazestab_version).
#pragma once

#include <string>
#include <string_view>

#include "gazestab_build_version.hpp"

namespace gazestab {

inline constexpr std::string_view kVersion = GAZESTAB_VERSION;
inline constexpr std::string_view kGitRevision = GAZESTAB_GIT_REVISION;

inline std::string version_line(std::string_view program) {
  return std::string(program) + " " + std::string(kVersion) + " (git " + std::string(kGitRevision) + ")";
}

}  // namespace gazestab
