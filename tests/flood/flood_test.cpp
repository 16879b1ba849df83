// Floods (label flood): a test participant on loopback floods one real service process with what
// an outside peer could send, and checks the bounds of docs/bounds.md hold: the service's
// resident memory (VmRSS of /proc/<pid>/status) grows less than a stated bound, the excess is
// dropped and counted (the service's ServiceStatus.rejected_count and its log), and afterwards
// the service still answers a legitimate request. Each flood is bounded in count and waits.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "support/child_process.hpp"
#include "support/test_images.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/geometry/geometry.hpp"

namespace vantage::dds {
namespace {

using namespace std::chrono_literals;
using testing::ChildProcess;
using Clock = std::chrono::steady_clock;

const std::string kBin = VANTAGE_BIN_DIR;

/// Resident set of a process in MiB (VmRSS), or -1 when it cannot be read.
double rss_mib(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      double kb = 0;
      in >> kb;
      return kb / 1024.0;
    }
    in.ignore(4096, '\n');
  }
  return -1.0;
}

/// A service process on this test's domain, with a client participant beside it that reads its
/// status.
struct Service {
  int domain = test_domain_id();
  std::unique_ptr<ChildProcess> process;
  Participant client{ParticipantOptions{}.with_name("flood").with_domain(domain)};
  Reader<msg::ServiceStatus> statuses = client.reader(topics::kStatus);
  std::optional<msg::ServiceStatus> last;

  Service(const std::string& executable, std::vector<std::string> args) {
    args.insert(args.end(), {"--domain", std::to_string(domain)});
    process = std::make_unique<ChildProcess>(kBin + "/" + executable, args);
  }
  ~Service() {
    process->signal(SIGTERM);
    process->wait(10s);
  }
  /// The latest status of `name` after at most `timeout` in which `done` holds, else the last seen.
  template <typename Done>
  std::optional<msg::ServiceStatus> status_until(const std::string& name, Done done, std::chrono::seconds timeout) {
    for (auto deadline = Clock::now() + timeout; Clock::now() < deadline;) {
      if (auto s = statuses.wait_take(200ms); s && s->service().to_string() == name) {
        last = *s;
        if (done(*s)) return last;
      }
    }
    return last;
  }
};

msg::PlanRequest plan_request(std::uint64_t id, std::uint64_t map_version, std::size_t goals) {
  msg::PlanRequest r;
  r.header(make_header("flood", 1, "world"));
  r.request_id(id);
  r.mode(msg::kPlanToViews);
  r.map_version(map_version);
  r.time_budget_s(0.2);
  r.start_rad({0.2, -0.6, 0.8, 1.5, -1.4, -2.3});
  for (std::size_t i = 0; i < goals; ++i) {
    msg::PlanGoal g;
    g.T_world_sensor(to_msg(geometry::from_xyz_rpy({0.3 + 0.001 * static_cast<double>(i % 100), 0.0, 0.5},
                                                   {std::numbers::pi, 0.0, 0.0})));
    g.roll_free(true);
    r.goals().push_back(g);
  }
  return r;
}

