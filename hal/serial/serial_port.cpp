#include "serial/serial_port.hpp"

#include <fcntl.h>
#include <linux/serial.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <utility>

#include <fmt/format.h>

namespace gazestab::hal {

namespace {

struct BaudSpeed {
  std::uint32_t baud;
  speed_t speed;
};
constexpr BaudSpeed BAUD_SPEEDS[] = {
    {9600, B9600},     {19200, B19200},   {38400, B38400},   {57600, B57600},
    {115200, B115200}, {230400, B230400}, {460800, B460800}, {921600, B921600},
};

speed_t speed_of(std::uint32_t baud) {
  for (const BaudSpeed& entry : BAUD_SPEEDS) {
    if (entry.baud == baud) return entry.speed;
  }
  return B0;
}

std::string open_error_text(std::string_view path, int err) {
  switch (err) {
    case ENOENT: return fmt::format("{}: no such device (is it plugged in?)", path);
    case EACCES: return fmt::format("{}: permission denied (is the user in group dialout?)", path);
    case EIO:
    case ENXIO:
    case ENODEV: return fmt::format("{}: device not responding (unplugged?)", path);
    default: return fmt::format("{}: {}", path, std::strerror(err));
  }
}

// Raw 8 data bits, no parity, 1 or 2 stop bits, no flow control, reads never wait (VMIN=VTIME=0).
bool configure_raw(int fd, const SerialConfig& config, std::string& error) {
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    error = fmt::format("tcgetattr: {}", std::strerror(errno));
    return false;
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB);
  if (config.stop_bits == 2) tio.c_cflag |= CSTOPB;
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  const speed_t speed = speed_of(config.baud);
  if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0 ||
      ::tcsetattr(fd, TCSANOW, &tio) != 0) {
    error = fmt::format("tcsetattr {} baud: {}", config.baud, std::strerror(errno));
    return false;
  }
  ::tcflush(fd, TCIOFLUSH);
  return true;
}

// FTDI: ASYNC_LOW_LATENCY makes ftdi_sio use a 1 ms latency timer. Not supported on ptys.
void try_low_latency(int fd) {
  serial_struct serial{};
  if (::ioctl(fd, TIOCGSERIAL, &serial) != 0) return;
  serial.flags = static_cast<int>(static_cast<unsigned>(serial.flags) | ASYNC_LOW_LATENCY);
  static_cast<void>(::ioctl(fd, TIOCSSERIAL, &serial));
}

bool hung_up(int fd) {
  pollfd pfd{fd, POLLIN, 0};
  return ::poll(&pfd, 1, 0) > 0 && (pfd.revents & (POLLHUP | POLLERR)) != 0;
}

// The real-time paths record only errno (first failure wins); error() formats the text later.
SerialResult read_fd(int fd, std::span<std::uint8_t> buffer, int& io_errno, bool& disconnected) {
  const ssize_t n = ::read(fd, buffer.data(), buffer.size());
  if (n > 0) return {SerialResult::Status::ok, static_cast<std::size_t>(n)};
  const int err = errno;
  if (n < 0 && (err == EAGAIN || err == EINTR)) return {};
  if (n == 0 && !hung_up(fd)) return {};
  disconnected = n == 0 || err == EIO || err == ENXIO || err == ENODEV;
  if (io_errno == 0) io_errno = disconnected ? ENODEV : err;
  return {SerialResult::Status::error, 0};
}

SerialResult write_fd(int fd, std::span<const std::uint8_t> bytes, int& io_errno) {
  const ssize_t n = ::write(fd, bytes.data(), bytes.size());
  if (n >= 0) return {SerialResult::Status::ok, static_cast<std::size_t>(n)};
  if (errno == EAGAIN || errno == EINTR) return {};
  if (io_errno == 0) io_errno = errno;
  return {SerialResult::Status::error, 0};
}

std::string io_error_text(const std::string& open_error, int io_errno) {
  if (io_errno == 0) return open_error;
  if (io_errno == ENODEV) return "device disconnected (unplugged? reopen() when it is back)";
  return fmt::format("read/write: {}", std::strerror(io_errno));
}

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

}  // namespace

bool serial_baud_supported(std::uint32_t baud) { return speed_of(baud) != B0; }

SerialPort::SerialPort(SerialPort&& other) noexcept { *this = std::move(other); }

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = std::exchange(other.fd_, -1);
    disconnected_ = other.disconnected_;
    path_ = std::move(other.path_);
    config_ = other.config_;
    error_ = std::move(other.error_);
    io_errno_ = other.io_errno_;
  }
  return *this;
}

SerialPort::~SerialPort() { close(); }

bool SerialPort::open(std::string_view path, const SerialConfig& config) {
  close();
  path_ = std::string(path);
  config_ = config;
  error_.clear();
  io_errno_ = 0;
  disconnected_ = false;
  if (!serial_baud_supported(config.baud) || (config.stop_bits != 1 && config.stop_bits != 2)) {
    error_ = fmt::format("{}: unsupported setting {} baud, {} stop bits", path, config.baud,
                         config.stop_bits);
    return false;
  }
  fd_ = ::open(path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    error_ = open_error_text(path, errno);
    return false;
  }
  std::string why;
  if (!configure_raw(fd_, config, why)) {
    error_ = fmt::format("{}: {}", path, why);
    close();
    return false;
  }
  if (config.low_latency) try_low_latency(fd_);
  return true;
}

bool SerialPort::reopen() {
  const std::string path = path_;
  return open(path, config_);
}

void SerialPort::close() { close_fd(fd_); }

SerialResult SerialPort::read(std::span<std::uint8_t> buffer) {
  if (fd_ < 0) return {SerialResult::Status::error, 0};
  return read_fd(fd_, buffer, io_errno_, disconnected_);
}

SerialResult SerialPort::write(std::span<const std::uint8_t> bytes) {
  if (fd_ < 0) return {SerialResult::Status::error, 0};
  return write_fd(fd_, bytes, io_errno_);
}

bool SerialPort::wait_readable(int timeout_ms) const {
  pollfd pfd{fd_, POLLIN, 0};
  return ::poll(&pfd, 1, timeout_ms) > 0;
}

std::string SerialPort::error() const { return io_error_text(error_, io_errno_); }

PseudoTerminal::~PseudoTerminal() { close(); }

bool PseudoTerminal::open() {
  close();
  master_fd_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  std::array<char, 128> name{};
  if (master_fd_ < 0 || ::grantpt(master_fd_) != 0 || ::unlockpt(master_fd_) != 0 ||
      ::ptsname_r(master_fd_, name.data(), name.size()) != 0) {
    error_ = fmt::format("pseudo-terminal: {}", std::strerror(errno));
    close();
    return false;
  }
  slave_path_ = name.data();
  slave_fd_ = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (slave_fd_ < 0 || !configure_raw(slave_fd_, SerialConfig{}, error_)) {
    error_ = fmt::format("{}: {}", slave_path_, error_.empty() ? std::strerror(errno) : error_);
    close();
    return false;
  }
  return true;
}

std::string PseudoTerminal::error() const { return io_error_text(error_, io_errno_); }

void PseudoTerminal::close() {
  close_fd(slave_fd_);
  close_fd(master_fd_);
}

SerialResult PseudoTerminal::read(std::span<std::uint8_t> buffer) {
  bool disconnected = false;
  return read_fd(master_fd_, buffer, io_errno_, disconnected);
}

SerialResult PseudoTerminal::write(std::span<const std::uint8_t> bytes) {
  return write_fd(master_fd_, bytes, io_errno_);
}

}  // namespace gazestab::hal
