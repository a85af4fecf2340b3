// gazestab-mtx: emulates an Xsens MTx on a pseudo-terminal, for tests and bench work.
// Prints the slave path on the first stdout line, answers the configuration messages like the
// device (MID+1 acks, Error 0x04 for unknown messages), and in Measurement state streams MTData
// at the configured period (absolute-deadline clock_nanosleep) with the gyro signal it is given.
//
// Runs until SIGTERM or SIGINT (then removes its --link and closes the pty: an unplug).
//
// Examples:
// Rates of turn are typed in deg/s, as every angle of the tools (docs/cli.md); the MTx sends
// rad/s.
//   gazestab-mtx --gyro 5 0 -10                    # constant rate of turn, deg/s
//   gen_signal | gazestab-mtx --gyro-file -        # lines "t gx gy gz", t in s since measuring,
//                                                  # deg/s; nan, inf, -inf and huge values (1e9)
//                                                  # are sent as given (fault tests)
//   gazestab-mtx --corrupt-every 10 --stop-after 2 # flip a byte in every 10th frame, silent after 2 s
//   gazestab-mtx --link /tmp/mtx0                  # /tmp/mtx0 -> the pty (made atomically, removed at
//                                                  # exit): a restarted emulator is a re-plugged MTx
//   gazestab-mtx --measuring                       # streams from the start, as a powered-up MTx does
//   gazestab-mtx --measuring --baud-mismatch 115200:57600
//                                                  # every byte both ways as a UART at the second rate
//                                                  # reads the first (uart_resample.hpp): a wrong baud
#include <fcntl.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <optional>

#include <array>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <numbers>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "serial/serial_port.hpp"
#include "uart_resample.hpp"
#include "xsens_mt/mt_data.hpp"
#include "xsens_mt/mt_frame.hpp"
#include "xsens_mt/mt_parser.hpp"
#include "common/cli.hpp"

namespace {

using namespace gazestab;
using Vec3 = std::array<float, 3>;

constexpr std::uint32_t kEmulatedDid = xsens::DID_TYPEH_MT | 0x0123;
constexpr std::int64_t kIdleTickNs = 1'000'000;

std::int64_t now_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1'000'000'000LL + ts.tv_nsec;
}

void sleep_until(std::int64_t deadline_ns) {
  const timespec ts{deadline_ns / 1'000'000'000LL, deadline_ns % 1'000'000'000LL};
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

/// deg/s -> the rad/s the MTx sends.
Vec3 rad_s_of(double x_deg_s, double y_deg_s, double z_deg_s) {
  constexpr double kRad = std::numbers::pi / 180.0;
  return {static_cast<float>(x_deg_s * kRad), static_cast<float>(y_deg_s * kRad), static_cast<float>(z_deg_s * kRad)};
}

/// The gyro signal: a constant, or timed lines "t gx gy gz" (deg/s) read without blocking from a
/// file or a pipe ("-" = stdin); the latest line with t <= elapsed time applies.
class GyroSource {
 public:
  explicit GyroSource(const Vec3& constant_rad_s) : value_(constant_rad_s) {}

  bool open(const std::string& path) {
    fd_ = path == "-" ? STDIN_FILENO : ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    return fd_ >= 0 && ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) | O_NONBLOCK) == 0;
  }

  const Vec3& at(double elapsed_s) {
    read_lines();
    while (!pending_.empty() && pending_.front().t <= elapsed_s) {
      value_ = pending_.front().gyr;
      pending_.pop_front();
    }
    return value_;
  }

 private:
  struct Point {
    double t;
    Vec3 gyr;  ///< rad/s
  };

  void read_lines() {
    std::array<char, 4096> chunk{};
    ssize_t n = 0;
    while (fd_ >= 0 && (n = ::read(fd_, chunk.data(), chunk.size())) > 0) {
      text_.append(chunk.data(), static_cast<std::size_t>(n));
    }
    for (std::size_t end = text_.find('\n'); end != std::string::npos; end = text_.find('\n')) {
      double t = 0.0, x = 0.0, y = 0.0, z = 0.0;
      if (std::sscanf(text_.c_str(), "%lf %lf %lf %lf", &t, &x, &y, &z) == 4) {
        pending_.push_back({t, rad_s_of(x, y, z)});
      }
      text_.erase(0, end + 1);
    }
  }

  int fd_ = -1;
  Vec3 value_;
  std::string text_;
  std::deque<Point> pending_;
};

