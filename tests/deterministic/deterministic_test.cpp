// Deterministic mode end to end (docs/deterministic.md). The fixture records a short deterministic
// bunny run (deterministic_record_run); then:
//  - the same seed again with every core busy gives the same run: view poses, trajectories,
//    phases, model and map versions in run.json, and `vantage_mcap diff` finds the recordings the same;
//  - replay test 4: the pipeline without its sensor, vantage_replay --as sensor_sim answering from
//    the recording, reproduces the recorded views (checked by the divergence check and run.json);
//  - replay test 5: another seed is reported diverging, at the first iteration whose trajectory
//    differs in the two runs' run.json files; and a run of the same seed with a smaller view
//    budget, the same up to its last iteration, is reported diverging there.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "support/read_file.hpp"
#include "support/child_process.hpp"
#include "vantage/dds/domain.hpp"

namespace vantage {
namespace {

namespace fs = std::filesystem;
using vantage::test::read_json;
using namespace std::chrono_literals;
using dds::testing::ChildProcess;
using json = nlohmann::json;

const std::string kBin = VANTAGE_BIN_DIR;
const fs::path kRecordedRun = VANTAGE_DETERMINISTIC_RUN_DIR;
const std::string kViews = std::to_string(VANTAGE_DETERMINISTIC_VIEWS);

// The first iteration (1-based) whose requested trajectory differs between two run.json files, an
// iteration only one of them has, or 0 when every iteration is the same: computed apart from
// vantage_mcap diff, from what each coordinator wrote.
std::size_t first_different_trajectory(const json& a, const json& b) {
  const auto& ia = a.at("iterations");
  const auto& ib = b.at("iterations");
  const std::size_t n = std::min(ia.size(), ib.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (ia[i].value("trajectory", json::array()) != ib[i].value("trajectory", json::array())) return i + 1;
  }
  return ia.size() == ib.size() ? 0 : n + 1;
}

// Every iteration's view, motion, phase and versions (map versions from the run's first: they
// start from the mapping process's start time).
void expect_same_runs(const json& a, const json& b) {
  const auto& ia = a.at("iterations");
  const auto& ib = b.at("iterations");
  ASSERT_EQ(ia.size(), ib.size());
  ASSERT_FALSE(ia.empty());
  const auto map0_a = ia[0].at("map_version").get<std::uint64_t>();
  const auto map0_b = ib[0].at("map_version").get<std::uint64_t>();
  for (std::size_t i = 0; i < ia.size(); ++i) {
    SCOPED_TRACE("iteration " + std::to_string(i + 1));
    EXPECT_EQ(ia[i].at("phase"), ib[i].at("phase"));
    EXPECT_EQ(ia[i].at("moved"), ib[i].at("moved"));
    EXPECT_EQ(ia[i].value("view_pose", json()), ib[i].value("view_pose", json()));
    EXPECT_EQ(ia[i].value("trajectory", json::array()), ib[i].value("trajectory", json::array()));
    EXPECT_EQ(ia[i].at("model_version"), ib[i].at("model_version"));
    EXPECT_EQ(ia[i].at("map_version").get<std::uint64_t>() - map0_a, ib[i].at("map_version").get<std::uint64_t>() - map0_b);
    EXPECT_EQ(ia[i].at("targets"), ib[i].at("targets"));
    EXPECT_EQ(ia[i].at("coverage_estimate"), ib[i].at("coverage_estimate"));
  }
  EXPECT_EQ(a.at("termination"), b.at("termination"));
}

struct DeterministicRun : ::testing::Test {
  fs::path tmp = fs::temp_directory_path() / ("deterministic_" + std::to_string(::getpid()) + "_" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  void SetUp() override {
    ASSERT_TRUE(fs::exists(kRecordedRun / "run.mcap")) << "made by the ctest fixture deterministic_record_run";
    ASSERT_TRUE(read_json(kRecordedRun / "run.json").at("deterministic").get<bool>());
    fs::remove_all(tmp);
    fs::create_directories(tmp);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(tmp);  // a failed run's logs stay for a look
  }

  // vantage_launch with `extra` arguments; fails the test unless it ends with exit code 0.
  void launch(const fs::path& out, const std::vector<std::string>& extra, const std::string& views = kViews) {
    std::vector<std::string> args = {"--scene", "bunny", "--max-views", views, "--deterministic", "--no-report", "--out", out.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    ChildProcess run(kBin + "/vantage_launch", args);
    int code = run.wait(300s);
    if (code < 0) {  // never leave the launcher's children behind
      run.signal(SIGINT);
      code = run.wait(30s);
    }
    ASSERT_EQ(code, 0) << run.output();
  }

  // vantage_mcap diff --json A B: its verdict, and the exit code it gave.
  json diff(const fs::path& a, const fs::path& b, int& code) {
    ChildProcess p(kBin + "/vantage_mcap", {"diff", "--json", a.string(), b.string()});
    code = p.wait(60s);
    const std::string out = p.output();
    const auto start = out.find('{');
    EXPECT_NE(start, std::string::npos) << out;
    return start == std::string::npos ? json() : json::parse(out.substr(start));
  }
};

TEST_F(DeterministicRun, TheSameSeedUnderLoadGivesTheSameRun) {
  // Every core busy while it runs (and the services' threads with them): under the wall clock a
  // budget would then buy less work.
  std::atomic<bool> stop{false};
  std::vector<std::jthread> load;
  for (unsigned i = 0; i < std::max(2u, std::thread::hardware_concurrency()); ++i)
    load.emplace_back([&stop] {
      volatile double x = 1.0;
      while (!stop.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
    });
  const fs::path again = tmp / "again";
  launch(again, {"--seed", "1"});
  stop = true;
  load.clear();
  expect_same_runs(read_json(kRecordedRun / "run.json"), read_json(again / "run.json"));
  int code = -1;
  const json d = diff(kRecordedRun / "run.mcap", again / "run.mcap", code);
  EXPECT_EQ(code, 0) << d.dump();
  EXPECT_TRUE(d.value("same", false)) << d.dump();
  EXPECT_EQ(d.value("iterations_a", 0), read_json(kRecordedRun / "run.json").at("iterations").size());
}

// Replay test 4: the sensor swapped at its interface for the recording.
TEST_F(DeterministicRun, TheRecordedSensorReproducesTheRecordedViews) {
  const std::string domain = std::to_string(dds::test_domain_id());
  ChildProcess stand_in(kBin + "/vantage_replay", {"--as", "sensor_sim", "--domain", domain, (kRecordedRun / "run.mcap").string()});
  ASSERT_TRUE(stand_in.wait_for_output("ready", 30s)) << stand_in.output();
  const fs::path replayed = tmp / "replayed";
  launch(replayed, {"--seed", "1", "--domain", domain, "--skip", "sensor_sim"});
  stand_in.signal(SIGINT);
  EXPECT_GE(stand_in.wait(20s), 0) << stand_in.output();
  int code = -1;
  const json d = diff(kRecordedRun / "run.mcap", replayed / "run.mcap", code);
  EXPECT_EQ(code, 0) << d.dump();
  EXPECT_TRUE(d.value("same", false)) << d.dump();
  expect_same_runs(read_json(kRecordedRun / "run.json"), read_json(replayed / "run.json"));
}

// Replay test 5: one thing changed, the seed; the divergence check names the iteration that
// run.json says.
TEST_F(DeterministicRun, AnotherSeedIsReportedDivergingAtTheRightIteration) {
  const fs::path other = tmp / "seed2";
  launch(other, {"--seed", "2"});
  const json a = read_json(kRecordedRun / "run.json");
  const json b = read_json(other / "run.json");
  const std::size_t expected = first_different_trajectory(a, b);
  ASSERT_GT(expected, 0u) << "seeds 1 and 2 gave the same run";
  int code = -1;
  const json d = diff(kRecordedRun / "run.mcap", other / "run.mcap", code);
  EXPECT_EQ(code, 3) << d.dump();
  EXPECT_FALSE(d.value("same", true)) << d.dump();
  EXPECT_EQ(d.value("iteration", 0u), expected) << d.dump();
  std::printf("seed 2 diverges from seed 1 at iteration %zu of %zu: %s\n", expected, a.at("iterations").size(),
              d.value("reason", std::string()).c_str());
  // And a recording compared with itself is the same.
  const json self = diff(kRecordedRun / "run.mcap", kRecordedRun / "run.mcap", code);
  EXPECT_EQ(code, 0);
  EXPECT_TRUE(self.value("same", false));
}

// A run that parts later: the same seed with a smaller view budget is the same run up to its last
// iteration, which ends the run instead of moving. The check names that iteration, as run.json does.
TEST_F(DeterministicRun, AShorterRunIsReportedDivergingWhereItStopped) {
  const int views = VANTAGE_DETERMINISTIC_VIEWS - 3;
  const fs::path shorter = tmp / "shorter";
  launch(shorter, {"--seed", "1"}, std::to_string(views));
  const json a = read_json(kRecordedRun / "run.json");
  const json b = read_json(shorter / "run.json");
  ASSERT_EQ(b.at("iterations").size(), static_cast<std::size_t>(views));
  const std::size_t expected = first_different_trajectory(a, b);
  ASSERT_GT(expected, 1u) << "the runs part at once: the shorter one is not the same run up to its end";
  int code = -1;
  const json d = diff(kRecordedRun / "run.mcap", shorter / "run.mcap", code);
  EXPECT_EQ(code, 3) << d.dump();
  EXPECT_EQ(d.value("iteration", 0u), expected) << d.dump();
  EXPECT_EQ(d.value("iterations_b", 0), views) << d.dump();
  std::printf("%d views: the same as %d views up to iteration %zu: %s\n", views, VANTAGE_DETERMINISTIC_VIEWS, expected - 1,
              d.value("reason", std::string()).c_str());
}

}  // namespace
}  // namespace vantage
