#include "app/control_server.hpp"

#include <fmt/chrono.h>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "app/timing_report.hpp"
#include "os/clock.hpp"

namespace gazestab::app {
namespace {

constexpr int kPollMs = 100;           ///< how often the thread looks at its stop flag
constexpr int kWriteTimeoutMs = 1000;  ///< a client that does not read its reply is closed
constexpr std::int64_t kApplyTimeoutNs = hal::kNsPerSec;

std::string utc_now() {
  const auto now = std::chrono::time_point_cast<std::chrono::milliseconds>(std::chrono::system_clock::now());
  return fmt::format("{:%Y-%m-%dT%H:%M:%S}Z", now);
}

}  // namespace

ControlServer::ControlServer(const std::string& socket_path, loop::ControlChannel& channel,
                             CycleLog& log, std::int64_t period_ns)
    : listener_(socket_path), channel_(channel), log_(log), period_ns_(period_ns), wanted_(channel.wanted()) {
  thread_ = hal::Thread(kStackBytes, [this] { serve(); });
}

ControlServer::~ControlServer() {
  stop_.store(true);
  thread_.join();
}

void ControlServer::serve() {
  std::vector<int> fds;
  std::array<bool, kMaxClients + 1> ready{};
  while (!stop_.load()) {
    fds.assign(1, listener_.fd());
    for (const auto& c : clients_) fds.push_back(c.stream.fd());
    if (hal::poll_readable(fds, ready, kPollMs) <= 0) continue;
    // Clients first: accepting may add to clients_, whose fds were not polled.
    std::size_t kept = 0;
    for (std::size_t i = 0; i < clients_.size(); ++i) {
      if (ready[i + 1] && !serve_client(clients_[i])) continue;
      if (kept != i) clients_[kept] = std::move(clients_[i]);
      ++kept;
    }
    clients_.resize(kept);
    if (ready[0]) accept_clients();
  }
}

void ControlServer::accept_clients() {
  for (hal::UnixStream s = listener_.accept(); s.is_open(); s = listener_.accept()) {
    if (clients_.size() >= kMaxClients) {
      s.write_all(error_reply(fmt::format("too many connections (at most {})", kMaxClients)), kWriteTimeoutMs);
      continue;
    }
    clients_.push_back(Client{std::move(s), {}});
  }
}

bool ControlServer::serve_client(Client& client) {
  std::array<char, 4096> buffer{};
  const std::ptrdiff_t n = client.stream.read(buffer);
  if (n <= 0) return n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK);  // closed, or an error
  for (const auto& line : client.lines.feed(std::string_view(buffer.data(), static_cast<std::size_t>(n)))) {
    if (!client.stream.write_all(respond(line), kWriteTimeoutMs)) return false;
  }
  return true;
}

std::string ControlServer::respond(const LineSplitter::Line& line) {
  if (line.too_long) return error_reply(fmt::format("line too long (over {} bytes)", kMaxLineBytes));
  const Parsed parsed = parse_command(line.text);
  if (!parsed.command) return error_reply(parsed.error);
  std::string reply = handle(*parsed.command);
  if (parsed.command->verb != Verb::status) remember(*parsed.command, reply);
  return reply;
}

std::string ControlServer::handle(const ControlCommand& c) {
  switch (c.verb) {
    case Verb::status: return status();
    case Verb::enable:
    case Verb::disable:
      wanted_.enabled = c.verb == Verb::enable;
      return post_and_wait();
    case Verb::source:
      wanted_.source = c.source;
      return post_and_wait();
    case Verb::hold:
      ++wanted_.holds;
      return post_and_wait();
    case Verb::depth:
      wanted_.depth_mm = loop::ControlRequest::depth_in_mm(c.depth_m);
      return post_and_wait();
    case Verb::log_start:
    case Verb::log_stop: return log_command(c);
  }
  return error_reply("unhandled request");
}

std::string ControlServer::status() {
  loop::ControlState state;
  if (!channel_.state(state)) return error_reply("the loop has not run a cycle yet");
  log_.copy_timing(*timing_);
  StatusExtras extras;
  if (timing_->cycles > 0) extras.timing_json = timing_json(*timing_);
  extras.log_file = log_.file();
  extras.log_dropped = log_.dropped();
  extras.last_commands = &last_;
  return ok_reply(status_json(state, extras));
}

std::string ControlServer::post_and_wait() {
  const std::uint32_t sequence = channel_.post(wanted_);
  const std::int64_t deadline = hal::monotonic_ns() + std::max(kApplyTimeoutNs, 50 * period_ns_);
  const auto poll = std::chrono::nanoseconds(std::clamp<std::int64_t>(period_ns_ / 4, hal::kNsPerMs, 10 * hal::kNsPerMs));
  loop::ControlState state;
  while (hal::monotonic_ns() < deadline) {
    // Sequence numbers wrap: applied is at or after ours when their difference is not negative.
    if (channel_.state(state) && static_cast<std::int32_t>(state.applied_sequence - sequence) >= 0) {
      return ok_reply(fmt::format("applied at cycle {}", state.report.cycle));
    }
    std::this_thread::sleep_for(poll);
  }
  return error_reply("the loop did not apply the request within a second (it takes effect when it runs)");
}

std::string ControlServer::log_command(const ControlCommand& c) {
  try {
    if (c.verb == Verb::log_start) {
      log_.start_file(c.file);
      return ok_reply(fmt::format("timing log {}", c.file));
    }
    const std::string file = log_.file();
    log_.stop_file(c.file);
    return ok_reply(fmt::format("timing log {} closed", file));
  } catch (const std::runtime_error& e) {
    return error_reply(e.what());
  }
}

void ControlServer::remember(const ControlCommand& c, const std::string& reply) {
  if (last_.size() == kLastCommands) last_.erase(last_.begin());
  last_.push_back({utc_now(), format_command(c), reply.substr(0, reply.size() - 1)});
}

}  // namespace gazestab::app
