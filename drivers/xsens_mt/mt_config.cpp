#include "xsens_mt/mt_config.hpp"

#include <algorithm>

#include "xsens_mt/mt_data.hpp"

namespace gazestab::xsens {

std::string_view validate(const MtConfig& config) {
  if (config.period < PERIOD_MIN || config.period > PERIOD_MAX) {
    return "period must be 225 (512 Hz) .. 1152 (100 Hz)";
  }
  if (!mtdata_layout(config.output_mode, config.output_settings).supported) {
    return "output mode/settings not supported by the MTData decoder";
  }
  if (config.timeout_ns <= 0) return "timeout must be positive";
  if (config.retry_backoff_ns <= 0 || config.retry_backoff_max_ns < config.retry_backoff_ns) {
    return "retry back-off must be positive and at most its maximum";
  }
  return {};
}

std::string_view step_name(MtConfigurator::Step step) {
  switch (step) {
    case MtConfigurator::Step::idle: return "idle";
    case MtConfigurator::Step::go_to_config: return "GoToConfig";
    case MtConfigurator::Step::set_output_mode: return "SetOutputMode";
    case MtConfigurator::Step::set_output_settings: return "SetOutputSettings";
    case MtConfigurator::Step::set_period: return "SetPeriod";
    case MtConfigurator::Step::go_to_measurement: return "GoToMeasurement";
    case MtConfigurator::Step::done: return "done";
    case MtConfigurator::Step::failed: return "failed";
  }
  return "unknown";
}

void MtConfigurator::start() {
  backoff_ns_ = config_.retry_backoff_ns;
  restart();
  if (!validate(config_).empty()) fail(Failure::invalid_config);
}

void MtConfigurator::restart() {
  step_ = Step::go_to_config;
  failed_step_ = Step::idle;
  failure_ = Failure::none;
  device_error_ = 0;
  awaiting_ack_ = false;
  attempts_ = 0;
  retry_scheduled_ = false;
}

void MtConfigurator::retry_when_due(std::int64_t now_ns) {
  if (failure_ == Failure::invalid_config) return;
  if (!retry_scheduled_) {  // on_message() has no clock: the back-off starts at the next poll
    retry_scheduled_ = true;
    retry_at_ns_ = now_ns + backoff_ns_;
    return;
  }
  if (now_ns < retry_at_ns_) return;
  backoff_ns_ = std::min(2 * backoff_ns_, config_.retry_backoff_max_ns);
  restart();
}

Mid MtConfigurator::request_mid() const {
  switch (step_) {
    case Step::set_output_mode: return SetOutputMode;
    case Step::set_output_settings: return SetOutputSettings;
    case Step::set_period: return SetPeriod;
    case Step::go_to_measurement: return Mid::GoToMeasurement;
    default: return Mid::GoToConfig;
  }
}

std::size_t MtConfigurator::build_request() {
  std::array<std::uint8_t, 4> value{};
  std::span<const std::uint8_t> data;
  switch (step_) {
    case Step::set_output_mode:
    case Step::set_period:
      put_u16_be(step_ == Step::set_period ? config_.period : config_.output_mode,
                 std::span(value).first<2>());
      data = std::span(value).first(2);
      break;
    case Step::set_output_settings:
      put_u32_be(config_.output_settings, value);
      data = value;
      break;
    default: break;
  }
  return build_frame(request_mid(), data, tx_);
}

std::span<const std::uint8_t> MtConfigurator::poll(std::int64_t now_ns) {
  if (failed()) retry_when_due(now_ns);
  if (!in_progress()) return {};
  if (awaiting_ack_) {
    if (now_ns < deadline_ns_) return {};
    ++stats_.timeouts;
    if (attempts_ > config_.retries) {
      fail(Failure::timeout);
      return {};
    }
  }
  ++attempts_;
  ++stats_.sent;
  awaiting_ack_ = true;
  deadline_ns_ = now_ns + config_.timeout_ns;
  return std::span(tx_).first(build_request());
}

void MtConfigurator::on_message(const MtMessage& message) {
  if (!in_progress() || !awaiting_ack_) {
    ++stats_.ignored;
    return;
  }
  if (message.mid == ack_of(request_mid())) {
    step_ = static_cast<Step>(static_cast<std::uint8_t>(step_) + 1U);
    awaiting_ack_ = false;
    attempts_ = 0;
  } else if (const auto code = error_code_of(message)) {
    device_error_ = *code;
    fail(Failure::device_error);
  } else {
    ++stats_.ignored;
  }
}

void MtConfigurator::fail(Failure failure) {
  ++stats_.failures;
  failed_step_ = step_;
  failure_ = failure;
  step_ = Step::failed;
  awaiting_ack_ = false;
}

std::string_view MtConfigurator::failure_text() const {
  if (failure_ == Failure::invalid_config) return validate(config_);
  return xsens::failure_text(failure_, device_error_);
}

std::string_view failure_text(MtConfigurator::Failure failure, std::uint8_t device_error) {
  switch (failure) {
    case MtConfigurator::Failure::none: return {};
    case MtConfigurator::Failure::invalid_config: return "invalid configuration";
    case MtConfigurator::Failure::timeout: return "no acknowledge before timeout (all retries used)";
    case MtConfigurator::Failure::device_error: return error_text(device_error);
  }
  return {};
}

}  // namespace gazestab::xsens
