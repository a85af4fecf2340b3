// The control socket's line protocol as pure functions: every request parses to its command and
// back, and hostile lines (too long, binary, empty, unknown verbs, missing or extra arguments)
// are refused with a reason, never taken for a command.
#include <gtest/gtest.h>

#include <string>

#include "app/control_protocol.hpp"

namespace gazestab::app {
namespace {

ControlCommand parsed(std::string_view line) {
  const auto p = parse_command(line);
  EXPECT_TRUE(p.command.has_value()) << line << ": " << p.error;
  return p.command.value_or(ControlCommand{});
}

std::string refusal(std::string_view line) {
  const auto p = parse_command(line);
  EXPECT_FALSE(p.command.has_value()) << line;
  return p.error;
}

TEST(ControlProtocol, ParsesEveryRequest) {
  EXPECT_EQ(parsed("status").verb, Verb::status);
  EXPECT_EQ(parsed("enable").verb, Verb::enable);
  EXPECT_EQ(parsed("disable").verb, Verb::disable);
  EXPECT_EQ(parsed("hold").verb, Verb::hold);
  for (std::size_t i = 0; i < est::kSourceNames.size(); ++i) {
    const auto c = parsed("source " + std::string(est::kSourceNames[i]));
    EXPECT_EQ(c.verb, Verb::source);
    EXPECT_EQ(c.source, static_cast<est::Source>(i));
  }
  const auto start = parsed("log start /tmp/t.csv");
  EXPECT_EQ(start.verb, Verb::log_start);
  EXPECT_EQ(start.file, "/tmp/t.csv");
  EXPECT_EQ(parsed("log stop").verb, Verb::log_stop);
  EXPECT_EQ(parsed("log stop /tmp/t.csv").file, "/tmp/t.csv");
  const auto depth = parsed("depth 0.94");
  EXPECT_EQ(depth.verb, Verb::depth);
  EXPECT_DOUBLE_EQ(depth.depth_m, 0.94);
  EXPECT_EQ(parsed("depth fixation_point").depth_m, 0.0);
  EXPECT_DOUBLE_EQ(parsed("depth 20").depth_m, 20.0);
}

TEST(ControlProtocol, RefusesADepthOutsideTheRangeOrNotANumber) {
  for (const char* line : {"depth 0.05", "depth 20.5", "depth -1", "depth nan", "depth inf", "depth 1m",
                           "depth 0x1", "depth", "depth 1 2", "depth fixation"}) {
    EXPECT_NE(refusal(line).find("depth: expected metres (0.1..20) or fixation_point"), std::string::npos) << line;
  }
}

TEST(ControlProtocol, BlanksAndACarriageReturnAreTolerated) {
  EXPECT_EQ(parsed("  source\t fused  ").source, est::Source::fused);
  EXPECT_EQ(parsed("disable\r").verb, Verb::disable);
}

TEST(ControlProtocol, FormatsWhatItParses) {
  for (const char* line : {"status", "enable", "disable", "hold", "source ifb", "depth 0.94",
                           "depth fixation_point", "log start a.csv", "log stop", "log stop a.csv"}) {
    EXPECT_EQ(format_command(parsed(line)), line);
  }
}

TEST(ControlProtocol, RefusesAnEmptyLine) {
  EXPECT_NE(refusal("").find("empty request"), std::string::npos);
  EXPECT_NE(refusal(" \t ").find("empty request"), std::string::npos);
}

TEST(ControlProtocol, RefusesUnknownVerbsNamingThem) {
  EXPECT_NE(refusal("enabled").find("unknown request \"enabled\""), std::string::npos);
  EXPECT_NE(refusal("STATUS").find("unknown request"), std::string::npos);  // case matters
  EXPECT_NE(refusal("source kalman").find("unknown source 'kalman'"), std::string::npos);
  EXPECT_NE(refusal("log rotate x").find("unknown action 'rotate'"), std::string::npos);
}

TEST(ControlProtocol, RefusesMissingAndExtraArguments) {
  EXPECT_NE(refusal("status now").find("takes no arguments"), std::string::npos);
  EXPECT_NE(refusal("enable 1").find("takes no arguments"), std::string::npos);
  EXPECT_NE(refusal("hold x y").find("takes no arguments"), std::string::npos);
  refusal("source");
  refusal("source kff ifb");
  refusal("log");
  refusal("log start");
  refusal("log start a b");
  refusal("log stop a b");
}

TEST(ControlProtocol, RefusesBinaryAndTooLongLines) {
  EXPECT_NE(refusal(std::string("sta\0tus", 7)).find("control bytes"), std::string::npos);
  EXPECT_NE(refusal("\x1b[2Jstatus").find("control bytes"), std::string::npos);
  EXPECT_NE(refusal(std::string(kMaxLineBytes + 1, 'a')).find("too long"), std::string::npos);
  // High bytes are no control bytes (a UTF-8 file name): an unknown verb, quoted as JSON.
  EXPECT_NE(refusal("\xff\xfe").find(R"("\u00ff\u00fe")"), std::string::npos);
  parsed("log start " + std::string(kMaxLineBytes - 10, 'f'));  // at the limit: fine
}

TEST(LineSplitter, SplitsAcrossReadsAndSkipsATooLongLine) {
  LineSplitter s;
  EXPECT_TRUE(s.feed("sta").empty());
  auto lines = s.feed("tus\nhold\nsou");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].text, "status");
  EXPECT_EQ(lines[1].text, "hold");
  lines = s.feed("rce kff\n");
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].text, "source kff");

  // Reported once, however many reads it spans; the next line is whole again.
  int too_long = 0;
  for (int i = 0; i < 10; ++i) {
    for (const auto& l : s.feed(std::string(kMaxLineBytes, 'x'))) too_long += l.too_long;
  }
  EXPECT_EQ(too_long, 1);
  lines = s.feed("xx\nenable\n");
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].text, "enable");
  EXPECT_FALSE(lines[0].too_long);
}

