// CanSocket on a real SocketCAN stack (vcan0/vcan1), with can-utils' candump/cansend as
// independent clients. Label vcan: run as
//   tools/vcan.sh ctest --test-dir <build> -L "^vcan$" --output-on-failure
// Without vcan0 every test FAILS (never skips) and says so.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <cstdlib>
#include <iostream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/child_process.hpp"
#include "can/can_socket.hpp"

extern char** environ;

namespace gazestab::hal {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

/// CLOCK_MONOTONIC: the clock of rx_time_ns (the read time).
std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

CanFrame make(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  CanFrame f{};
  f.id = id;
  f.dlc = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (std::uint8_t b : bytes) {
    f.data[i++] = b;
  }
  return f;
}

/// Waits (poll) up to `timeout` for one data frame.
IoResult receive_within(CanSocket& s, CanFrame& f, std::chrono::milliseconds timeout) {
  const auto end = Clock::now() + timeout;
  for (;;) {
    const IoResult r = s.receive(f);
    if (r != IoResult::nothing) {
      return r;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
    if (left <= 0ms) {
      return IoResult::nothing;
    }
    pollfd p{s.fd(), POLLIN, 0};
    ::poll(&p, 1, static_cast<int>(left.count()));
  }
}

using test::ChildProcess;

class Vcan : public ::testing::Test {
 protected:
  void SetUp() override {
    if (if_nametoindex("vcan0") == 0 || if_nametoindex("vcan1") == 0) {
      FAIL() << "vcan0/vcan1 not present. These tests need SocketCAN; run them through "
                "tools/vcan.sh, e.g.\n  tools/vcan.sh ctest --test-dir <build> -L '^vcan$' "
                "--output-on-failure";
    }
  }
  static void open_ok(CanSocket& s, const char* iface) {
    ASSERT_TRUE(s.open(iface)) << s.error();
  }
  static void only(CanSocket& s, std::uint32_t id) {
    const CanFilter f{id, 0x7FFU};
    ASSERT_TRUE(s.set_filters(std::span<const CanFilter>(&f, 1))) << s.error();
  }
};

TEST_F(Vcan, RoundTripBetweenTwoSockets) {
  CanSocket tx;
  CanSocket rx;
  open_ok(tx, "vcan0");
  open_ok(rx, "vcan0");
  only(rx, 0x003);
  const std::int64_t before = monotonic_ns();
  const CanFrame out = make(0x003, {0x1C, 0xB0, 0x05, 0x01, 0x00});
  ASSERT_EQ(tx.send(out), IoResult::ok) << std::strerror(tx.last_errno());
  CanFrame in{};
  ASSERT_EQ(receive_within(rx, in, 2000ms), IoResult::ok);
  EXPECT_EQ(in.id, 0x003U);
  EXPECT_EQ(in.dlc, 5U);
  EXPECT_EQ(in.data, (std::array<std::uint8_t, 8>{0x1C, 0xB0, 0x05, 0x01, 0x00, 0, 0, 0}));
  EXPECT_GE(in.rx_time_ns, before);
  EXPECT_LE(in.rx_time_ns, monotonic_ns());
  // Nothing more queued; the sender does not receive its own frame.
  EXPECT_EQ(rx.receive(in), IoResult::nothing);
  EXPECT_EQ(tx.receive(in), IoResult::nothing);
  EXPECT_EQ(tx.status().send_errors + tx.status().tx_queue_full, 0U);
}

TEST_F(Vcan, ZeroAndFullLengthFrames) {
  CanSocket tx;
  CanSocket rx;
  open_ok(tx, "vcan0");
  open_ok(rx, "vcan0");
  only(rx, 0x7FF);
  ASSERT_EQ(tx.send(make(0x7FF, {})), IoResult::ok);
  ASSERT_EQ(tx.send(make(0x7FF, {1, 2, 3, 4, 5, 6, 7, 8})), IoResult::ok);
  CanFrame in{};
  ASSERT_EQ(receive_within(rx, in, 2000ms), IoResult::ok);
  EXPECT_EQ(in.dlc, 0U);
  ASSERT_EQ(receive_within(rx, in, 2000ms), IoResult::ok);
  EXPECT_EQ(in.dlc, 8U);
  EXPECT_EQ(in.data, (std::array<std::uint8_t, 8>{1, 2, 3, 4, 5, 6, 7, 8}));
  // Invalid frames are refused before the kernel and counted.
  EXPECT_EQ(tx.send(make(0x800, {1})), IoResult::error);
  CanFrame bad = make(0x100, {});
  bad.dlc = 9;
  EXPECT_EQ(tx.send(bad), IoResult::error);
  EXPECT_EQ(tx.status().invalid_frames, 2U);
}

TEST_F(Vcan, FilteredSocketSeesOnlyItsIds) {
  CanSocket tx;
  CanSocket exact;
  CanSocket masked;
  CanSocket all;
  open_ok(tx, "vcan0");
  open_ok(exact, "vcan0");
  open_ok(masked, "vcan0");
  open_ok(all, "vcan0");
  only(exact, 0x101);
  const std::array<CanFilter, 2> two{CanFilter{0x100, 0x7F0}, CanFilter{0x222, 0x7FF}};
  ASSERT_TRUE(masked.set_filters(two)) << masked.error();
  const std::array<CanFilter, 1> range{CanFilter{0x100, 0x700}};  // 0x100..0x1FF
  ASSERT_TRUE(all.set_filters(range));
  ASSERT_TRUE(all.set_filters({})) << "empty list = accept all";

  for (std::uint32_t id : {0x101U, 0x10FU, 0x110U, 0x222U, 0x223U}) {
    ASSERT_EQ(tx.send(make(id, {static_cast<std::uint8_t>(id)})), IoResult::ok);
  }
  auto drain = [](CanSocket& s) {
    std::vector<std::uint32_t> ids;
    CanFrame f{};
    while (receive_within(s, f, 300ms) == IoResult::ok) {
      if (f.id >= 0x100 && f.id <= 0x223) {  // ignore other traffic on vcan0
        ids.push_back(f.id);
      }
    }
    return ids;
  };
  EXPECT_EQ(drain(exact), (std::vector<std::uint32_t>{0x101}));
  EXPECT_EQ(drain(masked), (std::vector<std::uint32_t>{0x101, 0x10F, 0x222}));
  EXPECT_EQ(drain(all), (std::vector<std::uint32_t>{0x101, 0x10F, 0x110, 0x222, 0x223}));
}

TEST_F(Vcan, InterfacesAreSeparate) {
  CanSocket tx;
  CanSocket rx0;
  CanSocket rx1;
  open_ok(tx, "vcan1");
  open_ok(rx0, "vcan0");
  open_ok(rx1, "vcan1");
  only(rx0, 0x321);
  only(rx1, 0x321);
  ASSERT_EQ(tx.send(make(0x321, {0xAA})), IoResult::ok);
  CanFrame f{};
  EXPECT_EQ(receive_within(rx1, f, 2000ms), IoResult::ok);
  EXPECT_EQ(receive_within(rx0, f, 200ms), IoResult::nothing);
}

TEST_F(Vcan, TimestampsNonZeroAndMonotonic) {
  CanSocket tx;
  CanSocket rx;
  open_ok(tx, "vcan0");
  open_ok(rx, "vcan0");
  only(rx, 0x042);
  const std::int64_t before = monotonic_ns();
  constexpr int kFrames = 50;
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_EQ(tx.send(make(0x042, {static_cast<std::uint8_t>(i)})), IoResult::ok);
    if (i % 10 == 0) {
      std::this_thread::sleep_for(1ms);
    }
  }
  std::int64_t last = 0;
  for (int i = 0; i < kFrames; ++i) {
    CanFrame f{};
    ASSERT_EQ(receive_within(rx, f, 2000ms), IoResult::ok) << "frame " << i;
    EXPECT_EQ(f.data[0], i);
    EXPECT_NE(f.rx_time_ns, 0);
    EXPECT_GE(f.rx_time_ns, last) << "frame " << i;
    EXPECT_GE(f.rx_time_ns, before);
    last = f.rx_time_ns;
  }
  EXPECT_LE(last, monotonic_ns());
  EXPECT_GE(last - before, 1'000'000) << "the 1 ms sleeps should show in the stamps";
}

// The stamp is the read's CLOCK_MONOTONIC time (can_socket.cpp says why not the kernel's
// CLOCK_REALTIME stamp): between the times just before and after the read, through receive and
// receive_many.
TEST_F(Vcan, StampIsTheMonotonicReadTime) {
  CanSocket tx;
  CanSocket rx;
  open_ok(tx, "vcan0");
  open_ok(rx, "vcan0");
  only(rx, 0x044);
  ASSERT_EQ(tx.send(make(0x044, {1})), IoResult::ok);
  ASSERT_EQ(tx.send(make(0x044, {2})), IoResult::ok);
  std::this_thread::sleep_for(30ms);
  const std::int64_t before = monotonic_ns();
  CanFrame f{};
  ASSERT_EQ(rx.receive(f), IoResult::ok);
  const std::int64_t between = monotonic_ns();
  EXPECT_GE(f.rx_time_ns, before);
  EXPECT_LE(f.rx_time_ns, between);
  std::array<CanFrame, 4> batch{};
  ASSERT_EQ(rx.receive_many(batch), 1U);
  EXPECT_EQ(batch[0].data[0], 2);
  EXPECT_GE(batch[0].rx_time_ns, between);
  EXPECT_LE(batch[0].rx_time_ns, monotonic_ns());
}

TEST_F(Vcan, CandumpPrintsWhatWeSend) {
  CanSocket tx;
  open_ok(tx, "vcan0");
  ChildProcess dump({"candump", "-L", "vcan0,003:7FF,7FE:7FF"}, test::stdout_piped());
  ASSERT_TRUE(dump.started()) << "cannot start candump (can-utils installed?)";
  // candump has no ready signal: send a probe until it shows up.
  const auto end = Clock::now() + 10s;
  while (dump.output().find("7FE#") == std::string::npos && Clock::now() < end) {
    ASSERT_EQ(tx.send(make(0x7FE, {})), IoResult::ok);
    dump.read_available(100);
  }
  ASSERT_NE(dump.output().find("7FE#"), std::string::npos) << "candump printed: " << dump.output();
  ASSERT_EQ(tx.send(make(0x003, {0x1C, 0xB0, 0x05, 0x01, 0x00})), IoResult::ok);
  ASSERT_EQ(tx.send(make(0x003, {})), IoResult::ok);
  const std::regex line1(R"(\(\d{10}\.\d{6}\) vcan0 003#1CB0050100\n)");
  const std::regex line2(R"(\(\d{10}\.\d{6}\) vcan0 003#\n)");
  const auto end2 = Clock::now() + 5s;
  while (!std::regex_search(dump.output(), line2) && Clock::now() < end2) {
    dump.read_available(100);
  }
  EXPECT_TRUE(std::regex_search(dump.output(), line1)) << dump.output();
  EXPECT_TRUE(std::regex_search(dump.output(), line2)) << dump.output();
}

TEST_F(Vcan, ReceivesWhatCansendSent) {
  CanSocket rx;
  open_ok(rx, "vcan0");
  only(rx, 0x123);
  ChildProcess send({"cansend", "vcan0", "123#DEADBEEF"});
  ASSERT_TRUE(send.started()) << "cannot start cansend (can-utils installed?)";
  EXPECT_EQ(send.wait(), 0);
  CanFrame f{};
  ASSERT_EQ(receive_within(rx, f, 3000ms), IoResult::ok);
  EXPECT_EQ(f.id, 0x123U);
  EXPECT_EQ(f.dlc, 4U);
  EXPECT_EQ(f.data, (std::array<std::uint8_t, 8>{0xDE, 0xAD, 0xBE, 0xEF, 0, 0, 0, 0}));
  EXPECT_NE(f.rx_time_ns, 0);
}

// vcan cannot produce real bus errors, but the kernel lets a raw socket write a frame with
// CAN_ERR_FLAG, and it reaches other sockets as an error frame (CAN_RAW_ERR_FILTER).
TEST_F(Vcan, ErrorFramesUpdateStatus) {
  CanSocket tx;
  CanSocket rx;
  open_ok(tx, "vcan0");
  open_ok(rx, "vcan0");
  only(rx, 0x055);  // error frames bypass the id filters
  auto send_raw = [&](canid_t id, std::uint8_t d1) {
    can_frame k{};
    k.can_id = id;
    k.len = CAN_ERR_DLC;
    k.data[1] = d1;
    const ssize_t n = ::send(tx.fd(), &k, sizeof(k), 0);
    ASSERT_EQ(n, static_cast<ssize_t>(sizeof(k))) << "sending an error frame: " << std::strerror(errno);
  };
  send_raw(CAN_ERR_FLAG | CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE);
  send_raw(CAN_ERR_FLAG | CAN_ERR_BUSOFF, 0);
  ASSERT_EQ(tx.send(make(0x055, {7})), IoResult::ok);

  CanFrame f{};
  // The two error frames are consumed inside receive(); the data frame behind them comes out.
  ASSERT_EQ(receive_within(rx, f, 2000ms), IoResult::ok);
  EXPECT_EQ(f.id, 0x055U);
  EXPECT_EQ(rx.status().error_frames, 2U);
  EXPECT_TRUE(rx.status().error_passive);
  EXPECT_TRUE(rx.status().bus_off);

  send_raw(CAN_ERR_FLAG | CAN_ERR_RESTARTED, 0);
  EXPECT_EQ(receive_within(rx, f, 300ms), IoResult::nothing);
  EXPECT_EQ(rx.status().error_frames, 3U);
  EXPECT_FALSE(rx.status().bus_off);
}

TEST_F(Vcan, ReceiveManyDrainsInOrderSkippingErrorFrames) {
  CanSocket tx;
  CanSocket rx;
  open_ok(tx, "vcan0");
  open_ok(rx, "vcan0");
  only(rx, 0x066);
  constexpr int kFrames = 70;  // more than two batches
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_EQ(tx.send(make(0x066, {static_cast<std::uint8_t>(i)})), IoResult::ok);
    if (i == 10) {
      can_frame k{};
      k.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL;
      k.len = CAN_ERR_DLC;
      k.data[1] = CAN_ERR_CRTL_RX_WARNING;
      ASSERT_EQ(::send(tx.fd(), &k, sizeof(k), 0), static_cast<ssize_t>(sizeof(k)));
    }
  }
  pollfd p{rx.fd(), POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 2000), 1);
  std::this_thread::sleep_for(50ms);  // everything queued on the loopback
  std::array<CanFrame, CanSocket::kMaxBatch> batch{};
  std::vector<int> seen;
  int calls = 0;
  for (std::size_t n; (n = rx.receive_many(batch)) > 0; ++calls) {
    EXPECT_LE(n, batch.size());
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_EQ(batch[i].id, 0x066U);
      EXPECT_GT(batch[i].rx_time_ns, 0);
      seen.push_back(batch[i].data[0]);
    }
  }
  ASSERT_EQ(seen.size(), static_cast<std::size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i) EXPECT_EQ(seen[static_cast<std::size_t>(i)], i);
  EXPECT_EQ(calls, 3);  // 32 + 32 + 6: one system call per batch
  EXPECT_EQ(rx.status().error_frames, 1U);
  EXPECT_TRUE(rx.status().controller_problem);
}

