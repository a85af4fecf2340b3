#include <gtest/gtest.h>

#include <filesystem>

#include "candump_format.hpp"
#include "frame_text.hpp"
#include "config/robot_loader.hpp"

namespace gazestab::tools {
namespace {

const JointMap& map() {
  static const JointMap m(
      load_robot_description(std::filesystem::path(GAZESTAB_SOURCE_DIR) / "config/robots/icub-v2.toml"));
  return m;
}

std::string describe(std::string_view text) {
  TextFrame f;
  EXPECT_EQ(parse_frame_text(text, f), TextError::none) << text;
  return describe_frame(f, map());
}

TEST(FrameText, DescribesCommandsBroadcastsAndReplies) {
  EXPECT_EQ(describe("003#1CB0050100"), "VELOCITY_MOVE eyes_version 9.998 deg/s acc 1");
  EXPECT_EQ(describe("003#0902"), "SET_CONTROL_MODE eyes_version velocity");
  EXPECT_EQ(describe("003#8900"), "SET_CONTROL_MODE eyes_vergence idle");
  EXPECT_EQ(describe("006#D66400"), "SET_VEL_TIMEOUT torso_pitch 100 ms");
  EXPECT_EQ(describe("001#4A0800"), "SET_VEL_SHIFT neck_pitch 8");
  EXPECT_EQ(describe("002#4935000000"), "SET_BCAST_POLICY neck_yaw 0x00000035");
  EXPECT_EQ(describe("005#5B0106"), "GET_FIRMWARE_VERSION torso_yaw proto 1.6");
  EXPECT_EQ(describe("005#AE"), "STOP_TRAJECTORY addr5.axis1");
  // 2048 ticks: neck_pitch 2048 / 11.375 - 180 = 0.044 deg; neck_roll 2048 / -11.375 + 180 = -0.044.
  EXPECT_EQ(describe("111#0008000000080000"), "POSITION neck_pitch=0.044 neck_roll=-0.044");
  EXPECT_EQ(describe("151#0008000000000000"), "POSITION torso_yaw=0.044");
  EXPECT_EQ(describe("133#0002080000000000"), "STATUS eyes_version=velocity eyes_vergence=idle(fault 0x08)");
  EXPECT_EQ(describe("030#DB03021500010601"),
            "REPLY GET_FIRMWARE_VERSION eyes_vergence type 3 fw 2.21 build 0 proto 1.6 ack 1");
  EXPECT_EQ(describe("117#0102030405060708"), "PERIODIC type 7 from 1 117#0102030405060708");
  EXPECT_EQ(describe("5FF#00"), "OTHER 5FF#00");
}

TEST(FrameText, DescribesExtendedRemoteAndErrorFramesInCandumpNotation) {
  EXPECT_EQ(describe("003#0902"), "SET_CONTROL_MODE eyes_version velocity");
  EXPECT_EQ(describe("1f334455#1122"), "EXTENDED 1F334455#1122");
  EXPECT_EQ(describe("003#r"), "REMOTE_REQUEST 003#R");
  EXPECT_EQ(describe("1F334455#R2"), "REMOTE_REQUEST 1F334455#R2");
  EXPECT_EQ(describe("20000040#0000000000000000"), "ERRORFRAME 20000040#0000000000000000 bus-off");
  EXPECT_EQ(describe("20000104#0050000000000000"),
            "ERRORFRAME 20000104#0050000000000000 controller-problem{rx-error-passive,back-to-error-active},"
            "restarted-after-bus-off");
  EXPECT_EQ(describe("20000080#0000000000007F80"),
            "ERRORFRAME 20000080#0000000000007F80 bus-error,error-counter-tx-rx{{127}{128}}");
  EXPECT_EQ(describe("20000000#"), "ERRORFRAME 20000000# no error class");
}

}  // namespace
}  // namespace gazestab::tools
