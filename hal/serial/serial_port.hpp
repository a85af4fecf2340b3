// Raw termios serial port for the Xsens MTx (and any byte-stream device): non-blocking reads
// and writes with three-way results, clear error texts, and a reopen() path after an unplug.
// Thin OS access only; no protocol knowledge.
//
// Latency note (xsens-mt-protocol.md §4): the Xsens USB-serial converter is an FTDI chip
// (VID 0x0403, PID 0xD388..0xD38F; or VID 0x2639 PID 0xD00D). FTDI chips hold received bytes
// for up to their latency timer, 16 ms by default, before sending a USB packet: at 100 Hz that
// is more than a whole sample period. Lower it to 1 ms with
//   echo 1 > /sys/bus/usb-serial/devices/ttyUSB0/latency_timer     (or a udev rule), or
//   setserial /dev/ttyUSB0 low_latency
// open() also sets ASYNC_LOW_LATENCY through TIOCSSERIAL when the driver supports it (on
// ftdi_sio this sets the latency timer to 1 ms); failure is ignored (ptys, most USB-ACM).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace gazestab::hal {

/// Three-way result of a non-blocking transfer, as ArduPilot's UART/CAN interfaces:
/// error (see error()), nothing (would block), or ok with `bytes` transferred.
struct SerialResult {
  enum class Status : std::int8_t { error = -1, nothing = 0, ok = 1 };
  Status status = Status::nothing;
  std::size_t bytes = 0;

  bool ok() const { return status == Status::ok; }
  bool error() const { return status == Status::error; }
};

struct SerialConfig {
  std::uint32_t baud = 115200;  ///< 9600 .. 921600 (termios B* rates)
  unsigned stop_bits = 1;       ///< 1 (the MTx's default, [UM] p-39) or 2: MTx made before 2008 need 2 (note 21)
  bool low_latency = true;      ///< try ASYNC_LOW_LATENCY (TIOCSSERIAL)
};

/// True when `baud` is one this port can set (9600, 19200, 38400, 57600, 115200, 230400,
/// 460800, 921600).
bool serial_baud_supported(std::uint32_t baud);

class SerialPort {
 public:
  SerialPort() = default;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  ~SerialPort();

  /// Opens `path` raw 8N1/8N2, non-blocking, flushed. On failure returns false and error()
  /// says why, e.g. "/dev/ttyUSB0: no such device (is it plugged in?)" (ENOENT) or
  /// "...: permission denied (is the user in group dialout?)" (EACCES). Not real-time safe.
  bool open(std::string_view path, const SerialConfig& config);
  /// Closes and opens the same path with the same settings: the recovery after disconnected().
  bool reopen();
  void close();

  /// Real-time safe while the port works: one read(2), never blocks. An unplugged device
  /// (EIO, or end of file with POLLHUP) returns error and sets disconnected().
  SerialResult read(std::span<std::uint8_t> buffer);
  /// Real-time safe: one write(2), never blocks; may write fewer bytes than given.
  SerialResult write(std::span<const std::uint8_t> bytes);
  /// Blocks up to `timeout_ms` for input (poll); for tools, not for the real-time loop.
  bool wait_readable(int timeout_ms) const;

  bool is_open() const { return fd_ >= 0; }
  bool disconnected() const { return disconnected_; }
  int fd() const { return fd_; }
  const std::string& path() const { return path_; }
  /// Why open() or the first failed read/write failed; empty when nothing failed. Allocates.
  std::string error() const;

 private:
  int fd_ = -1;
  bool disconnected_ = false;
  std::string path_;
  SerialConfig config_{};
  std::string error_;
  int io_errno_ = 0;
};

/// A pseudo-terminal pair (posix_openpt, grantpt, unlockpt, ptsname) in raw mode, for device
/// emulators: the emulator owns the master side, clients open slave_path() as a serial port.
/// A slave descriptor is kept open so the master never reads EIO while no client is attached.
class PseudoTerminal {
 public:
  PseudoTerminal() = default;
  PseudoTerminal(const PseudoTerminal&) = delete;
  PseudoTerminal& operator=(const PseudoTerminal&) = delete;
  ~PseudoTerminal();

  bool open();
  void close();
  /// Non-blocking transfers on the master side, same results as SerialPort.
  SerialResult read(std::span<std::uint8_t> buffer);
  SerialResult write(std::span<const std::uint8_t> bytes);

  int master_fd() const { return master_fd_; }
  const std::string& slave_path() const { return slave_path_; }
  std::string error() const;

 private:
  int master_fd_ = -1;
  int slave_fd_ = -1;
  std::string slave_path_;
  std::string error_;
  int io_errno_ = 0;
};

}  // namespace gazestab::hal
