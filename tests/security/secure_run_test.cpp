// The whole pipeline secured (docs/security.md): vantage_launch --secure makes a CA and one
// identity per process in the run folder, gives each service its own, and the short bunny run
// completes as a plain one does, every process authenticated and allowed only its own topics; a
// participant without a certificate on the run's domain all along receives nothing of any topic,
// and the trajectories it sends move nothing.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <functional>
#include <memory>
#include <regex>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "support/read_file.hpp"
#include "support/spawn.hpp"
#include "support/wait.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/dds/topics.hpp"
#include "vantage/mcap/reader.hpp"

namespace fs = std::filesystem;
using vantage::test::wait_exit;
using vantage::test::read_json;
using vantage::test::read_text;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

// Starts vantage_launch with `args`, its stdout into `stdout_file` when given.
pid_t start(const std::vector<std::string>& extra, const fs::path& stdout_file = {}) {
  std::vector<std::string> args = {std::string(VANTAGE_BIN_DIR) + "/vantage_launch", "--scene", "bunny"};
  args.insert(args.end(), extra.begin(), extra.end());
  return vantage::test::spawn(std::move(args), stdout_file);
}

std::optional<int> launch(const std::vector<std::string>& extra, std::chrono::seconds limit) {
  return wait_exit(start(extra), limit);
}

// Messages per topic in a recording (empty when it cannot be read).
std::map<std::string, std::uint64_t> recorded(const fs::path& file) {
  std::map<std::string, std::uint64_t> count;
  auto reader = vantage::mcap::Reader::open(file);
  if (!reader) return count;
  for (const auto& [id, channel] : reader->channels()) {
    const auto it = reader->statistics().channel_message_counts.find(id);
    count[channel.topic] = it == reader->statistics().channel_message_counts.end() ? 0 : it->second;
  }
  return count;
}

// Topics a 3-view run always uses, one service's each.
constexpr const char* kUsedTopics[] = {"vantage/arm/trajectory", "vantage/sensor/range_image", "vantage/map/delta",
                                       "vantage/model/registered_scan", "vantage/nbv/candidates",
                                       "vantage/motion/result"};

}  // namespace

