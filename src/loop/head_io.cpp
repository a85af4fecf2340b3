#include "loop/head_io.hpp"

#include <algorithm>
#include <numbers>

namespace gazestab::loop {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
/// A receive time this far after the cycle's time is on another clock (a read takes microseconds).
constexpr std::int64_t kMaxStampLeadNs = 100'000'000;

Joint head_joint(int i) { return static_cast<Joint>(kNumTorsoJoints + i); }
std::size_t joint_index(int head_i) { return static_cast<std::size_t>(index(head_joint(head_i))); }

}  // namespace

bool HeadState::all_boards_streaming() const noexcept {
  for (const auto b : boards) {
    if (b != BoardLifecycle::State::streaming) return false;
  }
  return true;
}

bool HeadState::any_board_failed() const noexcept {
  for (std::size_t i = 0; i < boards.size(); ++i) {
    if (boards[i] != BoardLifecycle::State::streaming && board_failures[i] > 0) return true;
  }
  return false;
}

BoardReport report_of(const BoardLifecycle& board) noexcept {
  using R = BoardLifecycle::Restart;
  BoardReport r;
  r.state = board.state();
  r.last_restart = board.last_restart();
  for (const R why : {R::silent, R::broadcast_gap, R::mode_changed, R::firmware_reply, R::requested}) {
    r.resets += board.restarts(why);
  }
  r.failures = board.consecutive_failures();
  r.reenables = board.reenables();
  return r;
}

HeadIo::HeadIo(const RobotDescription& robot, const HeadIoParams& params)
    : params_(params),
      map_(robot),
      frames_(map_),
      encoders_(robot, params.encoders),
      imu_(xsens::mtdata_layout(params.imu.output_mode, params.imu.output_settings),
           params.gyro_range_rad_s),
      imu_config_(params.imu),
      plausibility_(params.plausibility, robot) {
  boards_.fill(BoardLifecycle(params.boards));
  for (int j = 0; j < kNumTorsoJoints; ++j) {  // one entry per board: a POSITION frame has both axes
    const auto joint = static_cast<Joint>(j);
    const auto address = map_.can(joint).address;
    const auto first = torso_boards_.begin();
    const auto end = first + num_torso_boards_;
    if (std::none_of(first, end, [&](const TorsoBoard& t) { return map_.can(t.joint).address == address; })) {
      torso_boards_[static_cast<std::size_t>(num_torso_boards_++)] = {joint, kNever};
    }
  }
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const icub_can::JointCan& can = map_.can(head_joint(i));
    velocity_move_[static_cast<std::size_t>(i)] = icub_can::encode_velocity_move(
        icub_can::axis_address(can), 0, icub_can::accel_to_can(params.command_accel_deg_s2, can));
    velocity_factor_[static_cast<std::size_t>(i)] = icub_can::velocity_factor(can);
  }
}

const HeadState& HeadIo::read(Transport& transport, std::int64_t now_ns) noexcept {
  state_.t_ns = now_ns;
  drain_can(transport, now_ns);
  watch_imu_link(transport);
  drain_imu(transport, now_ns);
  update_sensor_health();
  state_.encoders_fresh = positions_fresh(state_.joints, now_ns, params_.encoder_timeout_ns);
  state_.bus_off = transport.can_status().bus_off;
  update_foreign(now_ns);
  // Disabled, the boards are in position mode by our own command: no reset to look for, no
  // motion of ours to check.
  if (enabled_) {
    update_boards(now_ns);
    check_motion();
  }
  return state_;
}