// SO_RXQ_OVFL: a reader with a tiny receive buffer that does not keep up loses frames; the
// kernel stamps its running drop count on each frame it queues, so the count is seen with
// the first frame queued after the drops; then every frame is accounted for.
TEST_F(Vcan, ReceiveOverflowIsCounted) {
  CanSocket tx;
  CanSocket rx;
  open_ok(tx, "vcan1");
  open_ok(rx, "vcan1");
  only(rx, 0x077);
  const int small = 1;  // the kernel rounds up to its minimum
  ASSERT_EQ(::setsockopt(rx.fd(), SOL_SOCKET, SO_RCVBUF, &small, sizeof(small)), 0);
  constexpr std::uint32_t kFrames = 500;
  for (std::uint32_t i = 0; i < kFrames; ++i) {
    ASSERT_EQ(tx.send(make(0x077, {static_cast<std::uint8_t>(i)})), IoResult::ok);
  }
  std::uint32_t got = 0;
  CanFrame f{};
  while (receive_within(rx, f, 300ms) == IoResult::ok) {
    ++got;
  }
  ASSERT_EQ(tx.send(make(0x077, {0xFF})), IoResult::ok);  // carries the final drop count
  ASSERT_EQ(receive_within(rx, f, 2000ms), IoResult::ok);
  EXPECT_EQ(f.data[0], 0xFF);
  EXPECT_GT(rx.status().rx_dropped, 0U);
  EXPECT_LT(got, kFrames);
  EXPECT_EQ(got + rx.status().rx_dropped, kFrames);
}

