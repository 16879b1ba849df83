// The whole pipeline secured (docs/security.md): vantage_launch --secure makes a CA and one
// identity per process in the run folder, gives each service its own, and the short bunny run
// completes as a plain one does, every process authenticated and allowed only its own topics.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "vantage/mcap/reader.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

// Runs vantage_launch with `args`; its exit code, or nothing after `limit` (it is then killed).
std::optional<int> launch(const std::vector<std::string>& extra, std::chrono::seconds limit) {
  std::vector<std::string> args = {std::string(VANTAGE_BIN_DIR) + "/vantage_launch", "--scene", "bunny"};
  args.insert(args.end(), extra.begin(), extra.end());
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  const auto deadline = Clock::now() + limit;
  while (Clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  return std::nullopt;
}

json read_json(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return json::parse(text.str());
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

TEST(SecureRun, AShortRunOfEveryProcessSecuredCompletes) {
  const fs::path out = fs::path(VANTAGE_TEST_TMP) / "secure_run";
  fs::remove_all(out);
  const auto code = launch({"--secure", "--max-views", "3", "--no-foxglove", "--out", out.string()}, std::chrono::seconds(540));
  ASSERT_TRUE(code.has_value()) << "the run did not end";
  EXPECT_EQ(*code, 0) << "see " << out / "logs";

  // The identities: one per process the launcher started, each given only its own.
  for (const char* id : {"launcher", "arm_sim", "sensor_sim", "mapping", "registration", "nbv", "motion", "coordinator",
                         "recorder"}) {
    EXPECT_TRUE(fs::exists(out / "security" / id / "permissions.p7s")) << id;
    struct stat st{};
    ASSERT_EQ(::stat((out / "security" / id / "key.pem").c_str(), &st), 0) << id;
    EXPECT_EQ(st.st_mode & 0077, 0u) << id << "'s key is readable by others";
  }
  for (const char* service : {"arm_sim", "sensor_sim", "mapping", "registration", "nbv", "motion", "coordinator"}) {
    const std::string log = read_text(out / "logs" / (std::string(service) + ".log"));
    EXPECT_EQ(log.find("rejected a sample"), std::string::npos) << service;
    EXPECT_EQ(log.find("SECURITY"), std::string::npos) << service << ": " << log;
  }
  const std::string pids = read_text(out / "logs" / "pids");
  EXPECT_FALSE(pids.empty());

  const json run = read_json(out / "run.json");
  EXPECT_EQ(run.at("iterations").size(), 3u) << run.at("termination");
  EXPECT_EQ(run.at("collisions").get<int>(), 0);
  EXPECT_TRUE(run.at("iterations")[0].at("moved").get<bool>());
  for (const auto& p : read_json(out / "processes.json")) {
    EXPECT_TRUE(p.at("clean").get<bool>()) << p.at("name") << " exited with " << p.at("exit_code");
  }
  const json report = read_json(out / "report.json");
  EXPECT_GT(report.at("iterations").back().at("ground_truth").at("coverage").get<double>(), 0.2);

  // The recorder (its identity reads every topic) recorded the run in clear, as in a plain run.
  auto reader = vantage::mcap::Reader::open(out / "run.mcap");
  ASSERT_TRUE(reader) << reader.error().describe();
  std::map<std::string, std::uint64_t> count;
  for (const auto& [id, channel] : reader->channels()) {
    const auto it = reader->statistics().channel_message_counts.find(id);
    count[channel.topic] = it == reader->statistics().channel_message_counts.end() ? 0 : it->second;
  }
  EXPECT_EQ(count.size(), 15u);
  for (const char* topic : {"vantage/arm/trajectory", "vantage/sensor/range_image", "vantage/map/delta",
                            "vantage/model/registered_scan", "vantage/nbv/candidates", "vantage/motion/result"})
    EXPECT_GT(count[topic], 0u) << topic;
  EXPECT_EQ(count["vantage/sensor/range_image"], count["vantage/sensor/scan_request"]);
}

// What the launcher refuses before it starts anything.
TEST(SecureRun, TheLauncherRefusesWhatSecureModeCannotDo) {
  const fs::path out = fs::path(VANTAGE_TEST_TMP) / "secure_refused";
  fs::remove_all(out);
  EXPECT_EQ(launch({"--security-dir", "/tmp", "--out", out.string()}, std::chrono::seconds(60)), 2);
  EXPECT_FALSE(fs::exists(out));
  // Several hosts: Fast DDS 2.9.1's discovery server does not work with DDS Security (docs/security.md).
  EXPECT_EQ(launch({"--secure", "--host-plan", "two-hosts", "--host", "robot", "--run-id", "x", "--out", out.string()},
                   std::chrono::seconds(60)),
            2);
  EXPECT_FALSE(fs::exists(out));
  // A folder of other things, without a CA to make identities with: refused, nothing written.
  const fs::path copied = fs::path(VANTAGE_TEST_TMP) / "secure_refused_ids";
  fs::remove_all(copied);
  fs::create_directories(copied / "mapping");
  std::ofstream(copied / "mapping" / "ca.pem") << "not a certificate\n";
  EXPECT_EQ(launch({"--secure", "--security-dir", copied.string(), "--out", out.string()}, std::chrono::seconds(60)), 2);
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(copied);
}
