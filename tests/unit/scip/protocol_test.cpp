// SCIP 2.0 protocol tests, from the specification's own examples where it gives them: the
// encodings ("CB" = 1234, "1Dh" = 5432, "m2@0" = 16000000), the sums of the status lines ("00P",
// "99b") and of the URG-04LX's PP reply lines, every status code, the replies and malformed input.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "vantage/scip/protocol.hpp"

namespace vantage::scip {
namespace {

// The URG-04LX's PP reply as the specification prints it (each line's sum character included).
const std::string kUrgPp =
    "PP\n00P\n"
    "MODL:URG-04LX(Hokuyo Automatic Co.,Ltd.);N\n"
    "DMIN:20;4\n"
    "DMAX:5600;_\n"
    "ARES:1024;\\\n"
    "AMIN:44;7\n"
    "AMAX:725;o\n"
    "AFRT:384;6\n"
    "SCAN:600;e\n"
    "\n";

std::vector<Reply> parse_all(ReplyParser& p) {
  std::vector<Reply> out;
  while (auto r = p.next()) out.push_back(std::move(*r));
  return out;
}

TEST(ScipEncoding, SpecificationExamples) {
  EXPECT_EQ(*decode("CB"), 1234u);
  EXPECT_EQ(*decode("1Dh"), 5432u);
  EXPECT_EQ(*decode("m2@0"), 16000000u);
  EXPECT_EQ(*encode(1234, 2), "CB");
  EXPECT_EQ(*encode(5432, 3), "1Dh");
  EXPECT_EQ(*encode(16000000, 4), "m2@0");
}

TEST(ScipEncoding, RoundTripsEveryWidthAndRefusesWhatDoesNotFit) {
  for (int chars = 2; chars <= 4; ++chars) {
    const std::uint32_t max = (1u << (6 * chars)) - 1;
    for (std::uint32_t v : {0u, 1u, 63u, 64u, 4095u, max / 2, max}) {
      if (v > max) continue;
      auto e = encode(v, chars);
      ASSERT_TRUE(e) << v;
      ASSERT_EQ(e->size(), static_cast<std::size_t>(chars));
      EXPECT_EQ(*decode(*e), v);
    }
    EXPECT_FALSE(encode(max + 1, chars));
  }
  EXPECT_FALSE(encode(1, 5));
  EXPECT_FALSE(decode("1/"));  // 0x2F is below the SCIP range
  EXPECT_FALSE(decode("p0"));  // 0x70 is above it
  EXPECT_FALSE(decode(""));
}

TEST(ScipChecksum, StatusAndParameterLines) {
  EXPECT_EQ(checksum("00"), 'P');
  EXPECT_EQ(checksum("99"), 'b');
  EXPECT_EQ(checksum("0E"), 'e');
  EXPECT_EQ(checksum("DMIN:20"), '4');
  EXPECT_EQ(checksum("DMAX:5600"), '_');
  EXPECT_EQ(checksum("ARES:1024"), '\\');
  EXPECT_EQ(checksum("AMIN:44"), '7');
  EXPECT_EQ(checksum("AMAX:725"), 'o');
  EXPECT_EQ(checksum("AFRT:384"), '6');
  EXPECT_EQ(checksum("SCAN:600"), 'e');
  EXPECT_EQ(checksum("LLL"), 'T');  // 3 x 0x4C = 0xE4, low 6 bits 0x24, + 0x30 = 'T'
}

TEST(ScipCommands, FormatsMeasurementCommands) {
  MeasureCommand c;
  c.start_step = 44;
  c.end_step = 725;
  c.cluster = 1;
  c.interval = 0;
  c.scans = 0;
  EXPECT_EQ(*format_command(c), "MD0044072501000\n");
  c.three_chars = false;
  c.scans = 5;
  c.tag = "sweep_7";
  EXPECT_EQ(*format_command(c), "MS0044072501005;sweep_7\n");
  c.continuous = false;
  c.three_chars = true;
  EXPECT_EQ(*format_command(c), "GD0044072501;sweep_7\n");
  c.end_step = 10;
  EXPECT_FALSE(format_command(c));  // end before start
  c.end_step = 725;
  c.tag = "a tag that is far too long";
  EXPECT_FALSE(format_command(c));
  c.tag = "bad!";
  EXPECT_FALSE(format_command(c));
  EXPECT_EQ(simple_command("BM"), "BM\n");
  EXPECT_EQ(simple_command("QT", "x1"), "QT;x1\n");
}

TEST(ScipCommands, DeviceSideParseGivesEachMeasurementStatus) {
  auto status_of = [](std::string line) {
    auto pc = parse_command(line);
    EXPECT_TRUE(pc) << line;
    return parse_measure(*pc, 768).status;
  };
  EXPECT_EQ(status_of("MD0044072501000"), "00");
  EXPECT_EQ(status_of("MDx044072501000"), "01");
  EXPECT_EQ(status_of("MD00440x2501000"), "02");
  EXPECT_EQ(status_of("MD004407250x000"), "03");
  EXPECT_EQ(status_of("MD0044099901000"), "04");
  EXPECT_EQ(status_of("MD0500040001000"), "05");
  EXPECT_EQ(status_of("MD0044072501x00"), "06");
  EXPECT_EQ(status_of("MD004407250100x"), "07");
  EXPECT_EQ(status_of("GD0044072501"), "00");
  EXPECT_EQ(status_of("GD0044072501;abc"), "00");
  EXPECT_EQ(status_of("GD004407250"), "03");
  auto pc = parse_command("MS0010075002103;tag");
  auto m = parse_measure(*pc, 768);
  EXPECT_EQ(m.status, "00");
  EXPECT_FALSE(m.command.three_chars);
  EXPECT_EQ(m.command.start_step, 10);
  EXPECT_EQ(m.command.end_step, 750);
  EXPECT_EQ(m.command.cluster, 2);
  EXPECT_EQ(m.command.interval, 1);
  EXPECT_EQ(m.command.scans, 3);
  EXPECT_EQ(m.command.tag, "tag");
  EXPECT_FALSE(parse_command("12"));

  CommandSplitter split;
  split.feed("BM\r\nQ");
  split.feed("T\rVV\n\n");
  EXPECT_EQ(*split.next(), "BM");
  EXPECT_EQ(*split.next(), "QT");
  EXPECT_EQ(*split.next(), "VV");
  EXPECT_FALSE(split.next());
}

TEST(ScipStatus, EveryCommandsStatusHasItsMeaning) {
  EXPECT_EQ(status_meaning("BM", "00"), "command received without error");
  EXPECT_EQ(status_meaning("MD", "99"), "measurement data follows");
  EXPECT_EQ(status_meaning("MD", "01"), "starting step has a non-numeric value");
  EXPECT_EQ(status_meaning("MS", "04"), "end step is out of range");
  EXPECT_EQ(status_meaning("MD", "05"), "end step is smaller than starting step");
  EXPECT_EQ(status_meaning("MD", "06"), "scan interval has a non-numeric value");
  EXPECT_EQ(status_meaning("MD", "07"), "number of scans has a non-numeric value");
  EXPECT_EQ(status_meaning("MD", "35"), "processing stopped to verify the error");
  EXPECT_EQ(status_meaning("MD", "60"), "hardware trouble (laser, motor, ...)");
  EXPECT_EQ(status_meaning("MD", "98"), "resumption of process after confirming normal laser operation");
  EXPECT_EQ(status_meaning("GD", "10"), "laser is off");
  EXPECT_EQ(status_meaning("GS", "98"), "hardware trouble (laser, motor, ...)");
  EXPECT_EQ(status_meaning("GD", "07").rfind("undocumented", 0), 0u);  // GD has no scan count
  EXPECT_EQ(status_meaning("BM", "01"), "unable to control the laser because of a laser malfunction");
  EXPECT_EQ(status_meaning("BM", "02"), "laser is already on");
  EXPECT_EQ(status_meaning("TM", "01"), "invalid control code");
  EXPECT_EQ(status_meaning("TM", "02"), "adjust mode on requested while adjust mode is already on");
  EXPECT_EQ(status_meaning("TM", "03"), "adjust mode off requested while adjust mode is already off");
  EXPECT_EQ(status_meaning("TM", "04"), "time requested while adjust mode is off");
  EXPECT_EQ(status_meaning("SS", "03"), "sensor is already running at that bit rate");
  EXPECT_EQ(status_meaning("CR", "02"), "speed is out of range");
  EXPECT_EQ(status_meaning("HS", "02"), "already running in that mode");
  EXPECT_EQ(status_meaning("QT", "0A"), "unable to create transmission data or reply command internally");
  EXPECT_EQ(status_meaning("PP", "0B"), "buffer shortage or command repeated that is already processed");
  EXPECT_EQ(status_meaning("MD", "0C"), "command with insufficient parameters 1");
  EXPECT_EQ(status_meaning("XX", "0D"), "undefined command 1");
  EXPECT_EQ(status_meaning("XX", "0E"), "undefined command 2");
  EXPECT_EQ(status_meaning("GD", "0F"), "command with insufficient parameters 2");
  EXPECT_EQ(status_meaning("MD", "0G"), "string characters in the command exceed 16 letters");
  EXPECT_EQ(status_meaning("MD", "0H"), "string characters have invalid letters");
  EXPECT_EQ(status_meaning("VV", "0I"), "sensor is in firmware update mode");
  EXPECT_EQ(status_meaning("SCIP2.0", "0"), "switched from SCIP 1.1 to SCIP 2.0");
  EXPECT_EQ(status_meaning("SCIP2.0", "0E"), "already in SCIP 2.0 (SCIP2.0 is not a SCIP 2.0 command)");
  EXPECT_EQ(status_meaning("RS", "77"), "undocumented status '77' for RS");

  EXPECT_TRUE(status_ok("MD", "99"));
  EXPECT_TRUE(status_ok("MD", "00"));
  EXPECT_FALSE(status_ok("GD", "99"));
  EXPECT_TRUE(status_ok("BM", "02"));
  EXPECT_FALSE(status_ok("BM", "01"));
  EXPECT_TRUE(status_ok("SCIP2.0", "0"));
  EXPECT_TRUE(status_ok("SCIP2.0", "0E"));
  EXPECT_FALSE(status_ok("QT", "0E"));
}

TEST(ScipParser, ParsesThePpReplyOfTheSpecification) {
  ReplyParser p;
  p.feed(kUrgPp);
  auto replies = parse_all(p);
  ASSERT_EQ(replies.size(), 1u);
  const Reply& r = replies[0];
  EXPECT_TRUE(r.complete());
  EXPECT_EQ(r.code, "PP");
  EXPECT_EQ(r.status, "00");
  auto params = parse_parameters(r);
  ASSERT_TRUE(params) << params.error().message;
  EXPECT_EQ(params->model, "URG-04LX(Hokuyo Automatic Co.,Ltd.)");
  EXPECT_EQ(params->dmin_mm, 20);
  EXPECT_EQ(params->dmax_mm, 5600);
  EXPECT_EQ(params->ares, 1024);
  EXPECT_EQ(params->amin, 44);
  EXPECT_EQ(params->amax, 725);
  EXPECT_EQ(params->afrt, 384);
  EXPECT_EQ(params->scan_rpm, 600);
  EXPECT_EQ(params->steps(), 682);
  EXPECT_NEAR(params->line_period_s(), 0.1, 1e-12);
  EXPECT_NEAR(params->step_rad() * 180 / std::numbers::pi, 0.3515625, 1e-12);
  EXPECT_NEAR(params->angle_rad(44) * 180 / std::numbers::pi, -119.53125, 1e-9);
  EXPECT_NEAR(params->angle_rad(725) * 180 / std::numbers::pi, 119.8828125, 1e-9);
  EXPECT_EQ(p.stats().bad_sums, 0u);
  EXPECT_EQ(p.stats().garbage_bytes, 0u);
}

TEST(ScipParser, PpWithAMissingOrBadKeyIsRefusedByName) {
  for (const auto& [key, expect] : {std::pair{"SCAN", "no SCAN"}, {"AFRT", "no AFRT"}}) {
    std::string text = kUrgPp;
    const auto at = text.find(std::string(key) + ":");
    text.erase(at, text.find('\n', at) - at + 1);
    ReplyParser p;
    p.feed(text);
    auto r = p.next();
    ASSERT_TRUE(r);
    auto params = parse_parameters(*r);
    ASSERT_FALSE(params);
    EXPECT_NE(params.error().message.find(expect), std::string::npos) << params.error().message;
  }
  const std::pair<std::string, std::string> items[] = {{"MODL", "X"}, {"DMIN", "20"}, {"DMAX", "10"}, {"ARES", "1024"},
                                                       {"AMIN", "44"}, {"AMAX", "725"}, {"AFRT", "384"}, {"SCAN", "600"}};
  ReplyParser p;
  p.feed(key_value_reply("PP", "00", items));
  auto params = parse_parameters(*p.next());
  ASSERT_FALSE(params);
  EXPECT_NE(params.error().message.find("DMAX 10 not above DMIN 20"), std::string::npos);
}

TEST(ScipParser, DataReplyRoundTripsInEveryPieceSize) {
  std::vector<std::uint32_t> values;
  for (int i = 0; i < 682; ++i) values.push_back(static_cast<std::uint32_t>(20 + (i * 37) % 5581));
  // 682 values x 3 characters = 2046 bytes: 31 full blocks and one of 62 bytes.
  const std::string text = status_reply("MD0044072501000", "00") + data_reply("MD0044072501099", "99", 0xABCDE, values, 3) +
                           data_reply("MS0044072501098", "99", 7, std::vector<std::uint32_t>(values.begin(), values.begin() + 40), 2);
  for (std::size_t piece : {1u, 2u, 7u, 64u, 65u, 1000u, 100000u}) {
    ReplyParser p;
    for (std::size_t at = 0; at < text.size(); at += piece) p.feed(std::string_view(text).substr(at, piece));
    auto replies = parse_all(p);
    ASSERT_EQ(replies.size(), 3u) << piece;
    EXPECT_EQ(replies[0].status, "00");
    EXPECT_FALSE(decode_scan(replies[0]));  // the acknowledgement carries no data
    auto d = decode_scan(replies[1]);
    ASSERT_TRUE(d) << d.error().message;
    EXPECT_EQ(d->timestamp_ms, 0xABCDEu);
    EXPECT_EQ(d->remaining_scans, 99);
    EXPECT_EQ(d->values_mm, values);
    EXPECT_EQ(replies[1].lines.size(), 1u + 32u);
    auto s = decode_scan(replies[2]);
    ASSERT_TRUE(s);
    EXPECT_EQ(s->values_mm.size(), 40u);
    EXPECT_EQ(s->values_mm[39], values[39]);
    EXPECT_EQ(p.stats().bad_sums, 0u);
  }
}

// A reply that never ends (no empty line) is cut at 512 lines, marked incomplete and counted,
// instead of growing without limit; the stream goes on with the next reply.
TEST(ScipParser, ReplyWithoutEndIsCutAt512Lines) {
  std::vector<std::uint32_t> values(682 * 20, 1000);  // 20 lines' worth of data blocks: 640 lines
  std::string endless = data_reply("MD0044072501099", "99", 1, values, 3);
  endless.pop_back();  // no empty line: the reply never ends
  ReplyParser p;
  p.feed(endless);
  p.feed(status_reply("QT", "00"));
  auto replies = parse_all(p);
  ASSERT_GE(replies.size(), 2u);
  EXPECT_EQ(replies[0].lines.size(), 513u);  // cut after the 513th
  EXPECT_FALSE(replies[0].complete());
  EXPECT_FALSE(decode_scan(replies[0]));
  EXPECT_EQ(p.stats().overlong_replies, 1u);
  EXPECT_EQ(replies.back().code, "QT");
  EXPECT_EQ(replies.back().status, "00");
}

TEST(ScipParser, WrongSumDropsTheLineCountsItAndTheScanIsRefused) {
  std::vector<std::uint32_t> values(200, 1000);
  std::string bad = data_reply("MD0044072501000", "99", 5, values, 3);
  // Corrupt one byte in the second data block (keeps it a valid SCIP character).
  const auto second = bad.find('\n', bad.find('\n', bad.find('\n', bad.find('\n') + 1) + 1) + 1) + 1;
  bad[second + 10] = bad[second + 10] == '0' ? '1' : '0';
  const std::string good = data_reply("MD0044072501000", "99", 6, values, 3);
  ReplyParser p;
  p.feed(bad + good);
  auto replies = parse_all(p);
  ASSERT_EQ(replies.size(), 2u);
  EXPECT_EQ(replies[0].bad_sums, 1);
  EXPECT_FALSE(replies[0].complete());
  auto d = decode_scan(replies[0]);
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().message.find("lost 1 line"), std::string::npos);
  EXPECT_TRUE(decode_scan(replies[1]));
  EXPECT_EQ(p.stats().bad_sums, 1u);
  // A wrong status sum too.
  ReplyParser q;
  q.feed("BM\n00Q\n\nBM\n00P\n\n");
  auto r = parse_all(q);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_FALSE(r[0].complete());
  EXPECT_TRUE(r[1].complete());
  EXPECT_EQ(r[1].status, "00");
  EXPECT_EQ(q.stats().bad_sums, 1u);
}

TEST(ScipParser, GarbageIsSkippedCountedAndTheStreamResynchronises) {
  std::vector<std::uint32_t> values(100, 777);
  const std::string line = data_reply("MD0044072501000", "99", 9, values, 3);
  std::mt19937 rng(3);
  std::string noise;
  for (int i = 0; i < 300; ++i) noise += static_cast<char>(rng() % 256);
  // Garbage between replies, garbage glued in front of an echo, and garbage that cuts a reply.
  std::string cut = line.substr(0, 60);
  const std::string text = noise + "\n" + line + "\x01\x7f\xff" + line + cut + "\n\n" + line;
  ReplyParser p;
  p.feed(text);
  auto replies = parse_all(p);
  int decoded = 0;
  for (const auto& r : replies) {
    if (auto d = decode_scan(r); d && d->values_mm == values) ++decoded;
  }
  EXPECT_EQ(decoded, 3);
  EXPECT_GT(p.stats().garbage_bytes, 300u);
  // Each line of a stream with garbage everywhere: the good replies after it still decode.
  ReplyParser q;
  q.feed(std::string(5000, 'x'));  // an endless line
  q.feed("\n" + line);
  auto r = parse_all(q);
  ASSERT_FALSE(r.empty());
  EXPECT_TRUE(decode_scan(r.back()));
  EXPECT_GE(q.stats().overlong_lines, 1u);
}

TEST(ScipParser, EchoesAreRecognisedOnlyWithWellFormedParameters) {
  EXPECT_EQ(echo_code("MD0044072501000"), "MD");
  EXPECT_EQ(echo_code("GS0044072501;abc"), "GS");
  EXPECT_EQ(echo_code("SCIP2.0"), "SCIP2.0");
  EXPECT_EQ(echo_code("TM1"), "TM");
  EXPECT_EQ(echo_code("SS115200"), "SS");
  EXPECT_EQ(echo_code("CR05"), "CR");
  EXPECT_FALSE(echo_code("MD004407250100"));  // one digit short
  EXPECT_FALSE(echo_code("MD0044072501000;bad!"));
  EXPECT_FALSE(echo_code("99b"));
  EXPECT_FALSE(echo_code("XX"));
}

TEST(ScipParser, VersionAndStateRepliesAndTheScip11Answer) {
  const std::pair<std::string, std::string> vv[] = {{"VEND", "Hokuyo Automatic Co.,Ltd."},
                                                    {"PROD", "SOKUIKI Sensor URG-04LX"},
                                                    {"FIRM", "3.3.00,07/01/26(20-4095[mm],240[deg])"},
                                                    {"PROT", "SCIP 2.0"},
                                                    {"SERI", "H0807228"}};
  const std::string text = key_value_reply("VV", "00", vv);
  EXPECT_NE(text.find("VEND:Hokuyo Automatic Co.,Ltd.;[\n"), std::string::npos);
  EXPECT_NE(text.find("PROT:SCIP 2.0;N\n"), std::string::npos);
  ReplyParser p;
  p.feed(text + "SCIP2.0\n0\n\n" + "SCIP2.0\n0Ee\n\n");
  auto r = parse_all(p);
  ASSERT_EQ(r.size(), 3u);
  auto kv = key_values(r[0]);
  ASSERT_TRUE(kv);
  EXPECT_EQ(kv->at("SERI"), "H0807228");
  EXPECT_EQ(kv->at("PROD"), "SOKUIKI Sensor URG-04LX");
  EXPECT_EQ(r[1].status, "0");
  EXPECT_TRUE(status_ok("SCIP2.0", r[1].status));
  EXPECT_EQ(r[2].status, "0E");
  EXPECT_TRUE(status_ok("SCIP2.0", r[2].status));
  // A key:value line without its ';' fails its sum.
  ReplyParser q;
  q.feed("II\n00P\nLASR:OFF4\n\n");
  auto s = q.next();
  ASSERT_TRUE(s);
  EXPECT_EQ(s->bad_sums, 1);
}

TEST(ScipParser, ErrorStatusRepliesAreDeliveredWithTheirStatus) {
  ReplyParser p;
  p.feed(status_reply("MD0044099901000", "04") + status_reply("GD0044072501", "10") + status_reply("BM", "02"));
  auto r = parse_all(p);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].status, "04");
  auto d = decode_scan(r[0]);
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().message.find("end step is out of range"), std::string::npos);
  auto g = decode_scan(r[1]);
  ASSERT_FALSE(g);
  EXPECT_NE(g.error().message.find("laser is off"), std::string::npos);
  EXPECT_TRUE(status_ok("BM", r[2].status));
}

}  // namespace
}  // namespace vantage::scip
