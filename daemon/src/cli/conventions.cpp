#include "cli/conventions.hpp"

#include <cmath>
#include <ostream>

namespace geoposed::cli {
namespace {

/// Subcommands, and with `groups` also option groups (CLI11 keeps those as unnamed
/// subcommands).
std::vector<CLI::App*> all_subcommands(const CLI::App& app, bool groups = false) {
  return const_cast<CLI::App&>(app).get_subcommands(
      [groups](CLI::App* s) { return groups || !s->get_name().empty(); });
}

/// The deepest subcommand that took part in the parse (the one whose arguments were
/// being read when an error came).
const CLI::App* deepest_parsed(const CLI::App& app) {
  const CLI::App* level = &app;
  for (;;) {
    const auto parsed = level->get_subcommands();
    if (parsed.empty()) return level;
    const CLI::App* next = nullptr;
    for (const CLI::App* s : parsed)
      if (!s->get_name().empty()) next = s;
    if (!next) return level;
    level = next;
  }
}

}  // namespace

std::string command_path(const CLI::App& app) {
  std::string path = app.get_name();
  for (const CLI::App* p = app.get_parent(); p; p = p->get_parent())
    if (!p->get_name().empty()) path = p->get_name() + " " + path;
  return path;
}

std::optional<std::string> unknown_subcommand(const CLI::App& app, int argc,
                                              const char* const* argv) {
  const CLI::App* level = &app;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const std::vector<CLI::App*> subs = all_subcommands(*level);
    if (subs.empty()) return std::nullopt;
    if (arg.empty()) break;
    if (arg[0] == '-') {
      if (arg == "--") break;
      // An option of this level: skip its value when it takes one and has no '='.
      if (arg.find('=') == std::string::npos) {
        const CLI::Option* o = level->get_option_no_throw(arg);
        if (o && o->get_type_size_min() > 0 && i + 1 < argc) ++i;
      }
      continue;
    }
    const CLI::App* next = nullptr;
    for (const CLI::App* s : subs)
      if (s->check_name(arg)) next = s;
    if (!next) {
      const std::string path = command_path(*level);
      const std::string kind = level->get_parent() ? path : level->get_name();
      return "'" + arg + "' is not a " + kind + " command. See '" + path + " --help'.";
    }
    level = next;
  }
  return std::nullopt;
}

void refuse_negative_unsigned(CLI::App& app) {
  CLI::Validator non_negative(
      [](std::string& value) -> std::string {
        const auto first = value.find_first_not_of(" \t");
        if (first != std::string::npos && value[first] == '-')
          return "'" + value + "' is negative: expected a whole number >= 0";
        return {};
      },
      "");  // no text in --help
  for (CLI::Option* o : app.get_options())
    if (o->get_type_name().rfind("UINT", 0) == 0) o->check(non_negative);
  for (CLI::App* s : all_subcommands(app, true)) refuse_negative_unsigned(*s);
}

namespace {
CLI::Validator number_check(bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& value) -> std::string {
        double v = 0;
        std::size_t used = 0;
        try {
          v = std::stod(value, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        const bool ok = used == value.size() && std::isfinite(v) && (allow_zero ? v >= 0 : v > 0);
        return ok ? std::string()
                  : "'" + value + "' is not a number " + (allow_zero ? ">= 0" : "> 0");
      },
      "");
}
}  // namespace

CLI::Validator positive_number() { return number_check(false); }
CLI::Validator non_negative_number() { return number_check(true); }

std::optional<int> parse(CLI::App& app, int argc, const char* const* argv, std::ostream& out,
                         std::ostream& err) {
  refuse_negative_unsigned(app);
  if (const auto message = unknown_subcommand(app, argc, argv)) {
    err << app.get_name() << ": " << *message << '\n';
    return kUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e, out, err);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e, out, err);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e, out, err);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e, out, err);
    const std::string path = command_path(*deepest_parsed(app));
    err << path << ": " << e.what() << "\nSee '" << path << " --help'.\n";
    return kUsage;
  }
  return std::nullopt;
}

}  // namespace geoposed::cli
