// The command-line convention (src/common/cli.hpp): CLI11's exit codes mapped onto 0/1/2, the
// number validators, an option of the program before or after its subcommand, the settings file
// positional or --config, and what escapes a program's body.
#include <gtest/gtest.h>

#include <cerrno>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "common/input_error.hpp"
#include "config/config_error.hpp"

namespace gazestab::cli {
namespace {

/// parse() of `args` (after the program name) into `app`: nullopt when it went on.
std::optional<int> parse_args(CLI::App& app, std::vector<std::string> args) {
  args.insert(args.begin(), "prog");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  return parse(app, static_cast<int>(argv.size()), argv.data());
}

/// A program like gazestab-can: --robot its own, a subcommand with positionals and an option.
struct Can {
  CLI::App app{"test", "prog"};
  std::string robot, joint;
  double speed = 0.0, accel = 0.0;
  CLI::App* velocity = nullptr;
  Can() {
    apply(app, "prog");
    app.require_subcommand(1);
    app.add_option("--robot", robot, "robot description")->required();
    velocity = app.add_subcommand("velocity", "a frame");
    velocity->add_option("JOINT", joint)->required();
    velocity->add_option("DEG_PER_S", speed)->required()->check(finite());
    velocity->add_option("--accel", accel)->check(finite_in(0.0, 100.0, "deg/s^2"));
    list_program_options(app);
  }
};

std::optional<int> can_parse(const std::vector<std::string>& args) {
  Can can;
  return parse_args(can.app, args);
}

TEST(Cli, TheProgramsOptionComesBeforeOrAfterItsSubcommand) {
  for (const auto& args : {std::vector<std::string>{"--robot", "R", "velocity", "neck_yaw", "1.5"},
                           std::vector<std::string>{"velocity", "--robot", "R", "neck_yaw", "1.5"},
                           std::vector<std::string>{"velocity", "neck_yaw", "--robot", "R", "1.5"},
                           std::vector<std::string>{"velocity", "neck_yaw", "1.5", "--robot", "R"}}) {
    Can can;
    EXPECT_EQ(parse_args(can.app, args), std::nullopt) << args[0] << " " << args[1];
    EXPECT_EQ(can.robot, "R");
    EXPECT_EQ(can.joint, "neck_yaw");
    EXPECT_EQ(can.speed, 1.5);
    EXPECT_TRUE(can.velocity->parsed());
  }
}

TEST(Cli, UsageErrorsExitTwoHelpAndVersionZero) {
  EXPECT_EQ(can_parse({"velocity", "neck_yaw", "1"}), kExitBadInput);           // 106: --robot missing
  EXPECT_EQ(can_parse({"--robot", "R", "velocity", "neck_yaw"}), kExitBadInput);  // a positional missing
  EXPECT_EQ(can_parse({"--robot", "R", "velocity", "j", "1", "2"}), kExitBadInput);  // 109: extra
  EXPECT_EQ(can_parse({"--robot", "R", "velocity", "j", "fast"}), kExitBadInput);    // not a number
  EXPECT_EQ(can_parse({"--robot", "R"}), kExitBadInput);                             // no subcommand
  EXPECT_EQ(can_parse({"--bogus"}), kExitBadInput);
  EXPECT_EQ(can_parse({"--help"}), kExitOk);
  EXPECT_EQ(can_parse({"velocity", "--help"}), kExitOk);
  EXPECT_EQ(can_parse({"--version"}), kExitOk);
  EXPECT_EQ(exit_status(CLI::ExtrasError(std::vector<std::string>{"x"})), kExitBadInput);
  EXPECT_EQ(exit_status(CLI::RequiredError("x")), kExitBadInput);
  EXPECT_EQ(exit_status(CLI::ConversionError("x")), kExitBadInput);
  EXPECT_EQ(exit_status(CLI::ValidationError("x")), kExitBadInput);
  EXPECT_EQ(exit_status(CLI::CallForHelp()), kExitOk);
  EXPECT_EQ(exit_status(CLI::CallForVersion()), kExitOk);
}

TEST(Cli, NonFiniteAndOutOfRangeNumbersAreRefused) {
  for (const char* bad : {"nan", "inf", "-inf", "NaN"}) {
    EXPECT_EQ(can_parse({"--robot", "R", "velocity", "j", bad}), kExitBadInput) << bad;
  }
  for (const char* bad : {"nan", "-1", "100.5", "1e9"}) {
    EXPECT_EQ(can_parse({"--robot", "R", "velocity", "j", "1", "--accel", bad}), kExitBadInput) << bad;
  }
  Can can;
  EXPECT_EQ(parse_args(can.app, {"--robot", "R", "velocity", "j", "-1e3", "--accel", "100"}), std::nullopt);
  EXPECT_EQ(can.accel, 100.0);
  std::string text = "nan";
  EXPECT_EQ(finite()(text), "nan is not a finite number");
  text = "200";
  EXPECT_EQ(finite_in(0.0, 100.0, "deg/s^2")(text), "200 is outside [0, 100] deg/s^2");
  text = "0";
  EXPECT_NE(positive()(text), "");
  text = "0.5";
  EXPECT_EQ(positive()(text), "");
}

TEST(Cli, ASubcommandsHelpListsTheProgramsOptions) {
  Can can;
  EXPECT_NE(can.velocity->get_footer().find("--robot"), std::string::npos) << can.velocity->get_footer();
  EXPECT_NE(can.velocity->get_footer().find("(required)"), std::string::npos);
}

TEST(Cli, TheSettingsFileIsPositionalOrConfig) {
  for (const auto& args : {std::vector<std::string>{"run", "s.toml"}, std::vector<std::string>{"run", "--config", "s.toml"},
                           std::vector<std::string>{"--config", "s.toml", "run"}, std::vector<std::string>{"s.toml", "run"}}) {
    CLI::App app{"test", "prog"};
    apply(app, "prog");
    std::string file = "default.toml";
    add_config(app, file);
    app.add_subcommand("run", "run");
    EXPECT_EQ(parse_args(app, args), std::nullopt);
    EXPECT_EQ(file, "s.toml");
  }
  CLI::App app{"test", "prog"};
  apply(app, "prog");
  std::string file = "default.toml";
  add_config(app, file);
  EXPECT_EQ(parse_args(app, {}), std::nullopt);
  EXPECT_EQ(file, "default.toml");
  EXPECT_EQ(parse_args(app, {"a.toml", "b.toml"}), kExitBadInput);
}

TEST(Cli, WhatEscapesAProgramIsTwoForRefusedInputOneOtherwise) {
  EXPECT_EQ(run("prog", [] { return 0; }), kExitOk);
  EXPECT_EQ(run("prog", [] { return 4; }), 4);  // a program's own documented status passes through
  EXPECT_EQ(run("prog", []() -> int { throw InputError("bad"); }), kExitBadInput);
  EXPECT_EQ(run("prog", []() -> int { throw ConfigError("f.toml", "loop.rate_hz", "out of range", 3); }), kExitBadInput);
  EXPECT_EQ(run("prog", []() -> int { throw std::runtime_error("no device"); }), kExitFailure);
  EXPECT_EQ(refuse("prog", "why"), kExitBadInput);
  EXPECT_EQ(os_error("open x", ENOENT), "open x: No such file or directory");
}

}  // namespace
}  // namespace gazestab::cli
