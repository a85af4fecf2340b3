// Pure tests of hal/can: error-frame decoding, frame validation, and the failure paths of
// CanSocket that need no bus (label unit; they pass on a kernel without CAN support).
#include <gtest/gtest.h>

#include <linux/can.h>
#include <linux/can/error.h>

#include <array>
#include <cstdint>
#include <utility>

#include "can/can_error.hpp"
#include "can/can_socket.hpp"

namespace gazestab::hal {
namespace {

std::array<std::uint8_t, 8> crtl(std::uint8_t bits) {
  std::array<std::uint8_t, 8> d{};
  d[1] = bits;
  return d;
}

TEST(CanErrorFrame, IgnoresDataFrames) {
  CanBusStatus s;
  EXPECT_FALSE(apply_error_frame(0x123U, {}, s));
  EXPECT_EQ(s.error_frames, 0U);
}

TEST(CanErrorFrame, BusOffAndRestart) {
  CanBusStatus s;
  EXPECT_TRUE(apply_error_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {}, s));
  EXPECT_TRUE(s.bus_off);
  EXPECT_EQ(s.error_frames, 1U);
  EXPECT_EQ(s.last_error_class, CAN_ERR_BUSOFF);
  EXPECT_TRUE(apply_error_frame(CAN_ERR_FLAG | CAN_ERR_RESTARTED, {}, s));
  EXPECT_FALSE(s.bus_off);
  EXPECT_EQ(s.error_frames, 2U);
}

TEST(CanErrorFrame, ErrorPassiveFromControllerBits) {
  CanBusStatus s;
  apply_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, crtl(CAN_ERR_CRTL_TX_PASSIVE), s);
  EXPECT_TRUE(s.error_passive);
  EXPECT_FALSE(s.controller_problem);
  EXPECT_FALSE(s.bus_off);
  apply_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, crtl(CAN_ERR_CRTL_ACTIVE), s);
  EXPECT_FALSE(s.error_passive);

  CanBusStatus r;
  apply_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, crtl(CAN_ERR_CRTL_RX_PASSIVE), r);
  EXPECT_TRUE(r.error_passive);
}

TEST(CanErrorFrame, ControllerProblems) {
  for (std::uint8_t bits : {std::uint8_t{CAN_ERR_CRTL_RX_OVERFLOW}, std::uint8_t{CAN_ERR_CRTL_TX_OVERFLOW},
                            std::uint8_t{CAN_ERR_CRTL_RX_WARNING}, std::uint8_t{CAN_ERR_CRTL_TX_WARNING},
                            std::uint8_t{CAN_ERR_CRTL_UNSPEC}}) {
    CanBusStatus s;
    apply_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, crtl(bits), s);
    EXPECT_TRUE(s.controller_problem) << "bits 0x" << std::hex << int{bits};
    EXPECT_FALSE(s.error_passive);
  }
  // Controller bits are only meaningful with CAN_ERR_CRTL set.
  CanBusStatus s;
  apply_error_frame(CAN_ERR_FLAG | CAN_ERR_PROT, crtl(CAN_ERR_CRTL_TX_PASSIVE), s);
  EXPECT_FALSE(s.error_passive);
  EXPECT_FALSE(s.controller_problem);
  EXPECT_EQ(s.error_frames, 1U);
}

TEST(CanErrorFrame, CombinedBusOffWithPassive) {
  CanBusStatus s;
  apply_error_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF | CAN_ERR_CRTL, crtl(CAN_ERR_CRTL_TX_PASSIVE), s);
  EXPECT_TRUE(s.bus_off);
  EXPECT_TRUE(s.error_passive);
  EXPECT_EQ(s.last_error_class, CAN_ERR_BUSOFF | CAN_ERR_CRTL);
}

TEST(CanFrameCheck, Validity) {
  EXPECT_TRUE(is_valid_frame(CanFrame{0x7FFU, 8, {}, 0}));
  EXPECT_TRUE(is_valid_frame(CanFrame{0x000U, 0, {}, 0}));
  EXPECT_FALSE(is_valid_frame(CanFrame{0x800U, 1, {}, 0}));
  EXPECT_FALSE(is_valid_frame(CanFrame{0x100U, 9, {}, 0}));
  EXPECT_EQ(to_ns(1700000000, 123456789), 1700000000123456789LL);
}

TEST(CanSocketOffline, MissingInterfaceHasClearError) {
  CanSocket s;
  EXPECT_FALSE(s.open("nosuchcan9"));
  EXPECT_FALSE(s.is_open());
  EXPECT_EQ(s.error(), "nosuchcan9: No such device");
}

TEST(CanSocketOffline, OverlongInterfaceNameRefused) {
  CanSocket s;
  EXPECT_FALSE(s.open("a_name_longer_than_ifnamsiz"));
  EXPECT_NE(s.error().find("interface name"), std::string::npos) << s.error();
  EXPECT_FALSE(s.open(""));
}

TEST(CanSocketOffline, ClosedSocketCountsErrors) {
  CanSocket s;
  CanFrame f{};
  EXPECT_EQ(s.send(f), IoResult::error);
  EXPECT_EQ(s.receive(f), IoResult::error);
  EXPECT_EQ(s.status().send_errors, 1U);
  EXPECT_EQ(s.status().receive_errors, 1U);
  EXPECT_FALSE(s.set_filters({}));
  EXPECT_EQ(s.fd(), -1);

  CanSocket moved(std::move(s));
  EXPECT_EQ(moved.fd(), -1);
  EXPECT_EQ(moved.status().send_errors, 1U);
  moved.close();
  moved.close();  // idempotent
}

}  // namespace
}  // namespace gazestab::hal
