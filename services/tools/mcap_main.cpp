// vantage_mcap: inspect and check MCAP recordings.
//
//   vantage_mcap info FILE                         what the file holds (like `mcap info`)
//   vantage_mcap cat FILE [--topic T]... [--limit N] [--full] [--allow-schema-mismatch]
//                                                  each message as one JSON line, decoded with this
//                                                  build's generated types
//   vantage_mcap verify FILE                       every record, CRC and index; exit 1 on the first problem
//   vantage_mcap diff A B [--json]                 the first iteration whose requested motion (the
//                                                  JointTrajectory sent) differs between two runs' recordings
//   vantage_mcap foxglove FILE [-o OUT] [--scene S] adds Foxglove's 3D channels (foxglove/...) computed from
//                                                  the raw topics; without -o, FILE is rewritten in place
//
// Exit codes: 0 done (diff: the same); 1 bad input (the message names the offset and the reason)
// or, for verify, a truncated file; 2 bad usage; 3 (diff) the runs diverge. A truncated file is read up to its last complete chunk: info and cat
// say how many messages were recovered and what was lost (on stderr), and exit 0.

#include <ctime>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "vantage/core/process.hpp"
#include "vantage/idl/schemas.hpp"
#include "vantage/mcap/mcap.hpp"
#include "vantage/tools/foxglove.hpp"
#include "vantage/tools/msg_json.hpp"
#include "vantage/tools/run_diff.hpp"

