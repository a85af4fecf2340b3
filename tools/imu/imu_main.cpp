// gazestab-imu: command-line access to an Xsens MTx, can-utils style. One JSON object per line.
// --mode and --settings are the program's options: before or after the subcommand (docs/cli.md).
//
//   gazestab-imu dump --port /dev/ttyUSB0 [--baud 115200] [--mode 0x0002 --settings 0x00000001]
//                     [--period 1152] [--count N]
//       configures the MTx (GoToConfig, SetOutputMode, SetOutputSettings, SetPeriod,
//       GoToMeasurement) and prints its samples, each stamped when its bytes were read with
//       CLOCK_MONOTONIC and CLOCK_REALTIME (the clocks of the timing log's anchor line):
//       {"t_monotonic_s":2756.085215284,"t_realtime_s":1797911756.693873253,"counter":1234,...}
//       reopens the port if the device is unplugged.
//   gazestab-imu decode capture.bin [--mode 0x0002 --settings 0x00000001]
//       decodes a raw capture ("-" = stdin): one line per MTData sample:
//       {"counter":1234,"acc":[0,0,9.81],"gyr":[0.01,-0.02,0.5],"mag":[0.3,0.1,-0.8]}
//       exit 2 when no sample decoded, 1 when the file cannot be read.
// Both print the counters on stderr at the end:
//       {"frames":N,"bad_checksum":N,"skipped_bytes":N,...,"counter_gaps":N,...}
#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "os/clock.hpp"
#include "serial/serial_port.hpp"
#include "xsens_mt/mt_config.hpp"
#include "xsens_mt/mt_data.hpp"
#include "xsens_mt/mt_parser.hpp"
#include "common/cli.hpp"
#include "common/seconds_text.hpp"

