// Where the settings are when none is named: relative to the running executable, so one binary
// serves every install prefix and the build tree alike (no path of the build in an installed
// binary). <prefix>/bin/gazestab reads <prefix>/etc/gazestab/, except that prefix /usr reads
// /etc/gazestab/ (the FHS rule GNUInstallDirs applies to CMAKE_INSTALL_FULL_SYSCONFDIR; the install
// rules, cmake/Install.cmake, place the files by the same rule). The build tree has the same
// shape: CMake writes build/etc/gazestab/gazestab.toml and sim.toml, each including the source
// tree's config/sim.toml, so the uninstalled daemon still runs the simulated head by default.
#pragma once

#include <filesystem>
#include <string_view>

namespace gazestab::app {

/// The settings directory of a program installed as `executable`.
std::filesystem::path settings_dir_of(const std::filesystem::path& executable);
/// settings_dir_of(the running executable) / `name` ("gazestab.toml", "sim.toml").
std::filesystem::path default_settings_file(std::string_view name);
/// The robot description `robot` (a settings value) names: relative to `settings_file` (the file
/// that names it) when that exists, else relative to the installed settings directory (its
/// robots/ holds the shipped descriptions).
std::filesystem::path robot_description_file(const std::filesystem::path& settings_file, std::string_view robot);

}  // namespace gazestab::app
