// Xsens MTi/MTx legacy "MT Low-Level Communication Protocol": datasheet facts only.
// Names follow the MTi and MTx User Manual MT0100P ([UM]) and Xsens' MTComm.h ([MTComm]), spelled
// as there (not kName) so each can be found in the vendor's text;
// see ../shared/reference/xsens-mt-protocol.md for page references.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace gazestab::xsens {

// ---- Framing ([UM] p-31, [MTComm]) -------------------------------------------------------------
//   PRE BID MID LEN [DATA..LEN] CS                (standard, LEN 0..254)
//   PRE BID MID 0xFF LENH LENL [DATA..] CS        (extended length, 16-bit big-endian)
inline constexpr std::uint8_t PREAMBLE = 0xFA;
inline constexpr std::uint8_t BID_MASTER = 0xFF;  ///< all messages to/from a single MTi/MTx
inline constexpr std::uint8_t BID_MT = 0x01;      ///< first MT on an Xbus
inline constexpr std::uint8_t EXTLENCODE = 0xFF;  ///< LEN value announcing an extended length
inline constexpr std::size_t LEN_MSGHEADER = 4;       ///< PRE BID MID LEN
inline constexpr std::size_t LEN_MSGEXTHEADER = 6;    ///< PRE BID MID 0xFF LENH LENL
inline constexpr std::size_t LEN_MSGHEADERCS = 5;     ///< header + checksum
inline constexpr std::size_t LEN_MSGEXTHEADERCS = 7;  ///< extended header + checksum
inline constexpr std::size_t MAXSHORTDATALEN = 254;   ///< LEN 255 is reserved for EXTLENCODE
inline constexpr std::size_t MAXDATALEN = 2048;       ///< [MTComm] MAXDATALEN (extended frames)
inline constexpr std::size_t MAXSHORTMSGLEN = MAXSHORTDATALEN + LEN_MSGHEADERCS;
inline constexpr std::size_t MAXMSGLEN = MAXDATALEN + LEN_MSGEXTHEADERCS;
static_assert(MAXSHORTMSGLEN == 259, "[MTComm] MAXSHORTMSGLEN");
static_assert(MAXMSGLEN == 2055);

// ---- Message identifiers ([UM] ch. 4, [MTComm] MID_*). Ack MID = request MID + 1. --------------
enum class Mid : std::uint8_t {
  ReqDID = 0x00,
  DeviceID = 0x01,
  InitBus = 0x02,
  InitBusResults = 0x03,
  ReqPeriod = 0x04,  ///< = SetPeriod (LEN 2)
  ReqPeriodAck = 0x05,
  ReqDataLength = 0x0A,
  DataLength = 0x0B,
  ReqConfiguration = 0x0C,
  Configuration = 0x0D,
  RestoreFactoryDef = 0x0E,
  GoToMeasurement = 0x10,
  GoToMeasurementAck = 0x11,
  ReqFWRev = 0x12,
  FirmwareRev = 0x13,
  ReqBaudrate = 0x18,  ///< = SetBaudrate (LEN 1)
  ReqBaudrateAck = 0x19,
  ReqProductCode = 0x1C,
  ProductCode = 0x1D,
  GoToConfig = 0x30,
  GoToConfigAck = 0x31,
  MTData = 0x32,
  ReqData = 0x34,
  WakeUp = 0x3E,
  WakeUpAck = 0x3F,
  Reset = 0x40,
  ResetAck = 0x41,
  Error = 0x42,
  ReqOutputMode = 0xD0,  ///< = SetOutputMode (LEN 2)
  ReqOutputModeAck = 0xD1,
  ReqOutputSettings = 0xD2,  ///< = SetOutputSettings (LEN 4)
  ReqOutputSettingsAck = 0xD3,
  ReqOutputSkipFactor = 0xD4,  ///< = SetOutputSkipFactor (LEN 2)
  ReqOutputSkipFactorAck = 0xD5,
  ReqErrorMode = 0xDA,  ///< = SetErrorMode (LEN 2)
  ReqErrorModeAck = 0xDB,
};
inline constexpr Mid SetPeriod = Mid::ReqPeriod;
inline constexpr Mid SetBaudrate = Mid::ReqBaudrate;
inline constexpr Mid SetOutputMode = Mid::ReqOutputMode;
inline constexpr Mid SetOutputSettings = Mid::ReqOutputSettings;
inline constexpr Mid SetOutputSkipFactor = Mid::ReqOutputSkipFactor;
inline constexpr Mid SetErrorMode = Mid::ReqErrorMode;

