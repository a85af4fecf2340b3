#include "config/toml_reader.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <sstream>

namespace gazestab::config {

toml::table parse_file(const std::filesystem::path& file) {
  try {
    return toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    throw ConfigError(file.string(), fmt::format("line {} column {}", where.line, where.column),
                      std::string(e.description()));
  }
}

namespace {

void merge_into(toml::table& base, toml::table&& overlay) {
  for (auto&& [key, node] : overlay) {
    toml::node* existing = base.get(key.str());
    if (existing != nullptr && existing->is_table() && node.is_table()) {
      merge_into(*existing->as_table(), std::move(*node.as_table()));
    } else {
      base.insert_or_assign(key, std::move(node));  // moved: keeps its source region
    }
  }
}

toml::table parse_chain(const std::filesystem::path& file,
                        std::vector<std::filesystem::path>& chain) {
  toml::table table = parse_file(file);
  const toml::node* include = table.get("include");
  if (include == nullptr) return table;
  const int line = static_cast<int>(include->source().begin.line);
  const auto name = include->value_exact<std::string>();
  if (!name || name->empty()) {
    throw ConfigError(file.string(), "include", "expected the path of the base file (a string)",
                      line);
  }
  const std::filesystem::path base = file.parent_path() / *name;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(base, ec)) {
    throw ConfigError(file.string(), "include",
                      fmt::format("cannot read the base file {}", base.string()), line);
  }
  const auto id = std::filesystem::weakly_canonical(base, ec);
  for (const auto& seen : chain) {
    if (seen == id) {
      std::string cycle;
      for (const auto& f : chain) cycle += f.filename().string() + " -> ";
      throw ConfigError(file.string(), "include",
                        fmt::format("include cycle: {}{}", cycle, base.filename().string()), line);
    }
  }
  chain.push_back(id);
  toml::table merged = parse_chain(base, chain);
  chain.pop_back();
  table.erase("include");
  merge_into(merged, std::move(table));
  return merged;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0u : 1u)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace

toml::table parse_file_with_includes(const std::filesystem::path& file) {
  std::error_code ec;
  std::vector<std::filesystem::path> chain{std::filesystem::weakly_canonical(file, ec)};
  return parse_chain(file, chain);
}

std::string closest_key(std::string_view key, const std::vector<std::string_view>& known) {
  std::string best;
  std::size_t best_distance = 3;
  for (const std::string_view k : known) {
    std::size_t d = edit_distance(key, k);
    if (d > 2 && (k.starts_with(key) || key.starts_with(k))) d = 2;
    if (d < best_distance) {
      best_distance = d;
      best = std::string(k);
    }
  }
  return best;
}

TableReader::TableReader(const toml::table& table, std::string file, std::string prefix)
    : table_(&table), file_(std::move(file)), prefix_(std::move(prefix)) {}

std::string TableReader::path_of(std::string_view key) const {
  return prefix_.empty() ? std::string(key) : fmt::format("{}.{}", prefix_, key);
}

void TableReader::fail(std::string_view key, const std::string& reason) const {
  const toml::node* node = table_->get(key);
  if (node != nullptr && node->source().path != nullptr) {
    throw ConfigError(*node->source().path, path_of(key), reason,
                      static_cast<int>(node->source().begin.line));
  }
  throw ConfigError(file_, path_of(key), reason);
}

std::filesystem::path TableReader::source_file(std::string_view key) const {
  const toml::node* node = table_->get(key);
  if (node != nullptr && node->source().path != nullptr) return *node->source().path;
  return file_;
}

bool TableReader::has(std::string_view key) const { return table_->contains(key); }

bool TableReader::is_string(std::string_view key) const {
  const toml::node* node = table_->get(key);
  return node != nullptr && node->is_string();
}

const toml::node* TableReader::find(std::string_view key) {
  const toml::node* node = table_->get(key);
  if (node != nullptr) read_.emplace(key);
  return node;
}

const toml::node& TableReader::require(std::string_view key) {
  const toml::node* node = find(key);
  if (node == nullptr) fail(key, "missing (required key)");
  return *node;
}

double TableReader::as_number(std::string_view key, const toml::node& node) const {
  if (auto v = node.value_exact<double>()) return *v;
  if (auto i = node.value_exact<std::int64_t>()) return static_cast<double>(*i);
  std::ostringstream type;
  type << node.type();
  fail(key, "expected a number, got " + type.str());
}

void TableReader::check_range(std::string_view key, double value, double min, double max) const {
  if (!std::isfinite(value) || value < min || value > max) {
    fail(key, fmt::format("{} is out of range [{}, {}]", value, min, max));
  }
}

double TableReader::number(std::string_view key, double min, double max) {
  const double value = as_number(key, require(key));
  check_range(key, value, min, max);
  return value;
}

double TableReader::number_or(std::string_view key, double fallback, double min, double max) {
  return has(key) ? number(key, min, max) : fallback;
}

std::int64_t TableReader::integer(std::string_view key, std::int64_t min, std::int64_t max) {
  const toml::node& node = require(key);
  const auto value = node.value_exact<std::int64_t>();
  if (!value) fail(key, "expected an integer");
  if (*value < min || *value > max) {
    fail(key, fmt::format("{} is out of range [{}, {}]", *value, min, max));
  }
  return *value;
}

std::int64_t TableReader::integer_or(std::string_view key, std::int64_t fallback,
                                     std::int64_t min, std::int64_t max) {
  return has(key) ? integer(key, min, max) : fallback;
}

bool TableReader::boolean_or(std::string_view key, bool fallback) {
  if (!has(key)) return fallback;
  const auto value = require(key).value_exact<bool>();
  if (!value) fail(key, "expected true or false");
  return *value;
}

std::string TableReader::string(std::string_view key) {
  const auto value = require(key).value_exact<std::string>();
  if (!value) fail(key, "expected a string");
  return *value;
}

std::string TableReader::string_or(std::string_view key, std::string fallback) {
  return has(key) ? string(key) : fallback;
}

std::string TableReader::choice(std::string_view key, const std::vector<std::string>& choices) {
  std::string value = string(key);
  for (const auto& c : choices) {
    if (c == value) return value;
  }
  fail(key, fmt::format("'{}' is not one of: {}", value, fmt::join(choices, ", ")));
}

std::string TableReader::choice_or(std::string_view key, std::string fallback,
                                   const std::vector<std::string>& choices) {
  return has(key) ? choice(key, choices) : fallback;
}

std::vector<std::string> TableReader::strings(std::string_view key, std::size_t count) {
  const toml::array* array = require(key).as_array();
  if (array == nullptr) fail(key, "expected an array of strings");
  if (array->size() != count) {
    fail(key, fmt::format("expected {} entries, got {}", count, array->size()));
  }
  std::vector<std::string> out;
  for (const auto& node : *array) {
    const auto value = node.value_exact<std::string>();
    if (!value) fail(key, "expected an array of strings");
    out.push_back(*value);
  }
  return out;
}

Eigen::Matrix4d TableReader::transform(std::string_view key) {
  const toml::array* rows = require(key).as_array();
  if (rows == nullptr || rows->size() != 4) fail(key, "expected 4 rows of 4 numbers");
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r) {
    const toml::array* row = (*rows)[static_cast<std::size_t>(r)].as_array();
    if (row == nullptr || row->size() != 4) fail(key, "expected 4 rows of 4 numbers");
    for (int c = 0; c < 4; ++c) T(r, c) = as_number(key, (*row)[static_cast<std::size_t>(c)]);
  }
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  if (!T.allFinite() || (R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-9 ||
      R.determinant() < 0.0 || !T.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1))) {
    fail(key, "not a rigid transform (rotation must be orthonormal, last row 0 0 0 1)");
  }
  return T;
}

