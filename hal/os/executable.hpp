// Where the running program's file is (/proc/self/exe), for paths relative to the install prefix.
#pragma once

#include <filesystem>

namespace gazestab::hal {

/// The running executable, symlinks resolved; empty when /proc is not mounted.
std::filesystem::path executable_path();

}  // namespace gazestab::hal
