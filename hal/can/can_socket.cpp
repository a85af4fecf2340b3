// SocketCAN raw socket (see can_socket.hpp). Modelled on can-utils' candump.c/cansend.c:
// bounded interface-name copy, drop counts from recvmsg() control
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
static_assert(can_err::kEffFlag == CAN_EFF_FLAG && can_err::kRtrFlag == CAN_RTR_FLAG);
static_assert(can_err::kEffMask == CAN_EFF_MASK);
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

/// Receive times are the read's CLOCK_MONOTONIC time, taken when recvmsg/recvmmsg returns. The
/// kernel's stamp (SO_TIMESTAMPNS, SO_TIMESTAMPING software) exists on CLOCK_REALTIME only, and
/// shifting it needs the realtime-monotonic offset, which NTP steps move and which in the
/// user-mode-Linux test guest jitters by milliseconds (measured: stamps out of order, encoders
/// "stale"). The loop drains the socket every cycle, so the read time is late by at most the
/// queueing since the previous cycle, and never on another clock.
std::int64_t monotonic_now_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);  // vDSO on x86-64/aarch64: no system call
  return to_ns(ts.tv_sec, ts.tv_nsec);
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
      last_errno_(other.last_errno_),
      status_(other.status_),
      error_(std::move(other.error_)) {}

CanSocket& CanSocket::operator=(CanSocket&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = std::exchange(other.fd_, -1);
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
      error_ += " (kernel without CAN support: run through tools/vcan.sh)";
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

constexpr std::size_t kControlBytes = CMSG_SPACE(sizeof(std::uint32_t));

/// Buffers of one message: the frame and room for SO_RXQ_OVFL. Lives on the caller's stack.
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

/// One received message of `n` bytes: the kernel's drop count from the
/// control data, then the frame. Returns true for a data frame (written to `out`); an error
/// frame updates `status`, anything else is counted as ignored.
bool decode_message(msghdr& msg, ssize_t n, const can_frame& k, std::int64_t read_ns,
                    CanBusStatus& status, CanFrame& out) {
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SO_RXQ_OVFL) {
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
  out.rx_time_ns = read_ns;
  return true;
}

}  // namespace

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
    if (decode_message(msg, n, slot.k, monotonic_now_ns(), status_, frame)) return IoResult::ok;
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
    const std::int64_t read_ns = monotonic_now_ns();
    for (int i = 0; i < got; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (decode_message(msgs[k].msg_hdr, static_cast<ssize_t>(msgs[k].msg_len), slots[k].k,
                         read_ns, status_, out[frames])) {
        ++frames;
      }
    }
    if (static_cast<unsigned>(got) < count) break;
  }
  return frames;
}

}  // namespace gazestab::hal
