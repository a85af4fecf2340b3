// SocketCAN raw socket (see can_socket.hpp). Modelled on can-utils' candump.c/cansend.c:
// bounded interface-name copy, kernel timestamps and drop counts from recvmsg() control
// messages, perror-style error text, one counter per failure kind.
#include "can/can_socket.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <utility>
#include <vector>

#include "can/can_error.hpp"

namespace gazestab::hal {

static_assert(can_err::kErrFlag == CAN_ERR_FLAG);
static_assert(can_err::kErrMask == CAN_ERR_MASK);
static_assert(can_err::kCrtl == CAN_ERR_CRTL && can_err::kBusOff == CAN_ERR_BUSOFF);
static_assert(can_err::kRestarted == CAN_ERR_RESTARTED && can_err::kBusError == CAN_ERR_BUSERROR);
static_assert(can_err::kCrtlRxPassive == CAN_ERR_CRTL_RX_PASSIVE);
static_assert(can_err::kCrtlTxPassive == CAN_ERR_CRTL_TX_PASSIVE);
static_assert(can_err::kCrtlActive == CAN_ERR_CRTL_ACTIVE);
static_assert(can_err::kCrtlRxOverflow == CAN_ERR_CRTL_RX_OVERFLOW);
static_assert(can_err::kCrtlTxWarning == CAN_ERR_CRTL_TX_WARNING);
static_assert(sizeof(can_frame) == 16, "classic CAN frame layout");

namespace {

constexpr int kMaxErrorFramesPerReceive = 8;

std::int64_t clock_ns(clockid_t clock) {
  timespec ts{};
  ::clock_gettime(clock, &ts);  // vDSO on x86-64/aarch64: no system call
  return to_ns(ts.tv_sec, ts.tv_nsec);
}

constexpr std::int64_t kClockOffsetRefreshNs = 1'000'000'000;

/// CLOCK_REALTIME - CLOCK_MONOTONIC from the tightest of three monotonic/realtime/monotonic
/// brackets (a preemption inside one bracket, common in a loaded VM, would skew it by ms).
std::int64_t sample_realtime_minus_mono() {
  std::int64_t best_width = INT64_MAX;
  std::int64_t offset = 0;
  for (int i = 0; i < 3; ++i) {
    const std::int64_t m0 = clock_ns(CLOCK_MONOTONIC);
    const std::int64_t rt = clock_ns(CLOCK_REALTIME);
    const std::int64_t m1 = clock_ns(CLOCK_MONOTONIC);
    if (m1 - m0 < best_width) {
      best_width = m1 - m0;
      offset = rt - (m0 + (m1 - m0) / 2);
    }
  }
  return offset;
}

// "<iface>: <what>: <strerror>" or, without `what`, "<iface>: <strerror>" (perror style).
std::string describe(std::string_view iface, const char* what, int err) {
  std::string s(iface);
  s += ": ";
  if (what != nullptr) {
    s += what;
    s += ": ";
  }
  s += std::strerror(err);
  return s;
}

}  // namespace

bool apply_error_frame(std::uint32_t can_id, const std::array<std::uint8_t, 8>& data,
                       CanBusStatus& status) noexcept {
  if ((can_id & can_err::kErrFlag) == 0U) {
    return false;
  }
  const std::uint32_t cls = can_id & can_err::kErrMask;
  ++status.error_frames;
  status.last_error_class = cls;
  if ((cls & can_err::kRestarted) != 0U) {
    status.bus_off = false;
    status.error_passive = false;
  }
  if ((cls & can_err::kBusOff) != 0U) {
    status.bus_off = true;
  }
  if ((cls & can_err::kCrtl) != 0U) {
    const std::uint8_t c = data[1];
    if ((c & (can_err::kCrtlRxPassive | can_err::kCrtlTxPassive)) != 0U) {
      status.error_passive = true;
    }
    if ((c & can_err::kCrtlActive) != 0U) {
      status.error_passive = false;
    }
    constexpr std::uint8_t kProblem = can_err::kCrtlRxOverflow | can_err::kCrtlTxOverflow |
                                      can_err::kCrtlRxWarning | can_err::kCrtlTxWarning;
    if ((c & kProblem) != 0U || c == 0U) {  // 0 = CAN_ERR_CRTL_UNSPEC
      status.controller_problem = true;
    }
  }
  return true;
}

CanSocket::CanSocket(CanSocket&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      realtime_minus_mono_ns_(other.realtime_minus_mono_ns_),
      offset_sampled_ns_(other.offset_sampled_ns_),
      last_errno_(other.last_errno_),
      status_(other.status_),
      error_(std::move(other.error_)) {}

CanSocket& CanSocket::operator=(CanSocket&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = std::exchange(other.fd_, -1);
    realtime_minus_mono_ns_ = other.realtime_minus_mono_ns_;
    offset_sampled_ns_ = other.offset_sampled_ns_;
    last_errno_ = other.last_errno_;
    status_ = other.status_;
    error_ = std::move(other.error_);
  }
  return *this;
}

CanSocket::~CanSocket() { close(); }

void CanSocket::close() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;  // not 0 (ros_odrive): 0 is a valid descriptor
  }
}