namespace {

namespace mcap = vantage::mcap;

std::string bytes_text(std::uint64_t n) {
  if (n < 1024) return fmt::format("{} B", n);
  if (n < 1024 * 1024) return fmt::format("{:.1f} KiB", n / 1024.0);
  if (n < 1024ull * 1024 * 1024) return fmt::format("{:.1f} MiB", n / (1024.0 * 1024));
  return fmt::format("{:.2f} GiB", n / (1024.0 * 1024 * 1024));
}

/// ns since the Unix epoch as UTC ISO 8601 with nanoseconds (and the raw seconds).
std::string time_text(std::uint64_t ns) {
  const std::time_t s = static_cast<std::time_t>(ns / 1'000'000'000);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return fmt::format("{}.{:09d}Z ({}.{:09d})", buf, ns % 1'000'000'000, ns / 1'000'000'000, ns % 1'000'000'000);
}

/// What a truncated file lost, for stderr.
void report_truncation(const std::string& file, const mcap::Reader& r) {
  const auto& i = r.info();
  if (!i.truncated) return;
  std::string lost = fmt::format("{} bytes from offset {}", i.lost_bytes, i.valid_end);
  if (i.lost_record_opcode) {
    lost += fmt::format(" (an incomplete {} record", mcap::opcode_name(*i.lost_record_opcode));
    if (i.lost_chunk_start_ns) {
      lost += fmt::format(" with messages logged from {} to {} ns", *i.lost_chunk_start_ns, *i.lost_chunk_end_ns);
    }
    lost += ")";
  }
  std::fprintf(stderr,
               "warning: %s is truncated (no footer: the recorder was killed, or the power cut): %s\n"
               "warning: recovered %llu complete messages in %u chunks; lost %s\n",
               file.c_str(), i.reason.c_str(),
               static_cast<unsigned long long>(r.statistics().message_count), r.statistics().chunk_count,
               lost.c_str());
}

int info(const std::string& file) {
  auto reader = mcap::Reader::open(file);
  if (!reader) {
    std::fprintf(stderr, "error: %s\n", reader.error().message.c_str());
    return 1;
  }
  const mcap::Reader& r = *reader;
  const mcap::Statistics& s = r.statistics();
  const double duration_s = s.message_count > 0 ? (s.message_end_time_ns - s.message_start_time_ns) * 1e-9 : 0.0;
  fmt::print("file:        {} ({})\n", file, bytes_text(r.info().file_size));
  fmt::print("read:        {}\n", r.info().indexed ? "from the summary and its indexes"
                                  : r.info().truncated ? "scanned (no footer: truncated)"
                                                       : "scanned (no summary)");
  fmt::print("library:     {}\n", r.header().library);
  fmt::print("profile:     {}\n", r.header().profile.empty() ? "(none)" : r.header().profile);
  fmt::print("messages:    {}\n", s.message_count);
  fmt::print("duration:    {:.9f} s\n", duration_s);
  if (s.message_count > 0) {
    fmt::print("start:       {}\n", time_text(s.message_start_time_ns));
    fmt::print("end:         {}\n", time_text(s.message_end_time_ns));
  }
  // Chunks by compression: count, compressed and uncompressed bytes.
  std::map<std::string, std::array<std::uint64_t, 3>> by_compression;
  std::uint64_t largest = 0;
  for (const auto& c : r.chunk_indexes()) {
    auto& v = by_compression[c.compression.empty() ? "none" : c.compression];
    ++v[0];
    v[1] += c.compressed_size;
    v[2] += c.uncompressed_size;
    largest = std::max(largest, c.uncompressed_size);
  }
  fmt::print("chunks:      {}{}\n", r.chunk_indexes().size(),
             r.chunk_indexes().empty() ? "" : fmt::format(" (largest {} uncompressed)", bytes_text(largest)));
  for (const auto& [name, v] : by_compression) {
    fmt::print("  {:<6} {} chunks: {} -> {} ({:.1f} % of uncompressed)\n", name, v[0], bytes_text(v[2]),
               bytes_text(v[1]), v[2] ? 100.0 * v[1] / v[2] : 0.0);
  }
  fmt::print("channels:    {}\n", r.channels().size());
  std::size_t width = 0;
  for (const auto& [id, c] : r.channels()) width = std::max(width, c.topic.size());
  for (const auto& [id, c] : r.channels()) {
    const auto it = s.channel_message_counts.find(id);
    const std::uint64_t n = it == s.channel_message_counts.end() ? 0 : it->second;
    const auto schema = r.schemas().find(c.schema_id);
    const std::string schema_text =
        schema == r.schemas().end() ? "(no schema)"
                                    : fmt::format("{} [{}]", schema->second.name, schema->second.encoding);
    const std::string rate = duration_s > 0 ? fmt::format("{:8.2f} Hz", n / duration_s) : std::string(11, ' ');
    fmt::print("  ({:>3}) {:<{}}  {:>8} msgs {}  {}  {}\n", id, c.topic, width, n, rate, schema_text, c.message_encoding);
  }
  fmt::print("attachments: {}\n", r.attachment_indexes().size());
  for (const auto& a : r.attachment_indexes()) {
    fmt::print("  {}  {}  {}\n", a.name, a.media_type.empty() ? "(no media type)" : a.media_type, bytes_text(a.data_size));
  }
  fmt::print("metadata:    {}\n", r.metadata_indexes().size());
  auto metadata = r.read_all_metadata();
  if (!metadata) {
    std::fprintf(stderr, "error: %s\n", metadata.error().message.c_str());
    return 1;
  }
  for (const auto& m : *metadata) {
    std::string kv;
    for (const auto& [k, v] : m.metadata) kv += fmt::format("{}{}={}", kv.empty() ? "" : ", ", k, v);
    fmt::print("  {}: {}\n", m.name, kv);
  }
  report_truncation(file, r);
  return 0;
}

/// The first line where two texts differ, for a schema mismatch message.
std::string first_difference(const std::string& a, const std::string& b) {
  std::size_t line = 1;
  std::size_t i = 0;
  while (i < a.size() && i < b.size() && a[i] == b[i]) line += a[i++] == '\n';
  auto line_of = [](const std::string& s, std::size_t at) {
    const std::size_t start = s.rfind('\n', at == 0 ? 0 : at - 1);
    const std::size_t from = start == std::string::npos ? 0 : start + 1;
    return s.substr(from, s.find('\n', from) - from);
  };
  return fmt::format("line {}: the file has '{}', this build '{}'", line, line_of(a, i), line_of(b, i));
}

int cat(const std::string& file, const std::vector<std::string>& topics, std::uint64_t limit, bool full,
        bool allow_mismatch) {
  auto reader = mcap::Reader::open(file);
  if (!reader) {
    std::fprintf(stderr, "error: %s\n", reader.error().message.c_str());
    return 1;
  }
  const mcap::Reader& r = *reader;
  mcap::ReadOptions options;
  std::set<std::string> missing(topics.begin(), topics.end());
  std::vector<std::string> skipped;
  for (const auto& [id, c] : r.channels()) {
    if (!topics.empty() && !missing.contains(c.topic)) continue;
    missing.erase(c.topic);
    const auto schema = r.schemas().find(c.schema_id);
    if (topics.empty() && schema != r.schemas().end() && !vantage::tools::is_message_type(schema->second.name)) {
      skipped.push_back(c.topic);  // e.g. the foxglove/ channels: not this build's types
      continue;
    }
    options.channels.insert(id);
  }
  if (!skipped.empty()) {
    std::string list;
    for (const auto& t : skipped) list += (list.empty() ? "" : ", ") + t;
    std::fprintf(stderr, "note: %s: %zu channels of other than Vantage types are not printed: %s\n", file.c_str(),
                 skipped.size(), list.c_str());
  }
  if (!missing.empty()) {
    std::string known;
    for (const auto& [id, c] : r.channels()) known += (known.empty() ? "" : ", ") + c.topic;
    std::fprintf(stderr, "error: %s: no channel with topic '%s' (the file has: %s)\n", file.c_str(),
                 missing.begin()->c_str(), known.c_str());
    return 1;
  }
  // Refuse before printing anything: every selected channel must be a CDR message of a type this
  // build knows, with the IDL this build has.
  for (std::uint16_t id : options.channels) {
    const mcap::Channel& c = r.channels().at(id);
    const auto schema = r.schemas().find(c.schema_id);
    if (schema == r.schemas().end()) {
      std::fprintf(stderr, "error: %s: channel %u ('%s') has no schema: cannot decode\n", file.c_str(), id, c.topic.c_str());
      return 1;
    }
    const mcap::Schema& sc = schema->second;
    if (c.message_encoding != "cdr" || sc.encoding != vantage::idl::kSchemaEncoding) {
      std::fprintf(stderr, "error: %s: channel '%s': message encoding '%s', schema encoding '%s' (this tool decodes cdr with omgidl schemas)\n",
                   file.c_str(), c.topic.c_str(), c.message_encoding.c_str(), sc.encoding.c_str());
      return 1;
    }
    if (!vantage::tools::is_message_type(sc.name)) {
      std::fprintf(stderr, "error: %s: channel '%s' has schema '%s', not a Vantage message type of this build\n",
                   file.c_str(), c.topic.c_str(), sc.name.c_str());
      return 1;
    }
    const std::string stored(reinterpret_cast<const char*>(sc.data.data()), sc.data.size());
    const std::string ours = vantage::idl::schema_idl(sc.name);
    if (stored != ours && !allow_mismatch) {
      std::fprintf(stderr, "error: %s: the schema of '%s' (%s, schema id %u) differs from this build's IDL: %s "
                   "(--allow-schema-mismatch decodes anyway)\n",
                   file.c_str(), c.topic.c_str(), sc.name.c_str(), sc.id, first_difference(stored, ours).c_str());
      return 1;
    }
  }
  vantage::tools::JsonOptions json_options;
  json_options.full = full;
  std::string failure;
  std::uint64_t printed = 0;
  auto n = r.read_messages(
      [&](const mcap::MessageView& m) {
        const mcap::Channel& c = r.channels().at(m.channel_id);
        const std::string& type = r.schemas().at(c.schema_id).name;
        auto decoded = vantage::tools::cdr_to_json(type, m.data, json_options);
        if (!decoded) {
          failure = fmt::format("{}: message {} on '{}' (log time {} ns, in the chunk at offset {}): {}", file, printed,
                                c.topic, m.log_time_ns, m.chunk_offset, decoded.error().message);
          return false;
        }
        nlohmann::ordered_json line = {{"topic", c.topic},
                               {"sequence", m.sequence},
                               {"log_time_ns", m.log_time_ns},
                               {"publish_time_ns", m.publish_time_ns},
                               {"message", std::move(*decoded)}};
        std::fputs(line.dump().c_str(), stdout);
        std::fputc('\n', stdout);
        ++printed;
        return limit == 0 || printed < limit;
      },
      options);
  std::fflush(stdout);
  if (!n) {
    std::fprintf(stderr, "error: %s\n", n.error().message.c_str());
    return 1;
  }
  if (!failure.empty()) {
    std::fprintf(stderr, "error: %s\n", failure.c_str());
    return 1;
  }
  report_truncation(file, r);
  return 0;
}

int verify_file(const std::string& file) {
  mcap::VerifyOptions options;
  options.allow_truncated = true;
  auto report = mcap::verify(file, options);
  if (!report) {
    std::fprintf(stderr, "error: %s\n", report.error().message.c_str());
    return 1;
  }
  std::string records;
  for (const auto& [op, n] : report->records_by_opcode) {
    records += fmt::format("{}{} {}", records.empty() ? "" : ", ", n, mcap::opcode_name(op));
  }
  if (report->truncated) {
    std::fprintf(stderr, "error: %s: %s\n", file.c_str(), report->truncation_reason.c_str());
    std::fprintf(stderr, "error: %llu bytes lost after offset %llu; the records before it are valid (%s)\n",
                 static_cast<unsigned long long>(report->file_size - report->valid_end),
                 static_cast<unsigned long long>(report->valid_end), records.c_str());
    return 1;
  }
  fmt::print("{}: OK: {} messages in {} chunks, every CRC, length and index checked{}\n", file, report->messages,
             report->chunks, report->has_summary ? "" : " (the file has no summary)");
  fmt::print("records: {}\n", records);
  return 0;
}

int foxglove(const std::string& file, const std::string& out, const std::string& scene, const std::string& compression,
             int brick) {
  namespace fox = vantage::tools::foxglove;
  fox::ConvertOptions options;
  options.brick_voxels = brick;
  if (!scene.empty()) options.scene_file = scene;
  const auto c = mcap::parse_compression(compression == "none" ? "" : compression);
  if (!c) {
    std::fprintf(stderr, "error: --compression %s: expected zstd, lz4 or none\n", compression.c_str());
    return 2;
  }
  options.compression = *c;
  auto summary = out.empty() ? fox::convert_in_place(file, options) : fox::convert(file, out, options);
  if (!summary) {
    std::fprintf(stderr, "error: %s\n", summary.error().message.c_str());
    return 1;
  }
  for (const auto& w : summary->warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  std::string written;
  for (const auto& [topic, n] : summary->written) written += fmt::format("{}{} {}", written.empty() ? "" : ", ", n, topic);
  fmt::print("{}: {} raw messages kept; added {} (arm: {}; model {} points; map {} occupied voxels){}\n",
             out.empty() ? file : out, summary->input_messages, written, summary->arm, summary->model_points,
             summary->occupied_voxels,
             summary->replaced_channels ? fmt::format("; {} earlier foxglove/ channels replaced", summary->replaced_channels)
                                        : std::string());
  return 0;
}

constexpr int kDiverging = 3;

int diff(const std::string& file_a, const std::string& file_b, bool as_json) {
  auto a = vantage::tools::read_recorded_run(file_a);
  if (!a) {
    std::fprintf(stderr, "error: %s\n", a.error().message.c_str());
    return 1;
  }
  auto b = vantage::tools::read_recorded_run(file_b);
  if (!b) {
    std::fprintf(stderr, "error: %s\n", b.error().message.c_str());
    return 1;
  }
  const vantage::tools::Divergence d = vantage::tools::compare_runs(*a, *b);
  if (as_json) {
    const nlohmann::ordered_json j = {{"same", d.same},
                                      {"compared", "JointTrajectory"},
                                      {"iteration", d.iteration},
                                      {"iterations_a", d.iterations_a},
                                      {"iterations_b", d.iterations_b},
                                      {"reason", d.reason},
                                      {"max_joint_difference_rad", d.max_joint_difference_rad}};
    fmt::print("{}\n", j.dump());
  } else if (d.same) {
    fmt::print("same: the {} iterations request the same motions (every JointTrajectory sent, bit for bit)\n",
               d.iterations_a);
  } else {
    fmt::print("diverging at iteration {}: its requested motion (the JointTrajectory sent) differs: {}{}\n", d.iteration,
               d.reason,
               d.max_joint_difference_rad > 0.0 ? fmt::format(" (at most {:.3g} rad apart)", d.max_joint_difference_rad) : "");
    fmt::print("A: {} ({} iterations), B: {} ({} iterations)\n", file_a, d.iterations_a, file_b, d.iterations_b);
  }
  return d.same ? 0 : kDiverging;
}

}  // namespace

namespace {

int run_tool(int argc, char** argv) {
  CLI::App app{"Inspect, check, compare and convert MCAP recordings (info, cat, verify, diff, foxglove)"};
  app.require_subcommand(1);
  std::string file;
  auto* info_cmd = app.add_subcommand("info", "what the file holds: channels, counts, rates, chunks, attachments, metadata");
  info_cmd->add_option("file", file, "MCAP file")->required();
  auto* cat_cmd = app.add_subcommand("cat", "each message as one JSON line, in log-time order");
  std::vector<std::string> topics;
  std::uint64_t limit = 0;
  bool full = false;
  bool allow_mismatch = false;
  cat_cmd->add_option("file", file, "MCAP file")->required();
  cat_cmd->add_option("--topic", topics, "only these topics (repeatable; default: all)");
  cat_cmd->add_option("--limit", limit, "stop after N messages (0: all)");
  cat_cmd->add_flag("--full", full, "print long arrays in full (default: their length and first values)");
  cat_cmd->add_flag("--allow-schema-mismatch", allow_mismatch,
                    "decode even when the file's IDL differs from this build's (the layout may not match)");
  auto* verify_cmd = app.add_subcommand("verify", "stream the whole file and check every record, CRC and index");
  verify_cmd->add_option("file", file, "MCAP file")->required();
  auto* diff_cmd = app.add_subcommand(
      "diff", "the first iteration whose requested motion (the JointTrajectory sent) differs between two runs' recordings; "
              "exit 0 the same, 3 diverging");
  std::string file_b;
  bool as_json = false;
  diff_cmd->add_option("a", file, "MCAP recording of a run")->required();
  diff_cmd->add_option("b", file_b, "MCAP recording of another run")->required();
  diff_cmd->add_flag("--json", as_json, "one JSON object instead of text");
  auto* fox_cmd = app.add_subcommand(
      "foxglove", "add Foxglove's 3D channels (robot transforms and links, registered scans, model, map voxels, view "
                  "candidates) computed from the raw topics; in place unless -o is given");
  std::string fox_out;
  std::string fox_scene;
  std::string fox_compression = "zstd";
  fox_cmd->add_option("file", file, "MCAP recording of a run")->required();
  fox_cmd->add_option("-o,--out", fox_out, "write here instead of rewriting FILE");
  fox_cmd->add_option("--scene", fox_scene, "scene file whose arm gives the link frames (default: the run metadata's scene_file)");
  fox_cmd->add_option("--compression", fox_compression, "chunk compression of the output: zstd, lz4, none");
  int fox_brick = 8;
  fox_cmd->add_option("--map-brick", fox_brick, "map voxels per SceneEntity edge (an entity is re-sent when its occupied voxels change)")
      ->check(CLI::Range(1, 64));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // --help is not an error
  }

  if (info_cmd->parsed()) return info(file);
  if (cat_cmd->parsed()) return cat(file, topics, limit, full, allow_mismatch);
  if (diff_cmd->parsed()) return diff(file, file_b, as_json);
  if (fox_cmd->parsed()) return foxglove(file, fox_out, fox_scene, fox_compression, fox_brick);
  return verify_file(file);
}

}  // namespace

// The one catch ladder (docs/contracts.md, "Exit codes"): nothing this process throws ends in std::terminate.
int main(int argc, char** argv) {
  return vantage::run_main("mcap", [&] { return run_tool(argc, argv); });
}