struct Faults {
  unsigned corrupt_every = 0;  ///< flip one payload bit in every Nth MTData frame (0 = never)
  double stop_after_s = 0.0;   ///< go silent this long after the first GoToMeasurement (0 = never)
  /// Set: the host's UART runs at another rate than the emulated MTx's (both directions).
  std::optional<tools::UartLink> baud_mismatch;
};

/// "115200:57600" -> the MTx sends at 115200, the host reads at 57600.
std::optional<tools::UartLink> parse_baud_pair(const std::string& text) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) return std::nullopt;
  char* end = nullptr;
  const unsigned long mtx = std::strtoul(text.c_str(), &end, 10);
  if (end != text.c_str() + colon) return std::nullopt;
  const unsigned long host = std::strtoul(text.c_str() + colon + 1, &end, 10);
  if (*end != '\0' || mtx < 1200 || host < 1200 || mtx > 4'000'000 || host > 4'000'000) return std::nullopt;
  return tools::UartLink{static_cast<std::uint32_t>(mtx), static_cast<std::uint32_t>(host), 1};
}

/// Removes `link` if it still points to `target` (a newer emulator may have taken it over).
void remove_link_to(const std::string& target, const std::string& link) {
  std::array<char, 256> buf{};
  const ssize_t n = ::readlink(link.c_str(), buf.data(), buf.size() - 1);
  if (n > 0 && std::string(buf.data(), static_cast<std::size_t>(n)) == target) ::unlink(link.c_str());
}

std::atomic<bool> g_stop{false};
void on_signal(int /*signal*/) { g_stop.store(true); }

/// A symlink `link` -> `target`, replacing any earlier one atomically (symlink + rename).
bool make_link(const std::string& target, const std::string& link) {
  const std::string tmp = link + ".tmp" + std::to_string(::getpid());
  ::unlink(tmp.c_str());
  return ::symlink(target.c_str(), tmp.c_str()) == 0 && ::rename(tmp.c_str(), link.c_str()) == 0;
}

class MtxEmulator {
 public:
  MtxEmulator(hal::PseudoTerminal& pty, GyroSource& gyro, const Faults& faults)
      : pty_(pty), gyro_(gyro), faults_(faults) {}

  /// Measurement state from the start with calibrated data (a powered-up MTx streams at once).
  void start_measuring(std::int64_t now) {
    output_mode_ = xsens::OUTPUTMODE_CALIB;
    go_to_measurement(now);
  }

  /// One cycle: answer pending requests, send a sample when due; returns the next deadline.
  std::int64_t step(std::int64_t now) {
    if (silent(now)) return now + kIdleTickNs;
    answer_requests(now);
    if (measuring_ && now >= next_sample_ns_) {
      send_sample(now);
      next_sample_ns_ += xsens::period_to_ns(period_);
    }
    const std::int64_t idle = now + kIdleTickNs;
    return measuring_ && next_sample_ns_ < idle ? next_sample_ns_ : idle;
  }

 private:
  bool silent(std::int64_t now) const {
    return faults_.stop_after_s > 0.0 && started_ns_ != 0 &&
           static_cast<double>(now - started_ns_) * 1e-9 >= faults_.stop_after_s;
  }

  void answer_requests(std::int64_t now) {
    std::array<std::uint8_t, 256> bytes{};
    for (hal::SerialResult got = pty_.read(bytes); got.ok(); got = pty_.read(bytes)) {
      std::span<const std::uint8_t> received = std::span(bytes).first(got.bytes);
      std::vector<std::uint8_t> garbled;
      if (faults_.baud_mismatch) {  // the host sends at its rate, the MTx reads at its own
        const auto& m = *faults_.baud_mismatch;
        garbled = tools::uart_resample(received, {m.receiver_baud, m.sender_baud, 1});
        received = garbled;
      }
      parser_.feed_all(received, [&](const xsens::MtMessage& request) { answer(request, now); });
    }
  }

