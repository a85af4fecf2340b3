// iCub motor-control CAN protocol (MC4 "4DC", 2BLLDC, 2BLL boards): wire facts only.
// Names follow icub-firmware-shared can/canProtocolLib (ICUBCANPROTO_CLASS_*,
// ICUBCANPROTO_POL_MC_CMD__*, ICUBCANPROTO_PER_MC_MSG__*, icubCanProto_controlmode_t), spelled as
// there (not kName) so each can be found in the firmware;
// see ../shared/reference/icub-can-protocol.md for the sources of every number.
#pragma once

#include <cstddef>
#include <cstdint>

namespace gazestab::icub_can {

// ---- 11-bit standard ID (§1.2) ------------------------------------------------------------------
//   bits 10..8 CLASS | bits 7..4 SOURCE | bits 3..0 DESTINATION (polling) or MESSAGE TYPE (periodic)
enum class MsgClass : std::uint8_t {
  POLLING_MOTORCONTROL = 0x00,
  PERIODIC_MOTORCONTROL = 0x01,
  POLLING_ANALOGSENSOR = 0x02,
  PERIODIC_ANALOGSENSOR = 0x03,
  PERIODIC_SKIN = 0x04,
  PERIODIC_INERTIALSENSOR = 0x05,
  PERIODIC_BATTERY = 0x06,
  BOOTLOADER = 0x07,
};
inline constexpr unsigned ID_CLASS_SHIFT = 8;
inline constexpr unsigned ID_SOURCE_SHIFT = 4;
inline constexpr std::uint32_t ID_CLASS_MASK = 0x700;
inline constexpr std::uint32_t ID_SOURCE_MASK = 0x0F0;
inline constexpr std::uint32_t ID_DEST_MASK = 0x00F;
inline constexpr std::uint32_t ID_MAX = 0x7FF;
inline constexpr std::uint8_t HOST_ADDRESS = 0x0;     ///< CanBusMotionControl sends with source 0
inline constexpr std::uint8_t MIN_BOARD_ADDRESS = 1;  ///< iCubCanProto_types.h: range [1, E]
inline constexpr std::uint8_t MAX_BOARD_ADDRESS = 14;
inline constexpr std::size_t NUM_ADDRESSES = 16;      ///< 4-bit address space
inline constexpr std::size_t AXES_PER_ADDRESS = 2;    ///< data[0] bit 7 selects the axis

// ---- Polling (class 0) payload byte 0 (§1.3) -----------------------------------------------------
inline constexpr std::uint8_t DATA0_AXIS_BIT = 0x80;
inline constexpr std::uint8_t DATA0_CMD_MASK = 0x7F;

/// ICUBCANPROTO_POL_MC_CMD__* (iCubCanProto_motorControlMessages.h). 1, 2, 5, 6 are obsolete
/// (CONTROLLER_RUN/IDLE, ENABLE/DISABLE_PWM_PAD) and deliberately absent.
enum class Cmd : std::uint8_t {
  NO_MESSAGE = 0,
  CALIBRATE_ENCODER = 4,
  GET_CONTROL_MODE = 7,
  MOTION_DONE = 8,
  SET_CONTROL_MODE = 9,
  SET_SPEED_ESTIM_SHIFT = 14,
  GET_ENCODER_POSITION = 20,
  SET_DESIRED_POSITION = 21,
  GET_DESIRED_POSITION = 22,
  SET_DESIRED_VELOCITY = 23,
  GET_DESIRED_VELOCITY = 24,
  SET_DESIRED_ACCELER = 25,
  GET_DESIRED_ACCELER = 26,
  POSITION_MOVE = 27,
  VELOCITY_MOVE = 28,
  SET_ENCODER_POSITION = 29,
  STOP_TRAJECTORY = 46,
  SET_PWM_LIMIT = 47,
  GET_PWM_LIMIT = 48,
  GET_PID_ERROR = 55,
  GET_VELOCITY_MOVE_REF = 58,
  GET_ERROR_STATUS = 60,
  GET_ENCODER_VELOCITY = 61,
  SET_COMMAND_POSITION = 62,
  GET_PID_OUTPUT = 63,
  SET_MIN_POSITION = 64,
  GET_MIN_POSITION = 65,
  SET_MAX_POSITION = 66,
  GET_MAX_POSITION = 67,
  SET_MAX_VELOCITY = 68,
  GET_MAX_VELOCITY = 69,
  SET_CURRENT_LIMIT = 72,
  SET_BCAST_POLICY = 73,
  SET_VEL_SHIFT = 74,
  SET_POS_PID = 82,
  GET_POS_PID = 83,
  SET_POS_PIDLIMITS = 84,
  GET_POS_PIDLIMITS = 85,
  SET_VEL_TIMEOUT = 86,
  GET_FIRMWARE_VERSION = 91,
  SET_INTERACTION_MODE = 116,
  GET_INTERACTION_MODE = 117,
};
inline constexpr std::uint8_t CMD_MAXNUM = 127;

/// Frame DLCs (data[0] included) the DSP firmware expects (§2.3, messages.h handlers).
inline constexpr std::uint8_t DLC_SET_CONTROL_MODE = 2;  ///< rejected unless exactly 2
inline constexpr std::uint8_t DLC_GET_CONTROL_MODE = 1;
inline constexpr std::uint8_t DLC_GET_CONTROL_MODE_REPLY = 3;
inline constexpr std::uint8_t DLC_VELOCITY_MOVE = 5;
inline constexpr std::uint8_t DLC_SET_VEL_SHIFT = 3;
inline constexpr std::uint8_t DLC_SET_VEL_TIMEOUT = 3;
inline constexpr std::uint8_t DLC_SET_BCAST_POLICY = 5;
inline constexpr std::uint8_t DLC_SET_MIN_MAX_POSITION = 5;
inline constexpr std::uint8_t DLC_GET_FIRMWARE_VERSION = 3;
inline constexpr std::uint8_t DLC_FIRMWARE_VERSION_REPLY = 8;
inline constexpr std::uint8_t DLC_STOP_TRAJECTORY = 1;

inline constexpr std::uint16_t VEL_SHIFT_MAX = 16;          ///< SET_VEL_SHIFT accepts 0..16
inline constexpr std::uint16_t FIRMWARE_VEL_SHIFT = 4;      ///< pid.c default _vel_shift
inline constexpr std::int16_t FIRMWARE_VEL_TIMEOUT_MS = 2000;  ///< pid.c default
inline constexpr std::int16_t CONFIG_VEL_TIMEOUT_MS = 100;     ///< [VELOCITY] Timeout of the configs
inline constexpr std::uint8_t CAN_PROTOCOL_MAJOR = 1;  ///< versions.h CAN_PROTOCOL_MAJOR/MINOR
inline constexpr std::uint8_t CAN_PROTOCOL_MINOR = 6;

/// GET_FIRMWARE_VERSION reply board types. Not in the reference: icub-firmware-shared
/// iCubCanProto_boardTypes.h (icubCanProto_boardType__4dc = 3, __bll = 4), quoted from memory.
inline constexpr std::uint8_t BOARDTYPE_4DC = 3;
inline constexpr std::uint8_t BOARDTYPE_BLL = 4;

// ---- Control modes (icubCanProto_controlmode_t, §2.2) --------------------------------------------
enum class ControlMode : std::uint8_t {
  idle = 0x00,
  position = 0x01,
  velocity = 0x02,
  torque = 0x03,
  impedance_pos = 0x04,
  impedance_vel = 0x05,
  current = 0x06,
  mixed = 0x07,
  direct = 0x08,
  forceIdle = 0x09,
  speed_voltage = 0x0A,
  speed_current = 0x0B,
  openloop = 0x50,
  calibration = 0x60,
  hwFault = 0xA0,
  notConfigured = 0xB0,
  configured = 0xB1,
  no_request = 0xB2,
  unknownError = 0xFF,
};

// ---- Periodic (class 1) message types (ICUBCANPROTO_PER_MC_MSG__*, §2.4) --------------------------
enum class PeriodicType : std::uint8_t {
  _2FOC = 0,
  POSITION = 1,
  PID_VAL = 2,
  STATUS = 3,
  CURRENT = 4,
  OVERFLOW = 5,
  PRINT = 6,
  VELOCITY = 7,
  PID_ERROR = 8,
  DEBUG = 9,
  MOTOR_POSITION = 10,
  MOTOR_SPEED = 11,
  ADDITIONAL_STATUS = 12,
  EMSTO2FOC_DESIRED_CURRENT = 15,
};
inline constexpr std::uint8_t DLC_POSITION = 8;  ///< d0..3 int32 LE axis 0, d4..7 axis 1
inline constexpr std::uint8_t DLC_STATUS = 8;    ///< d0 flags0 d1 mode0 d2 flags1 d3 mode1 d4 can d5 board d6 tx d7 rx
inline constexpr std::uint32_t BOARDSTATUSTIME_MS = 5000;  ///< STATUS sent on change or every 5 s

/// SET_BCAST_POLICY mask: bit (type-1) enables periodic message `type`.
constexpr std::uint32_t bcast_bit(PeriodicType t) {
  return 1U << (static_cast<unsigned>(t) - 1U);
}
/// broadcast_pos, fault (STATUS), overflow, canprint: the typical head configuration.
inline constexpr std::uint32_t BCAST_HEAD_DEFAULT =
    bcast_bit(PeriodicType::POSITION) | bcast_bit(PeriodicType::STATUS) |
    bcast_bit(PeriodicType::OVERFLOW) | bcast_bit(PeriodicType::PRINT);
static_assert(BCAST_HEAD_DEFAULT == 0x35, "§2.4: typical head mask");

/// Board loop and broadcast slots (§5): CAN_SYNCHRO_STEPS = POSITION period in ms.
inline constexpr std::uint32_t CONTROLLER_PERIOD_MS = 1;
inline constexpr std::uint16_t CAN_SYNCHRO_STEPS_4DC = 5;
inline constexpr std::uint16_t CAN_SYNCHRO_STEPS_2BLL = 4;
inline constexpr std::uint16_t SLOT_POSITION = 0;
inline constexpr std::uint16_t SLOT_STATUS = 2;

// ---- ID helpers ----------------------------------------------------------------------------------
constexpr std::uint32_t make_id(MsgClass cls, std::uint8_t source, std::uint8_t dest_or_type) {
  return (static_cast<std::uint32_t>(cls) << ID_CLASS_SHIFT) |
         ((static_cast<std::uint32_t>(source) & 0xFU) << ID_SOURCE_SHIFT) |
         (static_cast<std::uint32_t>(dest_or_type) & ID_DEST_MASK);
}
constexpr MsgClass id_class(std::uint32_t id) {
  return static_cast<MsgClass>((id & ID_CLASS_MASK) >> ID_CLASS_SHIFT);
}
constexpr std::uint8_t id_source(std::uint32_t id) {
  return static_cast<std::uint8_t>((id & ID_SOURCE_MASK) >> ID_SOURCE_SHIFT);
}
constexpr std::uint8_t id_dest_or_type(std::uint32_t id) {
  return static_cast<std::uint8_t>(id & ID_DEST_MASK);
}
constexpr std::uint32_t polling_id(std::uint8_t source, std::uint8_t dest) {
  return make_id(MsgClass::POLLING_MOTORCONTROL, source, dest);
}
constexpr std::uint32_t periodic_id(std::uint8_t board, PeriodicType type) {
  return make_id(MsgClass::PERIODIC_MOTORCONTROL, board, static_cast<std::uint8_t>(type));
}
constexpr std::uint8_t data0(Cmd cmd, std::uint8_t axis) {
  return static_cast<std::uint8_t>(static_cast<std::uint8_t>(cmd) | (axis != 0 ? DATA0_AXIS_BIT : 0U));
}

// §6 cheat-sheet.
static_assert(polling_id(HOST_ADDRESS, 3) == 0x003);
static_assert(polling_id(3, HOST_ADDRESS) == 0x030);
static_assert(periodic_id(1, PeriodicType::POSITION) == 0x111);
static_assert(periodic_id(6, PeriodicType::POSITION) == 0x161);
static_assert(periodic_id(2, PeriodicType::STATUS) == 0x123);
static_assert(periodic_id(1, PeriodicType::VELOCITY) == 0x117);
static_assert(id_class(0x161) == MsgClass::PERIODIC_MOTORCONTROL && id_source(0x161) == 6 &&
              id_dest_or_type(0x161) == 1);
static_assert(data0(Cmd::SET_CONTROL_MODE, 1) == 0x89 && data0(Cmd::VELOCITY_MOVE, 0) == 0x1C);

}  // namespace gazestab::icub_can