// A participant sends 2,000 plan requests with unique ids, each with 256 goals (~16 KB: 32 MB in
// all), for a map version that never comes. The motion service keeps 32 waiting
// (max_pending_requests) and refuses the rest at once; its memory grows by less than 32 MB; a
// legitimate request is then answered.
TEST(Flood, MotionRefusesPlanRequestsBeyondItsBoundAndStillPlans) {
  Service motion("vantage_motion", {"--scene", "bunny", "--samples", "300"});
  auto requests = motion.client.writer(topics::kPlanRequest);
  auto results = motion.client.reader(topics::kPlanResult);
  ASSERT_TRUE(requests.wait_for_matched(1, 60s)) << motion.process->output();
  ASSERT_TRUE(results.wait_for_matched(1, 60s));
  ASSERT_TRUE(motion.status_until("motion", [](const auto& s) { return s.state() == msg::kStateReady; }, 60s))
      << motion.process->output();

  // Warm up with one legitimate request, so the baseline holds what planning allocates.
  ASSERT_TRUE(requests.write(plan_request(1, 0, 1)));
  ASSERT_TRUE(results.wait_take(30s)) << motion.process->output();
  const double before = rss_mib(motion.process->pid());
  ASSERT_GT(before, 0.0);

  constexpr int kFlood = 2000;
  const auto flood_start = Clock::now();
  for (int i = 0; i < kFlood; ++i) {
    ASSERT_TRUE(requests.write(plan_request(1000 + i, 1'000'000, msg::kMaxPlanGoals)));
    // Every 16 (the command role's history), wait for them to be acknowledged: none is lost.
    if (i % 16 == 15) {
      ASSERT_TRUE(requests.wait_for_acknowledgments(10s));
    }
  }
  ASSERT_TRUE(requests.wait_for_acknowledgments(10s));
  const double flood_s = std::chrono::duration<double>(Clock::now() - flood_start).count();
  const double after = rss_mib(motion.process->pid());
  std::printf("motion: RSS %.1f MiB before, %.1f MiB after %d requests of 256 goals (%.1f s)\n", before, after, kFlood,
              flood_s);
  EXPECT_LT(after - before, 32.0) << "the flood's requests are kept";

  // Refused ones are counted at once. At least 32 were admitted (more if the flood outlasted the
  // 10 s the first ones wait); the rest are refused, but for those the service's reader history
  // (command role: KEEP_LAST 16) replaced before its thread took them (41 of 2,000 in a run here).
  std::uint64_t rejected = 0;
  motion.status_until("motion", [&](const auto& s) {
    rejected = s.rejected_count();
    return false;  // the latest count after the replies are out
  }, 5s);
  EXPECT_LE(rejected, static_cast<std::uint64_t>(kFlood - 32));
  EXPECT_GE(rejected, static_cast<std::uint64_t>(kFlood * 3 / 4));
  EXPECT_NE(motion.process->output().find("refused (1 so far)"), std::string::npos);
  // Not one line per refusal: the log says 1..10, 100, 1000.
  EXPECT_EQ(motion.process->output().find("refused (11 so far)"), std::string::npos);

  // A legitimate request (map version 0, held) is answered once the admitted ones expire.
  ASSERT_TRUE(requests.write(plan_request(5, 0, 1)));
  bool answered = false;
  for (auto deadline = Clock::now() + 40s; !answered && Clock::now() < deadline;) {
    if (auto r = results.wait_take(500ms); r && r->request_id() == 5) answered = true;
  }
  EXPECT_TRUE(answered) << motion.process->output().substr(0, 4000);
}


