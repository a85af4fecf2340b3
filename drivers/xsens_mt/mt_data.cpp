#include "xsens_mt/mt_data.hpp"

#include <cmath>

namespace gazestab::xsens {

namespace {

Orientation orientation_of(std::uint32_t settings) {
  switch (settings & OUTPUTSETTINGS_ORIENTMODE_MASK) {
    case OUTPUTSETTINGS_ORIENTMODE_QUATERNION: return Orientation::quaternion;
    case OUTPUTSETTINGS_ORIENTMODE_EULER: return Orientation::euler;
    case OUTPUTSETTINGS_ORIENTMODE_MATRIX: return Orientation::matrix;
    default: return Orientation::none;
  }
}

// The one place that knows the MTData field order ([UM] p-34). `field` is called as
// field(float&) for every value and field(std::uint16_t&) for every 16-bit word, in wire order.
template <typename Sample, typename Field>
void for_each_field(const MtDataLayout& layout, Sample& sample, Field&& field) {
  const auto each = [&field](auto& values) {
    for (auto& value : values) field(value);
  };
  if (layout.temp) field(sample.temp);
  if (layout.acc) each(sample.acc);
  if (layout.gyr) each(sample.gyr);
  if (layout.mag) each(sample.mag);
  if (layout.orientation == Orientation::quaternion) each(sample.quat);
  if (layout.orientation == Orientation::euler) each(sample.euler);
  if (layout.orientation == Orientation::matrix) each(sample.matrix);
  if (layout.ain1) field(sample.ain[0]);
  if (layout.ain2) field(sample.ain[1]);
  if (layout.counter) field(sample.counter);
}

struct LengthCounter {
  std::size_t length = 0;
  void operator()(const float&) { length += LEN_VALUE; }
  void operator()(const std::uint16_t&) { length += LEN_SAMPLECNT; }
};

struct FieldReader {
  std::span<const std::uint8_t> in;
  bool fixed_point;
  void operator()(float& value) {
    const auto bytes = in.first<4>();
    value = fixed_point ? static_cast<float>(static_cast<double>(static_cast<std::int32_t>(
                                                 get_u32_be(bytes))) / F1220_SCALE)
                        : get_f32_be(bytes);
    in = in.subspan(LEN_VALUE);
  }
  void operator()(std::uint16_t& value) {
    value = get_u16_be(in.first<2>());
    in = in.subspan(LEN_SAMPLECNT);
  }
};

struct FieldWriter {
  std::span<std::uint8_t> out;
  bool fixed_point;
  void operator()(const float& value) {
    const auto bytes = out.first<4>();
    if (fixed_point) {
      put_u32_be(static_cast<std::uint32_t>(
                     static_cast<std::int32_t>(std::lround(static_cast<double>(value) * F1220_SCALE))),
                 bytes);
    } else {
      put_f32_be(value, bytes);
    }
    out = out.subspan(LEN_VALUE);
  }
  void operator()(const std::uint16_t& value) {
    put_u16_be(value, out.first<2>());
    out = out.subspan(LEN_SAMPLECNT);
  }
};

}  // namespace

MtDataLayout mtdata_layout(std::uint16_t mode, std::uint32_t settings) {
  MtDataLayout layout;
  const std::uint32_t format = settings & OUTPUTSETTINGS_DATAFORMAT_MASK;
  layout.supported = (mode & ~OUTPUTMODE_SUPPORTED) == 0 && mode != 0 &&
                     (format == OUTPUTSETTINGS_DATAFORMAT_FLOAT ||
                      format == OUTPUTSETTINGS_DATAFORMAT_F1220) &&
                     (settings & OUTPUTSETTINGS_TIMESTAMP_MASK) <= OUTPUTSETTINGS_TIMESTAMP_SAMPLECNT;
  if (!layout.supported) return layout;
  layout.fixed_point = format == OUTPUTSETTINGS_DATAFORMAT_F1220;
  layout.temp = (mode & OUTPUTMODE_TEMP) != 0;
  const bool calib = (mode & OUTPUTMODE_CALIB) != 0;
  layout.acc = calib && (settings & OUTPUTSETTINGS_CALIBMODE_ACC_DISABLE) == 0;
  layout.gyr = calib && (settings & OUTPUTSETTINGS_CALIBMODE_GYR_DISABLE) == 0;
  layout.mag = calib && (settings & OUTPUTSETTINGS_CALIBMODE_MAG_DISABLE) == 0;
  layout.orientation = (mode & OUTPUTMODE_ORIENT) != 0 ? orientation_of(settings) : Orientation::none;
  const bool aux = (mode & OUTPUTMODE_AUX) != 0;
  layout.ain1 = aux && (settings & OUTPUTSETTINGS_AUXMODE_AIN1_DISABLE) == 0;
  layout.ain2 = aux && (settings & OUTPUTSETTINGS_AUXMODE_AIN2_DISABLE) == 0;
  layout.counter =
      (settings & OUTPUTSETTINGS_TIMESTAMP_MASK) == OUTPUTSETTINGS_TIMESTAMP_SAMPLECNT;
  if ((mode & OUTPUTMODE_ORIENT) != 0 && layout.orientation == Orientation::none) {
    layout.supported = false;  // orientation mode 11 is reserved
    return layout;
  }
  LengthCounter counter;
  const MtSample sample{};
  for_each_field(layout, sample, counter);
  layout.length = counter.length;
  return layout;
}

bool decode_mtdata(std::span<const std::uint8_t> data, const MtDataLayout& layout,
                   MtSample& sample) {
  if (!layout.supported || data.size() != layout.length) return false;
  for_each_field(layout, sample, FieldReader{data, layout.fixed_point});
  return true;
}

std::size_t encode_mtdata(const MtSample& sample, const MtDataLayout& layout,
                          std::span<std::uint8_t> out) {
  if (!layout.supported || out.size() < layout.length) return 0;
  for_each_field(layout, sample, FieldWriter{out, layout.fixed_point});
  return layout.length;
}

std::optional<std::uint8_t> error_code_of(const MtMessage& message) {
  if (message.mid != to_byte(Mid::Error) || message.data.empty()) return std::nullopt;
  return message.data[0];
}

MtDataDecoder::Result MtDataDecoder::decode(const MtMessage& message, MtSample& sample) {
  if (const auto code = error_code_of(message)) {
    ++stats_.device_errors;
    stats_.last_error_code = *code;
    return Result::device_error;
  }
  if (message.mid != to_byte(Mid::MTData)) {
    ++stats_.other_messages;
    return Result::other;
  }
  if (!decode_mtdata(message.data, layout_, sample)) {
    ++stats_.length_mismatch;
    return Result::bad_length;
  }
  ++stats_.samples;
  if (layout_.counter) track_counter(sample.counter);
  return Result::sample;
}

// [UM] p-27: 16-bit counter, wraps from 65535 to 0.
void MtDataDecoder::track_counter(std::uint16_t counter) {
  const auto expected = static_cast<std::uint16_t>(last_counter_ + 1U);
  if (have_counter_ && counter != expected) {
    ++stats_.counter_gaps;
    stats_.lost_samples += static_cast<std::uint16_t>(counter - expected);
  }
  have_counter_ = true;
  last_counter_ = counter;
}

}  // namespace gazestab::xsens