  void answer(const xsens::MtMessage& request, std::int64_t now) {
    using xsens::Mid;
    const auto mid = static_cast<Mid>(request.mid);
    if (mid == Mid::GoToConfig) {
      measuring_ = false;
      return send(xsens::ack_of(mid), {});
    }
    if (measuring_ && mid != Mid::GoToMeasurement) return send_error(xsens::ErrorCode::MESSAGEINVALID);
    switch (mid) {
      case Mid::GoToMeasurement: return go_to_measurement(now);
      case Mid::ReqDID: return send_u32(xsens::ack_of(mid), kEmulatedDid);
      case xsens::SetOutputMode: return setting_u16(request, output_mode_);
      case xsens::SetOutputSettings: return setting_u32(request);
      case xsens::SetPeriod: return set_period(request);
      default: return send_error(xsens::ErrorCode::MESSAGEINVALID);
    }
  }

  void go_to_measurement(std::int64_t now) {
    layout_ = xsens::mtdata_layout(output_mode_, output_settings_);
    if (!layout_.supported) return send_error(xsens::ErrorCode::PARAMETERINVALID);
    if (!measuring_) next_sample_ns_ = now + xsens::period_to_ns(period_);
    if (started_ns_ == 0) started_ns_ = now;
    measuring_ = true;
    send(xsens::ack_of(xsens::Mid::GoToMeasurement), {});
  }

  // Req (LEN 0) replies the value; Set (LEN 2) stores it and acks without data.
  void setting_u16(const xsens::MtMessage& request, std::uint16_t& value) {
    if (request.data.empty()) return send_u16(static_cast<std::uint8_t>(request.mid + 1), value);
    if (request.data.size() != 2) return send_error(xsens::ErrorCode::MESSAGEINVALID);
    value = xsens::get_u16_be(request.data.first<2>());
    send(static_cast<std::uint8_t>(request.mid + 1), {});
  }

  void setting_u32(const xsens::MtMessage& request) {
    if (request.data.empty()) return send_u32(xsens::ack_of(xsens::SetOutputSettings), output_settings_);
    if (request.data.size() != 4) return send_error(xsens::ErrorCode::MESSAGEINVALID);
    output_settings_ = xsens::get_u32_be(request.data.first<4>());
    send(xsens::ack_of(xsens::SetOutputSettings), {});
  }

  void set_period(const xsens::MtMessage& request) {
    if (request.data.size() == 2) {
      const std::uint16_t period = xsens::get_u16_be(request.data.first<2>());
      if (period < xsens::PERIOD_MIN || period > xsens::PERIOD_MAX) {
        return send_error(xsens::ErrorCode::PERIODINVALID);
      }
    }
    setting_u16(request, period_);
  }

  void send_sample(std::int64_t now) {
    xsens::MtSample sample;
    sample.temp = 25.0F;
    sample.acc = {0.0F, 0.0F, 9.81F};
    sample.gyr = gyro_.at(static_cast<double>(now - started_ns_) * 1e-9);
    sample.mag = {0.3F, 0.1F, -0.8F};
    sample.quat = {1.0F, 0.0F, 0.0F, 0.0F};
    sample.matrix = {1.0F, 0.0F, 0.0F, 0.0F, 1.0F, 0.0F, 0.0F, 0.0F, 1.0F};
    sample.counter = counter_++;
    std::array<std::uint8_t, 128> payload{};
    const std::size_t length = xsens::encode_mtdata(sample, layout_, payload);
    ++frames_;
    const bool corrupt = faults_.corrupt_every != 0 && frames_ % faults_.corrupt_every == 0;
    send(xsens::to_byte(xsens::Mid::MTData), std::span(payload).first(length), corrupt);
  }

  void send_u16(std::uint8_t mid, std::uint16_t value) {
    std::array<std::uint8_t, 2> data{};
    xsens::put_u16_be(value, data);
    send(mid, data);
  }
  void send_u32(std::uint8_t mid, std::uint32_t value) {
    std::array<std::uint8_t, 4> data{};
    xsens::put_u32_be(value, data);
    send(mid, data);
  }
  void send_error(xsens::ErrorCode code) {
    const std::array<std::uint8_t, 1> data{static_cast<std::uint8_t>(code)};
    send(xsens::to_byte(xsens::Mid::Error), data);
  }
  // `corrupt` flips one bit after the checksum is computed, so the frame arrives damaged.
  void send(std::uint8_t mid, std::span<const std::uint8_t> data, bool corrupt = false) {
    std::array<std::uint8_t, xsens::MAXSHORTMSGLEN> frame{};
    const std::size_t size = xsens::build_frame(xsens::BID_MASTER, mid, data, frame);
    if (corrupt) frame[1 + frames_ % (size - 1)] ^= 0x10;
    std::span<const std::uint8_t> out = std::span(frame).first(size);
    std::vector<std::uint8_t> garbled;
    if (faults_.baud_mismatch) {
      garbled = tools::uart_resample(out, *faults_.baud_mismatch);
      out = garbled;
    }
    if (!out.empty() && !pty_.write(out).ok()) ++write_failures_;
  }