bool CanSocket::open(std::string_view iface) {
  close();
  status_ = CanBusStatus{};
  last_errno_ = 0;
  error_.clear();

  if (iface.empty() || iface.size() > IFNAMSIZ - 1) {
    error_ = std::string(iface) + ": interface name must be 1.." +
             std::to_string(IFNAMSIZ - 1) + " characters";
    return false;
  }
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, std::string(iface).c_str(), IFNAMSIZ - 1);
  ifr.ifr_name[IFNAMSIZ - 1] = '\0';

  // Look the interface up first: this gives "vcan0: No such device" even on a kernel
  // without CAN support, where socket(PF_CAN) would fail with a less helpful message.
  const unsigned int index = if_nametoindex(ifr.ifr_name);
  if (index == 0U) {
    error_ = describe(iface, nullptr, errno);
    return false;
  }

  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int err = errno;
    error_ = describe(iface, "socket(PF_CAN, SOCK_RAW, CAN_RAW)", err);
    if (err == EAFNOSUPPORT) {
      error_ += " (kernel without CAN support: run through tools/vcan-uml.sh)";
    }
    return false;
  }
  auto fail = [&](const char* what) {
    error_ = describe(iface, what, errno);
    ::close(fd);
    return false;
  };

  const can_err_mask_t err_mask = CAN_ERR_MASK;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) < 0) {
    return fail("setsockopt(CAN_RAW_ERR_FILTER)");
  }
  const int one = 1;
  if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof(one)) < 0 &&
      ::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof(one)) < 0) {
    return fail("setsockopt(SO_TIMESTAMPNS)");
  }
  if (::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof(one)) < 0) {
    return fail("setsockopt(SO_RXQ_OVFL)");
  }

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  // sockaddr_can -> sockaddr is the sockets API's own cast.
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) < 0) {
    return fail("bind");
  }
  fd_ = fd;
  realtime_minus_mono_ns_ = sample_realtime_minus_mono();
  offset_sampled_ns_ = clock_ns(CLOCK_MONOTONIC);
  return true;
}

bool CanSocket::set_filters(std::span<const CanFilter> filters) {
  if (fd_ < 0) {
    error_ = "set_filters: socket not open";
    return false;
  }
  std::vector<can_filter> k;
  if (filters.empty()) {
    k.push_back(can_filter{0U, 0U});  // accept everything (a zero-length list accepts nothing)
  } else {
    k.reserve(filters.size());
    for (const CanFilter& f : filters) {
      // Include the EFF/RTR flags in the mask so only standard data frames match.
      k.push_back(can_filter{f.id & CAN_SFF_MASK,
                             (f.mask & CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG});
    }
  }
  const auto len = static_cast<socklen_t>(k.size() * sizeof(can_filter));
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, k.data(), len) < 0) {
    error_ = describe("can", "setsockopt(CAN_RAW_FILTER)", errno);
    return false;
  }
  return true;
}

IoResult CanSocket::send(const CanFrame& frame) {
  if (fd_ < 0) {
    last_errno_ = EBADF;
    ++status_.send_errors;
    return IoResult::error;
  }
  if (!is_valid_frame(frame)) {
    last_errno_ = EINVAL;
    ++status_.invalid_frames;
    return IoResult::error;
  }
  can_frame k{};
  k.can_id = frame.id;
  k.len = frame.dlc;
  std::memcpy(k.data, frame.data.data(), frame.dlc);
  const ssize_t n = ::send(fd_, &k, sizeof(k), MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(sizeof(k))) {
    return IoResult::ok;
  }
  if (n < 0 && (errno == ENOBUFS || errno == EAGAIN || errno == EWOULDBLOCK)) {
    last_errno_ = errno;
    ++status_.tx_queue_full;
    return IoResult::nothing;
  }
  last_errno_ = n < 0 ? errno : EIO;  // a short write of a CAN frame should not happen
  ++status_.send_errors;
  return IoResult::error;
}

namespace {

constexpr std::size_t kControlBytes = CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(timeval)) +
                                      CMSG_SPACE(sizeof(std::uint32_t));

/// Buffers of one message: the frame and room for SCM_TIMESTAMPNS (or SCM_TIMESTAMP) and
/// SO_RXQ_OVFL. Lives on the caller's stack.
struct RxSlot {
  can_frame k{};
  iovec iov{};
  alignas(cmsghdr) std::array<char, kControlBytes> control{};

  void prepare(msghdr& msg) {
    iov = {&k, sizeof(k)};
    msg = msghdr{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control.data();
    msg.msg_controllen = control.size();
  }
};

/// Receive times on CLOCK_MONOTONIC, the loop's clock. The kernel stamps a frame when the
/// driver hands it over (SO_TIMESTAMPNS), on CLOCK_REALTIME only (SO_TIMESTAMPING has no
/// monotonic software stamp either). So the stamp is kept and shifted by (realtime - monotonic),
/// sampled at open and refreshed every second: NTP slews that offset by ppm (nothing over a
/// second); a clock step misplaces the frames of at most one second, clamped to the read time.
/// Without a kernel stamp the read time itself is used.
struct MonotonicStamper {
  std::int64_t mono_now;
  std::int64_t realtime_minus_mono;

