// Strict typed access to a TOML table: refuse_unknown() refuses, before anything is read, every
// key outside the table's known ones, so a misspelled key can never pass silently. Start-up only.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <toml++/toml.h>
#include <vector>

#include "config/config_error.hpp"

namespace gazestab::config {

/// Parses `file`; a syntax error becomes a ConfigError with the line and column. The bytes are
/// screened first (screen_toml_text).
toml::table parse_file(const std::filesystem::path& file);

/// parse_file on `text` read from `file` (named in refusals and kept as the nodes' source).
toml::table parse_text(std::string_view text, const std::string& file);

/// What toml++ is given for `text`: the same TOML in ASCII alone, since Debian's toml++ 3.3 has
/// undefined behaviour on some non-ASCII characters. A comment's non-ASCII characters become '?',
/// a string's their \u or \U escapes, and a literal string the basic string of the same value.
/// Refuses (ConfigError naming `file` and the line) malformed UTF-8, non-ASCII outside comments
/// and strings, a backslash before a non-ASCII character, and the two ASCII inputs that also take
/// toml++ 3.3 into undefined behaviour. Lines are kept; toml++'s columns count its ASCII text.
std::string screen_toml_text(std::string_view text, const std::string& file);

/// Parses `file` and, when its root has `include = "BASE"` (a path relative to `file`), the base
/// first (recursively): the result is the base with `file`'s keys laid over it, table by table
/// (a key of the overlay replaces the base's; a table present in both is merged key by key;
/// arrays are replaced whole). The `include` key itself is removed. Every node keeps the source
/// (file, line) it was parsed from, so refusals name the file where the key is written.
/// Refuses a missing base, a non-string include and an include cycle (ConfigError naming the
/// including file and the chain).
toml::table parse_file_with_includes(const std::filesystem::path& file);

/// The known key closest to `key` (edit distance <= 2, or one a prefix of the other), or "".
std::string closest_key(std::string_view key, const std::vector<std::string_view>& known);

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
  /// `key` is present and a string (a key that takes a number or a word).
  bool is_string(std::string_view key) const;
  /// An array of exactly `count` tables (count 0 = any number >= 1).
  std::vector<TableReader> tables(std::string_view key, std::size_t count);

  /// Refuses the first key of the table that is not in `known`, naming it and the closest known
  /// key: "unknown key 'rate_hx' (did you mean 'rate_hz'?)". Call before reading, so a typo is
  /// reported as itself and not as the key it was meant to be, missing.
  void refuse_unknown(const std::vector<std::string_view>& known) const;

  /// ConfigError for `key`: the file and line where the key is written when it is in the table
  /// (with include, possibly a base file), else this reader's file and no line.
  [[noreturn]] void fail(std::string_view key, const std::string& reason) const;
  std::string path_of(std::string_view key) const;
  const std::string& file() const { return file_; }
  /// The file `key` was read from (with include, possibly a base file); file() when absent.
  std::filesystem::path source_file(std::string_view key) const;

 private:
  const toml::node& require(std::string_view key);
  double as_number(std::string_view key, const toml::node& node) const;
  void check_range(std::string_view key, double value, double min, double max) const;

  const toml::table* table_;
  std::string file_;
  std::string prefix_;
};

}  // namespace gazestab::config
