#include "vantage/scip/protocol.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <numbers>

namespace vantage::scip {
namespace {

// No SCIP line is longer: echoes are <= 32 bytes, data blocks 65, key:value lines < 100.
constexpr std::size_t kMaxLine = 256;
constexpr std::size_t kMaxReplyLines = 512;
constexpr std::size_t kMaxTag = 16;

bool is_digits(std::string_view s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

bool valid_tag(std::string_view tag) {
  if (tag.size() > kMaxTag) return false;
  return std::all_of(tag.begin(), tag.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == ' ' || c == '.' ||
           c == '_' || c == '+' || c == '@';
  });
}

int to_int(std::string_view s) {
  int v = 0;
  std::from_chars(s.data(), s.data() + s.size(), v);
  return v;
}

// Each command code and the number of parameter digits its echo carries.
struct CodeFormat {
  std::string_view code;
  int digits;
};
constexpr std::array<CodeFormat, 15> kCodes{{{"MD", 13},
                                              {"MS", 13},
                                              {"GD", 10},
                                              {"GS", 10},
                                              {"BM", 0},
                                              {"QT", 0},
                                              {"RS", 0},
                                              {"RT", 0},
                                              {"VV", 0},
                                              {"PP", 0},
                                              {"II", 0},
                                              {"TM", 1},
                                              {"SS", 6},
                                              {"CR", 2},
                                              {"HS", 1}}};

bool is_key_value_code(std::string_view code) { return code == "VV" || code == "PP" || code == "II"; }

std::string pad(int value, int width) {
  std::string s = std::to_string(value);
  if (static_cast<int>(s.size()) < width) s.insert(0, static_cast<std::size_t>(width - static_cast<int>(s.size())), '0');
  return s;
}

}  // namespace

char checksum(std::string_view bytes) {
  unsigned sum = 0;
  for (char c : bytes) sum += static_cast<unsigned char>(c);
  return static_cast<char>((sum & 0x3Fu) + 0x30u);
}

Expected<std::string> encode(std::uint32_t value, int chars) {
  if (chars < 2 || chars > 4) return fail(ErrorCode::kInvalidArgument, "SCIP encoding has 2, 3 or 4 characters, not " + std::to_string(chars));
  if (value >= (1u << (6 * chars))) {
    return fail(ErrorCode::kOutOfRange, std::to_string(value) + " does not fit in " + std::to_string(chars) + " SCIP characters");
  }
  std::string out(static_cast<std::size_t>(chars), '0');
  for (int i = chars - 1; i >= 0; --i) {
    out[static_cast<std::size_t>(i)] = static_cast<char>((value & 0x3Fu) + 0x30u);
    value >>= 6;
  }
  return out;
}

Expected<std::uint32_t> decode(std::string_view chars) {
  if (chars.empty() || chars.size() > 4) return fail(ErrorCode::kInvalidArgument, "SCIP value of " + std::to_string(chars.size()) + " characters");
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < chars.size(); ++i) {
    const auto c = static_cast<unsigned char>(chars[i]);
    if (c < 0x30 || c > 0x6F) {
      return fail(ErrorCode::kInvalidArgument, "byte 0x" + std::to_string(c) + " at offset " + std::to_string(i) + " is not a SCIP character (0x30..0x6F)");
    }
    v = (v << 6) | (c - 0x30u);
  }
  return v;
}

