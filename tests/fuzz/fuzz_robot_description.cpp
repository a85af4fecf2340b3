// libFuzzer: the robot description loader (load_robot_description: the TOML screen,
// toml++, the description's refusals) on arbitrary file contents.
#include "config/config_error.hpp"
#include "config/robot_loader.hpp"
#include "fuzz_config_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)gazestab::load_robot_description(
        gazestab::fuzz::write_input(data, size, "robot.toml"));
  } catch (const gazestab::ConfigError&) {
  }
  return 0;
}
