// libFuzzer: the settings loader (app::load_settings: the TOML screen, toml++, includes, the
// schema's refusals, the robot description it names) on arbitrary file contents.
#include "app/settings.hpp"
#include "config/config_error.hpp"
#include "fuzz_config_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)gazestab::app::load_settings(gazestab::fuzz::write_input(data, size, "input.toml"));
  } catch (const gazestab::ConfigError&) {
  }
  return 0;
}