constexpr std::uint8_t to_byte(Mid mid) { return static_cast<std::uint8_t>(mid); }
/// [UM] p-31: "a message with a certain MID value will be replied with MID value + 1".
constexpr std::uint8_t ack_of(Mid mid) { return static_cast<std::uint8_t>(to_byte(mid) + 1U); }
static_assert(ack_of(Mid::GoToConfig) == to_byte(Mid::GoToConfigAck));
static_assert(ack_of(SetOutputSettings) == to_byte(Mid::ReqOutputSettingsAck));

// ---- OutputMode (SetOutputMode, 2 bytes) [UM] p-32 ---------------------------------------------
inline constexpr std::uint16_t OUTPUTMODE_TEMP = 0x0001;
inline constexpr std::uint16_t OUTPUTMODE_CALIB = 0x0002;
inline constexpr std::uint16_t OUTPUTMODE_ORIENT = 0x0004;
inline constexpr std::uint16_t OUTPUTMODE_AUX = 0x0008;
inline constexpr std::uint16_t OUTPUTMODE_POSITION = 0x0010;  ///< MTi-G only
inline constexpr std::uint16_t OUTPUTMODE_VELOCITY = 0x0020;  ///< MTi-G only
inline constexpr std::uint16_t OUTPUTMODE_STATUS = 0x0800;    ///< MTi-G only
inline constexpr std::uint16_t OUTPUTMODE_RAWGPS = 0x1000;    ///< MTi-G only
inline constexpr std::uint16_t OUTPUTMODE_RAW = 0x4000;       ///< not combinable
inline constexpr std::uint16_t OUTPUTMODE_MT9 = 0x8000;       ///< legacy MT9
/// The modes an MTi/MTx documents and this driver decodes ([UM] p-32 lists bits 0,1,2,3,14).
inline constexpr std::uint16_t OUTPUTMODE_SUPPORTED =
    OUTPUTMODE_TEMP | OUTPUTMODE_CALIB | OUTPUTMODE_ORIENT | OUTPUTMODE_AUX;

// ---- OutputSettings (SetOutputSettings, 4 bytes) [UM] p-33 --------------------------------------
inline constexpr std::uint32_t OUTPUTSETTINGS_TIMESTAMP_MASK = 0x00000003;
inline constexpr std::uint32_t OUTPUTSETTINGS_TIMESTAMP_NONE = 0x00000000;
inline constexpr std::uint32_t OUTPUTSETTINGS_TIMESTAMP_SAMPLECNT = 0x00000001;
inline constexpr std::uint32_t OUTPUTSETTINGS_ORIENTMODE_MASK = 0x0000000C;
inline constexpr std::uint32_t OUTPUTSETTINGS_ORIENTMODE_QUATERNION = 0x00000000;
inline constexpr std::uint32_t OUTPUTSETTINGS_ORIENTMODE_EULER = 0x00000004;
inline constexpr std::uint32_t OUTPUTSETTINGS_ORIENTMODE_MATRIX = 0x00000008;
inline constexpr std::uint32_t OUTPUTSETTINGS_CALIBMODE_ACC_DISABLE = 0x00000010;
inline constexpr std::uint32_t OUTPUTSETTINGS_CALIBMODE_GYR_DISABLE = 0x00000020;
inline constexpr std::uint32_t OUTPUTSETTINGS_CALIBMODE_MAG_DISABLE = 0x00000040;
inline constexpr std::uint32_t OUTPUTSETTINGS_CALIBMODE_MASK = 0x00000070;
inline constexpr std::uint32_t OUTPUTSETTINGS_CALIBMODE_GYR = 0x00000050;  ///< gyro only
inline constexpr std::uint32_t OUTPUTSETTINGS_DATAFORMAT_MASK = 0x00000300;
inline constexpr std::uint32_t OUTPUTSETTINGS_DATAFORMAT_FLOAT = 0x00000000;
inline constexpr std::uint32_t OUTPUTSETTINGS_DATAFORMAT_F1220 = 0x00000100;  ///< signed 12.20
inline constexpr std::uint32_t OUTPUTSETTINGS_AUXMODE_AIN1_DISABLE = 0x00000400;
inline constexpr std::uint32_t OUTPUTSETTINGS_AUXMODE_AIN2_DISABLE = 0x00000800;
inline constexpr std::uint32_t OUTPUTSETTINGS_COORDINATES_NED = 0x80000000;  ///< MTi fw >= 2.x
static_assert(OUTPUTSETTINGS_CALIBMODE_GYR ==
              (OUTPUTSETTINGS_CALIBMODE_ACC_DISABLE | OUTPUTSETTINGS_CALIBMODE_MAG_DISABLE));

