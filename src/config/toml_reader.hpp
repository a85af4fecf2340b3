// Strict typed access to a TOML table: every key a caller reads is marked, and done() refuses
// any key nobody read, so a misspelled key can never pass silently. Start-up only.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <string_view>
#include <toml++/toml.h>
#include <vector>

#include "config/config_error.hpp"

namespace gazestab::config {

/// Parses `file`; a syntax error becomes a ConfigError with the line and column.
toml::table parse_file(const std::filesystem::path& file);

class TableReader {
 public:
  /// `prefix` is the dotted path of `table` inside the file ("" for the root).
  TableReader(const toml::table& table, std::string file, std::string prefix);

  double number(std::string_view key, double min, double max);
  double number_or(std::string_view key, double fallback, double min, double max);
  std::int64_t integer(std::string_view key, std::int64_t min, std::int64_t max);
  std::int64_t integer_or(std::string_view key, std::int64_t fallback, std::int64_t min,
                          std::int64_t max);
  bool boolean_or(std::string_view key, bool fallback);
  std::string string(std::string_view key);
  std::string string_or(std::string_view key, std::string fallback);
  /// One of `choices`; the refusal lists them.
  std::string choice(std::string_view key, const std::vector<std::string>& choices);
  std::string choice_or(std::string_view key, std::string fallback,
                        const std::vector<std::string>& choices);
  std::vector<std::string> strings(std::string_view key, std::size_t count);
  /// A homogeneous rigid transform: 4 rows of 4 numbers, orthonormal rotation, last row 0 0 0 1.
  Eigen::Matrix4d transform(std::string_view key);
  TableReader table(std::string_view key);
  bool has(std::string_view key) const;
  /// An array of exactly `count` tables (count 0 = any number >= 1).
  std::vector<TableReader> tables(std::string_view key, std::size_t count);

  /// Refuses every key of the table that was not read.
  void done() const;

  [[noreturn]] void fail(std::string_view key, const std::string& reason) const;
  std::string path_of(std::string_view key) const;
  const std::string& file() const { return file_; }

 private:
  const toml::node& require(std::string_view key);
  const toml::node* find(std::string_view key);
  double as_number(std::string_view key, const toml::node& node) const;
  void check_range(std::string_view key, double value, double min, double max) const;

  const toml::table* table_;
  std::string file_;
  std::string prefix_;
  std::set<std::string, std::less<>> read_;
};

}  // namespace gazestab::config
