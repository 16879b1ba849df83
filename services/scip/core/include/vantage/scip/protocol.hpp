#pragma once
// Hokuyo's SCIP 2.0 protocol ("Communication Protocol Specification SCIP 2.0", URG series), both
// sides: the character encodings and checksums, the commands, a streaming reply parser for the
// host (bytes in arbitrary pieces, bad sums dropped and counted, garbage resynchronised) and the
// reply builders the emulator answers with. Pure: no I/O, no DDS.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vantage/core/error.hpp"

namespace vantage::scip {

// ---- encodings and checksum ------------------------------------------------------------------

/// The sum character of `bytes`: the low 6 bits of their byte sum, plus 0x30.
char checksum(std::string_view bytes);
/// `value` in `chars` characters of 6 bits each (most significant first), each plus 0x30.
/// `chars` is 2, 3 or 4; fails when the value does not fit.
Expected<std::string> encode(std::uint32_t value, int chars);
/// The inverse of encode, for 1 to 4 characters; fails on a character outside 0x30..0x6F.
Expected<std::uint32_t> decode(std::string_view chars);

// ---- commands (host -> sensor) ---------------------------------------------------------------

/// A measurement request: MD/MS (continuous, `scans` 0 = until QT) or GD/GS (latest scan).
struct MeasureCommand {
  bool continuous = true;   ///< MD/MS; false: GD/GS
  bool three_chars = true;  ///< MD/GD (3-character values); false: MS/GS (2-character)
  int start_step = 0;
  int end_step = 0;
  int cluster = 1;          ///< 0..99 adjacent steps merged (the nearest range kept)
  int interval = 0;         ///< MD/MS: scans skipped between replies, 0..9
  int scans = 0;            ///< MD/MS: 0..99, 0 = unlimited
  std::string tag;          ///< optional string characters (<= 16), echoed back after ';'
};
/// The command's text with its LF; fails on a field out of range (the message names it).
Expected<std::string> format_command(const MeasureCommand& command);
/// A command without parameters ("BM", "QT", "RS", "VV", "PP", "II", "SCIP2.0", "TM1"...).
std::string simple_command(std::string_view code, std::string_view tag = {});

/// A command the sensor received, split into its parts (the emulator's side).
struct ParsedCommand {
  std::string text;     ///< the whole line without CR/LF: the echo
  std::string code;     ///< "MD", "BM", "SCIP2.0", ... (2 letters, or "SCIP2.0")
  std::string params;   ///< the characters between the code and ';' (or the end)
  std::string tag;      ///< the string characters after ';', if any
};
/// Splits a received command line; fails on a line that is not a SCIP command at all.
Expected<ParsedCommand> parse_command(std::string_view line);
/// Parses an MD/MS/GD/GS command's parameters. On failure, `status` holds the status the
/// device answers with ("01" start step non-numeric ... "07" scan count non-numeric), given
/// the device's maximum step.
struct MeasureParse {
  MeasureCommand command;
  std::string status = "00";
};
MeasureParse parse_measure(const ParsedCommand& command, int max_step);

/// Splits host input (commands end with LF, CR or both) into lines, for the emulator.
class CommandSplitter {
 public:
  void feed(std::string_view bytes);
  std::optional<std::string> next();

