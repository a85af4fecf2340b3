#include "config/toml_reader.hpp"

#include <Eigen/LU>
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

TableReader::TableReader(const toml::table& table, std::string file, std::string prefix)
    : table_(&table), file_(std::move(file)), prefix_(std::move(prefix)) {}

std::string TableReader::path_of(std::string_view key) const {
  return prefix_.empty() ? std::string(key) : fmt::format("{}.{}", prefix_, key);
}

void TableReader::fail(std::string_view key, const std::string& reason) const {
  throw ConfigError(file_, path_of(key), reason);
}

bool TableReader::has(std::string_view key) const { return table_->contains(key); }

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

void TableReader::done() const {
  for (const auto& [key, node] : *table_) {
    if (read_.find(key.str()) == read_.end()) fail(key.str(), "unknown key");
  }
}

}  // namespace gazestab::config
