#include "app/settings_paths.hpp"

#include <system_error>

#include "os/executable.hpp"

namespace gazestab::app {

std::filesystem::path settings_dir_of(const std::filesystem::path& executable) {
  const auto prefix = executable.parent_path().parent_path();
  return (prefix == "/usr" ? std::filesystem::path("/etc") : prefix / "etc") / "gazestab";
}

std::filesystem::path default_settings_file(std::string_view name) {
  return settings_dir_of(hal::executable_path()) / name;
}

std::filesystem::path robot_description_file(const std::filesystem::path& settings_file, std::string_view robot) {
  const auto beside = settings_file.parent_path() / robot;
  std::error_code error;
  if (std::filesystem::exists(beside, error)) return beside;
  const auto installed = settings_dir_of(hal::executable_path()) / robot;
  return std::filesystem::exists(installed, error) ? installed : beside;
}

}  // namespace gazestab::app