Expected<std::string> format_command(const MeasureCommand& c) {
  auto bad = [](std::string what) { return fail(ErrorCode::kInvalidArgument, "SCIP measurement command: " + what); };
  if (c.start_step < 0 || c.start_step > 9999) return bad("start step " + std::to_string(c.start_step) + " outside 0..9999");
  if (c.end_step < c.start_step || c.end_step > 9999) return bad("end step " + std::to_string(c.end_step) + " before the start step or above 9999");
  if (c.cluster < 0 || c.cluster > 99) return bad("cluster count " + std::to_string(c.cluster) + " outside 0..99");
  if (c.interval < 0 || c.interval > 9) return bad("scan interval " + std::to_string(c.interval) + " outside 0..9");
  if (c.scans < 0 || c.scans > 99) return bad("number of scans " + std::to_string(c.scans) + " outside 0..99");
  if (!valid_tag(c.tag)) return bad("string characters '" + c.tag + "' (at most 16 of letters, digits, ' ._+@')");
  std::string s = c.continuous ? "M" : "G";
  s += c.three_chars ? "D" : "S";
  s += pad(c.start_step, 4) + pad(c.end_step, 4) + pad(c.cluster, 2);
  if (c.continuous) s += pad(c.interval, 1) + pad(c.scans, 2);
  if (!c.tag.empty()) s += ";" + c.tag;
  s += '\n';
  return s;
}

std::string simple_command(std::string_view code, std::string_view tag) {
  std::string s(code);
  if (!tag.empty()) {
    s += ';';
    s += tag;
  }
  s += '\n';
  return s;
}

Expected<ParsedCommand> parse_command(std::string_view line) {
  ParsedCommand p;
  p.text = std::string(line);
  std::string_view body = line;
  if (auto semi = line.find(';'); semi != std::string_view::npos) {
    body = line.substr(0, semi);
    p.tag = std::string(line.substr(semi + 1));
  }
  if (body.starts_with("SCIP2.0")) {
    p.code = "SCIP2.0";
    p.params = std::string(body.substr(7));
    return p;
  }
  if (body.size() < 2 || body[0] < 'A' || body[0] > 'Z' || body[1] < 'A' || body[1] > 'Z') {
    return fail(ErrorCode::kInvalidArgument, "not a SCIP command: '" + std::string(line.substr(0, 32)) + "'");
  }
  p.code = std::string(body.substr(0, 2));
  p.params = std::string(body.substr(2));
  return p;
}

MeasureParse parse_measure(const ParsedCommand& pc, int max_step) {
  MeasureParse r;
  MeasureCommand& c = r.command;
  c.continuous = pc.code[0] == 'M';
  c.three_chars = pc.code[1] == 'D';
  c.tag = pc.tag;
  const std::string_view p = pc.params;
  const std::size_t need = c.continuous ? 13 : 10;
  auto field = [&](std::size_t at, std::size_t n) -> std::string_view { return at + n <= p.size() ? p.substr(at, n) : std::string_view{}; };
  const auto start = field(0, 4), end = field(4, 4), cluster = field(8, 2);
  if (start.size() != 4 || !is_digits(start)) return r.status = "01", r;
  if (end.size() != 4 || !is_digits(end)) return r.status = "02", r;
  if (cluster.size() != 2 || !is_digits(cluster)) return r.status = "03", r;
  c.start_step = to_int(start);
  c.end_step = to_int(end);
  c.cluster = to_int(cluster);
  if (c.end_step > max_step) return r.status = "04", r;
  if (c.end_step < c.start_step) return r.status = "05", r;
  if (c.continuous) {
    const auto interval = field(10, 1), scans = field(11, 2);
    if (interval.size() != 1 || !is_digits(interval)) return r.status = "06", r;
    if (scans.size() != 2 || !is_digits(scans)) return r.status = "07", r;
    c.interval = to_int(interval);
    c.scans = to_int(scans);
  }
  if (p.size() != need) return r.status = "0C", r;  // parameters of the wrong length
  if (!valid_tag(pc.tag)) return r.status = pc.tag.size() > kMaxTag ? "0G" : "0H", r;
  return r;
}

void CommandSplitter::feed(std::string_view bytes) {
  for (char ch : bytes) {
    if (ch == '\n' || ch == '\r') {
      if (!buffer_.empty()) lines_.push_back(std::move(buffer_));
      buffer_.clear();
    } else if (buffer_.size() < kMaxLine) {
      buffer_ += ch;
    }
  }
}