void HeadIo::drain_can(Transport& transport, std::int64_t now_ns) noexcept {
  const CanBatch batch = transport.can_receive_batch(rx_frames_);
  if (batch.end == hal::IoResult::error) ++counters_.can_rx_errors;
  const std::span<hal::CanFrame> frames(rx_frames_.data(), batch.count);
  for (hal::CanFrame& frame : frames) {
    // The hardware stamps with its read, a little after the cycle's `now`: clamp to now. A
    // frame stamped 0 (a transport that does not stamp) or far ahead (another clock) would make
    // an encoder look fresh for ever or never: use now, and count it.
    std::int64_t& stamp = frame.rx_time_ns;
    if ((stamp <= 0 && stamp != now_ns) || stamp > now_ns + kMaxStampLeadNs) {
      ++counters_.can_rx_unstamped;
      stamp = now_ns;
    }
    stamp = std::min(stamp, now_ns);
  }
  frames_.apply(frames, encoders_, state_.joints);
  state_.can_frames = static_cast<std::uint32_t>(batch.count);
}

void HeadIo::drain_imu(Transport& transport, std::int64_t now_ns) noexcept {
  std::array<std::uint8_t, kImuReadChunk> bytes;  // not zeroed: only what a read returned is fed
  auto to_configurator = [this](const xsens::MtMessage& m) {
    if (imu_config_.in_progress()) imu_config_.on_message(m);
  };
  for (int i = 0; i < kMaxImuReadsPerCycle; ++i) {
    std::int64_t rx_ns = now_ns;
    const std::ptrdiff_t n = transport.imu_read(bytes, rx_ns);
    if (n < 0) ++counters_.imu_read_errors;
    if (n <= 0) break;
    // A sample is stamped with the read of the chunk that completed it: its last byte's arrival.
    imu_.feed(std::span(bytes.data(), static_cast<std::size_t>(n)), rx_ns > now_ns ? now_ns : rx_ns,
              to_configurator);
  }
  state_.new_gyro_samples = imu_.take_new_samples();
  state_.w_S = imu_.w_S();
  state_.w_S_stamp_ns = imu_.stamp_ns();
  state_.imu_fresh = imu_.fresh(now_ns, params_.imu_timeout_ns);
  state_.imu_configured = !params_.configure_imu || imu_config_.done();
  state_.imu_config_failed = imu_config_.failed();
  state_.imu_ever_ready |= state_.imu_configured && state_.new_gyro_samples > 0;
}

void HeadIo::watch_imu_link(Transport& transport) noexcept {
  const auto link = transport.imu_link();
  state_.sensors.imu_port_open = link.open;
  if (link.opens == imu_opens_) return;
  if (imu_opens_ != 0) ++counters_.imu_reconnects;
  imu_opens_ = link.opens;
  imu_.restart_stream();  // a half-read frame or a garbled episode of the old port is over
  if (params_.configure_imu) imu_config_.start();
}

void HeadIo::update_sensor_health() noexcept {
  auto& h = state_.sensors;
  const auto& enc = encoders_.counters();
  h.implausible_encoders = encoders_.implausible_mask();
  h.encoder_reanchors = static_cast<std::uint32_t>(enc.reanchors);
  h.reanchored_joint = static_cast<std::uint8_t>(index(encoders_.last_reanchored()));
  counters_.encoder_out_of_limits = enc.out_of_limits;
  counters_.encoder_jumps = enc.jumps;
  counters_.encoder_reanchors = enc.reanchors;
  h.gyro_implausible = imu_.gyro_implausible();
  counters_.gyro_rejected = imu_.rejected_samples();
  counters_.imu_bad_checksums = imu_.parser_stats().bad_checksum;
  const bool garbled = imu_.garbled(kImuGarbledNs);
  if (garbled && !h.imu_garbled) ++counters_.imu_garbled;
  h.imu_garbled = garbled;
  const auto& config = imu_config_.stats();
  counters_.imu_config_failures = config.failures;
  h.imu_config_failures = config.failures;
  h.imu_failed_step = imu_config_.failed_step();
  h.imu_failure = imu_config_.failure();
  h.imu_device_error = imu_config_.device_error();
  h.imu_retry_ns = imu_config_.backoff_ns();
}