namespace {

using namespace gazestab;

/// When a sample's bytes were read: both clocks of the timing log's anchor.
struct Stamp {
  std::int64_t monotonic_ns = 0;
  std::int64_t realtime_ns = 0;
};

Stamp stamp_now() { return {hal::monotonic_ns(), hal::realtime_ns()}; }

template <typename Array>
void append_array(std::string& line, std::string_view name, const Array& values) {
  fmt::format_to(std::back_inserter(line), ",\"{}\":[{}]", name, fmt::join(values, ","));
}

std::string sample_json(const xsens::MtSample& sample, const xsens::MtDataLayout& layout,
                        const std::optional<Stamp>& stamp) {
  std::string line = "{";
  if (stamp) {
    fmt::format_to(std::back_inserter(line), ",\"t_monotonic_s\":{},\"t_realtime_s\":{}",
                   seconds_text(stamp->monotonic_ns), seconds_text(stamp->realtime_ns));
  }
  if (layout.counter) fmt::format_to(std::back_inserter(line), ",\"counter\":{}", sample.counter);
  if (layout.temp) fmt::format_to(std::back_inserter(line), ",\"temp\":{}", sample.temp);
  if (layout.acc) append_array(line, "acc", sample.acc);
  if (layout.gyr) append_array(line, "gyr", sample.gyr);
  if (layout.mag) append_array(line, "mag", sample.mag);
  if (layout.orientation == xsens::Orientation::quaternion) append_array(line, "quat", sample.quat);
  if (layout.orientation == xsens::Orientation::euler) append_array(line, "euler", sample.euler);
  if (layout.orientation == xsens::Orientation::matrix) append_array(line, "matrix", sample.matrix);
  if (layout.ain1 || layout.ain2) append_array(line, "ain", sample.ain);
  if (line.size() > 1 && line[1] == ',') line.erase(1, 1);
  return line + "}";
}

std::string stats_json(const xsens::MtParserStats& p, const xsens::MtDataStats& d) {
  return fmt::format(
      "{{\"frames\":{},\"bad_checksum\":{},\"skipped_bytes\":{},\"oversize\":{},\"overlapped\":{},"
      "\"truncated\":{},\"samples\":{},\"length_mismatch\":{},\"counter_gaps\":{},"
      "\"lost_samples\":{},\"device_errors\":{},\"other_messages\":{}}}",
      p.frames, p.bad_checksum, p.skipped_bytes, p.oversize, p.overlapped, p.truncated, d.samples,
      d.length_mismatch, d.counter_gaps, d.lost_samples, d.device_errors, d.other_messages);
}

/// Feeds received bytes; prints the samples among the messages (with `stamp` if given); returns
/// how many.
std::size_t print_samples(xsens::MtParser& parser, xsens::MtDataDecoder& decoder,
                          std::span<const std::uint8_t> bytes, const std::optional<Stamp>& stamp = {}) {
  std::size_t printed = 0;
  xsens::MtSample sample;
  parser.feed_all(bytes, [&](const xsens::MtMessage& message) {
    if (decoder.decode(message, sample) != xsens::MtDataDecoder::Result::sample) return;
    fmt::print("{}\n", sample_json(sample, decoder.layout(), stamp));
    ++printed;
  });
  return printed;
}

int decode_capture(const std::string& path, std::uint16_t mode, std::uint32_t settings) {
  std::FILE* file = path == "-" ? stdin : std::fopen(path.c_str(), "rb");
  if (file == nullptr) {
    fmt::print(stderr, "gazestab-imu: {}: {}\n", path, std::strerror(errno));
    return 1;
  }
  xsens::MtParser parser;
  xsens::MtDataDecoder decoder(xsens::mtdata_layout(mode, settings));
  std::array<std::uint8_t, 4096> chunk{};
  std::size_t samples = 0;
  for (std::size_t n = 0; (n = std::fread(chunk.data(), 1, chunk.size(), file)) > 0;) {
    samples += print_samples(parser, decoder, std::span(chunk).first(n));
  }
  if (file != stdin) std::fclose(file);
  parser.end_of_input();
  samples += print_samples(parser, decoder, {});
  fmt::print(stderr, "{}\n", stats_json(parser.stats(), decoder.stats()));
  if (samples != 0) return 0;
  fmt::print(stderr, "gazestab-imu: {}: no MTData sample decoded ({} frames, {} bytes skipped)\n",
             path == "-" ? "stdin" : path, parser.stats().frames, parser.stats().skipped_bytes);
  return 2;
}

struct DumpOptions {
  std::string port;
  hal::SerialConfig serial;
  xsens::MtConfig mt;
  std::uint64_t count = 0;  ///< samples to print before exiting; 0 = forever
};

/// Runs the configuration state machine to completion over `port`.
bool configure(hal::SerialPort& port, xsens::MtParser& parser, const xsens::MtConfig& config) {
  xsens::MtConfigurator configurator(config);
  configurator.start();
  std::array<std::uint8_t, 512> bytes{};
  while (configurator.in_progress()) {
    const auto request = configurator.poll(hal::monotonic_ns());
    if (!request.empty() && port.write(request).error()) break;
    port.wait_readable(5);
    const hal::SerialResult got = port.read(bytes);
    if (got.error()) break;
    parser.feed_all(std::span(bytes).first(got.bytes),
                    [&](const xsens::MtMessage& message) { configurator.on_message(message); });
  }
  if (configurator.done()) return true;
  if (port.error().empty()) {
    fmt::print(stderr, "gazestab-imu: {} failed: {} (error 0x{:02X})\n",
               xsens::step_name(configurator.failed_step()), configurator.failure_text(),
               configurator.device_error());
  }
  return false;
}

/// After an unplug (EIO / hangup): retry every 500 ms until the device is back.
void wait_for_device(hal::SerialPort& port) {
  fmt::print(stderr, "gazestab-imu: {}: {}\n", port.path(), port.error());
  while (!port.reopen()) std::this_thread::sleep_for(std::chrono::milliseconds(500));
  fmt::print(stderr, "gazestab-imu: {} reopened\n", port.path());
}

int dump(const DumpOptions& options) {
  hal::SerialPort port;
  if (!port.open(options.port, options.serial)) {
    fmt::print(stderr, "gazestab-imu: {}\n", port.error());
    return 1;
  }
  xsens::MtParser parser(xsens::MAXSHORTDATALEN);
  xsens::MtDataDecoder decoder(xsens::mtdata_layout(options.mt.output_mode, options.mt.output_settings));
  std::uint64_t printed = 0;
  std::array<std::uint8_t, 512> bytes{};
  bool configured = false;
  while (options.count == 0 || printed < options.count) {
    if (!configured) configured = configure(port, parser, options.mt);
    const hal::SerialResult got = configured && port.wait_readable(100) ? port.read(bytes)
                                                                        : hal::SerialResult{};
    if (port.disconnected()) {
      wait_for_device(port);
      configured = false;
    } else if (!configured || got.error()) {
      if (!port.error().empty()) fmt::print(stderr, "gazestab-imu: {}\n", port.error());
      return 1;
    } else {
      printed += print_samples(parser, decoder, std::span(bytes).first(got.bytes), stamp_now());
      std::fflush(stdout);
    }
  }
  fmt::print(stderr, "{}\n", stats_json(parser.stats(), decoder.stats()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Xsens MTx command-line tool: dump a live device or decode a raw capture.", "gazestab-imu"};
  cli::apply(app, "gazestab-imu");
  app.require_subcommand(1);

  DumpOptions dump_options;
  xsens::MtConfig& mt = dump_options.mt;
  app.add_option("--mode", mt.output_mode, "OutputMode (of the device, or the capture was made with), e.g. 0x0006");
  app.add_option("--settings", mt.output_settings, "OutputSettings (MT word, not a settings file), e.g. 0x00000005");

  CLI::App* dump_cmd = app.add_subcommand("dump", "configure an MTx and print its samples");
  dump_cmd->add_option("--port", dump_options.port, "serial device, e.g. /dev/ttyUSB0")->required();
  dump_cmd->add_option("--baud", dump_options.serial.baud, "bit/s, 9600..921600");
  dump_cmd->add_option("--stop-bits", dump_options.serial.stop_bits, "1 or 2");
  dump_cmd->add_option("--period", mt.period, "sample period, 1/115200 s: 225 (512 Hz) .. 1152 (100 Hz)");
  dump_cmd->add_option("--retries", mt.retries, "re-sends per configuration request");
  dump_cmd->add_option("--count", dump_options.count, "exit after N samples (0 = never)");

  std::string capture;
  CLI::App* decode_cmd = app.add_subcommand("decode", "decode a raw MT byte capture");
  decode_cmd->add_option("FILE", capture, "capture file, - = stdin")->required();
  cli::list_program_options(app);
  if (const auto status = cli::parse(app, argc, argv)) return *status;

  if (dump_cmd->parsed()) {
    if (const std::string_view why = xsens::validate(mt); !why.empty()) return cli::refuse("gazestab-imu", why);
    return dump(dump_options);
  }
  if (!xsens::mtdata_layout(mt.output_mode, mt.output_settings).supported) {
    return cli::refuse("gazestab-imu", "--mode/--settings: this MTData layout is not supported");
  }
  return decode_capture(capture, mt.output_mode, mt.output_settings);
}
