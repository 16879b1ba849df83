// The whole system as a user runs it: vantage_launch starts every service as its own process on a
// private DDS domain, runs the bunny scene, stops everything, and writes the run folder with its
// recording (run.mcap).

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/read_file.hpp"
#include "support/run_command.hpp"
#include "support/spawn.hpp"
#include "support/wait.hpp"
#include "vantage/mcap/reader.hpp"

namespace fs = std::filesystem;
using vantage::test::wait_exit;
using vantage::test::read_json;
using nlohmann::json;
using Clock = std::chrono::steady_clock;
using vantage::test::run_command;

namespace {

pid_t launch(const std::vector<std::string>& extra, const fs::path& out) {
  std::vector<std::string> args = {std::string(VANTAGE_BIN_DIR) + "/vantage_launch", "--scene", "bunny", "--out",
                                   out.string()};
  args.insert(args.end(), extra.begin(), extra.end());
  return vantage::test::spawn(std::move(args));
}

// Every topic of topics.hpp: a 3-view bunny run uses each (mapping sends a snapshot at start and
// at its stop; the first iteration moves the arm).
constexpr const char* kPipelineTopics[] = {
    "vantage/arm/joint_state",       "vantage/sim/true_joint_state", "vantage/arm/trajectory",
    "vantage/arm/motion_result",     "vantage/sensor/scan_request",  "vantage/sensor/range_image",
    "vantage/map/delta",             "vantage/map/snapshot",         "vantage/model/registered_scan",
    "vantage/model/update",          "vantage/nbv/request",          "vantage/nbv/candidates",
    "vantage/motion/request",        "vantage/motion/result",        "vantage/status"};

// The iterations run.json records so far, 0 before the coordinator first writes it (it replaces the
// file atomically after every iteration, so a read sees a whole record).
std::size_t iterations_recorded(const fs::path& out) {
  return fs::exists(out / "run.json") ? read_json(out / "run.json").at("iterations").size() : 0;
}

}  // namespace

TEST(System, ShortRunOfEveryProcessOnTheBunny) {
  const fs::path out = fs::path(VANTAGE_TEST_TMP) / "short_run";
  fs::remove_all(out);
  const pid_t pid = launch({"--max-views", "3"}, out);
  const auto code = wait_exit(pid, std::chrono::seconds(540));
  ASSERT_TRUE(code.has_value()) << "the run did not end";
  EXPECT_EQ(*code, 0) << "see " << out / "logs";

  const json run = read_json(out / "run.json");
  EXPECT_EQ(run.at("iterations").size(), 3u) << run.at("termination");
  EXPECT_EQ(run.at("collisions").get<int>(), 0);
  EXPECT_TRUE(run.at("iterations")[0].at("moved").get<bool>());
  for (const auto& p : read_json(out / "processes.json")) {
    EXPECT_TRUE(p.at("clean").get<bool>()) << p.at("name") << " exited with " << p.at("exit_code");
  }
  for (const char* file : {"model/cloud.ply", "model/mesh.ply", "map.bt", "report.html", "report.json"}) {
    EXPECT_TRUE(fs::exists(out / file)) << file;
  }
  const json report = read_json(out / "report.json");
  const auto& last = report.at("iterations").back();
  ASSERT_TRUE(last.contains("ground_truth"));
  // The fused model holds what the scans saw: the first scan alone covers ~25 % of the bunny.
  EXPECT_GT(last.at("ground_truth").at("coverage").get<double>(), 0.2);

  // The recording: complete (summary written at the recorder's clean stop), a channel for every
  // topic, traffic on each the run uses, and one range image per scan request.
  ASSERT_TRUE(fs::exists(out / "run.mcap"));
  auto reader = vantage::mcap::Reader::open(out / "run.mcap");
  ASSERT_TRUE(reader) << reader.error().describe();
  EXPECT_TRUE(reader->info().indexed);
  std::map<std::string, std::uint64_t> count;
  for (const auto& [id, channel] : reader->channels()) {
    const auto it = reader->statistics().channel_message_counts.find(id);
    count[channel.topic] = it == reader->statistics().channel_message_counts.end() ? 0 : it->second;
  }
  // 15 raw topics, and the 6 Foxglove channels the launcher adds after the run (each with messages).
  EXPECT_EQ(count.size(), 15u + 6u);
  for (const char* topic : {"foxglove/transforms", "foxglove/robot", "foxglove/registered_scans", "foxglove/model",
                            "foxglove/map", "foxglove/view_candidates"}) {
    ASSERT_TRUE(count.contains(topic)) << topic;
    EXPECT_GT(count[topic], 0u) << topic;
  }
  EXPECT_EQ(count["foxglove/transforms"], count["vantage/arm/joint_state"]);
  EXPECT_EQ(count["foxglove/registered_scans"], count["vantage/model/registered_scan"]);
  for (const char* topic : kPipelineTopics) {
    ASSERT_TRUE(count.contains(topic)) << topic;
    EXPECT_GT(count[topic], 0u) << topic;
  }
  EXPECT_EQ(count["vantage/sensor/range_image"], count["vantage/sensor/scan_request"]);
  EXPECT_EQ(count["vantage/model/registered_scan"], count["vantage/sensor/range_image"]);
  EXPECT_EQ(report.at("recording").at("messages").get<std::uint64_t>(), reader->statistics().message_count);
  EXPECT_TRUE(report.at("recording").at("complete").get<bool>());
  auto verified = vantage::mcap::verify(out / "run.mcap");
  EXPECT_TRUE(verified) << verified.error().describe();

  // What Foxglove uses: the reference reader @mcap/core reads it (every CRC) and Foxglove's OMG IDL
  // parser and CDR reader decode every message from the schemas in the file (tests/mcap_reference).
  ASSERT_TRUE(fs::exists(VANTAGE_MCAP_REFERENCE_DIR "/node_modules/@mcap/core"))
      << "the reference reader is not installed: run deploy/install_deps.sh (npm ci in " VANTAGE_MCAP_REFERENCE_DIR ")";
  const auto [status, output] = run_command("'" VANTAGE_NODE "' '" VANTAGE_MCAP_REFERENCE_DIR "/check.mjs' '" +
                                            (out / "run.mcap").string() + "' 2>&1");
  ASSERT_EQ(status, 0) << output;
  const json checked = json::parse(output);
  EXPECT_EQ(checked.at("messages").get<std::uint64_t>(), reader->statistics().message_count);
  EXPECT_EQ(checked.at("channels").size(), 15u + 6u);
  EXPECT_TRUE(checked.at("problems").empty()) << checked.at("problems").dump(2);
}