void HeadIo::update_boards(std::int64_t now_ns) noexcept {
  const auto& fb = state_.joints;
  std::array<AxisObservation, kNumHeadJoints> observed{};
  std::int64_t head_heard_ns = kNever;
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto j = joint_index(i);
    auto& obs = observed[static_cast<std::size_t>(i)];
    obs.mode = fb.mode[j];
    obs.mode_stamp_ns = fb.status_seen[j] ? fb.mode_stamp_ns[j] : kNever;
    obs.heard_ns = std::max(fb.position_rx_ns[j], obs.mode_stamp_ns);
    obs.firmware_stamp_ns = fb.firmware_stamp_ns[j];
    head_heard_ns = std::max(head_heard_ns, obs.heard_ns);
  }
  for (int i = 0; i < kNumHeadJoints; ++i) {
    auto& obs = observed[static_cast<std::size_t>(i)];
    obs.head_heard_ns = head_heard_ns;
    auto& board = boards_[static_cast<std::size_t>(i)];
    board.update(obs, now_ns);
    state_.boards[static_cast<std::size_t>(i)] = board.state();
    state_.board_failures[static_cast<std::size_t>(i)] = board.consecutive_failures();
  }
  count_boards();
}

std::uint32_t HeadIo::board_changes() const noexcept {
  std::uint32_t sum = 0;
  for (const auto& b : boards_) sum += b.changes();
  return sum;
}

void HeadIo::count_boards() noexcept {
  const std::uint32_t changes = board_changes();
  if (changes == counted_changes_) return;
  counted_changes_ = changes;
  using R = BoardLifecycle::Restart;
  HeadIoCounters& c = counters_;
  c.board_retries = c.boards_failed = c.board_handshake_timeouts = c.board_confirm_timeouts = 0;
  c.board_resets_detected = c.board_backoff_retries = c.board_reenable_requests = c.board_reenables = 0;
  for (const auto& b : boards_) {
    c.board_retries += b.retries();
    c.boards_failed += b.failures();
    c.board_handshake_timeouts += b.restarts(R::handshake_timeout);
    c.board_confirm_timeouts += b.restarts(R::confirm_timeout);
    c.board_resets_detected += b.restarts(R::silent) + b.restarts(R::broadcast_gap) +
                               b.restarts(R::mode_changed) + b.restarts(R::firmware_reply);
    c.board_backoff_retries += b.restarts(R::back_off);
    c.board_reenable_requests += b.restarts(R::requested);
    c.board_reenables += b.reenables();
  }
}

void HeadIo::check_motion() noexcept {
  std::array<JointMotionInput, kNumHeadJoints> in{};
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const auto j = joint_index(i);
    in[k] = {sent_deg_s_[k], state_.joints.q_deg[j], state_.joints.q_stamp_ns[j],
             boards_[k].streaming() && !foreign_joint(i)};
  }
  const int bad = plausibility_.step(in);
  if (bad != MotionPlausibility::kNone) {
    // SET_VEL_SHIFT and the rest again to every head axis we command, not only the one caught:
    // boards reset together (one power line), and an axis commanded slowly hides a 16x scale
    // inside the tolerance. The references are zero until they all stream again anyway.
    for (int i = 0; i < kNumHeadJoints; ++i) {
      auto& board = boards_[static_cast<std::size_t>(i)];
      if (!board.streaming() || foreign_joint(i)) continue;
      board.restart(BoardLifecycle::Restart::requested);
      state_.boards[static_cast<std::size_t>(i)] = board.state();
    }
    implausible_joint_ = bad;
    auto& trip = state_.implausible;
    trip = {trip.trips + 1, static_cast<std::uint8_t>(bad),
            static_cast<float>(plausibility_.measured_deg_s(bad)),
            static_cast<float>(plausibility_.expected_deg_s(bad))};
    counters_.implausible_motion_trips = trip.trips;
    count_boards();
  }
  if (implausible_joint_ != MotionPlausibility::kNone &&
      boards_[static_cast<std::size_t>(implausible_joint_)].streaming()) {
    implausible_joint_ = MotionPlausibility::kNone;
  }
  state_.implausible_motion = implausible_joint_ != MotionPlausibility::kNone;
}

