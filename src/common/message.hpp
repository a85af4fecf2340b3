// Every line the daemon says goes through here: stdout for what it reports as it runs (the log
// thread's events, the summaries), stderr for the errors of a command. When the stream is the
// journal (a systemd service: $JOURNAL_STREAM names it), each line carries the sd-daemon priority
// prefix ("<3>" error, "<4>" warning, "<6>" info), so `journalctl -p warning` shows the warnings
// and errors; on a terminal or in a file the lines are unchanged.
#pragma once

#include <fmt/format.h>

#include <cstdio>
#include <iterator>
#include <string>
#include <string_view>

namespace gazestab {

enum class Priority : int { error = 3, warning = 4, info = 6 };

/// Room for a message on the stack: a message up to this long allocates nothing (the daemon's
/// run makes no allocation after start-up, tests/app/heaptrack_allocations.sh); longer ones grow.
using MessageBuffer = fmt::basic_memory_buffer<char, 2048>;

/// Appends `text` (one or more lines) to `out` with "<N>" before each line when `journal`, and a
/// final newline.
void append_with_priority(MessageBuffer& out, Priority priority, std::string_view text, bool journal);
/// The same as a string (tests).
std::string with_priority(Priority priority, std::string_view text, bool journal);

/// Writes `text` as append_with_priority() gives it for `stream` (stdout or stderr: whether it is
/// the journal is found once per stream) in one write, and flushes.
void write_message(std::FILE* stream, Priority priority, std::string_view text);

/// `format`ted, written to `stream` by write_message().
template <typename... Args>
void say_on(std::FILE* stream, Priority priority, fmt::format_string<Args...> format, Args&&... args) {
  fmt::basic_memory_buffer<char, 1024> text;
  fmt::format_to(std::back_inserter(text), format, std::forward<Args>(args)...);
  write_message(stream, priority, std::string_view(text.data(), text.size()));
}

/// One event of the running daemon on stdout.
template <typename... Args>
void say(Priority priority, fmt::format_string<Args...> format, Args&&... args) {
  say_on(stdout, priority, format, std::forward<Args>(args)...);
}

/// A command's error (or a warning about how it runs) on stderr.
template <typename... Args>
void say_to_stderr(Priority priority, fmt::format_string<Args...> format, Args&&... args) {
  say_on(stderr, priority, format, std::forward<Args>(args)...);
}

}  // namespace gazestab