std::optional<std::string> CommandSplitter::next() {
  if (lines_.empty()) return std::nullopt;
  std::string s = std::move(lines_.front());
  lines_.pop_front();
  return s;
}

// ---- status codes ----------------------------------------------------------------------------

std::string status_meaning(std::string_view code, std::string_view status) {
  const std::string s(status);
  // Section 9, "response to invalid commands": the same for every command.
  static const std::map<std::string, std::string, std::less<>> common{
      {"0A", "unable to create transmission data or reply command internally"},
      {"0B", "buffer shortage or command repeated that is already processed"},
      {"0C", "command with insufficient parameters 1"},
      {"0D", "undefined command 1"},
      {"0E", "undefined command 2"},
      {"0F", "command with insufficient parameters 2"},
      {"0G", "string characters in the command exceed 16 letters"},
      {"0H", "string characters have invalid letters"},
      {"0I", "sensor is in firmware update mode"},
  };
  if (code == "SCIP2.0") {
    if (s == "0") return "switched from SCIP 1.1 to SCIP 2.0";
    if (s == "0E") return "already in SCIP 2.0 (SCIP2.0 is not a SCIP 2.0 command)";
  }
  if (s == "00") return "command received without error";
  if (auto it = common.find(s); it != common.end()) return it->second;
  const bool measure = code == "MD" || code == "MS", latest = code == "GD" || code == "GS";
  if (measure || latest) {
    static const std::map<std::string, std::string, std::less<>> m{
        {"01", "starting step has a non-numeric value"},   {"02", "end step has a non-numeric value"},
        {"03", "cluster count has a non-numeric value"},   {"04", "end step is out of range"},
        {"05", "end step is smaller than starting step"},  {"06", "scan interval has a non-numeric value"},
        {"07", "number of scans has a non-numeric value"}, {"10", "laser is off"},
        {"98", "resumption of process after confirming normal laser operation"},
        {"99", "measurement data follows"}};
    if (latest && s == "98") return "hardware trouble (laser, motor, ...)";
    if (auto it = m.find(s); it != m.end()) {
      if ((s == "06" || s == "07" || s == "98" || s == "99") && !measure) return "undocumented status " + s + " for " + std::string(code);
      if (s == "10" && !latest) return "undocumented status " + s + " for " + std::string(code);
      return it->second;
    }
    const int n = is_digits(s) && s.size() == 2 ? to_int(s) : -1;
    if (measure && n >= 21 && n <= 49) return "processing stopped to verify the error";
    if (n >= 50 && n <= (measure ? 97 : 98)) return "hardware trouble (laser, motor, ...)";
  }
  if (code == "BM") {
    if (s == "01") return "unable to control the laser because of a laser malfunction";
    if (s == "02") return "laser is already on";
  }
  if (code == "TM") {
    if (s == "01") return "invalid control code";
    if (s == "02") return "adjust mode on requested while adjust mode is already on";
    if (s == "03") return "adjust mode off requested while adjust mode is already off";
    if (s == "04") return "time requested while adjust mode is off";
  }
  if (code == "SS") {
    if (s == "01") return "bit rate has a non-numeric value";
    if (s == "02") return "invalid bit rate";
    if (s == "03") return "sensor is already running at that bit rate";
    if (s == "04") return "not compatible with the sensor model";
  }
  if (code == "CR") {
    if (s == "01") return "invalid speed (non-numeric)";
    if (s == "02") return "speed is out of range";
    if (s == "03") return "motor is already running at that speed";
    if (s == "04") return "not compatible with the sensor model";
  }
  if (code == "HS") {
    if (s == "01") return "parameter error";
    if (s == "02") return "already running in that mode";
    if (s == "03") return "not compatible with the sensor model";
  }
  return "undocumented status '" + s + "' for " + std::string(code);
}

