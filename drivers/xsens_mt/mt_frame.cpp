#include "xsens_mt/mt_frame.hpp"

#include <algorithm>

namespace gazestab::xsens {

std::size_t build_frame(std::uint8_t bid, std::uint8_t mid, std::span<const std::uint8_t> data,
                        std::span<std::uint8_t> out) {
  const std::size_t size = frame_size(data.size());
  if (data.size() > MAXDATALEN || out.size() < size) return 0;
  std::size_t pos = 0;
  out[pos++] = PREAMBLE;
  out[pos++] = bid;
  out[pos++] = mid;
  if (data.size() > MAXSHORTDATALEN) {
    out[pos++] = EXTLENCODE;
    put_u16_be(static_cast<std::uint16_t>(data.size()), out.subspan(pos).first<2>());
    pos += 2;
  } else {
    out[pos++] = static_cast<std::uint8_t>(data.size());
  }
  std::copy(data.begin(), data.end(), out.begin() + static_cast<std::ptrdiff_t>(pos));
  pos += data.size();
  out[pos] = checksum_of(out.subspan(1, pos - 1));
  return size;
}

}  // namespace gazestab::xsens
