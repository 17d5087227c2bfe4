#pragma once
// The command-line conventions shared by `geoposed` and `geoposectl` (docs/cli.md):
// one exit-status rule, usage errors named with the program's prefix, git-style
// "not a command" messages, unsigned options that refuse negative numbers.

#include <CLI/CLI.hpp>
#include <optional>
#include <string>

namespace geoposed::cli {

/// The exit status rule of every geoposed program (docs/cli.md "Exit status").
enum ExitStatus : int {
  kOk = 0,
  kFailure = 1,       ///< the work failed: bad input (named), I/O, devices, a failed run
  kUsage = 2,         ///< the command line is wrong: unknown command/option, bad value
  kTargetFailed = 3,  ///< `bench --check`: an evaluated target was not met
};

/// "geoposed" for the application, "geoposed session info" for a subcommand of it.
std::string command_path(const CLI::App& app);

/// When argv names a subcommand that `app` (or a subcommand on the way) does not have,
/// the message to print, as git does:
///   geoposed: 'foo' is not a geoposed command. See 'geoposed --help'.
/// Only levels that have subcommands are checked, up to the first token that is not an
/// option and not one of their subcommands' names.
std::optional<std::string> unknown_subcommand(const CLI::App& app, int argc,
                                              const char* const* argv);

/// Makes every unsigned option of `app` and its subcommands refuse negative numbers
/// (CLI11 would convert "-1" to 2^64 - 1). Call after all options are declared.
void refuse_negative_unsigned(CLI::App& app);

/// A check for options that take a number > 0, with a readable message ("'-3' is not
/// a number > 0"); CLI::PositiveNumber prints its whole double range.
CLI::Validator positive_number();
/// The same for a number >= 0.
CLI::Validator non_negative_number();

/// Parses argv with the conventions above. Returns the exit status when parsing ended
/// the program (0 after --help/--version; kUsage after a usage error, printed to
/// `err` with the command's prefix and a pointer to its --help), nullopt to go on.
/// Subcommand callbacks run inside; a CLI::ParseError they throw is a usage error.
std::optional<int> parse(CLI::App& app, int argc, const char* const* argv, std::ostream& out,
                         std::ostream& err);

}  // namespace geoposed::cli
