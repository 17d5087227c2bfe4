// The gpsd request parser without sockets: splitting a byte stream into commands,
// each command's meaning, ?WATCH as gpsd applies it, and replies that stay valid JSON.

#include "geoposed/service/gpsd_requests.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace geoposed::service {
namespace {

using Verb = GpsdCommand::Verb;

std::vector<std::string> commands(GpsdRequestSplitter& s) {
  std::vector<std::string> out;
  std::string c;
  while (s.next(c) == GpsdRequestSplitter::Result::kCommand) out.push_back(c);
  return out;
}

TEST(GpsdRequestSplitter, SplitsOnSemicolonsAndNewlinesAcrossReads) {
  GpsdRequestSplitter s;
  s.feed(" ;\r\n?WATCH={\"enable\":true};?PO");
  EXPECT_EQ(commands(s), std::vector<std::string>{"?WATCH={\"enable\":true}"});
  s.feed("LL \r\n\n;;?VERSION;");
  EXPECT_EQ(commands(s), (std::vector<std::string>{"?POLL", "?VERSION"}));
  EXPECT_EQ(s.buffered(), 0u);
}

TEST(GpsdRequestSplitter, ALineOverTheBoundIsAnErrorThatStays) {
  GpsdRequestSplitter s;
  s.feed(std::string(kMaxGpsdRequestBytes, 'x'));
  std::string c;
  EXPECT_EQ(s.next(c), GpsdRequestSplitter::Result::kNeedMore);  // at the bound: fine
  s.feed("x");
  EXPECT_EQ(s.next(c), GpsdRequestSplitter::Result::kTooLong);
  s.feed(";?VERSION;");
  EXPECT_EQ(s.next(c), GpsdRequestSplitter::Result::kTooLong);
}

TEST(GpsdCommand, ParsesTheVerbsAndNamesWhatItDoesNotKnow) {
  EXPECT_EQ(parse_gpsd_command("?VERSION").verb, Verb::kVersion);
  EXPECT_EQ(parse_gpsd_command("?DEVICES").verb, Verb::kDevices);
  EXPECT_EQ(parse_gpsd_command("?DEVICE").verb, Verb::kDevice);
  EXPECT_EQ(parse_gpsd_command("?POLL").verb, Verb::kPoll);
  const GpsdCommand bare = parse_gpsd_command("?WATCH");
  EXPECT_EQ(bare.verb, Verb::kWatch);
  EXPECT_FALSE(bare.watch_object);
  const GpsdCommand unknown = parse_gpsd_command("?FOO=1");
  EXPECT_EQ(unknown.verb, Verb::kInvalid);
  EXPECT_EQ(unknown.error, "Unrecognized request '?FOO=1'");
  const GpsdCommand long_one = parse_gpsd_command(std::string(100, 'A'));
  EXPECT_EQ(long_one.error, "Unrecognized request '" + std::string(64, 'A') + "'");
  const GpsdCommand bad_watch = parse_gpsd_command("?WATCH=[1]");
  EXPECT_EQ(bad_watch.verb, Verb::kInvalid);
  EXPECT_EQ(bad_watch.error, "Invalid WATCH: [1]");
}

TEST(GpsdCommand, WatchFlagsAreReadAsGpsdReadsThem) {
  const GpsdCommand c =
      parse_gpsd_command(R"(?WATCH={"enable":1,"json":0,"nmea":"yes","geoposed":true})");
  ASSERT_EQ(c.verb, Verb::kWatch);
  EXPECT_TRUE(c.watch_object);
  EXPECT_EQ(c.enable, true);      // a non-zero number
  EXPECT_EQ(c.json, false);       // zero
  EXPECT_EQ(c.nmea, false);       // neither a boolean nor a number
  EXPECT_EQ(c.geoposed, true);
  EXPECT_FALSE(c.raw.has_value());  // not named
}

TEST(GpsdWatch, EnablingWithoutAFormatMeansJsonAndRawMeansNmea) {
  GpsdWatch w = apply_watch({}, parse_gpsd_command(R"(?WATCH={"enable":true})"));
  EXPECT_TRUE(w.enable);
  EXPECT_TRUE(w.json);
  EXPECT_FALSE(w.nmea);
  w = apply_watch({}, parse_gpsd_command(R"(?WATCH={"enable":true,"raw":1})"));
  EXPECT_TRUE(w.nmea);
  EXPECT_FALSE(w.json);
  w = apply_watch(w, parse_gpsd_command(R"(?WATCH={"enable":false})"));
  EXPECT_FALSE(w.enable);
  EXPECT_TRUE(w.nmea);  // kept; not streamed while disabled
  // A bare ?WATCH or another command changes nothing.
  EXPECT_TRUE(apply_watch(w, parse_gpsd_command("?WATCH")).nmea);
  EXPECT_FALSE(apply_watch(w, parse_gpsd_command("?POLL")).enable);
}

TEST(GpsdReplies, AreValidJsonWhateverTheClientSent) {
  const std::string cut = "?" + std::string(62, 'A') + "\xc3\xa9";  // é cut at byte 64
  for (const std::string& request : {std::string("\xff\xfe"), std::string("?WATCH=\xff"), cut}) {
    const GpsdCommand c = parse_gpsd_command(request);
    ASSERT_EQ(c.verb, Verb::kInvalid);
    const std::string reply = gpsd_error_json(c.error);
    ASSERT_TRUE(nlohmann::json::accept(reply)) << reply;
    const auto j = nlohmann::json::parse(reply);
    EXPECT_EQ(j["class"], "ERROR");
    EXPECT_NE(j["message"].get<std::string>().find("\xef\xbf\xbd"), std::string::npos);
  }
  const auto w = nlohmann::json::parse(gpsd_watch_json({true, false, true, false}));
  EXPECT_EQ(w["class"], "WATCH");
  EXPECT_EQ(w["enable"], true);
  EXPECT_EQ(w["json"], false);
  EXPECT_EQ(w["nmea"], true);
}

}  // namespace
}  // namespace geoposed::service
