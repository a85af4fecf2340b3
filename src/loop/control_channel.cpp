#include "loop/control_channel.hpp"

#include <algorithm>
#include <cmath>

namespace gazestab::loop {
namespace {

// The word: bit 0 enabled, 1..3 source, 4..15 holds, 16..31 depth_mm, 32..63 sequence. The holds
// only need to differ from the last applied (each post waits for the loop to apply it).
constexpr std::uint32_t kHoldMask = (1U << 12) - 1;

}  // namespace

std::uint64_t ControlRequest::pack() const noexcept {
  return (enabled ? 1U : 0U) | static_cast<std::uint64_t>(source) << 1 |
         static_cast<std::uint64_t>(holds & kHoldMask) << 4 | static_cast<std::uint64_t>(depth_mm) << 16 |
         static_cast<std::uint64_t>(sequence) << 32;
}

ControlRequest ControlRequest::unpack(std::uint64_t word) noexcept {
  ControlRequest r;
  r.enabled = (word & 1U) != 0;
  r.source = static_cast<est::Source>((word >> 1) & 0x7U);
  r.holds = static_cast<std::uint32_t>(word >> 4) & kHoldMask;
  r.depth_mm = static_cast<std::uint16_t>(word >> 16);
  r.sequence = static_cast<std::uint32_t>(word >> 32);
  return r;
}

std::uint16_t ControlRequest::depth_in_mm(double depth_m) noexcept {
  if (!(depth_m > 0.0)) return 0;
  return static_cast<std::uint16_t>(std::lround(std::min(depth_m * 1000.0, 65535.0)));
}

std::uint32_t ControlChannel::post(ControlRequest request) noexcept {
  request.sequence = ++next_sequence_;
  request_.store(request.pack(), std::memory_order_release);
  return request.sequence;
}

void ControlChannel::apply(GazeController& controller) noexcept {
  const ControlRequest wanted = this->wanted();
  if (wanted.enabled != applied_.enabled) controller.set_enabled(wanted.enabled);
  if (wanted.source != applied_.source) controller.set_source(wanted.source);
  if (wanted.holds != applied_.holds) controller.hold();
  if (wanted.depth_mm != applied_.depth_mm) controller.set_depth(wanted.depth_mm / 1000.0);
  applied_ = wanted;
}

void ControlChannel::publish(const GazeController& controller) noexcept {
  ControlState s;
  s.report = controller.report();
  s.counters = controller.counters();
  s.enabled = controller.enabled();
  const auto& estimator = controller.estimator().status();
  s.configured = estimator.configured;
  s.fallback = estimator.fallback;
  s.fallback_changes = estimator.fallback_changes;
  s.has_reference = controller.stabilizer().has_reference();
  const auto& reference = controller.stabilizer().reference();
  for (int i = 0; i < 3; ++i) s.reference[static_cast<std::size_t>(i)] = static_cast<float>(reference(i));
  s.depth_m = static_cast<float>(controller.stabilizer().depth());
  s.applied_sequence = applied_.sequence;
  state_.publish(s);
}

}  // namespace gazestab::loop