// ---- MTData block sizes ([MTComm] LEN_*) --------------------------------------------------------
inline constexpr std::size_t LEN_VALUE = 4;  ///< one float or one 12.20 fixed-point value
inline constexpr std::size_t LEN_TEMPDATA = 4;
inline constexpr std::size_t LEN_CALIB_BLOCK = 12;  ///< one of acc / gyr / mag
inline constexpr std::size_t LEN_CALIBDATA = 36;
inline constexpr std::size_t LEN_ORIENT_QUATDATA = 16;
inline constexpr std::size_t LEN_ORIENT_EULERDATA = 12;
inline constexpr std::size_t LEN_ORIENT_MATRIXDATA = 36;
inline constexpr std::size_t LEN_AUX_CHANNEL = 2;  ///< one analog input, u16
inline constexpr std::size_t LEN_SAMPLECNT = 2;
static_assert(LEN_CALIBDATA == 3 * LEN_CALIB_BLOCK);
static_assert(LEN_ORIENT_MATRIXDATA == 9 * LEN_VALUE);
inline constexpr double F1220_SCALE = 1048576.0;  ///< 2^20, [MTComm] getValue

// ---- Period ([UM] SetPeriod: unit 1/115200 s) ---------------------------------------------------
inline constexpr std::uint32_t PERIOD_CLOCK_HZ = 115200;
inline constexpr std::uint16_t PERIOD_100HZ = 0x0480;
inline constexpr std::uint16_t PERIOD_200HZ = 0x0240;
inline constexpr std::uint16_t PERIOD_400HZ = 0x0120;
inline constexpr std::uint16_t PERIOD_512HZ = 0x00E1;
inline constexpr std::uint16_t PERIOD_MIN = PERIOD_512HZ;  ///< [ethz]: minimum 225 (512 Hz)
inline constexpr std::uint16_t PERIOD_MAX = PERIOD_100HZ;  ///< [ethz]: maximum 1152 (100 Hz)
static_assert(PERIOD_100HZ == 1152 && PERIOD_512HZ == 225);
constexpr std::int64_t period_to_ns(std::uint16_t period) {
  return static_cast<std::int64_t>(period) * 1'000'000'000LL / PERIOD_CLOCK_HZ;
}
static_assert(period_to_ns(PERIOD_100HZ) == 10'000'000);

// ---- Device ID ([CMT]) --------------------------------------------------------------------------
inline constexpr std::uint32_t DID_TYPE_MASK = 0x00F00000;
inline constexpr std::uint32_t DID_TYPEH_MT = 0x00300000;  ///< MTi / MTx

