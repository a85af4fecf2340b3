// A CAN interface's link as `gazestab check-system` reports it: sysfs for existence, type and
// flags, rtnetlink (RTM_GETLINK, IFLA_LINKINFO / IFLA_INFO_DATA) for the bitrate and the
// controller state. Reads only.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace gazestab::hal {

enum class CanControllerState { error_active, error_warning, error_passive, bus_off, stopped, sleeping, unknown };

struct CanLinkInfo {
  bool exists = false;
  bool is_can = false;        ///< ARPHRD_CAN (/sys/class/net/IF/type 280)
  bool up = false;            ///< IFF_UP in /sys/class/net/IF/flags
  std::string operstate;      ///< /sys/class/net/IF/operstate ("up", "down", "unknown" for vcan)
  std::string kind;           ///< IFLA_INFO_KIND: "can", "vcan", ...
  std::optional<std::uint32_t> bitrate;       ///< IFLA_CAN_BITTIMING (none on vcan)
  std::optional<CanControllerState> state;    ///< IFLA_CAN_STATE (none on vcan)
};

/// `root` is where sysfs is read from ("/" on a real system); netlink asks the running kernel.
CanLinkInfo read_can_link(const std::string& iface, const std::filesystem::path& root = "/");

/// "error-active", "bus-off", ... as `ip -details link` names them.
const char* to_string(CanControllerState state);

}  // namespace gazestab::hal
