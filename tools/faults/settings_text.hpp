// A settings file for a test or soak run: config/gazestab.toml with some keys replaced, so the
// run's settings stay in step with the documented file.
#pragma once

#include <string>
#include <vector>

namespace gazestab::faults {

struct Override {
  std::string section;
  std::string key;
  std::string value;  ///< TOML, quotes included for strings
};

/// A TOML string (GCC 12 warns falsely, -Wrestrict, on "\"" + s + "\"").
std::string toml_string(const std::string& s);

/// `base` (settings file text) with each override's key replaced in place and marked
/// `# <tag>`; every override must replace an existing key: those that do not are named in
/// `missing` ("section.key").
std::string override_settings(const std::string& base, const std::vector<Override>& overrides, const std::string& tag,
                              std::vector<std::string>& missing);

}  // namespace gazestab::faults