// A full TX queue (ENOBUFS/EAGAIN) must be counted and reported as `nothing`, never as an
// error. vcan has no TX queue (noqueue qdisc, frames looped back at once), so a flood with a
// minimal send buffer usually cannot provoke it; the test checks the accounting either way
// and reports which case it saw.
TEST_F(Vcan, TxQueueFullIsCountedNotFatal) {
  CanSocket tx;
  open_ok(tx, "vcan1");
  const int small = 1;
  ASSERT_EQ(::setsockopt(tx.fd(), SOL_SOCKET, SO_SNDBUF, &small, sizeof(small)), 0);
  std::uint32_t ok = 0;
  std::uint32_t full = 0;
  for (int i = 0; i < 5000; ++i) {
    const IoResult r = tx.send(make(0x078, {1}));
    ASSERT_NE(r, IoResult::error) << std::strerror(tx.last_errno());
    (r == IoResult::ok ? ok : full) += 1;
  }
  EXPECT_EQ(full, tx.status().tx_queue_full);
  EXPECT_EQ(tx.status().send_errors, 0U);
  EXPECT_GT(ok, 0U);
  RecordProperty("tx_queue_full", static_cast<int>(full));
  std::cout << "[ note     ] " << full << " of 5000 sends refused with ENOBUFS/EAGAIN"
            << (full == 0 ? " (vcan has no TX queue: not provokable here)" : "") << "\n";
}

