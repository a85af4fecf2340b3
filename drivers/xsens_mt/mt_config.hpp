// Non-blocking configuration sequence for an MTx: GoToConfig, SetOutputMode, SetOutputSettings,
// SetPeriod, GoToMeasurement. Each request must be acknowledged by MID + 1 within a timeout and
// is re-sent up to `retries` times; an Error (0x42) reply fails the sequence with its code. A
// failed sequence is started again after a back-off (doubled after each failure up to its
// maximum, back to the first after start()).
// No I/O: the caller sends what poll() returns and passes every received message to
// on_message(). Time is a monotonic clock in ns, passed in. Real-time safe.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include "xsens_mt/mt_frame.hpp"
#include "xsens_mt/mt_protocol.hpp"

namespace gazestab::xsens {

struct MtConfig {
  std::uint16_t output_mode = OUTPUTMODE_CALIB;
  std::uint32_t output_settings = OUTPUTSETTINGS_TIMESTAMP_SAMPLECNT;
  std::uint16_t period = PERIOD_100HZ;  ///< 1/115200 s, PERIOD_MIN..PERIOD_MAX
  unsigned retries = 3;                 ///< re-sends per request after the first one
  std::int64_t timeout_ns = 500'000'000;  ///< per attempt; [MTComm] TO_DEFAULT 500 ms
  std::int64_t retry_backoff_ns = 1'000'000'000;       ///< a failed sequence restarts after this ...
  std::int64_t retry_backoff_max_ns = 30'000'000'000;  ///< ... doubled per failure up to this
};

/// Why `config` cannot be used, or an empty view when it is valid.
std::string_view validate(const MtConfig& config);

class MtConfigurator {
 public:
  enum class Step : std::uint8_t {
    idle,
    go_to_config,
    set_output_mode,
    set_output_settings,
    set_period,
    go_to_measurement,
    done,
    failed,
  };
  enum class Failure : std::uint8_t { none, invalid_config, timeout, device_error };
  struct Stats {
    std::uint32_t sent = 0;      ///< request frames handed out, retries included
    std::uint32_t timeouts = 0;  ///< attempts that expired without an ack
    std::uint32_t ignored = 0;   ///< received messages that were neither ack nor error
    std::uint32_t failures = 0;  ///< sequences that failed (each retried after the back-off)
  };

  explicit MtConfigurator(const MtConfig& config) : config_(config) {}

  /// (Re)starts the sequence at GoToConfig with the first back-off; fails at once with
  /// invalid_config if validate() does (never retried).
  void start();
  /// The frame to send now: the current request when it is due (first attempt, or retry after
  /// a timeout, or GoToConfig again once a failed sequence's back-off has passed), else an empty
  /// span. The span stays valid until the next poll().
  std::span<const std::uint8_t> poll(std::int64_t now_ns);
  /// Consumes one received message: the awaited ack advances, an Error fails, others are counted.
  void on_message(const MtMessage& message);

  Step step() const { return step_; }
  bool done() const { return step_ == Step::done; }
  bool failed() const { return step_ == Step::failed; }
  bool in_progress() const { return step_ != Step::idle && !done() && !failed(); }
  Failure failure() const { return failure_; }
  Step failed_step() const { return failed_step_; }
  std::uint8_t device_error() const { return device_error_; }
  /// Human-readable reason of the failure (the device's error text for device_error).
  std::string_view failure_text() const;
  /// The wait after the latest failure before the sequence restarts.
  std::int64_t backoff_ns() const { return backoff_ns_; }
  const Stats& stats() const { return stats_; }

 private:
  Mid request_mid() const;
  std::size_t build_request();
  void fail(Failure failure);
  void restart();
  void retry_when_due(std::int64_t now_ns);

  MtConfig config_;
  Step step_ = Step::idle;
  Step failed_step_ = Step::idle;
  Failure failure_ = Failure::none;
  std::uint8_t device_error_ = 0;
  bool awaiting_ack_ = false;
  unsigned attempts_ = 0;
  std::int64_t deadline_ns_ = 0;
  std::int64_t backoff_ns_ = 0;
  std::int64_t retry_at_ns_ = 0;
  bool retry_scheduled_ = false;
  Stats stats_{};
  std::array<std::uint8_t, LEN_MSGHEADERCS + 4> tx_{};
};

/// The datasheet name of the request sent in `step` ("GoToConfig", ...), or the state name.
std::string_view step_name(MtConfigurator::Step step);
/// Why a sequence failed: `device_error` is the Error message's code for device_error (text of
/// error_text()); invalid_config says only that (validate() names the field).
std::string_view failure_text(MtConfigurator::Failure failure, std::uint8_t device_error);

}  // namespace gazestab::xsens