bool status_ok(std::string_view code, std::string_view status) {
  if (code == "SCIP2.0") return status == "0" || status == "0E" || status == "00";
  if (status == "00") return true;
  if ((code == "MD" || code == "MS") && status == "99") return true;
  return code == "BM" && status == "02";
}

// ---- the reply parser ------------------------------------------------------------------------

std::optional<std::string> echo_code(std::string_view line) {
  std::string_view body = line, tag;
  if (auto semi = line.find(';'); semi != std::string_view::npos) {
    body = line.substr(0, semi);
    tag = line.substr(semi + 1);
    if (!valid_tag(tag)) return std::nullopt;
  }
  if (body == "SCIP2.0") return std::string("SCIP2.0");
  for (const auto& f : kCodes) {
    if (body.size() == 2 + static_cast<std::size_t>(f.digits) && body.starts_with(f.code) && is_digits(body.substr(2))) {
      return std::string(f.code);
    }
  }
  return std::nullopt;
}

void ReplyParser::feed(std::string_view bytes) {
  for (char ch : bytes) {
    if (ch == '\n') {
      if (!partial_.empty() && partial_.back() == '\r') partial_.pop_back();
      on_line(std::move(partial_));
      partial_.clear();
      continue;
    }
    if (partial_.size() >= kMaxLine) {
      // No SCIP line is this long: drop it and whatever reply it was in.
      ++stats_.overlong_lines;
      stats_.garbage_bytes += partial_.size();
      partial_.clear();
      if (in_reply_) {
        ++current_.bad_sums;
        finish_reply();
      }
    }
    partial_ += ch;
  }
}

void ReplyParser::on_line(std::string line) {
  if (!in_reply_) {
    if (line.empty()) return;  // stray terminator
    // Resynchronise on the first position where a valid echo starts (garbage glued in front).
    for (std::size_t at = 0; at < line.size(); ++at) {
      if (auto code = echo_code(std::string_view(line).substr(at))) {
        stats_.garbage_bytes += at;
        current_ = Reply{};
        current_.echo = line.substr(at);
        current_.code = *code;
        in_reply_ = true;
        have_status_ = false;
        return;
      }
    }
    stats_.garbage_bytes += line.size() + 1;  // with its LF
    return;
  }
  if (line.empty()) {
    finish_reply();
    return;
  }
  if (!have_status_) {
    have_status_ = true;
    if (current_.code == "SCIP2.0" && line.size() == 1) {  // a SCIP 1.1 device's status has no sum
      current_.status = line;
      return;
    }
    if (line.size() == 3 && checksum(std::string_view(line).substr(0, 2)) == line[2]) {
      current_.status = line.substr(0, 2);
    } else {
      ++current_.bad_sums;
      ++stats_.bad_sums;
    }
    return;
  }
  if (line.size() < 2) {
    ++current_.bad_sums;
    ++stats_.bad_sums;
    return;
  }
  // Key:value lines sum what precedes the ';' (spec, VV/PP/II); every other line all but the sum.
  const bool kv = is_key_value_code(current_.code);
  const std::size_t summed = kv ? line.size() - 2 : line.size() - 1;
  if ((kv && line[line.size() - 2] != ';') || checksum(std::string_view(line).substr(0, summed)) != line.back()) {
    ++current_.bad_sums;
    ++stats_.bad_sums;
    return;
  }
  line.resize(summed);
  current_.lines.push_back(std::move(line));
  // A reply that never ends (a device streaming lines without the empty one) must not grow
  // without limit: the longest real reply (a UST-10LX line, 1,081 steps x 3 characters) has 52.
  if (current_.lines.size() > kMaxReplyLines) {
    ++current_.bad_sums;
    ++stats_.overlong_replies;
    finish_reply();
  }
}

void ReplyParser::finish_reply() {
  if (current_.status.empty() && current_.bad_sums == 0) ++current_.bad_sums;  // no status line at all
  ready_.push_back(std::move(current_));
  current_ = Reply{};
  in_reply_ = false;
  have_status_ = false;
  ++stats_.replies;
}

