#include "app/control_protocol.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <iterator>

namespace gazestab::app {
namespace {

constexpr std::string_view kUsage =
    "status | enable | disable | source kff|ifb|fused|none | hold | depth M|fixation_point | log start FILE | "
    "log stop [FILE]";
constexpr std::string_view kFixationPoint = "fixation_point";

std::vector<std::string_view> words_of(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    if (line[i] == ' ' || line[i] == '\t') {
      ++i;
      continue;
    }
    const std::size_t end = line.find_first_of(" \t", i);
    words.push_back(line.substr(i, end == std::string_view::npos ? std::string_view::npos : end - i));
    i = end == std::string_view::npos ? line.size() : end;
  }
  return words;
}

bool is_text(std::string_view line) {
  return std::none_of(line.begin(), line.end(), [](char c) {
    const auto b = static_cast<unsigned char>(c);
    return (b < 0x20 && b != '\t') || b == 0x7f;
  });
}

Parsed refuse(std::string error) { return Parsed{std::nullopt, std::move(error)}; }

Parsed accept(ControlCommand command) { return Parsed{std::move(command), {}}; }

/// The verb has exactly `wanted` arguments (words after it).
bool arity_ok(const std::vector<std::string_view>& words, std::size_t wanted) {
  return words.size() - 1 == wanted;
}

Parsed parse_log(const std::vector<std::string_view>& words) {
  if (words.size() < 2) return refuse("log: expected 'log start FILE' or 'log stop [FILE]'");
  ControlCommand c;
  if (words[1] == "start") {
    if (words.size() != 3) return refuse("log start: expected one FILE (no blanks in it)");
    c.verb = Verb::log_start;
  } else if (words[1] == "stop") {
    if (words.size() > 3) return refuse("log stop: expected at most one FILE");
    c.verb = Verb::log_stop;
  } else {
    return refuse(fmt::format("log: unknown action '{}' (start or stop)", words[1]));
  }
  if (words.size() == 3) c.file = std::string(words[2]);
  return accept(std::move(c));
}

Parsed parse_source(const std::vector<std::string_view>& words) {
  if (!arity_ok(words, 1)) return refuse("source: expected one of kff, ifb, fused, none");
  const auto& names = est::kSourceNames;
  const auto it = std::find(names.begin(), names.end(), words[1]);
  if (it == names.end()) return refuse(fmt::format("source: unknown source '{}' (kff, ifb, fused, none)", words[1]));
  ControlCommand c;
  c.verb = Verb::source;
  c.source = static_cast<est::Source>(it - names.begin());
  return accept(std::move(c));
}

Parsed parse_depth(const std::vector<std::string_view>& words) {
  const std::string expected =
      fmt::format("depth: expected metres ({}..{}) or {}", kMinDepthM, kMaxDepthM, kFixationPoint);
  if (!arity_ok(words, 1)) return refuse(expected);
  ControlCommand c;
  c.verb = Verb::depth;
  if (words[1] == kFixationPoint) return accept(std::move(c));
  const std::string_view text = words[1];
  double depth = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), depth);
  if (error != std::errc{} || end != text.data() + text.size() || !(depth >= kMinDepthM && depth <= kMaxDepthM)) {
    return refuse(fmt::format("{}, not {}", expected, json_string(text.substr(0, 64))));
  }
  c.depth_m = depth;
  return accept(std::move(c));
}

template <typename T, std::size_t N>
std::string json_array(const std::array<T, N>& values, int decimals) {
  std::string out = "[";
  for (std::size_t i = 0; i < N; ++i) {
    fmt::format_to(std::back_inserter(out), "{}{:.{}f}", i == 0 ? "" : ", ", values[i], decimals);
  }
  return out + "]";
}

std::string counters_json(const loop::ControlState& s, std::uint64_t log_dropped) {
  const auto& io = s.counters.io;
  return fmt::format(
      R"({{"safe_cycles": {}, "log_dropped": {}, "can_tx_full": {}, "can_tx_errors": {}, "can_rx_errors": {}, )"
      R"("board_retries": {}, "boards_failed": {}, "board_resets_detected": {}, "board_reenables": {}, )"
      R"("foreign_command_episodes": {}, "encoder_out_of_limits": {}, "encoder_jumps": {}, )"
      R"("gyro_rejected": {}, "imu_bad_checksums": {}, "imu_config_failures": {}, "imu_reconnects": {}, )"
      R"("implausible_motion_trips": {}}})",
      s.counters.safe_cycles, log_dropped, io.can_tx_full, io.can_tx_errors, io.can_rx_errors,
      io.board_retries, io.boards_failed, io.board_resets_detected, io.board_reenables,
      io.foreign_command_episodes, io.encoder_out_of_limits, io.encoder_jumps, io.gyro_rejected,
      io.imu_bad_checksums, io.imu_config_failures, io.imu_reconnects, io.implausible_motion_trips);
}

std::string last_commands_json(const std::vector<HandledCommand>* commands) {
  std::string out = "[";
  if (commands != nullptr) {
    for (const auto& c : *commands) {
      fmt::format_to(std::back_inserter(out), R"({}{{"t": {}, "request": {}, "reply": {}}})",
                     out.size() == 1 ? "" : ", ", json_string(c.wall_time), json_string(c.request),
                     json_string(c.reply));
    }
  }
  return out + "]";
}

}  // namespace

