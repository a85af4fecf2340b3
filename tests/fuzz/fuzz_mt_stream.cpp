// libFuzzer: the Xsens MT stream parser fed arbitrary bytes in arbitrary chunks, each message it
// emits decoded as MTData (under a layout the input chooses) and as an Error message. Checks: no
// memory error or UB (ASan+UBSan); no message longer than the parser's bound; a float MTData
// payload re-encodes to the same bytes.
#include <fuzzer/FuzzedDataProvider.h>

#include <array>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "xsens_mt/mt_data.hpp"
#include "xsens_mt/mt_parser.hpp"

using namespace gazestab::xsens;

namespace {

void check(const MtMessage& message, const MtDataLayout& layout, std::size_t max_payload) {
  if (message.data.size() > max_payload) std::abort();
  (void)error_code_of(message);
  MtSample sample;
  if (!decode_mtdata(message.data, layout, sample) || layout.fixed_point) return;
  std::array<std::uint8_t, MAXDATALEN> again{};
  const std::size_t n = encode_mtdata(sample, layout, again);
  if (n != message.data.size() || !std::equal(again.begin(), again.begin() + n, message.data.begin())) {
    std::abort();  // decode and encode are not inverses on a float payload
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const auto mode = in.ConsumeIntegral<std::uint16_t>();
  const auto settings = in.ConsumeIntegral<std::uint32_t>();
  const std::size_t max_payload = in.ConsumeBool() ? MAXDATALEN : MAXSHORTDATALEN;
  const MtDataLayout layout = mtdata_layout(mode, settings);
  MtParser parser(max_payload);
  while (in.remaining_bytes() > 0) {
    const auto chunk = in.ConsumeIntegralInRange<std::size_t>(1, 600);
    const std::vector<std::uint8_t> bytes = in.ConsumeBytes<std::uint8_t>(chunk);
    parser.feed_all(bytes, [&](const MtMessage& m) { check(m, layout, max_payload); });
  }
  parser.end_of_input();
  MtMessage message;
  while (parser.next(message)) check(message, layout, max_payload);
  return 0;
}
