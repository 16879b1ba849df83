// The divergence check (vantage_mcap diff) on recordings written here: scan requests and
// trajectories in the coordinator's order, one motion changed, one iteration without a motion,
// a shorter run, messages that reached the recorder out of order, bad input.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <optional>
#include <vector>

#include "vantage/dds/topics.hpp"
#include "vantage/idl/schemas.hpp"
#include "vantage/mcap/mcap.hpp"
#include "vantage/tools/cdr.hpp"
#include "vantage/tools/run_diff.hpp"

namespace vantage::tools {
namespace {

namespace fs = std::filesystem;

// One iteration of a run: its scan request, then (when it moved) a trajectory.
struct Iteration {
  std::optional<std::vector<std::array<double, 6>>> motion;  // waypoints, 1 s apart
};

msg::JointTrajectory trajectory(const std::vector<std::array<double, 6>>& points) {
  msg::JointTrajectory t;
  t.header().run_id("a run");
  t.request_id(99);
  for (std::size_t k = 0; k < points.size(); ++k) {
    msg::TrajectoryPoint p;
    p.positions_rad(points[k]);
    p.time_from_start_s(static_cast<double>(k));
    t.points().push_back(p);
  }
  return t;
}

// Writes `run` as a recording; `swap_log_times` gives each trajectory a log time before its scan
// request's (as if the recorder had received them the other way round): the publish times decide.
fs::path write_run(const std::string& name, const std::vector<Iteration>& run, bool swap_log_times = false,
                   const std::string& stamp = "A") {
  const fs::path path = fs::temp_directory_path() / ("run_diff_" + std::to_string(::getpid()) + "_" + name + ".mcap");
  auto writer = mcap::Writer::open(path);
  EXPECT_TRUE(writer) << writer.error().describe();
  const auto schema = [&](const char* type) {
    const std::string text = idl::schema_idl(type);
    return writer->add_schema(type, "omgidl", std::as_bytes(std::span(text.data(), text.size())));
  };
  const auto scans = writer->add_channel(schema("vantage::msg::ScanRequest"), dds::topics::kScanRequest.name, "cdr");
  const auto motions = writer->add_channel(schema("vantage::msg::JointTrajectory"), dds::topics::kTrajectory.name, "cdr");
  std::uint64_t t = 1'000'000'000;
  std::uint32_t seq = 0;
  for (std::size_t i = 0; i < run.size(); ++i) {
    msg::ScanRequest request;
    request.header().run_id(stamp);  // differs between runs: not compared
    request.header().scan_sequence(i + 1);
    request.request_id(10 * i + 1);
    const std::uint64_t scan_at = t += 1'000'000;
    const std::uint64_t motion_at = t += 1'000'000;
    EXPECT_TRUE(writer->write(scans, seq++, swap_log_times ? motion_at : scan_at, scan_at, to_cdr(request)));
    if (run[i].motion) {
      EXPECT_TRUE(writer->write(motions, seq++, swap_log_times ? scan_at : motion_at, motion_at, to_cdr(trajectory(*run[i].motion))));
    }
  }
  EXPECT_TRUE(writer->close());
  return path;
}

std::vector<Iteration> five_iterations() {
  std::vector<Iteration> run;
  for (int i = 0; i < 5; ++i) {
    std::vector<std::array<double, 6>> points;
    for (int k = 0; k < 3; ++k) points.push_back({0.1 * i, 0.2 * k, -0.3, 0.4, 0.5 + 0.01 * i * k, -0.6});
    run.push_back({points});
  }
  run[2].motion.reset();  // iteration 3 found no path: no trajectory
  return run;
}

Divergence diff_files(const fs::path& a, const fs::path& b) {
  auto ra = read_recorded_run(a);
  auto rb = read_recorded_run(b);
  EXPECT_TRUE(ra) << ra.error().describe();
  EXPECT_TRUE(rb) << rb.error().describe();
  return ra && rb ? compare_runs(*ra, *rb) : Divergence{};
}

TEST(RunDiff, ReadsIterationsAndTheirMotions) {
  const auto run = read_recorded_run(write_run("read", five_iterations()));
  ASSERT_TRUE(run) << run.error().describe();
  EXPECT_EQ(run->iterations, 5u);
  EXPECT_EQ(run->motions.size(), 4u);
  EXPECT_FALSE(run->motions.contains(3));
  ASSERT_EQ(run->motions.at(2).size(), 1u);
  EXPECT_EQ(run->motions.at(2)[0].positions_rad.size(), 3u);
  EXPECT_EQ(run->motions.at(2)[0].positions_rad[1][1], 0.2);
}

TEST(RunDiff, TheSameRunIsTheSameWhateverItsIdsAndArrivalOrder) {
  const auto d = diff_files(write_run("same_a", five_iterations()), write_run("same_b", five_iterations(), true, "B"));
  EXPECT_TRUE(d.same) << d.reason;
  EXPECT_EQ(d.iteration, 0u);
  EXPECT_EQ(d.iterations_a, 5u);
  EXPECT_EQ(d.iterations_b, 5u);
}

TEST(RunDiff, NamesTheFirstIterationWhoseMotionDiffers) {
  auto changed = five_iterations();
  (*changed[3].motion)[2][4] = std::nextafter((*changed[3].motion)[2][4], 10.0);  // one ulp, iteration 4
  (*changed[4].motion)[0][0] += 0.5;                                             // and later ones
  const auto d = diff_files(write_run("ulp_a", five_iterations()), write_run("ulp_b", changed));
  EXPECT_FALSE(d.same);
  EXPECT_EQ(d.iteration, 4u);
  EXPECT_NE(d.reason.find("point 2 joint 5"), std::string::npos) << d.reason;
  EXPECT_GT(d.max_joint_difference_rad, 0.0);
  EXPECT_LT(d.max_joint_difference_rad, 1e-12);
}

TEST(RunDiff, AMotionInOneRunOnlyAndAShorterRunDiverge) {
  auto moved = five_iterations();
  moved[2].motion = std::vector<std::array<double, 6>>{{0, 0, 0, 0, 0, 0}, {0.1, 0, 0, 0, 0, 0}};
  auto d = diff_files(write_run("nomove_a", five_iterations()), write_run("nomove_b", moved));
  EXPECT_FALSE(d.same);
  EXPECT_EQ(d.iteration, 3u);
  EXPECT_EQ(d.reason, "B moved, A did not");

  auto shorter = five_iterations();
  shorter.pop_back();
  d = diff_files(write_run("long", five_iterations()), write_run("short", shorter));
  EXPECT_FALSE(d.same);
  EXPECT_EQ(d.iteration, 5u);
  EXPECT_EQ(d.iterations_b, 4u);
  EXPECT_NE(d.reason.find("the same for the 4 iterations both have"), std::string::npos) << d.reason;
}

TEST(RunDiff, ARecordingThatIsNotARunIsRefusedWithItsName) {
  const fs::path path = fs::temp_directory_path() / ("run_diff_" + std::to_string(::getpid()) + "_empty.mcap");
  {
    auto writer = mcap::Writer::open(path);
    ASSERT_TRUE(writer);
    ASSERT_TRUE(writer->close());
  }
  const auto r = read_recorded_run(path);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(path.string()), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("vantage/sensor/scan_request"), std::string::npos) << r.error().message;
  EXPECT_FALSE(read_recorded_run(fs::temp_directory_path() / "no_such_recording.mcap"));
}

}  // namespace
}  // namespace vantage::tools