TEST_F(Vcan, SendOnDownInterfaceIsAnError) {
  // ENETDOWN is a real failure (not a full queue): counted in send_errors. Uses a private
  // interface so other tests' vcan0/vcan1 stay up.
  ASSERT_EQ(std::system("ip link add dev vcantest9 type vcan"), 0);
  CanSocket tx;
  open_ok(tx, "vcantest9");
  EXPECT_EQ(tx.send(make(0x001, {})), IoResult::error);
  EXPECT_EQ(tx.last_errno(), ENETDOWN);
  EXPECT_EQ(tx.status().send_errors, 1U);
  EXPECT_EQ(tx.status().tx_queue_full, 0U);
  tx.close();
  std::system("ip link del dev vcantest9");
}

TEST_F(Vcan, MissingInterfaceHasClearError) {
  CanSocket s;
  EXPECT_FALSE(s.open("vcan9"));
  EXPECT_EQ(s.error(), "vcan9: No such device");
  EXPECT_FALSE(s.is_open());
  // The same object still opens a real interface afterwards.
  open_ok(s, "vcan0");
  EXPECT_TRUE(s.error().empty());
}

TEST_F(Vcan, MoveKeepsTheSocket) {
  CanSocket a;
  open_ok(a, "vcan0");
  const int fd = a.fd();
  CanSocket b(std::move(a));
  EXPECT_EQ(b.fd(), fd);
  EXPECT_EQ(a.fd(), -1);  // NOLINT(bugprone-use-after-move): moved-from state is specified
  CanSocket c;
  c = std::move(b);
  EXPECT_EQ(c.fd(), fd);
  EXPECT_EQ(c.send(make(0x001, {})), IoResult::ok);
}

}  // namespace
}  // namespace gazestab::hal
