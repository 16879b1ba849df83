#include "vantage/tools/run_diff.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <variant>

#include <fmt/format.h>

#include "vantage/dds/topics.hpp"
#include "vantage/mcap/mcap.hpp"
#include "vantage/tools/cdr.hpp"

namespace vantage::tools {
namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

template <std::size_t N>
bool same_bits(const std::array<double, N>& a, const std::array<double, N>& b) {
  return std::memcmp(a.data(), b.data(), sizeof a) == 0;
}

// What differs between two trajectories of one iteration ("" when nothing), and the largest joint
// difference over their points.
std::string motion_difference(const RequestedMotion& a, const RequestedMotion& b, double& max_diff) {
  if (a.positions_rad.size() != b.positions_rad.size())
    return fmt::format("the trajectories have {} and {} points", a.positions_rad.size(), b.positions_rad.size());
  std::string first;
  for (std::size_t k = 0; k < a.positions_rad.size(); ++k) {
    for (std::size_t j = 0; j < 6; ++j) {
      const double d = std::abs(a.positions_rad[k][j] - b.positions_rad[k][j]);
      if (std::isfinite(d)) max_diff = std::max(max_diff, d);
      if (first.empty() && !same_bits(a.positions_rad[k][j], b.positions_rad[k][j]))
        first = fmt::format("point {} joint {}: {:.17g} vs {:.17g} rad", k, j + 1, a.positions_rad[k][j], b.positions_rad[k][j]);
    }
    if (first.empty() && !same_bits(a.time_from_start_s[k], b.time_from_start_s[k]))
      first = fmt::format("point {}: time from start {:.17g} vs {:.17g} s", k, a.time_from_start_s[k], b.time_from_start_s[k]);
    if (first.empty() && !same_bits(a.velocities_rad_s[k], b.velocities_rad_s[k]))
      first = fmt::format("point {}: the velocities differ", k);
  }
  return first;
}

}  // namespace

Expected<RecordedRun> read_recorded_run(const std::filesystem::path& file) {
  auto reader = mcap::Reader::open(file);
  if (!reader) return std::unexpected(reader.error());
  const mcap::Reader& r = *reader;
  std::optional<std::uint16_t> scans, trajectories;
  for (const auto& [id, c] : r.channels()) {
    if (c.topic == dds::topics::kScanRequest.name) scans = id;
    if (c.topic == dds::topics::kTrajectory.name) trajectories = id;
  }
  if (!scans)
    return fail(ErrorCode::kInvalidArgument,
                fmt::format("{}: no channel '{}': not the recording of a run", file.string(), dds::topics::kScanRequest.name));
  // The coordinator publishes both; its source timestamps (publish time) order them as it sent
  // them, whatever order they reached the recorder in.
  struct Item {
    std::uint64_t publish_ns, log_ns;
    std::variant<std::uint64_t, RequestedMotion> what;  // a scan request's sequence, or a motion
  };
  std::vector<Item> items;
  std::string failure;
  mcap::ReadOptions options;
  options.channels.insert(*scans);
  if (trajectories) options.channels.insert(*trajectories);
  auto n = r.read_messages(
      [&](const mcap::MessageView& m) {
        const std::uint64_t publish_ns = m.publish_time_ns != 0 ? m.publish_time_ns : m.log_time_ns;
        if (m.channel_id == *scans) {
          auto request = from_cdr<msg::ScanRequest>(m.data);
          if (!request) {
            failure = fmt::format("{}: scan request (log time {} ns, chunk at offset {}): {}", file.string(), m.log_time_ns,
                                  m.chunk_offset, request.error().message);
            return false;
          }
          items.push_back({publish_ns, m.log_time_ns, request->header().scan_sequence()});
          return true;
        }
        auto t = from_cdr<msg::JointTrajectory>(m.data);
        if (!t) {
          failure = fmt::format("{}: trajectory (log time {} ns, chunk at offset {}): {}", file.string(), m.log_time_ns,
                                m.chunk_offset, t.error().message);
          return false;
        }
        RequestedMotion motion;
        for (const auto& p : t->points()) {
          motion.positions_rad.push_back(p.positions_rad());
          motion.velocities_rad_s.push_back(p.velocities_rad_s());
          motion.time_from_start_s.push_back(p.time_from_start_s());
        }
        items.push_back({publish_ns, m.log_time_ns, std::move(motion)});
        return true;
      },
      options);
  if (!n) return std::unexpected(n.error());
  if (!failure.empty()) return fail(ErrorCode::kInvalidArgument, failure);
  std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
    return a.publish_ns != b.publish_ns ? a.publish_ns < b.publish_ns : a.log_ns < b.log_ns;
  });
  RecordedRun run;
  std::uint64_t iteration = 0;
  for (auto& item : items) {
    if (const auto* sequence = std::get_if<std::uint64_t>(&item.what)) {
      iteration = *sequence;
      run.iterations = std::max(run.iterations, iteration);
      continue;
    }
    if (iteration == 0)
      return fail(ErrorCode::kInvalidArgument,
                  fmt::format("{}: a trajectory sent before any scan request (publish time {} ns)", file.string(), item.publish_ns));
    run.motions[iteration].push_back(std::move(std::get<RequestedMotion>(item.what)));
  }
  return run;
}

Divergence compare_runs(const RecordedRun& a, const RecordedRun& b) {
  Divergence d;
  d.iterations_a = a.iterations;
  d.iterations_b = b.iterations;
  static const std::vector<RequestedMotion> kNone;
  const auto motions_of = [](const RecordedRun& r, std::uint64_t k) -> const std::vector<RequestedMotion>& {
    const auto it = r.motions.find(k);
    return it == r.motions.end() ? kNone : it->second;
  };
  const std::uint64_t common = std::min(a.iterations, b.iterations);
  for (std::uint64_t k = 1; k <= common; ++k) {
    const auto& ma = motions_of(a, k);
    const auto& mb = motions_of(b, k);
    std::string why;
    if (ma.size() != mb.size()) {
      why = ma.empty()   ? "B moved, A did not"
            : mb.empty() ? "A moved, B did not"
                         : fmt::format("A sent {} trajectories, B {}", ma.size(), mb.size());
    }
    for (std::size_t i = 0; why.empty() && i < ma.size(); ++i) {
      why = motion_difference(ma[i], mb[i], d.max_joint_difference_rad);
      if (!why.empty() && ma.size() > 1) why = fmt::format("trajectory {} of the iteration: {}", i + 1, why);
    }
    if (!why.empty()) {
      d.same = false;
      d.iteration = k;
      d.reason = std::move(why);
      if (ma.size() != mb.size()) d.max_joint_difference_rad = 0.0;
      return d;
    }
  }
  if (a.iterations != b.iterations) {
    d.same = false;
    d.iteration = common + 1;
    d.reason = fmt::format("the same for the {} iterations both have; {} has {} iterations, {} only {}", common,
                           a.iterations > b.iterations ? "A" : "B", std::max(a.iterations, b.iterations),
                           a.iterations > b.iterations ? "B" : "A", common);
  }
  return d;
}

}  // namespace vantage::tools
