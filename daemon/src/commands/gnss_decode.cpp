// `geoposed gnss decode [FILE|-]`: NMEA 0183 text (raw, or nmea.txt lines with a leading
// receive time) -> one gpsd TPV JSON object per completed fix (../shared/spec/cli.md).
// The decoding is the drivers' EpochAssembler, the same object the live driver uses.

#include <fmt/format.h>

#include <charconv>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "commands.hpp"
#include "geoposed/drivers/nmea/epoch_assembler.hpp"
#include "geoposed/drivers/nmea/tpv_json.hpp"

namespace geoposed::commands {
namespace {

using drivers::nmea::EpochAssembler;
using drivers::nmea::EpochAssemblerConfig;

struct DecodeOptions {
  std::string input = "-";
  bool allow_no_checksum = false;
  std::string end_of_epoch;
  bool verbose = false;
};

/// The first 100 characters of a line, non-printable bytes as \xNN.
std::string printable(std::string_view line) {
  std::string out;
  for (unsigned char c : line.substr(0, 100)) {
    if (c >= 0x20 && c < 0x7f)
      out += static_cast<char>(c);
    else
      out += fmt::format("\\x{:02x}", c);
  }
  return out;
}

bool parse_sentence_type(const std::string& name, drivers::nmea::SentenceType& out) {
  for (int i = 0; i < drivers::nmea::kSentenceTypeCount; ++i) {
    const auto t = static_cast<drivers::nmea::SentenceType>(i);
    if (name == drivers::nmea::to_string(t)) return out = t, true;
  }
  return false;
}

int run_gnss_decode(const DecodeOptions& options) {
  EpochAssemblerConfig config;
  config.parser.require_checksum = !options.allow_no_checksum;
  if (!options.end_of_epoch.empty()) {
    drivers::nmea::SentenceType t{};
    if (!parse_sentence_type(options.end_of_epoch, t)) {
      fmt::print(
          stderr,
          "geoposed gnss decode: --end-of-epoch: unknown sentence type '{}' (GGA, RMC, GNS, GSA, "
          "GST, VTG, GSV, ZDA or HDT)\n",
          options.end_of_epoch);
      return 2;
    }
    config.end_of_epoch = t;
  }
  const bool from_stdin = options.input == "-";
  const std::string name = from_stdin ? std::string("<stdin>") : options.input;
  std::FILE* in = from_stdin ? stdin : std::fopen(options.input.c_str(), "rb");
  if (!in) {
    fmt::print(stderr, "geoposed gnss decode: {}: cannot open: {}\n", name, std::strerror(errno));
    return 1;
  }

  EpochAssembler assembler(config);
  std::vector<GnssFix> fixes;
  std::string out;
  out.reserve(1 << 20);
  std::uint64_t line_no = 0, bad_timestamps = 0;
  bool stamped = false;  // lines carry receive times: print rx_time_ns

  auto write_fixes = [&] {
    for (const GnssFix& f : fixes) {
      drivers::nmea::append_tpv_json(
          f, stamped ? std::optional<std::int64_t>(f.rx_ns) : std::nullopt, out);
      out += '\n';
    }
    fixes.clear();
    if (out.size() > (1 << 20) - 4096) {
      std::fwrite(out.data(), 1, out.size(), stdout);
      out.clear();
    }
  };

  auto handle_line = [&](std::string_view line) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    TimestampNs rx = 0;
    bool has_rx = false;
    if (!line.empty() && line[0] >= '0' && line[0] <= '9') {
      const std::size_t sp = line.find(' ');
      std::int64_t v = 0;
      auto r =
          std::from_chars(line.data(), line.data() + (sp == std::string_view::npos ? 0 : sp), v);
      if (sp == std::string_view::npos || r.ptr != line.data() + sp) {
        ++bad_timestamps;
        if (options.verbose) fmt::print(stderr, "{}:{}: bad receive timestamp\n", name, line_no);
        return;
      }
      rx = v;
      has_rx = true;
      line.remove_prefix(sp + 1);
    }
    if (has_rx) stamped = true;
    const drivers::nmea::ParseResult r = assembler.add_line(line, rx, fixes);
    if (!fixes.empty()) write_fixes();
    if (options.verbose && r.status == drivers::nmea::ParseStatus::kRejected) {
      const std::string where = r.field > 0 ? fmt::format(" in field {}", r.field) : std::string();
      fmt::print(stderr, "{}:{}: {}{}: {}\n", name, line_no, drivers::nmea::to_string(r.error),
                 where, printable(line));
    }
  };

  std::vector<char> buf(1 << 16);
  std::string partial;
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), in)) > 0) {
    std::string_view chunk(buf.data(), n);
    while (true) {
      const std::size_t nl = chunk.find('\n');
      if (nl == std::string_view::npos) {
        if (partial.size() < 4096) partial.append(chunk.substr(0, 4096 - partial.size()));
        break;
      }
      if (partial.empty()) {
        handle_line(chunk.substr(0, nl));
      } else {
        partial.append(chunk.substr(0, nl));
        handle_line(partial);
        partial.clear();
      }
      chunk.remove_prefix(nl + 1);
    }
  }
  const bool read_error = std::ferror(in);
  if (!partial.empty()) handle_line(partial);
  if (!from_stdin) std::fclose(in);
  assembler.flush(fixes);
  write_fixes();
  std::fwrite(out.data(), 1, out.size(), stdout);
  std::fflush(stdout);

  const auto& ps = assembler.parser_stats();
  const auto& es = assembler.stats();
  fmt::print(stderr,
             "gnss decode: {}: {} lines, {} sentences decoded, {} ignored, {} malformed ({}), "
             "{} bad receive timestamps, {} late sentences; {} fixes\n",
             name, ps.lines + bad_timestamps, ps.decoded, ps.ignored,
             ps.rejected() + bad_timestamps, ps.summary(), bad_timestamps, es.late_sentences,
             es.epochs);
  if (read_error) {
    fmt::print(stderr, "geoposed gnss decode: {}: read error\n", name);
    return 1;
  }
  return 0;
}

}  // namespace

void register_gnss(CLI::App& app, int& exit_code) {
  CLI::App* gnss = app.add_subcommand("gnss", "GNSS tools");
  gnss->require_subcommand(1);
  auto options = std::make_shared<DecodeOptions>();
  CLI::App* decode = gnss->add_subcommand(
      "decode", "Decode NMEA 0183 (raw, or nmea.txt with receive times) into gpsd TPV JSON lines");
  decode->add_option("input", options->input, "NMEA file, or - for standard input")
      ->capture_default_str();
  decode->add_flag("--allow-no-checksum", options->allow_no_checksum,
                   "accept sentences without a *hh checksum");
  decode->add_option("--end-of-epoch", options->end_of_epoch,
                     "sentence type that ends each epoch (e.g. GGA); default: a new time of day");
  decode->add_flag("-v,--verbose", options->verbose, "name each rejected line on stderr");
  decode->callback([options, &exit_code] { exit_code = run_gnss_decode(*options); });
}

}  // namespace geoposed::commands
