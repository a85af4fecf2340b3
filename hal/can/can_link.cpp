#include "can/can_link.hpp"

#include <net/if.h>  // before the linux/ headers (linux/libc-compat.h)
#include <net/if_arp.h>
#include <linux/can/netlink.h>
#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cstring>
#include <fstream>

namespace gazestab::hal {
namespace {

std::string read_word(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string word;
  in >> word;
  return word;
}

/// Calls `each(type, payload, length)` for every attribute in [data, data + length).
template <typename F>
void for_each_attribute(const unsigned char* data, std::size_t length, F each) {
  while (length >= sizeof(rtattr)) {
    rtattr attr{};
    std::memcpy(&attr, data, sizeof(attr));
    if (attr.rta_len < sizeof(rtattr) || attr.rta_len > length) return;
    const unsigned type = attr.rta_type & ~static_cast<unsigned>(NLA_F_NESTED | NLA_F_NET_BYTEORDER);
    each(type, data + RTA_LENGTH(0), attr.rta_len - RTA_LENGTH(0));
    const std::size_t step = RTA_ALIGN(attr.rta_len);
    if (step >= length) return;
    data += step;
    length -= step;
  }
}

CanControllerState controller_state(std::uint32_t state) {
  switch (state) {
    case CAN_STATE_ERROR_ACTIVE: return CanControllerState::error_active;
    case CAN_STATE_ERROR_WARNING: return CanControllerState::error_warning;
    case CAN_STATE_ERROR_PASSIVE: return CanControllerState::error_passive;
    case CAN_STATE_BUS_OFF: return CanControllerState::bus_off;
    case CAN_STATE_STOPPED: return CanControllerState::stopped;
    case CAN_STATE_SLEEPING: return CanControllerState::sleeping;
    default: return CanControllerState::unknown;
  }
}

void read_can_data(const unsigned char* data, std::size_t length, CanLinkInfo& info) {
  for_each_attribute(data, length, [&](unsigned type, const unsigned char* payload, std::size_t size) {
    if (type == IFLA_CAN_BITTIMING && size >= sizeof(can_bittiming)) {
      can_bittiming timing{};
      std::memcpy(&timing, payload, sizeof(timing));
      info.bitrate = timing.bitrate;
    } else if (type == IFLA_CAN_STATE && size >= sizeof(std::uint32_t)) {
      std::uint32_t state = 0;
      std::memcpy(&state, payload, sizeof(state));
      info.state = controller_state(state);
    }
  });
}

void read_link_info(const unsigned char* data, std::size_t length, CanLinkInfo& info) {
  for_each_attribute(data, length, [&](unsigned type, const unsigned char* payload, std::size_t size) {
    if (type == IFLA_INFO_KIND) {
      info.kind.assign(reinterpret_cast<const char*>(payload), strnlen(reinterpret_cast<const char*>(payload), size));
    } else if (type == IFLA_INFO_DATA) {
      read_can_data(payload, size, info);
    }
  });
}

/// RTM_GETLINK for interface `index`: kind, bitrate and state from its IFLA_LINKINFO.
void ask_netlink(unsigned index, CanLinkInfo& info) {
  const int fd = ::socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, NETLINK_ROUTE);
  if (fd < 0) return;
  struct {
    nlmsghdr header;
    ifinfomsg link;
  } request{};
  request.header.nlmsg_len = sizeof(request);
  request.header.nlmsg_type = RTM_GETLINK;
  request.header.nlmsg_flags = NLM_F_REQUEST;
  request.link.ifi_family = AF_UNSPEC;
  request.link.ifi_index = static_cast<int>(index);
  alignas(nlmsghdr) std::array<unsigned char, 16384> reply{};
  if (::send(fd, &request, sizeof(request), 0) == static_cast<ssize_t>(sizeof(request))) {
    const ssize_t got = ::recv(fd, reply.data(), reply.size(), 0);
    nlmsghdr header{};
    if (got >= static_cast<ssize_t>(NLMSG_LENGTH(sizeof(ifinfomsg)))) std::memcpy(&header, reply.data(), sizeof(header));
    if (header.nlmsg_type == RTM_NEWLINK && header.nlmsg_len <= static_cast<std::size_t>(got)) {
      const std::size_t start = NLMSG_LENGTH(sizeof(ifinfomsg));
      for_each_attribute(reply.data() + NLMSG_ALIGN(start), header.nlmsg_len - NLMSG_ALIGN(start),
                         [&](unsigned type, const unsigned char* payload, std::size_t size) {
                           if (type == IFLA_LINKINFO) read_link_info(payload, size, info);
                         });
    }
  }
  ::close(fd);
}

}  // namespace

CanLinkInfo read_can_link(const std::string& iface, const std::filesystem::path& root) {
  CanLinkInfo info;
  const std::filesystem::path dir = root / "sys/class/net" / iface;
  info.exists = std::filesystem::exists(dir);
  if (!info.exists) return info;
  info.is_can = read_word(dir / "type") == std::to_string(ARPHRD_CAN);
  unsigned long flags = 0;  // "0x1003"
  std::ifstream(dir / "flags") >> std::hex >> flags;
  info.up = (flags & IFF_UP) != 0;
  info.operstate = read_word(dir / "operstate");
  if (const unsigned index = if_nametoindex(iface.c_str()); index != 0) ask_netlink(index, info);
  return info;
}

const char* to_string(CanControllerState state) {
  switch (state) {
    case CanControllerState::error_active: return "error-active";
    case CanControllerState::error_warning: return "error-warning";
    case CanControllerState::error_passive: return "error-passive";
    case CanControllerState::bus_off: return "bus-off";
    case CanControllerState::stopped: return "stopped";
    case CanControllerState::sleeping: return "sleeping";
    case CanControllerState::unknown: break;
  }
  return "unknown";
}

}  // namespace gazestab::hal