TEST(ControlProtocol, RepliesAreOkOrErrorLines) {
  EXPECT_EQ(ok_reply(), "ok\n");
  EXPECT_EQ(ok_reply("{}"), "ok {}\n");
  EXPECT_EQ(error_reply("no"), "error no\n");
  EXPECT_TRUE(parse_reply("ok\n").ok);
  const auto ok = parse_reply("ok {\"a\": 1}\n");
  EXPECT_TRUE(ok.ok);
  EXPECT_EQ(ok.text, "{\"a\": 1}");
  const auto bad = parse_reply("error unknown request");
  EXPECT_FALSE(bad.ok);
  EXPECT_EQ(bad.text, "unknown request");
  EXPECT_FALSE(parse_reply("okay").ok);
}

TEST(ControlProtocol, JsonStringsAreEscaped) {
  EXPECT_EQ(json_string("a\"b\\c"), R"("a\"b\\c")");
  EXPECT_EQ(json_string(std::string("\n\0", 2)), R"("\u000a\u0000")");
}

TEST(ControlProtocol, StatusCarriesEnabledSourceAndTheRest) {
  loop::ControlState s;
  s.enabled = false;
  s.configured = est::Source::ifb;
  s.report.source = est::Source::kff;
  s.report.safe = loop::SafeReason::disabled;
  s.report.phase = loop::Phase::running;
  s.fallback = true;
  s.has_reference = true;
  s.reference = {-0.5f, 0.0f, 0.3f};
  const std::vector<HandledCommand> last{{"2026-01-01T00:00:00Z", "disable", "ok applied at cycle 3"}};
  StatusExtras extras;
  extras.timing_json = R"({"cycles": 3})";
  extras.log_file = "/tmp/t.csv";
  extras.last_commands = &last;
  const std::string json = status_json(s, extras);
  for (const char* expected :
       {R"("enabled": false)", R"("source": "ifb")", R"("source_in_use": "kff")", R"("fallback": true)",
        R"("stabilizing": false)", R"("phase": "running")", R"("fixation_reference_m": [-0.5000, 0.0000, 0.3000])",
        R"("timing": {"cycles": 3})", R"("log": "/tmp/t.csv")", R"("request": "disable")",
        R"("safe_cycles": 0)", R"("depth_m": null)"}) {
    EXPECT_NE(json.find(expected), std::string::npos) << expected << " in " << json;
  }
  EXPECT_EQ(json.find('\n'), std::string::npos);  // one line
  EXPECT_EQ(json.front(), '{');
  EXPECT_EQ(json.back(), '}');
  s.depth_m = 0.94F;
  EXPECT_NE(status_json(s, extras).find(R"("depth_m": 0.940)"), std::string::npos);
}

}  // namespace
}  // namespace gazestab::app