// 64 valid 256 x 256 range images, each of another field of view, then 8 of 600 x 600 pixels
// (above the IDL's 131,072). Registration builds a ray table (~1.1 MB) per sensor geometry and
// keeps at most 4 (kMaxRayTables); the oversized images are rejected by validation and counted.
// Its memory grows by less than 24 MB (64 tables would be ~70 MB) and it registers a scan after.
TEST(Flood, RegistrationBoundsItsRayTablesAndRejectsOversizedImages) {
  const auto out = std::filesystem::temp_directory_path() / ("vantage_flood_registration_" + std::to_string(::getpid()));
  std::filesystem::remove_all(out);
  Service registration("vantage_registration", {"--scene", "bunny", "--out", out.string()});
  auto images = registration.client.writer(topics::kRangeImage);
  auto registered = registration.client.reader(topics::kRegisteredScan);
  ASSERT_TRUE(images.wait_for_matched(1, 60s)) << registration.process->output();
  ASSERT_TRUE(registered.wait_for_matched(1, 60s));
  ASSERT_TRUE(registration.status_until("registration", [](const auto& s) { return s.state() == msg::kStateReady; }, 60s))
      << registration.process->output();
  const auto wait_registered = [&](std::uint64_t sequence) {
    for (auto deadline = Clock::now() + 60s; Clock::now() < deadline;) {
      if (auto r = registered.wait_take(500ms); r && r->header().scan_sequence() == sequence) return true;
    }
    return false;
  };
  // Nothing in view (+Inf everywhere): refused as bad input after its rays are built, quickly.
  const auto empty_image = [](std::uint64_t sequence, double fov_rad) {
    msg::RangeImage m = testing::pattern_image(1, sequence);
    m.fov_rad(fov_rad);
    m.ranges_m(std::vector<float>(m.ranges_m().size(), std::numeric_limits<float>::infinity()));
    return m;
  };
  ASSERT_TRUE(images.write(empty_image(1, 0.7853981633974483)));
  ASSERT_TRUE(wait_registered(1)) << registration.process->output();
  const double before = rss_mib(registration.process->pid());

  constexpr int kGeometries = 64;
  for (int i = 0; i < kGeometries; ++i) {
    ASSERT_TRUE(images.write(empty_image(100 + i, 0.5 + 0.01 * i)));
    ASSERT_TRUE(wait_registered(100 + i)) << "image " << i;
  }
  const double after = rss_mib(registration.process->pid());
  std::printf("registration: RSS %.1f MiB before, %.1f MiB after %d sensor geometries\n", before, after, kGeometries);
  EXPECT_LT(after - before, 24.0) << "a ray table kept per geometry";
  EXPECT_NE(registration.process->output().find("the ray tables are dropped and built again (1 so far)"), std::string::npos);

  constexpr int kOversized = 8;
  for (int i = 0; i < kOversized; ++i) ASSERT_TRUE(images.write(testing::pattern_image(2, 500 + i, 600, 600)));
  ASSERT_TRUE(images.wait_for_acknowledgments(30s));
  const auto status = registration.status_until(
      "registration", [&](const auto& s) { return s.rejected_count() >= kOversized; }, 15s);
  ASSERT_TRUE(status);
  EXPECT_EQ(status->rejected_count(), static_cast<std::uint64_t>(kOversized));
  EXPECT_NE(registration.process->output().find("exceeds 131072 pixels"), std::string::npos);

  // A legitimate scan is still registered (the first one with points: it starts the model).
  ASSERT_TRUE(images.write(testing::pattern_image(3, 900)));
  EXPECT_TRUE(wait_registered(900)) << registration.process->output().substr(0, 4000);
  std::filesystem::remove_all(out);
}

// 24 readers of the durable map topics join late, each in its own participant (as processes
// started one after another would): each gets the latest snapshot from the mapping service's
// history at once (TRANSIENT_LOCAL, KEEP_LAST 1: one copy whatever the number of readers), and the
// service's memory grows by less than the stated 32 MB (what it keeps per remote participant and
// its endpoints, ~0.5 MB: 12.9 MB for the 24 here).
TEST(Flood, LateJoiningReadersOfTheMapEachGetTheSnapshotAndCostMappingLittle) {
  const auto out = std::filesystem::temp_directory_path() / ("vantage_flood_mapping_" + std::to_string(::getpid()));
  std::filesystem::remove_all(out);
  Service mapping("vantage_mapping", {"--scene", "bunny", "--out", out.string()});
  ASSERT_TRUE(mapping.status_until("mapping", [](const auto& s) { return s.state() == msg::kStateReady; }, 60s))
      << mapping.process->output();
  const double before = rss_mib(mapping.process->pid());
  constexpr int kReaders = 24;
  std::vector<std::unique_ptr<Participant>> participants;
  std::vector<Reader<msg::MapSnapshot>> snapshots;
  std::vector<Reader<msg::MapDelta>> deltas;
  int received = 0;
  for (int i = 0; i < kReaders; ++i) {
    participants.push_back(std::make_unique<Participant>(
        ParticipantOptions{}.with_name("late" + std::to_string(i)).with_domain(mapping.domain)));
    snapshots.push_back(participants.back()->reader(topics::kMapSnapshot));
    deltas.push_back(participants.back()->reader(topics::kMapDelta));
    if (auto snap = snapshots.back().wait_take(30s); snap && !snap->payload().empty()) ++received;
  }
  const double after = rss_mib(mapping.process->pid());
  std::printf("mapping: RSS %.1f MiB before, %.1f MiB after %d late-joining readers\n", before, after, kReaders);
  EXPECT_EQ(received, kReaders);
  EXPECT_LT(after - before, 32.0);
  // The service still serves: it goes on publishing its status.
  const auto status = mapping.status_until("mapping", [](const auto&) { return true; }, 5s);
  ASSERT_TRUE(status);
  EXPECT_NE(status->state(), msg::kStateFailed);
  std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace vantage::dds