// The hardware sensor's path (services/scip): the launcher starts the SCIP 2.0 emulator and the
// driver instead of sensor_sim; every scan is a sweep checked by the motion service and turned by
// the arm; the images are the device's own size. A UST-10LX and 64 lines keep a sweep at 1.6 s.
TEST(System, ShortRunWithTheSweptScipSensor) {
  const fs::path out = fs::path(VANTAGE_TEST_TMP) / "scip_run";
  fs::remove_all(out);
  // A free loopback port (10940 may be another run's on this host).
  int port = 0;
  {
    const int s = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    ASSERT_EQ(::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
    port = ntohs(a.sin_port);
    ::close(s);
  }
  const std::string address = "tcp://127.0.0.1:" + std::to_string(port);
  const pid_t pid = launch({"--max-views", "3", "--sensor", "scip", "--sensor-model", "ust-10lx", "--sweep-lines", "64",
                            "--sensor-address", address, "--no-record"},
                           out);
  const auto code = wait_exit(pid, std::chrono::seconds(540));
  ASSERT_TRUE(code.has_value()) << "the run did not end";
  EXPECT_EQ(*code, 0) << "see " << out / "logs";
  const json run = read_json(out / "run.json");
  EXPECT_EQ(run.at("iterations").size(), 3u) << run.at("termination");
  EXPECT_EQ(run.at("collisions").get<int>(), 0);
  EXPECT_NE(run.at("sensor").get<std::string>().find("SCIP 2.0 ust-10lx (emulated) at " + address), std::string::npos);
  for (const auto& it : run.at("iterations")) EXPECT_GT(it.at("scan_s").get<double>(), 1.6);  // a sweep, not a snapshot
  for (const auto& p : read_json(out / "processes.json")) {
    EXPECT_TRUE(p.at("clean").get<bool>()) << p.at("name") << " exited with " << p.at("exit_code");
  }
  const json report = read_json(out / "report.json");
  const auto& last = report.at("iterations").back();
  ASSERT_TRUE(last.contains("ground_truth"));
  EXPECT_GT(last.at("ground_truth").at("coverage").get<double>(), 0.2);
  std::ifstream log(out / "logs" / "scip.log");
  std::stringstream text;
  text << log.rdbuf();
  // The UST-10LX's 0.25 degree steps across the 45 degree cone, one row per line; the bunny's mount
  // nods the line through the cone and 2 degrees beyond each side.
  EXPECT_NE(text.str().find("-> 180x64 image"), std::string::npos);
  // The turn's direction is where joint 6 starts (either is right); its span is the claim: 24.5
  // degrees each side of the view, through zero.
  const std::string log_text = text.str();
  const auto at = log_text.find("sweep ");
  ASSERT_NE(at, std::string::npos) << "no sweep in scip.log";
  double from_deg = 0.0, to_deg = 0.0;
  ASSERT_EQ(std::sscanf(log_text.c_str() + at, "sweep %lf to %lf deg of joint 6", &from_deg, &to_deg), 2)
      << log_text.substr(at, 60);
  EXPECT_DOUBLE_EQ(std::abs(from_deg), 24.5);
  EXPECT_DOUBLE_EQ(to_deg, -from_deg);
}

TEST(System, SigintToTheCoordinatorStopsEveryProcessAndKeepsTheModel) {
  const fs::path out = fs::path(VANTAGE_TEST_TMP) / "sigint_run";
  fs::remove_all(out);
  const pid_t pid = launch({"--max-views", "30", "--no-report"}, out);
  // Wait for the first iteration to be recorded, then stop the coordinator as an operator would.
  ASSERT_TRUE(vantage::test::wait_until([&] { return iterations_recorded(out) >= 1; }, std::chrono::seconds(300),
                                        std::chrono::milliseconds(200)))
      << "no iteration recorded";
  pid_t coordinator = -1;
  std::ifstream pids(out / "logs" / "pids");
  std::string name;
  pid_t p = -1;
  while (pids >> name >> p) {
    if (name == "coordinator") coordinator = p;
  }
  ASSERT_GT(coordinator, 0);
  const auto stop_start = Clock::now();
  ASSERT_EQ(kill(coordinator, SIGINT), 0);
  const auto code = wait_exit(pid, std::chrono::seconds(60));
  const double stop_s = std::chrono::duration<double>(Clock::now() - stop_start).count();
  ASSERT_TRUE(code.has_value());
  std::printf("every process stopped %.2f s after SIGINT to the coordinator\n", stop_s);
  // Clean exits only: nobody had to be killed (the launcher kills what outlives its 5 s budget).
  for (const auto& proc : read_json(out / "processes.json")) {
    EXPECT_TRUE(proc.at("clean").get<bool>()) << proc.at("name") << " exited with " << proc.at("exit_code");
  }
  EXPECT_TRUE(fs::exists(out / "model" / "cloud.ply"));
  EXPECT_TRUE(fs::exists(out / "map.bt"));
  EXPECT_GE(read_json(out / "run.json").at("iterations").size(), 1u);
}

// Supervision: a supervised service killed with SIGKILL mid-run is started again by the launcher
// (after 1 s), the request it had not answered is sent again by the coordinator (a scan is taken
// again), and the run completes on its own: every view, 0 collisions, exit 0, the restart listed in
// processes.json and in the service's log. Mapping comes back with the map of its journal,
// registration with its checkpointed model, motion with its replica of the durable map, nbv with
// the targets of its journal and the whole model, arm_sim where the arm stopped, the coordinator
// with the iterations of run.json (docs/contracts.md, "What a restart loses").
class Supervision : public testing::TestWithParam<std::string> {};

TEST_P(Supervision, AKilledServiceIsStartedAgainAndTheRunCompletes) {
  // "arm_sim_moving": arm_sim killed while it executes a trajectory, not at rest.
  const bool mid_motion = GetParam() == "arm_sim_moving";
  const std::string service = mid_motion ? "arm_sim" : GetParam();
  const fs::path out = fs::path(VANTAGE_TEST_TMP) / ("kill_" + GetParam() + "_run");
  fs::remove_all(out);
  // With the one-host default profile (shared memory and UDP): the launcher starts the service
  // again on UDP alone, since Fast DDS 2.9.1's shared memory does not survive a kill -9
  // (eProsima/Fast-DDS#4728; a coordinator started again over it found neither registration nor
  // the arm). 16 of 16 runs of the 8 cases went on so; over UDP throughout, 8 of 8 sensor runs.
  constexpr int kViews = 6;
  constexpr std::size_t kKillAfter = 2;  // iterations recorded before the kill
  const pid_t pid = launch({"--max-views", std::to_string(kViews), "--no-report", "--no-record"}, out);
  ASSERT_TRUE(vantage::test::wait_until([&] { return iterations_recorded(out) >= kKillAfter; },
                                        std::chrono::seconds(300), std::chrono::milliseconds(100)))
      << iterations_recorded(out) << " iterations recorded, not " << kKillAfter;
  if (mid_motion) {
    // arm.state names the trajectory being executed (0 at rest): kill as soon as one runs.
    const auto executing = [&] {
      std::ifstream in(out / "arm.state");
      std::string line, key;
      std::uint64_t id = 0;
      while (std::getline(in, line))
        if (std::istringstream(line) >> key >> id && key == "trajectory") return id != 0;
      return false;
    };
    ASSERT_TRUE(vantage::test::wait_until(executing, std::chrono::seconds(300), std::chrono::milliseconds(5)))
        << "the arm never moved";
  }
  const std::uint64_t model_before = read_json(out / "run.json").at("iterations").back().at("model_version").get<std::uint64_t>();
  pid_t victim = -1;
  {
    std::ifstream pids(out / "logs" / "pids");
    std::string name;
    pid_t p = -1;
    while (pids >> name >> p) {
      if (name == service) victim = p;
    }
  }
  ASSERT_GT(victim, 0);
  ASSERT_EQ(kill(victim, SIGKILL), 0);
  const auto code = wait_exit(pid, std::chrono::seconds(300));
  ASSERT_TRUE(code.has_value()) << "the run did not end";
  EXPECT_EQ(*code, 0);
  const json run = read_json(out / "run.json");
  EXPECT_EQ(run.at("iterations").size(), static_cast<std::size_t>(kViews)) << run.at("termination");
  EXPECT_EQ(run.at("collisions").get<int>(), 0);
  EXPECT_FALSE(run.at("aborted").get<bool>());
  // The model is never set back: a restarted registration goes on from its checkpoint.
  for (std::size_t i = kKillAfter; i < run.at("iterations").size(); ++i)
    EXPECT_GE(run.at("iterations")[i].at("model_version").get<std::uint64_t>(), model_before) << "iteration " << i + 1;
  int restarts = -1;
  for (const auto& proc : read_json(out / "processes.json")) {
    if (proc.at("name") == service) restarts = proc.at("restarts").get<int>();
    EXPECT_TRUE(proc.at("clean").get<bool>()) << proc.at("name") << " exited with " << proc.at("exit_code");
  }
  EXPECT_EQ(restarts, 1);
  const auto log_of = [&](const std::string& name) {
    std::ifstream log(out / "logs" / (name + ".log"));
    return std::string((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  };
  const std::string text = log_of(service);
  EXPECT_NE(text.find("vantage_launch: " + service + " exited with code 137; started again (restart 1)"), std::string::npos);
  if (service == "registration") {
    EXPECT_NE(text.find("model reloaded from"), std::string::npos) << "no checkpoint reloaded";
  }
  if (service == "nbv") {
    EXPECT_NE(text.find("targets restored from"), std::string::npos) << "no journal taken in";
    EXPECT_NE(log_of("registration").find("whole model v"), std::string::npos) << "the restarted nbv was not sent the model";
  }
  if (service == "arm_sim") {
    EXPECT_NE(text.find("arm restored from"), std::string::npos) << "the arm's pose not restored";
  }
  if (mid_motion) {
    EXPECT_NE(text.find("interrupted: vantage_arm_sim was started again"), std::string::npos) << "not answered";
  }
  if (service == "coordinator") {
    EXPECT_NE(text.find("going on with run"), std::string::npos) << "run.json not taken up";
  }
  // Every view's scan was taken, by one process or the other: none lost to the kill (the killed
  // process's own log cannot tell: lines it had not flushed die with it). A coordinator started
  // again numbers its scans from two past its last recorded one: the scan of the iteration it died
  // in (taken or not) is the one a kill of it may lose.
  std::vector<int> sequences;
  for (const auto& it : run.at("iterations")) sequences.push_back(it.at("scan_sequence").get<int>());
  std::vector<int> expected(kViews);
  for (int i = 0; i < kViews; ++i) expected[i] = i + 1 + (service == "coordinator" && i >= static_cast<int>(kKillAfter));
  EXPECT_EQ(sequences, expected);
}

INSTANTIATE_TEST_SUITE_P(System, Supervision, testing::Values("sensor_sim", "mapping", "registration", "motion", "nbv", "arm_sim",
                                                                     "arm_sim_moving", "coordinator"),
                         [](const testing::TestParamInfo<std::string>& info) { return info.param; });