void HeadIo::update_foreign(std::int64_t now_ns) noexcept {
  counters_.foreign_command_frames = state_.joints.counters.foreign_commands;
  for (int g = 0; g < kNumHeadGroups; ++g) {
    const auto k = static_cast<std::size_t>(g);
    const std::int64_t stamp = state_.joints.foreign[k].stamp_ns;
    const bool active = stamp != kNever && now_ns - stamp < params_.foreign_command_quiet_ns;
    if (active && !state_.foreign[k]) ++counters_.foreign_command_episodes;
    state_.foreign[k] = active;
  }
}

bool HeadIo::write(Transport& transport, const HeadCommand& command, std::int64_t now_ns) noexcept {
  bool due = write_index_++ % static_cast<std::uint64_t>(params_.command_divider) == 0;
  if (enabled_) {
    if (due) send_references(transport, command);
    send_setup_frames(transport, now_ns);
  } else {
    due = park_next_ == 0;
    park(transport);
  }
  request_torso_broadcasts(transport, now_ns);
  if (imu_config_.in_progress() || imu_config_.failed()) {
    const auto request = imu_config_.poll(now_ns);
    if (!request.empty() && !transport.imu_write(request)) ++counters_.imu_write_errors;
  }
  return due;
}

void HeadIo::send_references(Transport& transport, const HeadCommand& command) noexcept {
  state_.neck_sent_rad_s = command.q_N_dot;
  std::array<double, kNumHeadJoints> deg_s;     // tx_frames_[m] asks deg_s[m] of
  std::array<std::size_t, kNumHeadJoints> of;  // head joint of[m]
  std::size_t n = 0;
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    sent_deg_s_[k] = 0.0;
    if (foreign_joint(i)) continue;  // another host commands the group: we leave it alone
    deg_s[n] = (i < 3 ? command.q_N_dot(i) : command.q_E_dot(i - 3)) / kDeg;
    tx_frames_[n] = velocity_move_[k];
    const auto speed = icub_can::velocity_to_can(deg_s[n], velocity_factor_[k]);
    icub_can::set_velocity_move_speed(tx_frames_[n], speed);
    of[n++] = k;
  }
  for (std::size_t m = 0; m < n;) {
    const CanBatch batch = transport.can_send_batch(std::span(tx_frames_.data() + m, n - m));
    for (const std::size_t sent = m + batch.count; m < sent; ++m) sent_deg_s_[of[m]] = deg_s[m];
    if (m == n) break;
    went_out(batch.end);  // frame m refused or failed, counted; the ones after it still go out
    ++m;
  }
}

void HeadIo::send_setup_frames(Transport& transport, std::int64_t now_ns) noexcept {
  // The common case: a streaming axis has no setup frame pending, and no slot turns the round.
  bool all_streaming = true;
  for (const auto& board : boards_) all_streaming = all_streaming && board.streaming();
  if (all_streaming) return;
  int budget = params_.setup_frames_per_cycle;
  for (int k = 0; k < kNumHeadJoints && budget > 0; ++k) {
    const int from_next = next_setup_joint_ + k;
    const int i = from_next < kNumHeadJoints ? from_next : from_next - kNumHeadJoints;  // mod, no division
    auto& board = boards_[static_cast<std::size_t>(i)];
    const auto frame = board.pending(now_ns);
    if (frame == BoardLifecycle::Frame::none || foreign_joint(i)) continue;
    --budget;  // a refused frame uses its slot too: the bus is busy, try again next cycle
    next_setup_joint_ = (i + 1) % kNumHeadJoints;
    if (!send(transport, setup_frame(i, frame))) continue;
    board.sent(frame, now_ns);
    if (frame == BoardLifecycle::Frame::get_control_mode) ++counters_.mode_queries;
  }
}

