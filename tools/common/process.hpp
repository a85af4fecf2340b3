// A child process for the tool and bus tests and the fault tools (posix_spawnp: argv[0] may be a PATH name such as
// candump): stdin and stdout as pipes, files or /dev/null; SIGTERM and reap on destruction.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <string>
#include <vector>

extern char** environ;

namespace gazestab::tools {

struct ChildIo {
  std::string stdout_file;   ///< used unless stdout_pipe; "" = inherited
  std::string stderr_file;   ///< "" = inherited
  bool stdin_pipe = false;   ///< else /dev/null
  bool stdout_pipe = false;
};
inline ChildIo piped() { return {"", "", true, true}; }
inline ChildIo stdout_piped() { return {"", "", false, true}; }
inline ChildIo stdout_to(std::string file) { return {std::move(file), "", false, false}; }

class ChildProcess {
 public:
  ChildProcess(const std::vector<std::string>& argv, const ChildIo& io = {}) {
    int in[2] = {-1, -1};
    int out[2] = {-1, -1};
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    if (io.stdin_pipe && ::pipe2(in, O_CLOEXEC) == 0) {
      posix_spawn_file_actions_adddup2(&fa, in[0], STDIN_FILENO);
    } else {
      posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    }
    if (io.stdout_pipe && ::pipe2(out, O_CLOEXEC) == 0) {
      posix_spawn_file_actions_adddup2(&fa, out[1], STDOUT_FILENO);
    } else if (!io.stdout_file.empty()) {
      posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, io.stdout_file.c_str(),
                                       O_WRONLY | O_CREAT | O_TRUNC, 0644);
    }
    if (!io.stderr_file.empty()) {
      posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, io.stderr_file.c_str(),
                                       O_WRONLY | O_CREAT | O_TRUNC, 0644);
    }
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    if (posix_spawnp(&pid_, args[0], &fa, nullptr, args.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
    if (in[0] >= 0) ::close(in[0]);
    if (out[1] >= 0) ::close(out[1]);
    stdin_ = in[1];
    stdout_ = out[0];
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess() {
    stop();
    if (stdout_ >= 0) ::close(stdout_);
  }

  bool started() const { return pid_ > 0 || status_ >= 0; }
  /// The process id while it runs (-1 after it ended).
  pid_t pid() const { return pid_; }
  bool running() {
    if (pid_ <= 0) return false;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == 0) return true;
    record_exit(st);
    return false;
  }
  /// Closes stdin and waits: the exit status, 128 + signal if killed, -1 if never started.
  int wait() {
    close_stdin();
    int st = 0;
    if (pid_ > 0 && ::waitpid(pid_, &st, 0) == pid_) record_exit(st);
    return status_;
  }
  /// As wait(), but SIGKILL and -1 when it has not ended within `timeout_ms`.
  int wait_exit(int timeout_ms) {
    for (int waited = 0; running(); waited += 10) {
      if (waited >= timeout_ms) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, nullptr, 0);
        pid_ = -1;
        return -1;
      }
      ::usleep(10'000);
    }
    return status_;
  }
  /// Sends `sig`; false if the process is not running.
  bool signal(int sig) { return running() && ::kill(pid_, sig) == 0; }
  /// SIGTERM, then wait_exit(timeout_ms).
  int stop(int timeout_ms = 15000) {
    close_stdin();
    if (!running()) return status_;
    ::kill(pid_, SIGTERM);
    return wait_exit(timeout_ms);
  }

  /// One line of stdout without its newline; false on EOF or after `timeout_ms`.
  bool read_line(std::string& line, int timeout_ms) {
    line.clear();
    for (char c = 0; c != '\n';) {
      pollfd pfd{stdout_, POLLIN, 0};
      if (::poll(&pfd, 1, timeout_ms) <= 0 || ::read(stdout_, &c, 1) != 1) return false;
      if (c != '\n') line += c;
    }
    return true;
  }
  /// Appends what stdout has within `timeout_ms` to output(), which it returns.
  const std::string& read_available(int timeout_ms) {
    pollfd pfd{stdout_, POLLIN, 0};
    if (::poll(&pfd, 1, timeout_ms) > 0) {
      std::array<char, 4096> buf{};
      const ssize_t n = ::read(stdout_, buf.data(), buf.size());
      if (n > 0) output_.append(buf.data(), static_cast<std::size_t>(n));
    }
    return output_;
  }
  const std::string& output() const { return output_; }
  bool write_stdin(const std::string& text) {
    return ::write(stdin_, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  }
  void close_stdin() {
    if (stdin_ >= 0) ::close(stdin_);
    stdin_ = -1;
  }

 private:
  void record_exit(int st) {
    pid_ = -1;
    status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  }

  pid_t pid_ = -1;
  int status_ = -1;
  int stdin_ = -1;
  int stdout_ = -1;
  std::string output_;
};

}  // namespace gazestab::tools
