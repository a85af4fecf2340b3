#pragma once

#include <string>

#include "common/input_error.hpp"

namespace gazestab {

/// A configuration refused at start: which file, which key, and why; the line of the key when
/// the file gives it (0 = no line: a missing key, or a whole-file refusal). "FILE:LINE: KEY:
/// REASON", without "KEY: " for a refusal of the whole file (key "").
class ConfigError : public InputError {
 public:
  ConfigError(std::string file, std::string key, std::string reason, int line = 0)
      : InputError((line > 0 ? file + ":" + std::to_string(line) : file) + ": " +
                   (key.empty() ? "" : key + ": ") + reason),
        file_(std::move(file)), key_(std::move(key)), reason_(std::move(reason)), line_(line) {}
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }
  const std::string& reason() const { return reason_; }
  int line() const { return line_; }

 private:
  std::string file_, key_, reason_;
  int line_ = 0;
};

}  // namespace gazestab
