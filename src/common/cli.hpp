// The command-line convention of every gazestab program (docs/cli.md), on CLI11:
//   - --help shows each option's default (units are in the descriptions), --version prints
//     version_line();
//   - an option of the program may stand before or after its subcommand (the subcommands fall
//     through to the program's options and positionals);
//   - a settings file is CONFIG or --config CONFIG, the same option wherever one is taken;
//   - exit status 0 ok (and --help, --version), 1 a failure while running, 2 bad input or usage
//     (CLI11's own 105, 106, 109, 114, ... become 2; an InputError escaping the program too);
//   - numbers are refused when not finite or out of range, the message naming the option.
#pragma once

#include <CLI/CLI.hpp>

#include <cerrno>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

namespace gazestab::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;

/// The status for a CLI11 ParseError: 0 after --help or --version, 2 for any usage error.
int exit_status(const CLI::ParseError& e) noexcept;

/// Sets the convention on `app` (before its options and subcommands are added, which inherit
/// it): --version printing version_line(program), defaults captured for --help, fall-through.
void apply(CLI::App& app, std::string_view program);

/// Parses `argv` into `app`: nullopt to go on, else the status to exit with (the help, the
/// version or the usage error already printed by CLI11).
std::optional<int> parse(CLI::App& app, int argc, const char* const* argv);

/// Each subcommand's --help lists the program's options (which CLI11 shows only in the
/// program's): call once every option and subcommand is added.
void list_program_options(CLI::App& app);

/// The settings file option, positional CONFIG or --config CONFIG; `file` keeps its value when
/// neither is given.
CLI::Option* add_config(CLI::App& app, std::string& file, const std::string& description = "runtime settings (TOML)");

/// Refuses a number that is not finite (nan, inf).
CLI::Validator finite();
/// Refuses a number that is not finite or outside [min, max] (`unit` in the message). CLI11's
/// own Range, PositiveNumber and NonNegativeNumber let nan through.
CLI::Validator finite_in(double min, double max, const std::string& unit);
/// Refuses a number that is not finite or not above 0.
CLI::Validator positive();

/// Runs `body` and returns its status; an InputError escaping it is written "PROGRAM: refused:
/// WHAT" and 2, any other exception "PROGRAM: WHAT" and 1 (stderr).
int run(std::string_view program, const std::function<int()>& body);

/// "PROGRAM: WHY" on stderr; returns 2.
int refuse(std::string_view program, std::string_view why);

/// "WHAT: " and the errno text of `error` (strerror).
std::string os_error(std::string_view what, int error = errno);

}  // namespace gazestab::cli