  hal::PseudoTerminal& pty_;
  GyroSource& gyro_;
  Faults faults_;
  xsens::MtParser parser_{xsens::MAXSHORTDATALEN};
  std::uint16_t output_mode_ = xsens::OUTPUTMODE_ORIENT;  // factory default ([UM] p-30)
  std::uint32_t output_settings_ = xsens::OUTPUTSETTINGS_TIMESTAMP_SAMPLECNT;
  std::uint16_t period_ = xsens::PERIOD_100HZ;
  xsens::MtDataLayout layout_{};
  bool measuring_ = false;
  std::int64_t next_sample_ns_ = 0;
  std::int64_t started_ns_ = 0;
  std::uint16_t counter_ = 0;
  std::uint64_t frames_ = 0;
  std::uint64_t write_failures_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Emulates an Xsens MTx on a pseudo-terminal; prints the slave path first.", "gazestab-mtx"};
  cli::apply(app, "gazestab-mtx");
  std::vector<double> gyro_deg_s{0.0, 0.0, 0.0};
  std::string gyro_file;
  Faults faults;
  app.add_option("--gyro", gyro_deg_s, "constant rate of turn X Y Z, deg/s")->expected(3)->check(cli::finite());
  app.add_option("--gyro-file", gyro_file,
                 "lines 't gx gy gz' (t in s since GoToMeasurement, rates in deg/s), - = stdin");
  app.add_option("--corrupt-every", faults.corrupt_every, "flip a byte in every Nth MTData frame (0 = never)");
  app.add_option("--stop-after", faults.stop_after_s, "go silent S seconds after GoToMeasurement (0 = never)")
      ->check(cli::finite_in(0.0, 1e6, "s"));
  std::string link;
  app.add_option("--link", link, "a symlink to the pty at this path (replaced atomically, removed at exit)");
  bool measuring = false;
  app.add_flag("--measuring", measuring, "stream calibrated data from the start, as a powered-up MTx");
  std::string baud_pair;
  app.add_option("--baud-mismatch", baud_pair,
                 "MTX_BAUD:HOST_BAUD, bit/s: bytes both ways as a UART at the other rate reads them");
  if (const auto status = cli::parse(app, argc, argv)) return *status;
  if (!baud_pair.empty()) {
    faults.baud_mismatch = parse_baud_pair(baud_pair);
    if (!faults.baud_mismatch) {
      return cli::refuse("gazestab-mtx", "--baud-mismatch wants MTX_BAUD:HOST_BAUD, e.g. 115200:57600");
    }
  }

  GyroSource source(rad_s_of(gyro_deg_s[0], gyro_deg_s[1], gyro_deg_s[2]));
  if (!gyro_file.empty() && !source.open(gyro_file)) {
    fmt::print(stderr, "gazestab-mtx: {}\n", cli::os_error("--gyro-file " + gyro_file));
    return cli::kExitFailure;
  }
  gazestab::hal::PseudoTerminal pty;
  if (!pty.open()) {
    fmt::print(stderr, "gazestab-mtx: {}\n", pty.error());
    return cli::kExitFailure;
  }
  if (!link.empty() && !make_link(pty.slave_path(), link)) {
    fmt::print(stderr, "gazestab-mtx: {}\n", cli::os_error("--link " + link));
    return cli::kExitFailure;
  }
  struct sigaction action {};
  action.sa_handler = &on_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  fmt::print("{}\n", pty.slave_path());
  std::fflush(stdout);
  MtxEmulator emulator(pty, source, faults);
  if (measuring) emulator.start_measuring(now_ns());
  while (!g_stop.load()) sleep_until(emulator.step(now_ns()));
  if (!link.empty()) remove_link_to(pty.slave_path(), link);
  return 0;
}
