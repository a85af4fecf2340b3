// parse_file_with_includes (the overlay of one settings file on another), the line and file of a
// refusal, and the closest-key suggestion for unknown keys.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "config/config_error.hpp"
#include "config/toml_reader.hpp"

namespace gazestab::config {
namespace {

/// A fresh directory per test, removed at the end.
struct IncludeTest : ::testing::Test {
  std::filesystem::path dir = std::filesystem::temp_directory_path() /
                              ("gazestab-include-" + std::to_string(::getpid()) + "-" +
                               ::testing::UnitTest::GetInstance()->current_test_info()->name());
  IncludeTest() { std::filesystem::create_directories(dir); }
  ~IncludeTest() override { std::filesystem::remove_all(dir); }
  std::filesystem::path write(const std::string& name, const std::string& text) const {
    std::filesystem::create_directories((dir / name).parent_path());
    std::ofstream(dir / name) << text;
    return dir / name;
  }
  ConfigError refusal(const std::filesystem::path& file) const {
    try {
      parse_file_with_includes(file);
    } catch (const ConfigError& e) {
      return e;
    }
    ADD_FAILURE() << "accepted " << file;
    return ConfigError("", "", "");
  }
};

TEST_F(IncludeTest, OverlayKeysReplaceTheBaseTableByTable) {
  write("base.toml", "a = 1\nb = \"x\"\n[t]\nk = 1.5\nm = [1, 2]\n[u]\nz = true\n");
  const auto top = write("top.toml", "include = \"base.toml\"\nb = \"y\"\n[t]\nm = [3]\nn = 2\n");
  const toml::table t = parse_file_with_includes(top);
  EXPECT_FALSE(t.contains("include"));
  EXPECT_EQ(t["a"].value<std::int64_t>(), 1);
  EXPECT_EQ(t["b"].value<std::string>(), "y");
  EXPECT_EQ(t["t"]["k"].value<double>(), 1.5);                 // kept from the base
  EXPECT_EQ(t["t"]["n"].value<std::int64_t>(), 2);             // added by the overlay
  ASSERT_NE(t["t"]["m"].as_array(), nullptr);
  EXPECT_EQ(t["t"]["m"].as_array()->size(), 1u);               // arrays replaced whole
  EXPECT_EQ(t["u"]["z"].value<bool>(), true);
}

TEST_F(IncludeTest, ARefusalNamesTheFileAndLineWhereTheKeyIsWritten) {
  const auto base = write("base.toml", "# base\n[t]\nfrom_base = \"text\"\n");
  const auto top = write("top.toml", "include = \"base.toml\"\n\n[t]\nfrom_top = \"text\"\n");
  const toml::table t = parse_file_with_includes(top);
  TableReader root(t, top.string(), "");
  TableReader sub = root.table("t");
  try {
    sub.number("from_base", 0, 1);
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), base.string());
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.key(), "t.from_base");
  }
  try {
    sub.number("from_top", 0, 1);
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), top.string());
    EXPECT_EQ(e.line(), 4);
    EXPECT_NE(std::string(e.what()).find(top.string() + ":4: t.from_top"), std::string::npos) << e.what();
  }
  EXPECT_EQ(sub.source_file("from_base"), base);
}

TEST_F(IncludeTest, PathsAreRelativeToTheIncludingFileAndChainsWork) {
  write("a/base.toml", "x = 1\ny = 1\nz = 1\n");
  write("a/b/mid.toml", "include = \"../base.toml\"\ny = 2\n");
  const auto top = write("top.toml", "include = \"a/b/mid.toml\"\nz = 3\n");
  const toml::table t = parse_file_with_includes(top);
  EXPECT_EQ(t["x"].value<std::int64_t>(), 1);
  EXPECT_EQ(t["y"].value<std::int64_t>(), 2);
  EXPECT_EQ(t["z"].value<std::int64_t>(), 3);
}

TEST_F(IncludeTest, RefusesAMissingBaseNamingTheIncludingFile) {
  const auto top = write("top.toml", "# a comment\ninclude = \"nowhere.toml\"\n");
  const ConfigError e = refusal(top);
  EXPECT_EQ(e.file(), top.string());
  EXPECT_EQ(e.key(), "include");
  EXPECT_EQ(e.line(), 2);
  EXPECT_NE(e.reason().find("nowhere.toml"), std::string::npos) << e.reason();
}

TEST_F(IncludeTest, RefusesACycle) {
  write("a.toml", "include = \"b.toml\"\n");
  write("b.toml", "include = \"a.toml\"\n");
  const ConfigError e = refusal(dir / "a.toml");
  EXPECT_EQ(e.key(), "include");
  EXPECT_EQ(e.file(), (dir / "b.toml").string());
  EXPECT_NE(e.reason().find("include cycle: a.toml -> b.toml -> a.toml"), std::string::npos) << e.reason();
  const ConfigError self = refusal(write("self.toml", "include = \"self.toml\"\n"));
  EXPECT_NE(self.reason().find("include cycle"), std::string::npos) << self.reason();
}

TEST_F(IncludeTest, RefusesANonStringInclude) {
  const ConfigError e = refusal(write("top.toml", "include = 3\n"));
  EXPECT_EQ(e.key(), "include");
  EXPECT_EQ(e.line(), 1);
}

TEST_F(IncludeTest, ASyntaxErrorInTheBaseNamesTheBase) {
  const auto base = write("base.toml", "x = = 1\n");
  const ConfigError e = refusal(write("top.toml", "include = \"base.toml\"\n"));
  EXPECT_EQ(e.file(), base.string());
}

TEST(ClosestKey, SuggestsTheNearestKnownKey) {
  const std::vector<std::string_view> known{"rate_hz", "command_divider", "priority", "cpu"};
  EXPECT_EQ(closest_key("rate_hx", known), "rate_hz");
  EXPECT_EQ(closest_key("rate", known), "rate_hz");            // a prefix
  EXPECT_EQ(closest_key("priorty", known), "priority");
  EXPECT_EQ(closest_key("cpus", known), "cpu");
  EXPECT_EQ(closest_key("lock_memory", known), "");            // nothing close
}

TEST_F(IncludeTest, AnUnknownKeyIsNamedWithASuggestionAndItsLine) {
  const auto file = write("s.toml", "[loop]\nrate_hx = 100.0\n");
  const toml::table t = parse_file_with_includes(file);
  TableReader root(t, file.string(), "");
  try {
    root.table("loop").refuse_unknown({"rate_hz", "cpu"});
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "loop.rate_hx");
    EXPECT_EQ(e.reason(), "unknown key 'rate_hx' (did you mean 'rate_hz'?)");
    EXPECT_EQ(e.line(), 2);
  }
}

}  // namespace
}  // namespace gazestab::config