std::string status_json(const loop::ControlState& s, const StatusExtras& extras) {
  const auto& r = s.report;
  const std::string reference = s.has_reference ? json_array(s.reference, 4) : "null";
  return fmt::format(
      R"({{"phase": {}, "enabled": {}, "stabilizing": {}, "safe_reason": {}, "source": {}, )"
      R"("source_in_use": {}, "fallback": {}, "fallback_changes": {}, "guard": {}, "cycle": {}, )"
      R"("fixation_point_m": {}, "fixation_reference_m": {}, "depth_m": {}, "commands_deg_s": {}, "joints_deg": {}, )"
      R"("counters": {}, "timing": {}, "log": {}, "applied_request": {}, "last_commands": {}}})",
      json_string(loop::to_string(r.phase)), s.enabled, r.safe == loop::SafeReason::none,
      json_string(loop::to_string(r.safe)), json_string(est::to_string(s.configured)),
      json_string(est::to_string(r.source)), s.fallback, s.fallback_changes,
      json_string(est::to_string(r.guard.state)), r.cycle, json_array(r.x_fp, 4), reference,
      s.depth_m > 0.0F ? fmt::format("{:.3f}", s.depth_m) : std::string("null"),
      json_array(r.cmd_deg_s, 3), json_array(r.q_deg, 3), counters_json(s, extras.log_dropped),
      extras.timing_json.empty() ? std::string("null") : extras.timing_json,
      extras.log_file.empty() ? std::string("null") : json_string(extras.log_file),
      s.applied_sequence, last_commands_json(extras.last_commands));
}

Parsed parse_command(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.size() > kMaxLineBytes) return refuse(fmt::format("line too long (over {} bytes)", kMaxLineBytes));
  if (!is_text(line)) return refuse("not a text line (control bytes)");
  const auto words = words_of(line);
  if (words.empty()) return refuse(fmt::format("empty request; expected {}", kUsage));
  const std::string_view verb = words.front();
  if (verb == "log") return parse_log(words);
  if (verb == "source") return parse_source(words);
  if (verb == "depth") return parse_depth(words);
  static constexpr std::pair<std::string_view, Verb> kBare[] = {
      {"status", Verb::status}, {"enable", Verb::enable}, {"disable", Verb::disable}, {"hold", Verb::hold}};
  for (const auto& [name, v] : kBare) {
    if (verb != name) continue;
    if (!arity_ok(words, 0)) return refuse(fmt::format("{}: takes no arguments", name));
    ControlCommand c;
    c.verb = v;
    return accept(std::move(c));
  }
  // Quoted as JSON: the verb may hold any byte above 0x7f.
  return refuse(fmt::format("unknown request {}; expected {}", json_string(verb.substr(0, 64)), kUsage));
}

std::string format_command(const ControlCommand& c) {
  switch (c.verb) {
    case Verb::status: return "status";
    case Verb::enable: return "enable";
    case Verb::disable: return "disable";
    case Verb::hold: return "hold";
    case Verb::source: return fmt::format("source {}", est::to_string(c.source));
    case Verb::depth: return c.depth_m > 0.0 ? fmt::format("depth {}", c.depth_m) : fmt::format("depth {}", kFixationPoint);
    case Verb::log_start: return "log start " + c.file;
    case Verb::log_stop: return c.file.empty() ? "log stop" : "log stop " + c.file;
  }
  return {};
}

std::string ok_reply(std::string_view detail) {
  return detail.empty() ? std::string("ok\n") : fmt::format("ok {}\n", detail);
}

std::string error_reply(std::string_view reason) { return fmt::format("error {}\n", reason); }

Reply parse_reply(std::string_view line) {
  if (!line.empty() && line.back() == '\n') line.remove_suffix(1);
  if (line == "ok") return {true, {}};
  if (line.starts_with("ok ")) return {true, std::string(line.substr(3))};
  if (line.starts_with("error ")) return {false, std::string(line.substr(6))};
  return {false, std::string(line)};
}

std::vector<LineSplitter::Line> LineSplitter::feed(std::string_view bytes) {
  std::vector<Line> lines;
  while (!bytes.empty()) {
    const std::size_t newline = bytes.find('\n');
    const std::string_view piece = bytes.substr(0, newline);
    if (!skipping_) partial_.append(piece.substr(0, kMaxLineBytes + 2 - std::min(partial_.size(), kMaxLineBytes + 2)));
    // One byte more than the limit (two with a CR) is enough to know the line is too long.
    const bool too_long = !skipping_ && partial_.size() > kMaxLineBytes + 1;
    if (too_long) {
      lines.push_back({{}, true});
      partial_.clear();
      skipping_ = true;
    }
    if (newline == std::string_view::npos) break;
    if (!skipping_) lines.push_back({std::move(partial_), false});
    partial_.clear();
    skipping_ = false;
    bytes.remove_prefix(newline + 1);
  }
  return lines;
}

std::string json_string(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    const auto b = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (b < 0x20 || b >= 0x7f) {
      out += fmt::format("\\u{:04x}", b);  // bytes, not UTF-8: each one escaped
    } else {
      out += c;
    }
  }
  return out + "\"";
}

}  // namespace gazestab::app