TEST(SecureRun, AShortRunOfEveryProcessSecuredCompletes) {
  const fs::path out = fs::path(VANTAGE_TEST_TMP) / "secure_run";
  const fs::path printed = fs::path(VANTAGE_TEST_TMP) / "secure_run.stdout";
  namespace dds = vantage::dds;
  constexpr std::uint64_t kFirstFake = 900000;
  std::map<std::string, std::size_t> received, most_matched;
  std::uint64_t next_fake = kFirstFake;
  fs::remove_all(out);
  const pid_t pid = start({"--secure", "--max-views", "3", "--no-foxglove", "--out", out.string()}, printed);

  // A stranger (no certificate) joins the run's domain as soon as the launcher names it, before
  // the services start: a reader of every topic, and a writer of trajectories that sends one
  // every 100 ms (request ids from 900000, each a large move of joint 1).
  std::optional<int> domain;
  vantage::test::wait_until(
      [&] {
        std::smatch m;
        const std::string text = read_text(printed);
        if (std::regex_search(text, m, std::regex(R"(DDS domain (\d+))"))) domain = std::stoi(m[1]);
        return domain.has_value();
      },
      std::chrono::seconds(60), std::chrono::milliseconds(10));
  ASSERT_TRUE(domain.has_value()) << read_text(printed);
  // It announces itself where the secure participants listen (they discover by unicast on
  // 127.0.0.1, participant.cpp), as anyone on the host may.
  ::setenv("VANTAGE_DDS_PEERS", "127.0.0.1", 1);
  ::setenv("VANTAGE_DDS_ADDRESS", "127.0.0.1", 1);
  dds::Participant stranger(dds::ParticipantOptions().with_name("stranger").with_domain(*domain).without_security());
  ::unsetenv("VANTAGE_DDS_PEERS");
  ::unsetenv("VANTAGE_DDS_ADDRESS");
  struct Listener {
    std::string topic;
    std::function<std::size_t()> take_all;
    std::function<std::size_t()> matched;
  };
  std::vector<Listener> listeners;
  // Its own trajectory writer matches its own reader (one participant): those samples (ids from
  // 900000) and that one match are its own, not the run's.
  dds::topics::for_each([&](const auto& topic) {
    auto reader = std::make_shared<decltype(stranger.reader(topic))>(stranger.reader(topic));
    const bool trajectories = topic.name == dds::topics::kTrajectory.name;
    listeners.push_back({std::string(topic.name),
                         [reader] {
                           std::size_t n = 0;
                           while (auto m = reader->take()) {
                             if constexpr (std::is_same_v<std::decay_t<decltype(*m)>, vantage::msg::JointTrajectory>) {
                               if (m->request_id() >= kFirstFake) continue;
                             }
                             ++n;
                           }
                           return n;
                         },
                         [reader, trajectories] { return reader->matched() - (trajectories && reader->matched() > 0 ? 1 : 0); }});
  });
  EXPECT_EQ(listeners.size(), static_cast<std::size_t>(dds::topics::kCount));
  auto fake = stranger.writer(dds::topics::kTrajectory);
  auto last_fake = Clock::now();
  const std::optional<int> code = wait_exit(pid, std::chrono::seconds(540), [&] {
    for (const auto& l : listeners) {
      received[l.topic] += l.take_all();
      most_matched[l.topic] = std::max(most_matched[l.topic], l.matched());
    }
    if (Clock::now() - last_fake > std::chrono::milliseconds(100)) {
      vantage::msg::JointTrajectory t;
      t.request_id(next_fake++);
      vantage::msg::TrajectoryPoint a, b;
      b.positions_rad({1.0, 0.0, 0.0, 0.0, 0.0, 0.0});
      b.time_from_start_s(1.0);
      t.points().push_back(a);
      t.points().push_back(b);
      fake.write(t);
      last_fake = Clock::now();
    }
  });
  const std::size_t fake_matched = fake.matched();
  ASSERT_TRUE(code.has_value()) << "the run did not end";
  EXPECT_EQ(*code, 0) << "see " << out / "logs";
  EXPECT_EQ(received.size(), static_cast<std::size_t>(dds::topics::kCount));
  for (const auto& [topic, n] : received) {
    EXPECT_EQ(n, 0u) << "the stranger received samples of " << topic;
    EXPECT_EQ(most_matched[topic], 0u) << "the stranger's reader of " << topic << " was matched";
  }
  EXPECT_EQ(fake_matched, 1u);             // its own reader only
  EXPECT_GT(next_fake, kFirstFake + 50u);  // it kept trying through the run
  const std::string arm_log = read_text(out / "logs" / "arm_sim.log");
  EXPECT_EQ(arm_log.find("trajectory 9000"), std::string::npos) << arm_log;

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
  auto count = recorded(out / "run.mcap");
  EXPECT_EQ(count.size(), 15u);
  for (const char* topic : kUsedTopics) EXPECT_GT(count[topic], 0u) << topic;
  EXPECT_EQ(count["vantage/sensor/range_image"], count["vantage/sensor/scan_request"]);
}

// What the launcher refuses before it starts anything.
TEST(SecureRun, TheLauncherRefusesWhatSecureModeCannotDo) {
  const fs::path out = fs::path(VANTAGE_TEST_TMP) / "secure_refused";
  fs::remove_all(out);
  EXPECT_EQ(launch({"--security-dir", "/tmp", "--out", out.string()}, std::chrono::seconds(60)), 2);
  EXPECT_FALSE(fs::exists(out));
  // Several hosts need identities of one CA, made once and copied to each: without --security-dir each
  // host would make its own CA (docs/security.md, "Several hosts").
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