TableReader TableReader::table(std::string_view key) {
  const toml::table* sub = require(key).as_table();
  if (sub == nullptr) fail(key, "expected a table");
  return TableReader(*sub, file_, path_of(key));
}

std::vector<TableReader> TableReader::tables(std::string_view key, std::size_t count) {
  const toml::array* array = require(key).as_array();
  if (array == nullptr || array->empty()) fail(key, "expected an array of tables");
  if (count != 0 && array->size() != count) {
    fail(key, fmt::format("expected {} entries, got {}", count, array->size()));
  }
  std::vector<TableReader> out;
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::table* sub = (*array)[i].as_table();
    if (sub == nullptr) fail(key, fmt::format("entry {} is not a table", i));
    out.emplace_back(*sub, file_, fmt::format("{}[{}]", path_of(key), i));
  }
  return out;
}

namespace {
std::string unknown_key(std::string_view key, const std::string& suggestion) {
  return suggestion.empty() ? fmt::format("unknown key '{}'", key)
                            : fmt::format("unknown key '{}' (did you mean '{}'?)", key, suggestion);
}
}  // namespace

void TableReader::done() const {
  for (const auto& [key, node] : *table_) {
    if (read_.find(key.str()) == read_.end()) {
      const std::vector<std::string_view> known(read_.begin(), read_.end());
      fail(key.str(), unknown_key(key.str(), closest_key(key.str(), known)));
    }
  }
}

void TableReader::refuse_unknown(const std::vector<std::string_view>& known) const {
  for (const auto& [key, node] : *table_) {
    if (std::find(known.begin(), known.end(), key.str()) == known.end()) {
      fail(key.str(), unknown_key(key.str(), closest_key(key.str(), known)));
    }
  }
}

}  // namespace gazestab::config
