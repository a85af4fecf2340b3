// The screen in front of toml++ (config::screen_toml_text): toml++ is given ASCII alone, the same
// TOML (strings' non-ASCII as escapes, literal strings as basic ones), so that Debian's toml++
// 3.3 never meets the non-ASCII characters it has undefined behaviour on; what must still be
// refused (non-ASCII outside comments and strings, malformed UTF-8, two ASCII triggers) is
// refused naming the file and line. tools/sanitize.sh runs these under ASan+UBSan with toml++
// compiled in (GAZESTAB_TOML_FROM_SOURCE), so an input that reaches the undefined behaviour fails
// there.
#include <gtest/gtest.h>

#include <algorithm>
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

bool is_ascii(const std::string& text) {
  return std::all_of(text.begin(), text.end(),
                     [](char c) { return static_cast<unsigned char>(c) < 0x80; });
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

TEST(TomlScreen, RefusesNonAsciiOutsideCommentsAndStrings) {
  for (const std::string text : {"a = \xC3\xA9\n", "a = 1\xC3\xA9\n", "a = [\n\xC2\xA7]\n",
                                 "a = 1\n\xEF\xAC\xB0\n", "  \xC2\xA0 = 1\n"}) {
    const ConfigError e = refusal(text);
    EXPECT_NE(e.reason().find("non-ASCII character"), std::string::npos) << e.what();
  }
}

TEST(TomlScreen, RefusesNonAsciiAfterABackslashInAString) {
  // As an escape of its own, the character would make an escape of the backslash ("\\u00E9").
  for (const std::string text : {"s = \"\"\"\\\xC2\xA7\"\"\"\n", "s = \"\\\xC2\xA7\"\n"}) {
    const ConfigError e = refusal(text);
    EXPECT_EQ(e.key(), "line 1");
    EXPECT_NE(e.reason().find("after a backslash"), std::string::npos) << e.what();
  }
}

TEST(TomlScreen, RefusesMalformedUtf8EvenInAComment) {
  for (const std::string bytes : {"\x80", "\xC0\xAF", "\xE0\x80\xAF", "\xED\xA0\x80",
                                  "\xF4\x90\x80\x80", "\xF8\x88\x80\x80\x80", "\xE2\x82"}) {
    const ConfigError e = refusal("a = 1\n# " + bytes);
    EXPECT_EQ(e.key(), "line 2") << e.what();
    EXPECT_NE(e.reason().find("malformed UTF-8"), std::string::npos) << e.what();
  }
}

TEST(TomlScreen, GivesTomlplusplusAsciiWithTheValuesAsWritten) {
  const std::string text =
      "\xEF\xBB\xBF# \xC2\xA7 a comment \xC3\xA9\n"
      "a = \"\xC2\xA7\xC3\xA9\xF0\x9F\x98\x80\"  # \xC2\xA7\n"
      "b = '\xC2\xA7'\n"
      "\"\xC3\xA9\" = 2\n"
      "c = \"\"\"\n\xC2\xA7 first column\n\xC3\xA9\"\"\"\n"
      "d = '''\n\xC2\xA7\n'''\n"
      "e = \"\"\"x\"\"\"\"\n"
      "f = \"\\\"\xC2\xA7\"\n"
      "'\xC2\xA7'.g = 'C:\\x\"\xC3\xA9\"'\n"
      "h = '''a\"\"\"\\\n\xC2\xA7'''''\n";
  EXPECT_TRUE(is_ascii(screen_toml_text(text, "screen.toml")));
  const toml::table t = parse_text(text, "screen.toml");
  EXPECT_EQ(t["a"].value_or(std::string()), "\xC2\xA7\xC3\xA9\xF0\x9F\x98\x80");
  EXPECT_EQ(t["b"].value_or(std::string()), "\xC2\xA7");
  EXPECT_EQ(t["\xC3\xA9"].value_or(0), 2);
  EXPECT_EQ(t["c"].value_or(std::string()), "\xC2\xA7 first column\n\xC3\xA9");
  EXPECT_EQ(t["d"].value_or(std::string()), "\xC2\xA7\n");
  EXPECT_EQ(t["e"].value_or(std::string()), "x\"");
  EXPECT_EQ(t["f"].value_or(std::string()), "\"\xC2\xA7");
  EXPECT_EQ(t["\xC2\xA7"]["g"].value_or(std::string()), "C:\\x\"\xC3\xA9\"");
  EXPECT_EQ(t["h"].value_or(std::string()), "a\"\"\"\\\n\xC2\xA7''");
}

TEST(TomlScreen, ReadsTheMultiLineStringOfTomlplusplusIssue190) {
  // marzer/tomlplusplus#190: a line-ending backslash, then U+00A7 first on the next line; and
  // the same after blank lines.
  const toml::table t = parse_text(
      "s = \"\"\"\\\n\xC2\xA7\"\"\"\nu = \"\"\"\\  \n\n   \xC3\xA9\"\"\"\n", "screen.toml");
  EXPECT_EQ(t["s"].value_or(std::string()), "\xC2\xA7");
  EXPECT_EQ(t["u"].value_or(std::string()), "\xC3\xA9");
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

// fuzz_robot_description's findings (the second failed session 12's CI): toml++ scans a value
// that begins like a number up to the next value terminator, quotes included, asking of each
// character whether it is whitespace. In ASCII that is toml++'s own error (its column named).
TEST(TomlScreen, AStringWhereTomlPutsNoneIsTomlplusplussError) {
  for (const std::string text :
       {"s = 1=__\"\x02\xC2\xA7 }__\"\"\"\"\"", "a = 1\"\xC2\xA7\"\n", "a = 2024-01-01 \"\xC2\xA7\"\n",
        "a = 1'\xC2\xA7'\n", "a = 0.\"\xC3\xA9\"\n", "a = [[1.0, 0.\"\"\"_\"\xC3\xA9\":\"20]]\n",
        "a = { b = 1.'\xC3\xA9' }\n", "a = [1,\n2.\"\xC2\xA7\"]\n"}) {
    const ConfigError e = refusal(text);
    EXPECT_NE(e.key().find("column"), std::string::npos) << "not toml++'s: " << e.what();
  }
  const toml::table t = parse_text(
      "\"a\" . 'b' = 1\nc = [ # x\n \"d\", 'e']\nf = { \"g\" = 1, h = \"\xC2\xA7\" }\n"
      "j = [{ k.\"l\" = 1 }, { m = 2, n.'o' = 3 }]\n[ \"i\" ]\n[p.\"q\"]\n",
      "screen.toml");
  EXPECT_EQ(t["a"]["b"].value_or(0), 1);
  EXPECT_EQ(t["c"][1].value_or(std::string()), "e");
  EXPECT_EQ(t["f"]["h"].value_or(std::string()), "\xC2\xA7");
  EXPECT_EQ(t["j"][0]["k"]["l"].value_or(0), 1);
  EXPECT_EQ(t["j"][1]["n"]["o"].value_or(0), 3);
  EXPECT_TRUE(t["i"].is_table());
  EXPECT_TRUE(t["p"]["q"].is_table());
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
