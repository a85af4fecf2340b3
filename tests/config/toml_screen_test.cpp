// The screen in front of toml++ (config::screen_toml_text): the inputs that take Debian's toml++
// 3.3 into undefined behaviour (each one reached TOML_UNREACHABLE in a UBSan build of toml++'s
// parser) are refused naming the file and line before toml++ sees them; non-ASCII in comments and
// strings, where toml++ is safe, is still read. tools/sanitize.sh runs these under ASan+UBSan with
// toml++ compiled in (GAZESTAB_TOML_FROM_SOURCE), so a screen that lets one through fails there.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "config/config_error.hpp"
#include "config/toml_reader.hpp"

namespace gazestab::config {
namespace {

ConfigError refusal(const std::string& text) {
  try {
    parse_text(text, "screen.toml");
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << text;
  return ConfigError("", "", "");
}

TEST(TomlScreen, RefusesTheMultiLineStringOfTomlplusplusIssue190) {
  // marzer/tomlplusplus#190: a line-ending backslash, then U+00A7 first on the next line.
  const ConfigError e = refusal("s = \"\"\"\\\n\xC2\xA7\"\"\"\n");
  EXPECT_EQ(e.file(), "screen.toml");
  EXPECT_EQ(e.key(), "line 2");
  EXPECT_NE(e.reason().find("after a line-ending backslash"), std::string::npos) << e.what();
}

TEST(TomlScreen, RefusesANonAsciiCharacterAtTheStartOfALine) {
  const ConfigError first = refusal("\xC2\xA7 = 1\n");
  EXPECT_EQ(first.key(), "line 1");
  const ConfigError e = refusal("a = 1\n# fine\n\xC3\xA9\n");
  EXPECT_EQ(e.key(), "line 3");
  EXPECT_NE(e.reason().find("non-ASCII character at the start of a line"), std::string::npos)
      << e.what();
  EXPECT_NE(std::string(e.what()).find("screen.toml: line 3: "), std::string::npos) << e.what();
}

TEST(TomlScreen, RefusesNonAsciiWhereverTomlplusplusAsksIfItIsWhitespace) {
  for (const std::string text : {"a = \xC3\xA9\n", "a = 1\xC3\xA9\n", "a = [\n\xC2\xA7]\n",
                                 "a = 1\n\xEF\xAC\xB0\n", "  \xC2\xA0 = 1\n"}) {
    const ConfigError e = refusal(text);
    EXPECT_NE(e.reason().find("non-ASCII character"), std::string::npos) << e.what();
  }
}

TEST(TomlScreen, RefusesNonAsciiAfterABackslashInAMultiLineString) {
  EXPECT_EQ(refusal("s = \"\"\"\\\xC2\xA7\"\"\"\n").key(), "line 1");
  // The whitespace and empty lines a line-ending backslash skips: refused where it stands.
  const ConfigError e = refusal("s = \"\"\"\\  \n\n   \xC3\xA9\"\"\"\n");
  EXPECT_EQ(e.key(), "line 3");
  EXPECT_EQ(refusal("s = \"\\\xC2\xA7\"\n").key(), "line 1");
}

TEST(TomlScreen, RefusesMalformedUtf8EvenInAComment) {
  for (const std::string bytes : {"\x80", "\xC0\xAF", "\xE0\x80\xAF", "\xED\xA0\x80",
                                  "\xF4\x90\x80\x80", "\xF8\x88\x80\x80\x80", "\xE2\x82"}) {
    const ConfigError e = refusal("a = 1\n# " + bytes);
    EXPECT_EQ(e.key(), "line 2") << e.what();
    EXPECT_NE(e.reason().find("malformed UTF-8"), std::string::npos) << e.what();
  }
}

TEST(TomlScreen, ReadsNonAsciiInCommentsAndStrings) {
  const toml::table t = parse_text(
      "\xEF\xBB\xBF# \xC2\xA7 a comment \xC3\xA9\n"
      "a = \"\xC2\xA7\xC3\xA9\"  # \xC2\xA7\n"
      "b = '\xC2\xA7'\n"
      "\"\xC3\xA9\" = 2\n"
      "c = \"\"\"\n\xC2\xA7 first column\n\xC3\xA9\"\"\"\n"
      "d = '''\n\xC2\xA7\n'''\n"
      "e = \"\"\"x\"\"\"\"\n"
      "f = \"\\\"\xC2\xA7\"\n",
      "screen.toml");
  EXPECT_EQ(t["a"].value_or(std::string()), "\xC2\xA7\xC3\xA9");
  EXPECT_EQ(t["b"].value_or(std::string()), "\xC2\xA7");
  EXPECT_EQ(t["\xC3\xA9"].value_or(0), 2);
  EXPECT_EQ(t["c"].value_or(std::string()), "\xC2\xA7 first column\n\xC3\xA9");
  EXPECT_EQ(t["d"].value_or(std::string()), "\xC2\xA7\n");
  EXPECT_EQ(t["e"].value_or(std::string()), "x\"");
  EXPECT_EQ(t["f"].value_or(std::string()), "\"\xC2\xA7");
}

// fuzz_settings' finding: parse_table_header hands parse_key whatever follows '[', and parse_key
// assumes it begins a key (TOML_ASSERT_ASSUME: an assertion failure with toml++ compiled in).
TEST(TomlScreen, RefusesATableHeaderThatDoesNotBeginWithAKey) {
  for (const std::string text : {"[ (Exp A torso waypoints]\n", "[[ !x]]\n", "  [\t#]\n",
                                 "[+a]\n", "[\r\n"}) {
    const ConfigError e = refusal(text);
    EXPECT_NE(e.reason().find("a table header must begin with a key"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(refusal("a = 1\n[\nb]\n").key(), "line 2");
}

// fuzz_settings' second finding: parse_array hands parse_value the '}' after '[' or ',', and
// parse_value assumes no value terminator (an assertion failure with toml++ compiled in).
TEST(TomlScreen, RefusesAClosingBraceWhereAnArrayExpectsAValue) {
  for (const std::string text : {"a = [0.0, 0.0, },\n", "a = [}\n", "a = [1, # c\n  }]\n"}) {
    const ConfigError e = refusal(text);
    EXPECT_NE(e.reason().find("where an array expects a value"), std::string::npos) << e.what();
  }
  const toml::table t = parse_text("a = [{ b = 1 }, { c = '}' }]  # [, }\n", "screen.toml");
  EXPECT_EQ(t["a"][1]["c"].value_or(std::string()), "}");
}

// fuzz_robot_description's finding: toml++ scans a value that begins like a number up to the next
// value terminator, quotes included, asking of each character whether it is whitespace.
TEST(TomlScreen, RefusesAStringWhereTomlPutsNone) {
  for (const std::string text : {"s = 1=__\"\x02\xC2\xA7 }__\"\"\"\"\"", "a = 1\"\xC2\xA7\"\n",
                                 "a = 2024-01-01 \"\xC2\xA7\"\n", "a = 1'x'\n"}) {
    const ConfigError e = refusal(text);
    EXPECT_NE(e.reason().find("a string must begin its line or follow"), std::string::npos)
        << e.what();
  }
  const toml::table t = parse_text(
      "\"a\" . 'b' = 1\nc = [ # x\n \"d\", 'e']\nf = { \"g\" = 1, h = \"\xC2\xA7\" }\n"
      "j = [{ k.\"l\" = 1 }, { m = 2, n.'o' = 3 }]\n[ \"i\" ]\n[p.\"q\"]\n",
      "screen.toml");
  EXPECT_EQ(t["a"]["b"].value_or(0), 1);
  EXPECT_EQ(t["j"][0]["k"]["l"].value_or(0), 1);
  EXPECT_EQ(t["j"][1]["n"]["o"].value_or(0), 3);
  EXPECT_TRUE(t["p"]["q"].is_table());
  EXPECT_EQ(t["c"][1].value_or(std::string()), "e");
  EXPECT_EQ(t["f"]["h"].value_or(std::string()), "\xC2\xA7");
  EXPECT_TRUE(t["i"].is_table());
}

// fuzz_robot_description's next finding (CI, session 12): "0." then a string is one number to
// toml++ as "1" then a string is; a '.' separates keys only where a key stands.
TEST(TomlScreen, RefusesAStringAfterTheDotOfAValue) {
  for (const std::string text :
       {"a = 0.\"\xC3\xA9\"\n", "a = [[1.0, 0.\"\"\"_\"\xC3\xA9\":\"20]]\n", "a = { b = 1.'x' }\n",
        "a = [1,\n2.\"\xC2\xA7\"]\n", "a = { b = [1], c = 0.\"x\" }\n"}) {
    const ConfigError e = refusal(text);
    EXPECT_NE(e.reason().find("a string must begin its line or follow"), std::string::npos)
        << e.what();
  }
}

TEST(TomlScreen, ReadsHeadersAndArraysThatBeginOtherwise) {
  const toml::table t = parse_text(
      "m = [\n[+1, 2],\n  [\n3]]\n"
      "[ t ]\n"
      "k = 1\n"
      "[[ \"q\" ]]\n"
      "[['r'.x]]\n",
      "screen.toml");
  EXPECT_EQ(t["m"][0][0].value_or(0), 1);
  EXPECT_EQ(t["m"][1][0].value_or(0), 3);
  EXPECT_EQ(t["t"]["k"].value_or(0), 1);
  EXPECT_TRUE(t["q"].is_array_of_tables());
  EXPECT_TRUE(t["r"]["x"].is_array_of_tables());
}

TEST(TomlScreen, GuardsEveryFileOfAnIncludeChain) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("gazestab-screen-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "base.toml") << "a = 1\n\xC2\xA7 = 2\n";
  std::ofstream(dir / "top.toml") << "include = \"base.toml\"\nb = 2\n";
  try {
    parse_file_with_includes(dir / "top.toml");
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), (dir / "base.toml").string());
    EXPECT_EQ(e.key(), "line 2");
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace gazestab::config
