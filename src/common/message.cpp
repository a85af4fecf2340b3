#include "common/message.hpp"

#include <unistd.h>

#include "os/service_manager.hpp"

namespace gazestab {

void append_with_priority(MessageBuffer& out, Priority priority, std::string_view text, bool journal) {
  if (!text.empty() && text.back() == '\n') text.remove_suffix(1);
  const char prefix[] = {'<', static_cast<char>('0' + static_cast<int>(priority)), '>'};  // 0..7
  for (std::size_t begin = 0;;) {
    const std::size_t end = text.find('\n', begin);
    if (journal) out.append(prefix, prefix + sizeof prefix);
    const std::string_view line = text.substr(begin, end == std::string_view::npos ? std::string_view::npos : end - begin + 1);
    out.append(line.data(), line.data() + line.size());
    if (end == std::string_view::npos) break;
    begin = end + 1;
  }
  out.push_back('\n');
}

std::string with_priority(Priority priority, std::string_view text, bool journal) {
  MessageBuffer out;
  append_with_priority(out, priority, text, journal);
  return fmt::to_string(out);
}

void write_message(std::FILE* stream, Priority priority, std::string_view text) {
  static const bool stdout_journal = hal::is_journal_stream(STDOUT_FILENO);
  static const bool stderr_journal = hal::is_journal_stream(STDERR_FILENO);
  const bool journal = stream == stdout ? stdout_journal : stream == stderr && stderr_journal;
  MessageBuffer line;
  append_with_priority(line, priority, text, journal);
  std::fwrite(line.data(), 1, line.size(), stream);
  std::fflush(stream);
}

}  // namespace gazestab
