#include "app/settings.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <sstream>

#include "app/settings_schema.hpp"
#include "config/robot_loader.hpp"
#include "config/toml_reader.hpp"
#include "loop/bus_load.hpp"

namespace gazestab::app {
namespace {

using config::TableReader;

/// "sim" of "sim.plant"; "" for a top-level section.
std::string_view parent_of(std::string_view name) {
  const auto dot = name.rfind('.');
  return dot == std::string_view::npos ? std::string_view{} : name.substr(0, dot);
}

std::string_view leaf_of(std::string_view name) { return name.substr(name.rfind('.') + 1); }

/// The keys a section's table may hold: its rows and its child sections.
std::vector<std::string_view> keys_of(const schema::Section& section) {
  std::vector<std::string_view> keys;
  for (const auto& row : section.rows) keys.push_back(row.key);
  for (const auto& child : schema::sections()) {
    if (!child.name.empty() && parent_of(child.name) == section.name) keys.push_back(leaf_of(child.name));
  }
  return keys;
}

/// Reads every row of `section` from `t` into `s`: the value if present (type and range
/// checked), the default of an optional row, a refusal for a missing required one.
void read_rows(const schema::Section& section, TableReader& t, Settings& s) {
  for (const schema::Row& row : section.rows) {
    schema::Value v;
    if (!t.has(row.key)) {
      if (row.required) t.fail(row.key, "missing (required key)");
      v = row.fallback;
    } else {
      v.origin = t.source_file(row.key);
      switch (row.type) {
        case schema::Type::number:
          if (!row.choices.empty() && t.is_string(row.key)) {
            const std::vector<std::string> words(row.choices.begin(), row.choices.end());
            v.text = t.choice(row.key, words);
          } else {
            v.number = t.number(row.key, row.min, row.max);
          }
          break;
        case schema::Type::integer: v.integer = t.integer(row.key, row.imin, row.imax); break;
        case schema::Type::boolean: v.boolean = t.boolean_or(row.key, row.fallback.boolean); break;
        case schema::Type::string: v.text = t.string(row.key); break;
        case schema::Type::choice: {
          const std::vector<std::string> names(row.choices.begin(), row.choices.end());
          const std::string name = t.choice(row.key, names);
          v.choice = static_cast<std::size_t>(
              std::find(names.begin(), names.end(), name) - names.begin());
          break;
        }
      }
    }
    row.set(s, v);
  }
}

// ---- Checks across keys (after a section's rows are read) ---------------------------------------

void check_can(const TableReader& t, const Settings& s) {
  const auto& c = s.controller;
  if (s.can_iface.empty() || s.can_iface.size() > 15) t.fail("iface", "must be 1..15 characters");
  if (1000.0 / c.rate_hz * c.command_divider >= c.board_velocity_timeout_ms) {
    t.fail("board_velocity_timeout_ms",
           "commands would come slower than the boards' velocity watchdog");
  }
}

void check_boards(const TableReader& t, const Settings& s) {
  const auto& b = s.controller.boards;
  if (b.mode_query_delay_ns >= b.confirm_timeout_ns) {
    t.fail("mode_query_delay_ms", "must be shorter than confirm_timeout_ms");
  }
  if (b.backoff_max_ns < b.backoff_ns) t.fail("retry_backoff_max_ms", "must be at least retry_backoff_ms");
}

void check_imu(const TableReader& t, const Settings& s) {
  const auto& c = s.controller;
  if (c.imu.retry_backoff_max_ns < c.imu.retry_backoff_ns) {
    t.fail("config_retry_max_s", "must be at least config_retry_s");
  }
  if (const auto why = xsens::validate(c.imu); !why.empty()) t.fail("output_mode", std::string(why));
  const auto layout = xsens::mtdata_layout(c.imu.output_mode, c.imu.output_settings);
  if (!layout.supported || !layout.gyr) {
    t.fail("output_settings", "the MTData layout must carry the calibrated gyro");
  }
}

void check_estimation(const TableReader& t, const Settings& s) {
  const auto& m = s.controller.estimation.model;
  const double neck_delay_cycles = (m.sensing_latency_s + m.neck_dead_time_s) * s.controller.rate_hz;
  if (neck_delay_cycles > est::JointResponseModel::kMaxInputs - 3) {
    t.fail("model_neck_dead_time_ms",
           fmt::format("sensing latency + neck dead time = {:.0f} loop cycles, more than the "
                       "model's history of {} cycles",
                       neck_delay_cycles, est::JointResponseModel::kMaxInputs - 3));
  }
  // The robust mode is watched from one window after a trip: a retry before then would leave it
  // unwatched, and the loop could never open.
  const auto& g = s.controller.estimation.guard;
  if (g.enabled && g.retry_after_s <= g.window_s) {
    t.fail("guard_retry_s", fmt::format("must be longer than guard_window_s ({} s)", g.window_s));
  }
}

void check_bus_load(const TableReader& loop, const Settings& s) {
  const auto& c = s.controller;
  const auto load = loop::bus_load(s.robot, c.rate_hz / c.command_divider, kNumHeadJoints);
  if (load.fraction > s.max_bus_load) {
    loop.fail("rate_hz",
              fmt::format("CAN bus load {:.0f} % (commands {:.0f} kbit/s + broadcasts {:.0f} "
                          "kbit/s at {} bit/s) exceeds can.max_bus_load {:.0f} %",
                          100 * load.fraction, load.command_bits_per_s / 1e3,
                          load.broadcast_bits_per_s / 1e3, s.robot.can_bitrate,
                          100 * s.max_bus_load));
  }
}

/// A summary line more often than every 0.1 s would flood the journal: 0 (none) or 0.1..60.
void check_log(const TableReader& t, const Settings& s) {
  const double period = s.log.summary_period_s;
  if (period > 0.0 && period < 0.1) t.fail("summary_period_s", "0 (no summary line) or 0.1..60 s");
}

/// FNV-1a (64 bit) of the table printed as TOML: the same for the same effective settings,
/// whatever the comments, the layout or the split into included files.
std::uint64_t digest_of(const toml::table& table) {
  std::ostringstream text;
  text << table;
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : text.str()) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

void check_sim_plant(const TableReader& t, const Settings& s) {
  const auto& phase = s.sim.plant.imu_sample_phase_s;
  const double period_s = s.controller.imu.period / static_cast<double>(xsens::PERIOD_CLOCK_HZ);
  if (phase && *phase >= period_s) {
    t.fail("imu_sample_phase", fmt::format("must be below one MT sample period ({:.2f} ms)", period_s * 1e3));
  }
}

/// The reader of a section: its table, which may be left out when every row has a default (a
/// child section's always have) and then reads as empty.
TableReader section_reader(TableReader& root, std::map<std::string_view, TableReader>& readers,
                           const schema::Section& section) {
  const std::string_view name = section.name;
  const std::string_view parent = parent_of(name);
  TableReader& up = parent.empty() ? root : readers.at(parent);
  const bool optional = std::none_of(section.rows.begin(), section.rows.end(),
                                     [](const schema::Row& r) { return r.required; });
  if (up.has(leaf_of(name)) || !optional) return up.table(leaf_of(name));
  static const toml::table kEmpty;
  return TableReader(kEmpty, up.file(), std::string(name));
}

/// A robot description given where settings belong: its [kinematics] and [joints] are no
/// settings' sections, and its unknown keys would say nothing of the mistake.
void refuse_robot_description(const toml::table& table, const std::filesystem::path& file) {
  if (table["kinematics"].is_table() && table["joints"].is_table()) {
    throw ConfigError(file.string(), "",
                      "this is a robot description (config/robots/*.toml), not settings: settings name "
                      "it in their robot key (config/gazestab.toml)");
  }
}

}  // namespace

Settings load_settings(const std::filesystem::path& file) {
  const toml::table table = config::parse_file_with_includes(file);
  refuse_robot_description(table, file);
  const auto& sections = schema::sections();
  TableReader root(table, file.string(), "");

  // Unknown keys first, everywhere: a typo is named as itself, not as the key it hides, missing.
  // [identification]: the record of the fits `gazestab identify` writes beside the model keys,
  // never read.
  std::vector<std::string_view> top = keys_of(sections.front());
  top.push_back("identification");
  root.refuse_unknown(top);
  for (const auto& section : sections) {
    if (section.name.empty()) continue;
    if (const toml::table* sub = schema::find_section(table, section.name)) {
      TableReader(*sub, file.string(), std::string(section.name)).refuse_unknown(keys_of(section));
    }
  }

  Settings s;
  s.file = file;
  s.digest = digest_of(table);
  read_rows(sections.front(), root, s);
  try {
    s.robot = load_robot_description(s.robot_file);
  } catch (const ConfigError& e) {
    root.fail("robot", e.what());
  }
  std::map<std::string_view, TableReader> readers;
  for (const auto& section : sections) {
    if (section.name.empty()) continue;
    if (section.sim_only && s.transport != TransportKind::sim) {
      if (root.has(section.name)) root.fail(section.name, "only allowed with transport = \"sim\"");
      continue;
    }
    TableReader t = section_reader(root, readers, section);
    read_rows(section, t, s);
    if (section.name == "can") check_can(t, s);
    if (section.name == "can.boards") check_boards(t, s);
    if (section.name == "imu") check_imu(t, s);
    if (section.name == "estimation") check_estimation(t, s);
    if (section.name == "log") check_log(t, s);
    if (section.name == "sim.plant") check_sim_plant(t, s);
    readers.emplace(section.name, std::move(t));
  }
  check_bus_load(readers.at("loop"), s);
  return s;
}

std::vector<std::string> settings_warnings(const Settings& s) {
  std::vector<std::string> out;
  const auto missing_directory = [&](const std::string& path, const char* key, const char* what,
                                     const char* unit_directive) {
    if (path.empty()) return;
    const auto dir = std::filesystem::absolute(path).parent_path();
    std::error_code ec;
    if (std::filesystem::is_directory(dir, ec)) return;
    out.push_back(fmt::format("{}: the directory {} does not exist: run cannot create {} until it does "
                              "(the unit's {} creates it)",
                              key, dir.string(), what, unit_directive));
  };
  missing_directory(s.log.file, "log.file", "the timing log", "LogsDirectory=");
  missing_directory(s.control.socket, "control.socket", "the control socket", "RuntimeDirectory=");
  return out;
}

sim::SimParams to_sim_params(const Settings& s, std::int64_t start_ns) {
  sim::SimParams p;
  p.ideal = s.sim.ideal;
  p.start_time_ns = start_ns;
  p.mt_start_in_measurement = !s.controller.configure_imu;
  p.mt_period = s.controller.imu.period;
  p.mt_output_mode = s.controller.imu.output_mode;
  p.mt_output_settings = s.controller.imu.output_settings;
  p.serial_baud = static_cast<std::uint32_t>(s.imu_port.baud);
  p.serial_bits_per_byte = s.imu_port.stop_bits == 2 ? 11u : 10u;
  p.neck = s.sim.plant.neck;
  p.eyes = s.sim.plant.eyes;
  p.torso = s.sim.plant.torso;
  p.imu_extra_latency_s = s.sim.plant.imu_extra_latency_s;
  p.imu_sample_phase_s = s.sim.plant.imu_sample_phase_s;
  return p;
}

}  // namespace gazestab::app