std::optional<Reply> ReplyParser::next() {
  if (ready_.empty()) return std::nullopt;
  Reply r = std::move(ready_.front());
  ready_.pop_front();
  return r;
}

void ReplyParser::reset() {
  partial_.clear();
  in_reply_ = false;
  have_status_ = false;
  current_ = Reply{};
}

Expected<std::map<std::string, std::string>> key_values(const Reply& reply) {
  std::map<std::string, std::string> out;
  for (std::size_t i = 0; i < reply.lines.size(); ++i) {
    const std::string& l = reply.lines[i];
    const auto colon = l.find(':');
    if (colon == std::string::npos || colon == 0) {
      return fail(ErrorCode::kInvalidArgument, reply.code + " reply line " + std::to_string(i + 1) + " '" + l + "' is not key:value");
    }
    out[l.substr(0, colon)] = l.substr(colon + 1);
  }
  return out;
}

double DeviceParameters::step_rad() const { return 2.0 * std::numbers::pi / ares; }
double DeviceParameters::angle_rad(int step) const { return (step - afrt) * step_rad(); }

Expected<DeviceParameters> parse_parameters(const Reply& reply) {
  if (reply.code != "PP") return fail(ErrorCode::kInvalidArgument, "expected a PP reply, got " + reply.code);
  if (!reply.complete()) return fail(ErrorCode::kInvalidArgument, "PP reply has " + std::to_string(reply.bad_sums) + " line(s) with a wrong sum");
  if (!status_ok("PP", reply.status)) return fail(ErrorCode::kFailed, "PP status " + reply.status + ": " + status_meaning("PP", reply.status));
  auto kv = key_values(reply);
  if (!kv) return std::unexpected(kv.error());
  DeviceParameters p;
  auto number = [&](const char* key, int& out, int lo) -> Expected<void> {
    auto it = kv->find(key);
    if (it == kv->end()) return fail(ErrorCode::kNotFound, std::string("PP reply has no ") + key);
    // Some models append units or comments after the number ("SCAN:600;" on all we know).
    int v = 0;
    const auto* b = it->second.data();
    auto [end, ec] = std::from_chars(b, b + it->second.size(), v);
    if (ec != std::errc() || end == b || v < lo) {
      return fail(ErrorCode::kInvalidArgument, std::string("PP ") + key + " '" + it->second + "' is not a number >= " + std::to_string(lo));
    }
    out = v;
    return {};
  };
  if (auto it = kv->find("MODL"); it != kv->end()) p.model = it->second;
  else return fail(ErrorCode::kNotFound, "PP reply has no MODL");
  for (auto [key, out, lo] : {std::tuple{"DMIN", &p.dmin_mm, 0}, {"DMAX", &p.dmax_mm, 1}, {"ARES", &p.ares, 1}, {"AMIN", &p.amin, 0},
                              {"AMAX", &p.amax, 0}, {"AFRT", &p.afrt, 0}, {"SCAN", &p.scan_rpm, 1}}) {
    if (auto ok = number(key, *out, lo); !ok) return std::unexpected(ok.error());
  }
  if (p.amax < p.amin || p.afrt < p.amin || p.afrt > p.amax) {
    return fail(ErrorCode::kInvalidArgument, "PP steps inconsistent: AMIN " + std::to_string(p.amin) + ", AFRT " + std::to_string(p.afrt) +
                                                 ", AMAX " + std::to_string(p.amax));
  }
  if (p.dmax_mm <= p.dmin_mm) {
    return fail(ErrorCode::kInvalidArgument, "PP DMAX " + std::to_string(p.dmax_mm) + " not above DMIN " + std::to_string(p.dmin_mm));
  }
  return p;
}

