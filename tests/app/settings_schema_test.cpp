// The settings schema against the shipped files: config/gazestab.toml must be exactly the
// reference the schema renders for it (every key present, in order, with the table's
// description, unit, range and default), and the schema's own rules hold.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "app/settings_schema.hpp"
#include "common/read_text.hpp"

namespace gazestab::app::schema {
namespace {

const std::filesystem::path kConfig = std::filesystem::path(GAZESTAB_SOURCE_DIR) / "config";

using test::read_text;

/// The first differing line of two texts, for a readable failure.
std::string first_difference(const std::string& a, const std::string& b) {
  std::istringstream sa(a), sb(b);
  std::string la, lb;
  for (int line = 1;; ++line) {
    const bool ga = static_cast<bool>(std::getline(sa, la));
    const bool gb = static_cast<bool>(std::getline(sb, lb));
    if (!ga && !gb) return "";
    if (!ga || !gb || la != lb) {
      return "line " + std::to_string(line) + ":\n  file:   " + (ga ? la : "<end>") +
             "\n  schema: " + (gb ? lb : "<end>");
    }
  }
}

TEST(SettingsSchema, TheShippedRobotFileIsTheSchemasReferenceForItself) {
  const auto file = kConfig / "gazestab.toml";
  const std::string shipped = read_text(file);
  const std::string rendered = render_settings_file(file);
  EXPECT_EQ(shipped, rendered)
      << "config/gazestab.toml and the settings schema disagree at " << first_difference(shipped, rendered)
      << "\nregenerate: gazestab config-reference config/gazestab.toml > new && mv new config/gazestab.toml";
}

TEST(SettingsSchema, TheReferenceShowsAMissingKeyAndAChangedComment) {
  // What the test above catches: a key left out, a comment edited in the file only.
  const auto dir = std::filesystem::temp_directory_path() / ("gazestab-schema-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "robots");
  std::filesystem::copy_file(kConfig / "robots/icub-v2.toml", dir / "robots/icub-v2.toml",
                             std::filesystem::copy_options::overwrite_existing);
  std::string text = read_text(kConfig / "gazestab.toml");
  text.erase(text.find("retries = 3"), text.find('\n', text.find("retries = 3")) + 1 - text.find("retries = 3"));
  text.replace(text.find("# per configuration attempt"), 27, "# per attempt");
  std::ofstream(dir / "s.toml") << text;
  const std::string rendered = render_settings_file(dir / "s.toml");
  std::filesystem::remove_all(dir);
  EXPECT_NE(rendered, text);
  EXPECT_NE(rendered.find("# retries = (missing: required)"), std::string::npos);
  EXPECT_NE(rendered.find("# per configuration attempt [ms, 10..5000]"), std::string::npos);
}

TEST(SettingsSchema, KeysAreUniqueAndEveryRowIsComplete) {
  for (const Section& section : sections()) {
    std::set<std::string_view> keys;
    for (const Row& row : section.rows) {
      SCOPED_TRACE(std::string(section.name) + "." + std::string(row.key));
      EXPECT_TRUE(keys.insert(row.key).second);
      EXPECT_NE(row.set, nullptr);
      EXPECT_FALSE(row.description.empty());
      if (row.type == Type::number) {
        EXPECT_LE(row.min, row.max);
      }
      if (row.type == Type::integer) {
        EXPECT_LE(row.imin, row.imax);
      }
      if (row.type == Type::choice) {
        EXPECT_GE(row.choices.size(), 2u);
      }
      if (row.type == Type::boolean) {
        EXPECT_FALSE(row.required);
      }  // every flag has a default
    }
  }
}

TEST(SettingsSchema, AUnitSuffixAndTheUnitColumnAgree) {
  const std::vector<std::pair<std::string_view, std::string_view>> suffixes{
      {"_deg_s2", "deg/s^2"}, {"_deg_s", "deg/s"}, {"_deg", "deg"},
      {"_hz", "Hz"},          {"_ms", "ms"},       {"_s", "s"}};
  for (const Section& section : sections()) {
    for (const Row& row : section.rows) {
      if (row.type != Type::number && row.type != Type::integer) continue;
      for (const auto& [suffix, unit] : suffixes) {
        if (row.key.ends_with(suffix)) {
          EXPECT_EQ(row.unit, unit) << section.name << "." << row.key;
          break;
        }
      }
    }
  }
}

TEST(SettingsSchema, TheReferenceListsEveryKeyWithItsRangeAndDefault) {
  const std::string ref = render_reference();
  for (const Section& section : sections()) {
    for (const Row& row : section.rows) {
      EXPECT_NE(ref.find("| `" + std::string(row.key) + "` |"), std::string::npos) << row.key;
    }
  }
  EXPECT_NE(ref.find("| `rate_hz` | number | Hz | 10..4000 | required |"), std::string::npos);
  EXPECT_NE(ref.find("| `lock_memory` | boolean |  |  | true |"), std::string::npos);
  EXPECT_NE(ref.find("none \\| kff \\| ifb \\| fused"), std::string::npos);
}

}  // namespace
}  // namespace gazestab::app::schema