void HeadIo::request_torso_broadcasts(Transport& transport, std::int64_t now_ns) noexcept {
  if (state_.bus_off) return;
  for (int b = 0; b < num_torso_boards_; ++b) {
    auto& board = torso_boards_[static_cast<std::size_t>(b)];
    const std::int64_t heard = state_.joints.position_rx_ns[static_cast<std::size_t>(index(board.joint))];
    if (board.asked_ns == kNever) board.asked_ns = now_ns;  // the first request a retry period after start
    const bool silent = heard == kNever || now_ns - heard > params_.encoder_timeout_ns;
    if (!silent || now_ns - board.asked_ns < kTorsoBcastRetryNs) continue;
    board.asked_ns = now_ns;
    const auto axis = icub_can::axis_address(map_.can(board.joint));
    if (send(transport, icub_can::encode_set_bcast_policy(axis, icub_can::BCAST_HEAD_DEFAULT))) {
      ++counters_.torso_bcast_requests;
    }
  }
}

void HeadIo::park(Transport& transport) noexcept {
  if (park_next_ == 0) {
    send_references(transport, HeadCommand{});
    park_next_ = 1;
    return;
  }
  for (int budget = params_.setup_frames_per_cycle; budget > 0 && park_next_ <= kNumHeadJoints; --budget) {
    const int i = park_next_ - 1;
    // A refused frame is sent again next cycle; another host's group is left alone.
    if (foreign_joint(i) || send(transport, position_mode_frame(i))) ++park_next_;
  }
}

void HeadIo::set_enabled(bool enabled) noexcept {
  if (enabled == enabled_) return;
  enabled_ = enabled;
  park_next_ = 0;
  if (!enabled) return;
  for (int i = 0; i < kNumHeadJoints; ++i) {
    auto& board = boards_[static_cast<std::size_t>(i)];
    board.restart(BoardLifecycle::Restart::requested);
    state_.boards[static_cast<std::size_t>(i)] = board.state();
  }
  count_boards();
}

bool HeadIo::start_imu_configuration() noexcept {
  if (params_.configure_imu) return false;
  params_.configure_imu = true;
  if (imu_opens_ != 0) {
    imu_.restart_stream();
    imu_config_.start();
  }
  state_.imu_configured = false;
  return true;
}

hal::CanFrame HeadIo::position_mode_frame(int i) const noexcept {
  return icub_can::encode_set_control_mode(icub_can::axis_address(map_.can(head_joint(i))),
                                           icub_can::ControlMode::position);
}

hal::CanFrame HeadIo::setup_frame(int i, BoardLifecycle::Frame frame) const noexcept {
  const auto& can = map_.can(head_joint(i));
  const auto axis = icub_can::axis_address(can);
  using F = BoardLifecycle::Frame;
  switch (frame) {
    case F::firmware_version: return icub_can::encode_get_firmware_version(axis);
    case F::vel_shift: return icub_can::encode_set_vel_shift(axis, can.vel_shift);
    case F::vel_timeout:
      return icub_can::encode_set_vel_timeout(
          axis, static_cast<std::int16_t>(params_.board_velocity_timeout_ms));
    case F::bcast_policy: return icub_can::encode_set_bcast_policy(axis, icub_can::BCAST_HEAD_DEFAULT);
    case F::control_mode_velocity:
      return icub_can::encode_set_control_mode(axis, icub_can::ControlMode::velocity);
    case F::get_control_mode: return icub_can::encode_get_control_mode(axis);
    case F::none: break;
  }
  return {};
}

bool HeadIo::shutdown_step(Transport& transport) noexcept {
  if (shutdown_next_ >= 2 * kNumHeadJoints) return false;
  const int i = shutdown_next_ / 2;
  send(transport, shutdown_next_ % 2 == 0 ? icub_can::velocity_move(map_.can(head_joint(i)), 0.0)
                                          : position_mode_frame(i));
  ++shutdown_next_;
  return shutdown_next_ < 2 * kNumHeadJoints;
}

bool HeadIo::send(Transport& transport, const hal::CanFrame& frame) noexcept {
  return went_out(transport.can_send(frame));
}

bool HeadIo::went_out(hal::IoResult result) noexcept {
  if (result == hal::IoResult::nothing) ++counters_.can_tx_full;
  if (result == hal::IoResult::error) ++counters_.can_tx_errors;
  return result == hal::IoResult::ok;
}

}  // namespace gazestab::loop
