#include "settings_text.hpp"

#include <sstream>

namespace gazestab::faults {

std::string toml_string(const std::string& s) {
  std::string q(1, '"');
  q.append(s).push_back('"');
  return q;
}

std::string override_settings(const std::string& base, const std::vector<Override>& overrides, const std::string& tag,
                              std::vector<std::string>& missing) {
  std::vector<bool> used(overrides.size(), false);
  std::istringstream in(base);
  std::string out, section;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] == '[') {
      section = line.substr(1, line.find(']') - 1);
    } else if (const auto eq = line.find('='); !line.empty() && line[0] != '#' && eq != std::string::npos) {
      std::string key = line.substr(0, eq);
      key.erase(key.find_last_not_of(' ') + 1);
      for (std::size_t i = 0; i < overrides.size(); ++i) {
        if (overrides[i].section == section && overrides[i].key == key) {
          line = key + " = " + overrides[i].value + "  # " + tag;
          used[i] = true;
        }
      }
    }
    out += line + "\n";
  }
  for (std::size_t i = 0; i < overrides.size(); ++i) {
    if (!used[i]) missing.push_back(overrides[i].section + "." + overrides[i].key);
  }
  return out;
}

}  // namespace gazestab::faults