  std::int64_t operator()(std::int64_t realtime_stamp_ns) const {
    if (realtime_stamp_ns == 0) return mono_now;
    return std::min(realtime_stamp_ns - realtime_minus_mono, mono_now);
  }
};

/// One received message of `n` bytes: its timestamp and the kernel's drop count from the
/// control data, then the frame. Returns true for a data frame (written to `out`); an error
/// frame updates `status`, anything else is counted as ignored.
bool decode_message(msghdr& msg, ssize_t n, const can_frame& k, const MonotonicStamper& stamper,
                    CanBusStatus& status, CanFrame& out) {
  std::int64_t stamp_ns = 0;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
      stamp_ns = to_ns(ts.tv_sec, ts.tv_nsec);
    } else if (c->cmsg_type == SCM_TIMESTAMP) {
      timeval tv{};
      std::memcpy(&tv, CMSG_DATA(c), sizeof(tv));
      stamp_ns = to_ns(tv.tv_sec, static_cast<std::int64_t>(tv.tv_usec) * 1000);
    } else if (c->cmsg_type == SO_RXQ_OVFL) {
      std::uint32_t dropped = 0;  // the kernel's running total for this socket
      std::memcpy(&dropped, CMSG_DATA(c), sizeof(dropped));
      status.rx_dropped = dropped;
    }
  }
  if (n != static_cast<ssize_t>(sizeof(k))) {
    ++status.rx_ignored;
    return false;
  }
  if ((k.can_id & CAN_ERR_FLAG) != 0U) {
    std::array<std::uint8_t, 8> data{};
    std::memcpy(data.data(), k.data, data.size());
    apply_error_frame(k.can_id, data, status);
    return false;
  }
  if ((k.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0U) {
    ++status.rx_ignored;
    return false;
  }
  out.id = k.can_id & CAN_SFF_MASK;
  out.dlc = k.len > 8U ? std::uint8_t{8} : k.len;
  out.data = {};
  std::memcpy(out.data.data(), k.data, out.dlc);
  out.rx_time_ns = stamper(stamp_ns);
  return true;
}

}  // namespace

std::int64_t CanSocket::mono_for_stamps() {
  const std::int64_t now = clock_ns(CLOCK_MONOTONIC);
  if (now - offset_sampled_ns_ >= kClockOffsetRefreshNs) {
    realtime_minus_mono_ns_ = sample_realtime_minus_mono();
    offset_sampled_ns_ = now;
  }
  return now;
}

IoResult CanSocket::receive(CanFrame& frame) {
  if (fd_ < 0) {
    last_errno_ = EBADF;
    ++status_.receive_errors;
    return IoResult::error;
  }
  for (int attempt = 0; attempt < kMaxErrorFramesPerReceive; ++attempt) {
    RxSlot slot;
    msghdr msg;
    slot.prepare(msg);
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return IoResult::nothing;
      if (errno == EINTR) continue;
      last_errno_ = errno;
      ++status_.receive_errors;
      return IoResult::error;
    }
    const MonotonicStamper stamper{mono_for_stamps(), realtime_minus_mono_ns_};
    if (decode_message(msg, n, slot.k, stamper, status_, frame)) return IoResult::ok;
  }
  return IoResult::nothing;
}

std::size_t CanSocket::receive_many(std::span<CanFrame> out) {
  if (fd_ < 0) {
    last_errno_ = EBADF;
    ++status_.receive_errors;
    return 0;
  }
  std::array<RxSlot, kMaxBatch> slots;
  std::array<mmsghdr, kMaxBatch> msgs{};
  const auto count = static_cast<unsigned>(std::min(out.size(), kMaxBatch));
  std::size_t frames = 0;
  // A batch of nothing but error frames does not end the drain.
  for (int batch = 0; batch < kMaxErrorFramesPerReceive && frames == 0; ++batch) {
    for (unsigned i = 0; i < count; ++i) slots[i].prepare(msgs[i].msg_hdr);
    const int got = ::recvmmsg(fd_, msgs.data(), count, MSG_DONTWAIT, nullptr);
    if (got < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
        last_errno_ = errno;
        ++status_.receive_errors;
      }
      return frames;
    }
    const MonotonicStamper stamper{mono_for_stamps(), realtime_minus_mono_ns_};
    for (int i = 0; i < got; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (decode_message(msgs[k].msg_hdr, static_cast<ssize_t>(msgs[k].msg_len), slots[k].k,
                         stamper, status_, out[frames])) {
        ++frames;
      }
    }
    if (static_cast<unsigned>(got) < count) break;
  }
  return frames;
}

}  // namespace gazestab::hal
