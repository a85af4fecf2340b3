#include "bus_view.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "icub_can/icub_can_codec.hpp"

namespace gazestab::faults {
namespace {

std::int64_t monotonic_ns() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

}  // namespace

double monotonic_s() { return static_cast<double>(monotonic_ns()) * 1e-9; }

std::optional<HeadCmd> head_command(const JointMap& map, const Rx& r) {
  using icub_can::Cmd;
  const auto p = icub_can::decode_polling(r.f);
  if (!p || p->source != 0 || p->dest < 1 || p->dest > 3) return std::nullopt;  // head boards: 1..3
  const auto joint = map.joint_at(p->target());
  if (!joint) return std::nullopt;
  HeadCmd c;
  c.t = r.t;
  c.joint = static_cast<std::size_t>(index(*joint) - kNumTorsoJoints);
  if (p->is(Cmd::VELOCITY_MOVE) && p->nargs == 4) {
    c.velocity = true;
    c.deg_s = icub_can::velocity_from_can(p->i16(0), map.can(*joint));
    return c;
  }
  if (p->is(Cmd::SET_CONTROL_MODE) && p->nargs == 1) {
    c.mode = p->u8(0);
    return c;
  }
  return std::nullopt;
}

bool BusView::open(const std::string& iface, std::span<const hal::CanFilter> filters, std::string& error) {
  if (!socket_.open(iface)) {
    error = socket_.error();
    return false;
  }
  // Room for seconds of broadcasts (~1.5 kframes/s) while this process is descheduled.
  const int size = 8 << 20;
  if (::setsockopt(socket_.fd(), SOL_SOCKET, SO_RCVBUFFORCE, &size, sizeof size) != 0) {
    ::setsockopt(socket_.fd(), SOL_SOCKET, SO_RCVBUF, &size, sizeof size);
  }
  if (!socket_.set_filters(filters)) {
    error = socket_.error();
    return false;
  }
  log_.reserve(200'000);
  return true;
}

bool BusView::send_waiting(const hal::CanFrame& f, int timeout_ms) {
  for (int waited = 0; waited <= timeout_ms; ++waited) {
    const auto result = socket_.send(f);
    if (result == hal::IoResult::ok) return true;
    if (result == hal::IoResult::error) return false;
    wait_ms(1);
  }
  return false;
}

bool BusView::send_error_frame(std::uint32_t error_class, std::uint8_t controller) {
  can_frame k{};
  k.can_id = CAN_ERR_FLAG | error_class;
  k.len = CAN_ERR_DLC;
  k.data[1] = controller;
  return ::write(socket_.fd(), &k, sizeof k) == static_cast<ssize_t>(sizeof k);
}

void BusView::drain() {
  hal::CanFrame f;
  while (socket_.receive(f) == hal::IoResult::ok) log_.push_back({f, static_cast<double>(f.rx_time_ns) * 1e-9});
}

bool BusView::wait_ms(int ms, const std::function<bool()>& done) {
  const std::int64_t end = monotonic_ns() + std::int64_t{ms} * 1'000'000;
  while (monotonic_ns() < end) {
    drain();
    if (done && done()) return true;
    pollfd p{socket_.fd(), POLLIN, 0};
    ::poll(&p, 1, std::min(ms, 20));
  }
  drain();
  return done && done();
}

std::vector<HeadCmd> BusView::head_commands(const JointMap& map, std::size_t from) const {
  std::vector<HeadCmd> out;
  for (std::size_t i = from; i < log_.size(); ++i) {
    if (const auto c = head_command(map, log_[i])) out.push_back(*c);
  }
  return out;
}

TorsoProfile constant(std::optional<double> deg_s) {
  return [deg_s](double) { return deg_s; };
}

Span host_loop(BusView& bus, const icub_can::JointCan& torso, const TorsoProfile& deg_s, double seconds,
               const std::function<bool()>& done) {
  const double t0 = monotonic_s();
  Span span{t0, t0};
  bool sent = false;
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  const auto ticks = static_cast<int>(std::lround(seconds * 100.0));
  for (int i = 0; i < ticks; ++i) {
    if (const auto v = deg_s(monotonic_s() - t0)) {
      bus.send(icub_can::velocity_move(torso, *v, 1e6));
      span.end = monotonic_s();
      sent = true;
    }
    next.tv_nsec += 10'000'000;
    if (next.tv_nsec >= 1'000'000'000) next.tv_nsec -= 1'000'000'000, ++next.tv_sec;
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    bus.drain();
    if (done && i % 10 == 9 && done()) break;
  }
  if (!sent) span.end = monotonic_s();
  return span;
}

HeadStats stats(const std::vector<HeadCmd>& cmds, double a, double b) {
  HeadStats s{};
  for (const auto& c : cmds) {
    if (!c.velocity || c.t < a || c.t > b) continue;
    auto& j = s[c.joint];
    ++j.n;
    j.mean += c.deg_s;
    j.min = std::min(j.min, c.deg_s);
    j.max = std::max(j.max, c.deg_s);
  }
  for (auto& j : s) {
    if (j.n > 0) j.mean /= j.n;
  }
  return s;
}

std::string describe(const HeadStats& s, double seconds) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    char line[200];
    std::snprintf(line, sizeof line, "  %-13s %4d frames (%5.1f /s)  mean %7.3f  min %7.3f  max %7.3f deg/s\n",
                  std::string(name(head_joint_at(i))).c_str(), s[i].n, s[i].n / seconds, s[i].mean, s[i].min,
                  s[i].max);
    out += line;
  }
  return out;
}

std::optional<double> zero_from(const std::vector<HeadCmd>& cmds, double from) {
  std::optional<double> t;
  for (const auto& c : cmds) {
    if (!c.velocity || c.t < from) continue;
    if (c.deg_s != 0.0) {
      t.reset();
    } else if (!t) {
      t = c.t;
    }
  }
  return t;
}

std::optional<double> first_nonzero_from(const std::vector<HeadCmd>& cmds, double from) {
  for (const auto& c : cmds) {
    if (c.velocity && c.t >= from && c.deg_s != 0.0) return c.t;
  }
  return std::nullopt;
}

}  // namespace gazestab::faults