// ---- Error codes (data byte of MID Error 0x42) [MTComm], texts from [ethz] ----------------------
enum class ErrorCode : std::uint8_t {
  NOBUSCOMM = 0x01,
  BUSNOTREADY = 0x02,
  PERIODINVALID = 0x03,
  MESSAGEINVALID = 0x04,
  INITOFBUSFAILED1 = 0x10,
  INITOFBUSFAILED2 = 0x11,
  INITOFBUSFAILED3 = 0x12,
  SETBIDPROCFAILED1 = 0x14,
  SETBIDPROCFAILED2 = 0x15,
  MEASUREMENTFAILED1 = 0x18,
  MEASUREMENTFAILED2 = 0x19,
  MEASUREMENTFAILED3 = 0x1A,
  MEASUREMENTFAILED4 = 0x1B,
  MEASUREMENTFAILED5 = 0x1C,
  MEASUREMENTFAILED6 = 0x1D,
  TIMEROVERFLOW = 0x1E,
  BAUDRATEINVALID = 0x20,
  PARAMETERINVALID = 0x21,
  MEASUREMENTFAILED7 = 0x23,
};

/// The meaning of an Error (0x42) code; "unknown error code" for codes not in the table.
constexpr std::string_view error_text(std::uint8_t code) {
  switch (static_cast<ErrorCode>(code)) {
    case ErrorCode::NOBUSCOMM: return "No bus communication possible";
    case ErrorCode::BUSNOTREADY: return "InitBus and/or SetBID are not issued";
    case ErrorCode::PERIODINVALID: return "Period sent is invalid";
    case ErrorCode::MESSAGEINVALID: return "The message is invalid or not implemented";
    case ErrorCode::INITOFBUSFAILED1: return "A slave did not respond to WaitForSetBID";
    case ErrorCode::INITOFBUSFAILED2: return "An incorrect answer received after WaitForSetBID";
    case ErrorCode::INITOFBUSFAILED3: return "After four bus-scans still undetected Motion Trackers";
    case ErrorCode::SETBIDPROCFAILED1: return "No reply to SetBID message during SetBID procedure";
    case ErrorCode::SETBIDPROCFAILED2: return "Other than SetBIDAck received";
    case ErrorCode::MEASUREMENTFAILED1:
      return "Timer overflow - period too short to collect all data from Motion Trackers";
    case ErrorCode::MEASUREMENTFAILED2: return "Motion Tracker responds with other than SlaveData message";
    case ErrorCode::MEASUREMENTFAILED3:
      return "Total bytes of data of Motion Trackers including sample counter exceeds 255 bytes";
    case ErrorCode::MEASUREMENTFAILED4: return "Timer overflows during measurement";
    case ErrorCode::MEASUREMENTFAILED5: return "Timer overflows during measurement";
    case ErrorCode::MEASUREMENTFAILED6: return "No correct response from Motion Tracker during measurement";
    case ErrorCode::TIMEROVERFLOW: return "Timer overflows during measurement";
    case ErrorCode::BAUDRATEINVALID: return "Baud rate does not comply with valid range";
    case ErrorCode::PARAMETERINVALID: return "An invalid parameter is supplied";
    case ErrorCode::MEASUREMENTFAILED7: return "TX PC Buffer is full";
  }
  return "unknown error code";
}

// ---- SetBaudrate codes ([MTComm], [CMT]); takes effect after Reset ------------------------------
struct BaudCode {
  std::uint32_t baud;
  std::uint8_t code;
};
inline constexpr BaudCode BAUD_CODES[] = {
    {921600, 0x80}, {460800, 0x00}, {230400, 0x01}, {115200, 0x02}, {76800, 0x03}, {57600, 0x04},
    {38400, 0x05},  {28800, 0x06},  {19200, 0x07},  {14400, 0x08},  {9600, 0x09},
};
inline constexpr std::uint32_t BAUD_DEFAULT = 115200;  ///< [UM] p-39, 8N1 (8N2 before 2008)

/// SetBaudrate code for `baud`, or -1 when the MTx has none.
constexpr int baud_code(std::uint32_t baud) {
  for (const BaudCode& entry : BAUD_CODES) {
    if (entry.baud == baud) return entry.code;
  }
  return -1;
}
static_assert(baud_code(115200) == 0x02 && baud_code(921600) == 0x80 && baud_code(1000) == -1);

}  // namespace gazestab::xsens
