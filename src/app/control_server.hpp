// The control socket's server: an ordinary thread (never the control thread) that accepts
// connections on a Unix-domain stream socket, answers each request line (control_protocol.hpp)
// and passes the operator's commands to the loop through the lock-free ControlChannel. A
// command that changes the loop is answered once the loop applied it (at a cycle boundary) or,
// if the loop does not within a second, with an error. `log` goes to the log's drain thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "app/control_protocol.hpp"
#include "app/cycle_log.hpp"
#include "loop/control_channel.hpp"
#include "os/thread.hpp"
#include "os/unix_stream.hpp"

namespace gazestab::app {

class ControlServer {
 public:
  static constexpr std::size_t kMaxClients = 16;
  static constexpr std::size_t kLastCommands = 8;  ///< kept for status

  /// Listens at `socket_path` (throws std::runtime_error: hal::UnixListener) and serves until
  /// destroyed. `period_ns`: the loop's period (how often to look whether a command was applied).
  ControlServer(const std::string& socket_path, loop::ControlChannel& channel, CycleLog& log,
                std::int64_t period_ns);
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;
  ~ControlServer();

 private:
  /// Its thread's stack (not RLIMIT_STACK's 8 MiB, all resident under mlockall): each of the
  /// daemon's ordinary threads touched about 13 KiB, the control socket's serving commands.
  static constexpr std::size_t kStackBytes = 64u << 10;
  struct Client {
    hal::UnixStream stream;
    LineSplitter lines;
  };
  void serve();
  void accept_clients();
  /// Reads what `client` sent and answers each complete line; false when it is to be closed.
  bool serve_client(Client& client);
  /// The reply line to one request line.
  std::string respond(const LineSplitter::Line& line);
  std::string handle(const ControlCommand& command);
  std::string status();
  /// Posts wanted_ and waits until the loop applied it.
  std::string post_and_wait();
  std::string log_command(const ControlCommand& command);
  void remember(const ControlCommand& command, const std::string& reply);

  hal::UnixListener listener_;
  loop::ControlChannel& channel_;
  CycleLog& log_;
  std::int64_t period_ns_;
  loop::ControlRequest wanted_;
  std::vector<Client> clients_;
  std::vector<HandledCommand> last_;
  std::unique_ptr<loop::LoopTiming> timing_ = std::make_unique<loop::LoopTiming>();
  std::atomic<bool> stop_{false};
  hal::Thread thread_;
};

}  // namespace gazestab::app