Expected<ScanData> decode_scan(const Reply& reply) {
  const bool measure = reply.code == "MD" || reply.code == "MS";
  if (!measure && reply.code != "GD" && reply.code != "GS") return fail(ErrorCode::kInvalidArgument, "not a data reply: " + reply.code);
  if (!reply.complete()) {
    return fail(ErrorCode::kInvalidArgument, reply.code + " reply lost " + std::to_string(reply.bad_sums) + " line(s) to wrong sums");
  }
  if (reply.status != (measure ? "99" : "00")) {
    return fail(ErrorCode::kFailed, reply.code + " status " + reply.status + ": " + status_meaning(reply.code, reply.status));
  }
  if (reply.lines.empty() || reply.lines[0].size() != 4) return fail(ErrorCode::kInvalidArgument, reply.code + " reply has no 4-character timestamp line");
  ScanData d;
  auto ts = decode(reply.lines[0]);
  if (!ts) return fail(ErrorCode::kInvalidArgument, reply.code + " timestamp: " + ts.error().message);
  d.timestamp_ms = *ts;
  if (measure && reply.echo.size() >= 15) d.remaining_scans = to_int(std::string_view(reply.echo).substr(13, 2));
  const int chars = reply.code[1] == 'D' ? 3 : 2;
  std::string joined;
  for (std::size_t i = 1; i < reply.lines.size(); ++i) {
    if (reply.lines[i].size() > 64) return fail(ErrorCode::kInvalidArgument, reply.code + " data line " + std::to_string(i) + " longer than 64 bytes");
    joined += reply.lines[i];
  }
  if (joined.size() % static_cast<std::size_t>(chars) != 0) {
    return fail(ErrorCode::kInvalidArgument, reply.code + " data of " + std::to_string(joined.size()) + " bytes is not a multiple of " + std::to_string(chars));
  }
  d.values_mm.reserve(joined.size() / static_cast<std::size_t>(chars));
  for (std::size_t at = 0; at < joined.size(); at += static_cast<std::size_t>(chars)) {
    auto v = decode(std::string_view(joined).substr(at, static_cast<std::size_t>(chars)));
    if (!v) return fail(ErrorCode::kInvalidArgument, reply.code + " data byte " + std::to_string(at) + ": " + v.error().message);
    d.values_mm.push_back(*v);
  }
  return d;
}

// ---- replies built by the device -------------------------------------------------------------

std::string status_reply(std::string_view echo, std::string_view status) {
  std::string s(echo);
  s += '\n';
  s += status;
  s += checksum(status);
  s += "\n\n";
  return s;
}

std::string key_value_reply(std::string_view echo, std::string_view status,
                            std::span<const std::pair<std::string, std::string>> items) {
  std::string s(echo);
  s += '\n';
  s += status;
  s += checksum(status);
  s += '\n';
  for (const auto& [k, v] : items) {
    const std::string body = k + ":" + v;
    s += body;
    s += ';';
    s += checksum(body);
    s += '\n';
  }
  s += '\n';
  return s;
}

std::string data_reply(std::string_view echo, std::string_view status, std::uint32_t timestamp_ms,
                       std::span<const std::uint32_t> values, int chars) {
  std::string s(echo);
  s += '\n';
  s += status;
  s += checksum(status);
  s += '\n';
  const std::string ts = *encode(timestamp_ms & 0xFFFFFFu, 4);
  s += ts;
  s += checksum(ts);
  s += '\n';
  const std::uint32_t max = (1u << (6 * chars)) - 1;
  std::string data;
  data.reserve(values.size() * static_cast<std::size_t>(chars));
  for (std::uint32_t v : values) data += *encode(std::min(v, max), chars);
  for (std::size_t at = 0; at < data.size(); at += 64) {
    const std::string_view block = std::string_view(data).substr(at, 64);
    s += block;
    s += checksum(block);
    s += '\n';
  }
  s += '\n';
  return s;
}

}  // namespace vantage::scip
