// The whole of a text file (tests only).
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace gazestab::test {

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace gazestab::test
