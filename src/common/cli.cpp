#include "common/cli.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <exception>

#include "common/input_error.hpp"
#include "common/message.hpp"
#include "common/version.hpp"

namespace gazestab::cli {
namespace {

/// The number `text` holds, or nullopt when it is not one.
std::optional<double> number_of(const std::string& text) {
  double value = 0.0;
  if (!CLI::detail::lexical_cast(text, value)) return std::nullopt;
  return value;
}

}  // namespace

int exit_status(const CLI::ParseError& e) noexcept {
  return e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success) ? kExitOk : kExitBadInput;
}

void apply(CLI::App& app, std::string_view program) {
  app.set_version_flag("--version", version_line(program));
  app.option_defaults()->always_capture_default();
  app.fallthrough();
}

std::optional<int> parse(CLI::App& app, int argc, const char* const* argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return exit_status(e);
  }
  return std::nullopt;
}

CLI::Option* add_config(CLI::App& app, std::string& file, const std::string& description) {
  return app.add_option("CONFIG,--config", file, description + "; CONFIG or --config CONFIG");
}

void list_program_options(CLI::App& app) {
  std::string text;
  for (const CLI::Option* option : app.get_options()) {
    if (option == app.get_help_ptr() || option == app.get_version_ptr()) continue;
    text += fmt::format("\n  {:<26} {}{}{}", option->get_name(true, true), option->get_description(),
                        option->get_required() ? " (required)" : "",
                        option->get_default_str().empty() ? "" : " [default " + option->get_default_str() + "]");
  }
  if (text.empty()) return;
  for (CLI::App* subcommand : app.get_subcommands([](CLI::App*) { return true; })) {
    subcommand->footer(fmt::format("Options of {}, before or after the subcommand:{}", app.get_name(), text));
  }
}

CLI::Validator finite() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const auto value = number_of(text);
        if (!value) return fmt::format("'{}' is not a number", text);
        return std::isfinite(*value) ? "" : fmt::format("{} is not a finite number", text);
      },
      "FINITE");
}

CLI::Validator finite_in(double min, double max, const std::string& unit) {
  const std::string range = fmt::format("[{:g}, {:g}]{}{}", min, max, unit.empty() ? "" : " ", unit);
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const auto value = number_of(text);
        if (!value) return fmt::format("'{}' is not a number", text);
        if (!std::isfinite(*value) || *value < min || *value > max) return fmt::format("{} is outside {}", text, range);
        return "";
      },
      "in " + range);
}

CLI::Validator positive() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const auto value = number_of(text);
        if (!value) return fmt::format("'{}' is not a number", text);
        return std::isfinite(*value) && *value > 0.0 ? "" : fmt::format("{} is not a finite number above 0", text);
      },
      "POSITIVE");
}

int run(std::string_view program, const std::function<int()>& body) {
  try {
    return body();
  } catch (const InputError& e) {
    say_to_stderr(Priority::error, "{}: refused: {}", program, e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    say_to_stderr(Priority::error, "{}: {}", program, e.what());
    return kExitFailure;
  }
}

int refuse(std::string_view program, std::string_view why) {
  say_to_stderr(Priority::error, "{}: {}", program, why);
  return kExitBadInput;
}

std::string os_error(std::string_view what, int error) { return fmt::format("{}: {}", what, std::strerror(error)); }

}  // namespace gazestab::cli
