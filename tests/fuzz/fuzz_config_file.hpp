// For the config fuzzers: each input becomes a file in a private directory beside the project's
// config files (robots/ and gazestab.toml linked in, so a settings file's `robot` and `include`
// keys find what they name), since the loaders read files. A ConfigError is the expected refusal;
// any other exception escapes and is a finding.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace gazestab::fuzz {

/// The private directory, removed at exit.
class ConfigDir {
 public:
  ConfigDir() {
    std::string name = (std::filesystem::temp_directory_path() / "gazestab-fuzz-XXXXXX").string();
    if (::mkdtemp(name.data()) == nullptr) std::abort();
    path_ = name;
    const std::filesystem::path config = GAZESTAB_SOURCE_DIR "/config";
    std::filesystem::create_directory_symlink(config / "robots", path_ / "robots");
    std::filesystem::create_symlink(config / "gazestab.toml", path_ / "gazestab.toml");
  }
  ~ConfigDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ConfigDir(const ConfigDir&) = delete;
  ConfigDir& operator=(const ConfigDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline const std::filesystem::path& config_dir() {
  static const ConfigDir dir;
  return dir.path();
}

/// Writes the input as `name` in config_dir() and returns its path.
inline std::filesystem::path write_input(const std::uint8_t* data, std::size_t size,
                                         const char* name) {
  const std::filesystem::path file = config_dir() / name;
  std::ofstream(file, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return file;
}

}  // namespace gazestab::fuzz