 private:
  std::string buffer_;
  std::deque<std::string> lines_;
};

// ---- status codes ----------------------------------------------------------------------------

/// What a status means for a command, as the specification lists it ("00" command received
/// without error, "99" data follows, "0E" undefined command, MD "04" end step out of range, BM
/// "02" laser already on, ...). Unknown codes get a generic text naming the code.
std::string status_meaning(std::string_view code, std::string_view status);
/// True for the statuses a command succeeds with: "00", "99" for MD/MS data, BM "02" (already
/// on), and for "SCIP2.0" the SCIP 1.1 "0" (switched) and "0E" (already in SCIP 2.0).
bool status_ok(std::string_view code, std::string_view status);

// ---- replies (sensor -> host) ----------------------------------------------------------------

/// One reply: the echo, the status, and the payload lines with their sums checked and removed.
struct Reply {
  std::string echo;                ///< the command echo, as received
  std::string code;                ///< the command code the echo starts with
  std::string status;              ///< "00", "99", ...; "0" for a SCIP 1.1 answer to SCIP2.0
  std::vector<std::string> lines;  ///< payload lines (timestamp, data blocks, key:value; lines)
  int bad_sums = 0;                ///< lines of this reply whose sum was wrong (they are dropped)
  bool complete() const { return bad_sums == 0; }
};

/// Counters of what the parser refused.
struct ParserStats {
  std::uint64_t replies = 0;        ///< replies delivered (complete or not)
  std::uint64_t bad_sums = 0;       ///< lines with a wrong sum (status, timestamp, data, parameter)
  std::uint64_t garbage_bytes = 0;  ///< bytes outside any reply, skipped to resynchronise
  std::uint64_t overlong_lines = 0; ///< lines longer than any SCIP line, skipped
  std::uint64_t overlong_replies = 0; ///< replies of more than 512 lines, cut there (and incomplete)
};

/// Streaming parser for the host: feed() bytes as they come (any split), next() the replies.
/// Lines end with LF (a CR before it is dropped); a reply ends with an empty line. Outside a
/// reply, anything that is not a command echo is garbage: skipped and counted, also when glued
/// in front of an echo. Key:value replies (VV, PP, II) sum the bytes before the ';', all
/// other lines every byte before the sum character.
class ReplyParser {
 public:
  void feed(std::string_view bytes);
  std::optional<Reply> next();
  const ParserStats& stats() const { return stats_; }
  /// Forgets a partial line or reply (after a reconnect); counters stay.
  void reset();

 private:
  void on_line(std::string line);
  void finish_reply();

  std::string partial_;
  bool in_reply_ = false;
  bool have_status_ = false;
  Reply current_;
  std::deque<Reply> ready_;
  ParserStats stats_;
};

/// Checks an echo line: a known command code with well-formed parameters and tag. Returns
/// the code, or nullopt.
std::optional<std::string> echo_code(std::string_view line);

/// The key:value pairs of a VV / PP / II reply ("DMIN:20;" -> {"DMIN", "20"}).
Expected<std::map<std::string, std::string>> key_values(const Reply& reply);

/// The sensor's parameters from its PP reply (never assumed: every field is read).
struct DeviceParameters {
  std::string model;     ///< MODL
  int dmin_mm = 0;       ///< DMIN: shortest valid range
  int dmax_mm = 0;       ///< DMAX: longest valid range
  int ares = 0;          ///< ARES: steps per full turn (angular resolution 2 pi / ARES)
  int amin = 0;          ///< AMIN: first measurable step
  int amax = 0;          ///< AMAX: last measurable step
  int afrt = 0;          ///< AFRT: the step straight ahead
  int scan_rpm = 0;      ///< SCAN: motor speed, one line per turn

  double step_rad() const;                 ///< angle between steps
  double angle_rad(int step) const;        ///< step -> angle from the front, counter-clockwise
  double line_period_s() const { return 60.0 / scan_rpm; }
  int steps() const { return amax - amin + 1; }
};
/// Parses and checks a PP reply; the message names the missing or bad key.
Expected<DeviceParameters> parse_parameters(const Reply& reply);

/// One measurement line of an MD/MS/GD/GS reply.
struct ScanData {
  std::uint32_t timestamp_ms = 0;        ///< the sensor's clock (24 bits, wraps after ~4.66 h)
  std::vector<std::uint32_t> values_mm;  ///< one per (clustered) step, start to end
  int remaining_scans = -1;              ///< MD/MS: from the echo; -1 for GD/GS
};
/// Decodes a data reply (status "99" for MD/MS, "00" for GD/GS): the timestamp line, then the
/// data blocks joined and cut into values of `chars` (3 for MD/GD, 2 for MS/GS). Fails on an
/// incomplete reply (a dropped line), a length that is not a multiple of `chars`, or a bad
/// character; the message says which line.
Expected<ScanData> decode_scan(const Reply& reply);

// ---- replies built by the device (the emulator) -------------------------------------------

/// echo LF status sum LF LF: the reply of a command without data (or with an error status).
std::string status_reply(std::string_view echo, std::string_view status);
/// echo LF status sum LF then each key:value line with its sum, then LF.
std::string key_value_reply(std::string_view echo, std::string_view status,
                            std::span<const std::pair<std::string, std::string>> items);
/// A data reply: echo, status ("99" MD/MS, "00" GD/GS), the 4-character timestamp, the values
/// encoded in `chars` characters and cut into 64-byte blocks, each with its sum, then LF.
std::string data_reply(std::string_view echo, std::string_view status, std::uint32_t timestamp_ms,
                       std::span<const std::uint32_t> values, int chars);

}  // namespace vantage::scip
