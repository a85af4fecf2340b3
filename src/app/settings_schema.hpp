// The settings schema: one table per section of the settings file, one row per key. The rows
// drive the loader (load_settings: types, ranges, defaults, refusals naming file, line and key),
// the reference comments of config/gazestab.toml (`gazestab config-reference FILE` writes them;
// tests/app/settings_schema_test.cpp fails when the shipped file and the table disagree) and the
// reference table of every key (`gazestab config-reference`).
//
// A row: key, type, unit, range, default (or required), one-line description, and the setter
// that stores the value in Settings (converting units). Units rule: the unit column is the unit
// of the number as written in the file, the one truth; a key's suffix names it when the key has
// one (_hz Hz, _ms ms, _s s, _deg deg, _deg_s deg/s, _deg_s2 deg/s^2: tests check suffix and
// column agree), keys without a suffix have their unit in this column only. Existing keys keep
// their names (so `model_sensing_latency_ms` and `model_torso_time_constant_s` differ in unit
// on purpose). The setter is the only place a unit is converted (deg -> rad, ms -> ns or s).
// Enum keys take their names from the enum's name array beside the enum (kSourceNames, ...).
// Start-up only.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <toml++/toml.h>
#include <vector>

#include "app/settings.hpp"

namespace gazestab::app::schema {

enum class Type : std::uint8_t { number, integer, boolean, string, choice };
/// How an integer is written in the reference (hex4: 0x0002).
enum class Format : std::uint8_t { decimal, hex4, hex8 };

/// A value as read from the file (or a row's default), before the setter converts it.
struct Value {
  double number = 0.0;
  std::int64_t integer = 0;
  bool boolean = false;
  std::string text;                  ///< string; the word of a number row that took one
  std::size_t choice = 0;            ///< index into Row::choices
  std::filesystem::path origin;      ///< the file the value was written in ("" for a default)
};

using Setter = void (*)(Settings&, const Value&);

struct Row {
  std::string_view key;
  Type type = Type::number;
  std::string_view unit;             ///< "" = dimensionless (or not a quantity)
  double min = 0.0, max = 0.0;       ///< number range, inclusive
  std::int64_t imin = 0, imax = 0;   ///< integer range, inclusive
  /// choice: the names; number: words accepted instead of a number (Value::text holds the word)
  std::span<const std::string_view> choices{};
  bool required = true;
  Value fallback{};                  ///< the default of an optional row
  std::string_view description;
  Setter set = nullptr;
  Format format = Format::decimal;
  std::string_view note{};           ///< comment lines printed before the row in the reference
};

struct Section {
  std::string_view name;             ///< "" = the root of the file; "sim.plant" = [plant] in [sim]
  std::string_view description;      ///< comment line(s) printed above the section
  std::vector<Row> rows;
  /// Only with transport = "sim" ([sim]); refused otherwise.
  bool sim_only = false;
};

/// Every section in file order: root, loop, can, imu, estimation, stabilization, log, control, sim,
/// sim.plant.
const std::vector<Section>& sections();

/// The table of section `name` in `root` ("" = root itself, "sim.plant" = root.sim.plant), or
/// nullptr when the file has none.
const toml::table* find_section(const toml::table& root, std::string_view name);

/// "Hz, 10..2000", "none | kff | ifb | fused", "optional, default true", ...: the bracket of a
/// row's reference comment.
std::string row_summary(const Row& row);

/// `file` (resolved through include) rewritten with the reference comments: its leading comment
/// block, then every section and key in schema order, each value as the file gives it (or the
/// default of an optional key it leaves out), each key's description and summary. The shipped
/// config/gazestab.toml is exactly this output for itself.
std::string render_settings_file(const std::filesystem::path& file);

/// The reference of every key (Markdown, one table per section).
std::string render_reference();

}  // namespace gazestab::app::schema
