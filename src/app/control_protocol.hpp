// The control socket's line protocol, as pure functions (docs/control.md). A request is one line
// of words separated by blanks:
//   status | enable | disable | source kff|ifb|fused|none | hold | depth M|fixation_point |
//   log start FILE | log stop [FILE]
// and every request gets one reply line: "ok", "ok " + a detail (status: its JSON object), or
// "error " + the reason. A line longer than kMaxLineBytes, with control bytes, empty, with an
// unknown verb or the wrong arguments is answered with an error and nothing else happens.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "estimation/estimator.hpp"
#include "loop/control_channel.hpp"

namespace gazestab::app {

inline constexpr std::size_t kMaxLineBytes = 1024;  ///< a request line, without its newline

enum class Verb { status, enable, disable, source, hold, depth, log_start, log_stop };

/// The stabilization depths `depth` takes, m (what a 16-bit mm request word holds, and no nearer
/// than the eyes can converge).
inline constexpr double kMinDepthM = 0.1;
inline constexpr double kMaxDepthM = 20.0;

struct ControlCommand {
  Verb verb = Verb::status;
  est::Source source = est::Source::none;  ///< Verb::source
  double depth_m = 0.0;                    ///< Verb::depth; 0 = the fixation point
  std::string file;                        ///< Verb::log_start, log_stop (empty: the open one)
};

/// A request line (without its newline; a trailing CR is dropped) or why it is refused.
struct Parsed {
  std::optional<ControlCommand> command;
  std::string error;  ///< when no command
};
Parsed parse_command(std::string_view line);

/// The request's line, normalised (single blanks), without the newline: what a client sends.
std::string format_command(const ControlCommand& command);

/// Reply lines, with their newline.
std::string ok_reply(std::string_view detail = {});
std::string error_reply(std::string_view reason);

/// A reply line split: ok or not, and the rest after "ok " / "error ".
struct Reply {
  bool ok = false;
  std::string text;
};
/// A line that is neither "ok..." nor "error ..." is not ok, with the whole line as its text.
Reply parse_reply(std::string_view line);

/// Splits a byte stream into lines. A line longer than kMaxLineBytes is reported once as too
/// long, and its bytes are skipped up to its newline.
class LineSplitter {
 public:
  struct Line {
    std::string text;
    bool too_long = false;
  };
  /// Appends `bytes`; returns the lines they completed.
  std::vector<Line> feed(std::string_view bytes);

 private:
  std::string partial_;
  bool skipping_ = false;  ///< inside a line already reported too long
};

/// A request the server handled, for status' "last_commands".
struct HandledCommand {
  std::string wall_time;  ///< UTC, ISO 8601
  std::string request;    ///< format_command()
  std::string reply;      ///< the reply line without its newline
};

/// What status reports besides the loop's snapshot.
struct StatusExtras {
  std::string timing_json;  ///< app::timing_json() of the records the log drained; empty: none
  std::string log_file;                      ///< the open timing log; empty: none
  std::uint64_t log_dropped = 0;
  const std::vector<HandledCommand>* last_commands = nullptr;  ///< oldest first
};

/// status' one JSON object (keys in docs/control.md).
std::string status_json(const loop::ControlState& state, const StatusExtras& extras);

/// A JSON string literal (quotes, escapes) for `text`.
std::string json_string(std::string_view text);

}  // namespace gazestab::app
