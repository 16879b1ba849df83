// DDS Security between real participants and real service processes (docs/security.md): the
// deployment's CA and identities made by deploy/security/make_identities.sh into a temp folder.
//  - authenticated participants exchange samples bit for bit;
//  - a participant without a certificate, or with one from another CA, receives nothing and
//    nothing it sends is accepted;
//  - a participant with a valid certificate but no permission to write vantage/arm/trajectory
//    cannot move the arm (vantage_arm_sim): refused locally, and refused by the arm when it signs
//    itself a permissions document with a CA of its own;
//  - a capture of the UDP traffic on lo while vantage_sensor_sim answers a scan holds the image's
//    ranges in a plain run and none of them in a secure one.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <netinet/ip.h>
#include <netinet/udp.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <mutex>
#include <thread>

#include "identities.hpp"
#include "support/child_process.hpp"
#include "support/test_images.hpp"
#include "support/wait.hpp"
#include "vantage/core/error.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/dds/security.hpp"
#include "vantage/dds/status_names.hpp"

namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace dds = vantage::dds;
namespace msg = vantage::msg;
namespace topics = vantage::dds::topics;
using vantage::dds::testing::ChildProcess;
using vantage::security_testing::make_identities;
using vantage::security_testing::sign_with;

const fs::path kBunny = fs::path(VANTAGE_SOURCE_DIR) / "config/scenes/bunny.yaml";
// Authentication (a certificate exchange and a key agreement per pair of participants) takes a
// few round trips on top of discovery; on a loaded 2-core host, seconds.
constexpr auto kMatch = 30s;

// One temp folder per test process: the deployment's identities, and a foreign CA's.
struct Identities {
  fs::path root = fs::path(VANTAGE_TEST_TMP) / ("security-" + std::to_string(::getpid()));
  fs::path ours = root / "ours";
  fs::path foreign = root / "foreign";
  Identities() {
    make_identities(ours);
    make_identities(foreign, "--identity mapping --identity monitor");
  }
  ~Identities() { fs::remove_all(root); }
  std::string operator()(const std::string& identity) const { return (ours / identity).string(); }
};

const Identities& ids() {
  static const Identities instance;
  return instance;
}

dds::ParticipantOptions secure(const std::string& name, const std::string& identity, int domain) {
  return dds::ParticipantOptions().with_name(name).with_domain(domain).with_security_dir(ids()(identity));
}

dds::ParticipantOptions plain(const std::string& name, int domain) {
  return dds::ParticipantOptions().with_name(name).with_domain(domain).without_security();
}

TEST(Security, IdentitiesHoldPrivateKeysOnlyTheOwnerReadsAndTheirSubjectNamesTheIdentity) {
  for (const auto& g : dds::security::grants()) {
    const fs::path dir = ids().ours / std::string(g.identity);
    ASSERT_NO_THROW(dds::security::identity_files(dir)) << dir;
    struct stat st{};
    ASSERT_EQ(::stat((dir / "key.pem").c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0077, 0u) << dir / "key.pem" << " is readable by others";
    const std::string command = "openssl x509 -noout -subject -nameopt RFC2253 -in '" + (dir / "cert.pem").string() + "'";
    FILE* p = ::popen(command.c_str(), "r");
    ASSERT_NE(p, nullptr);
    char line[256] = {};
    ASSERT_NE(std::fgets(line, sizeof line, p), nullptr);
    ::pclose(p);
    EXPECT_EQ(std::string(line), "subject=" + dds::security::subject_name(g.identity) + "\n");
  }
  EXPECT_THROW(dds::security::identity_files(ids().root / "nobody"), vantage::ConfigError);
}

TEST(Security, AuthenticatedParticipantsExchangeRangeImagesBitForBit) {
  const int domain = dds::test_domain_id();
  dds::Participant sensor(secure("sensor", "sensor_sim", domain));
  dds::Participant mapping(secure("mapping", "mapping", domain));
  EXPECT_EQ(sensor.security_dir(), ids()("sensor_sim"));
  auto writer = sensor.writer(topics::kRangeImage);
  auto reader = mapping.reader(topics::kRangeImage);
  ASSERT_TRUE(writer.wait_for_matched(1, kMatch));
  ASSERT_TRUE(reader.wait_for_matched(1, kMatch));
  for (std::uint32_t seed = 1; seed <= 3; ++seed) {
    const msg::RangeImage sent = dds::testing::pattern_image(seed, seed);
    ASSERT_TRUE(writer.write(sent));
    auto got = reader.wait_take(10s);
    ASSERT_TRUE(got.has_value()) << "image " << seed;
    ASSERT_EQ(got->ranges_m().size(), sent.ranges_m().size());
    EXPECT_EQ(std::memcmp(got->ranges_m().data(), sent.ranges_m().data(), sent.ranges_m().size() * sizeof(float)), 0);
    EXPECT_EQ(got->request_id(), sent.request_id());
  }
  // The permissions hold locally too: mapping may not write range images, nor the sensor read them.
  EXPECT_THROW(mapping.writer(topics::kRangeImage), vantage::ConfigError);
  EXPECT_THROW(sensor.reader(topics::kMapDelta), vantage::ConfigError);
}

// A secure pair (sensor -> mapping, arm_sim's trajectory reader) beside a participant without a
// certificate and one whose certificate another CA signed: the strangers match nothing, receive
// nothing, and the secure readers take only the secure writer's samples.
TEST(Security, AParticipantWithoutAValidCertificateReceivesNothingAndIsHeardByNoOne) {
  const int domain = dds::test_domain_id();
  struct Stranger {
    dds::Participant participant;
    dds::Reader<msg::RangeImage> images;
    dds::Reader<msg::JointState> joints;
    dds::Writer<msg::RangeImage> fake_images;
    dds::Writer<msg::JointTrajectory> fake_trajectories;
    explicit Stranger(const dds::ParticipantOptions& o)
        : participant(o),
          images(participant.reader(topics::kRangeImage)),
          joints(participant.reader(topics::kJointState)),
          fake_images(participant.writer(topics::kRangeImage)),
          fake_trajectories(participant.writer(topics::kTrajectory)) {}
  };
  // It announces itself where the secure participants listen (they discover by unicast on
  // 127.0.0.1, participant.cpp), as anyone on the host may.
  ::setenv("VANTAGE_DDS_PEERS", "127.0.0.1", 1);
  ::setenv("VANTAGE_DDS_ADDRESS", "127.0.0.1", 1);
  Stranger anonymous(plain("anonymous", domain));
  ::unsetenv("VANTAGE_DDS_PEERS");
  ::unsetenv("VANTAGE_DDS_ADDRESS");
  // Another CA's "mapping" may subscribe to images by its own documents (and its permissions let it
  // write none: it is refused a writer, so it gets only readers here).
  dds::Participant foreign(dds::ParticipantOptions().with_name("foreign").with_domain(domain).with_security_dir(
      (ids().foreign / "mapping").string()));
  auto foreign_images = foreign.reader(topics::kRangeImage);

  dds::Participant sensor(secure("sensor", "sensor_sim", domain));
  dds::Participant mapping(secure("mapping", "mapping", domain));
  dds::Participant arm(secure("arm", "arm_sim", domain));
  auto images = sensor.writer(topics::kRangeImage);
  auto joints = arm.writer(topics::kJointState);
  auto received = mapping.reader(topics::kRangeImage);
  auto trajectories = arm.reader(topics::kTrajectory);
  ASSERT_TRUE(images.wait_for_matched(1, kMatch));
  ASSERT_TRUE(received.wait_for_matched(1, kMatch));

  constexpr int kImages = 5;
  for (int i = 0; i < kImages; ++i) {
    msg::RangeImage fake = dds::testing::pattern_image(99, 1000 + static_cast<std::uint64_t>(i));
    fake.request_id(1000 + static_cast<std::uint64_t>(i));
    EXPECT_TRUE(anonymous.fake_images.write(fake));
    msg::JointTrajectory t;
    t.request_id(2000 + static_cast<std::uint64_t>(i));
    EXPECT_TRUE(anonymous.fake_trajectories.write(t));
    msg::RangeImage real = dds::testing::pattern_image(7, static_cast<std::uint64_t>(i));
    real.request_id(static_cast<std::uint64_t>(i + 1));
    ASSERT_TRUE(images.write(real));
    ASSERT_TRUE(joints.write(dds::to_msg(dds::make_header("run", 0, "world"), vantage::Joints::Zero(),
                                         vantage::Joints::Zero())));
  }
  int taken = 0;
  for (const auto deadline = std::chrono::steady_clock::now() + 20s; taken < kImages && std::chrono::steady_clock::now() < deadline;) {
    if (auto m = received.wait_take(1s)) {
      EXPECT_LE(m->request_id(), static_cast<std::uint64_t>(kImages)) << "a stranger's image was accepted";
      ++taken;
    }
  }
  EXPECT_EQ(taken, kImages);
  // Each of the stranger's images was written before the sensor's image of the same round: one that
  // got through would have been taken above (and failed there) or be queued now, with no fixed wait.
  while (auto m = received.take()) ADD_FAILURE() << "accepted image " << m->request_id();
  EXPECT_FALSE(trajectories.take().has_value()) << "the arm's reader took a stranger's trajectory";
  EXPECT_EQ(trajectories.matched(), 0u);
  EXPECT_EQ(received.matched(), 1u);  // the secure sensor only
  EXPECT_EQ(images.matched(), 1u);    // mapping only

  // The stranger's own image reader and writer match each other (one participant), nothing else.
  EXPECT_EQ(anonymous.images.matched(), 1u);
  EXPECT_EQ(anonymous.fake_images.matched(), 1u);
  EXPECT_EQ(anonymous.joints.matched(), 0u);
  EXPECT_EQ(anonymous.fake_trajectories.matched(), 0u);
  int own = 0;
  while (auto m = anonymous.images.take()) {
    EXPECT_GE(m->request_id(), 1000u) << "the stranger received the sensor's image " << m->request_id();
    ++own;
  }
  EXPECT_EQ(own, kImages);
  EXPECT_FALSE(anonymous.joints.take().has_value());
  EXPECT_EQ(foreign_images.matched(), 0u);
  EXPECT_FALSE(foreign_images.take().has_value());
}

msg::JointTrajectory move_joint0(const std::array<double, 6>& from, double by_rad, std::uint64_t request_id) {
  msg::JointTrajectory t;
  t.header(dds::make_header("", 0, "world"));
  t.request_id(request_id);
  msg::TrajectoryPoint a, b;
  a.positions_rad(from);
  auto to = from;
  to[0] += by_rad;
  b.positions_rad(to);
  b.time_from_start_s(1.0);
  t.points().push_back(a);
  t.points().push_back(b);
  return t;
}

// The real arm (vantage_arm_sim, instant motions, exact encoders) with its identity. The
// coordinator's identity moves it; the monitor's, which may not write trajectories, cannot: it is
// refused the writer, and with permissions it signed itself (another CA) the arm never matches it.
TEST(Security, ACertifiedParticipantWithoutPermissionToWriteTrajectoriesCannotMoveTheArm) {
  const int domain = dds::test_domain_id();
  ChildProcess arm(VANTAGE_BIN_DIR "/vantage_arm_sim",
                   {"--scene", kBunny.string(), "--domain", std::to_string(domain), "--time-scale", "0",
                    "--no-encoder-error", "--security-dir", ids()("arm_sim")});

  // The monitor signs itself permissions to write trajectories, with a CA of its own (the foreign
  // one); its certificate is ours. Locally Fast DDS accepts them; the arm checks them against ours.
  const fs::path forged = ids().root / "forged_monitor";
  fs::create_directories(forged);
  for (const char* f : {"ca.pem", "cert.pem", "key.pem"}) fs::copy_file(ids().ours / "monitor" / f, forged / f);
  fs::copy_file(ids().foreign / "ca" / "ca.pem", forged / "permissions_ca.pem");
  const dds::security::Grant wish{"monitor", "forged", {topics::kTrajectory.name}, {topics::kJointState.name, topics::kMotionResult.name}};
  std::ofstream(forged / "permissions.xml") << dds::security::permissions_xml(wish, "2020-01-01T00:00:00", "2037-01-01T00:00:00");
  std::ofstream(forged / "governance.xml") << dds::security::governance_xml();
  sign_with(ids().foreign, forged / "permissions.xml", forged / "permissions.p7s");
  sign_with(ids().foreign, forged / "governance.xml", forged / "governance.p7s");

  dds::Participant coordinator(secure("coordinator", "coordinator", domain));
  auto trajectories = coordinator.writer(topics::kTrajectory);
  auto joints = coordinator.reader(topics::kJointState);
  auto results = coordinator.reader(topics::kMotionResult);
  ASSERT_TRUE(trajectories.wait_for_matched(1, kMatch)) << arm.output();
  ASSERT_TRUE(results.wait_for_matched(1, kMatch)) << arm.output();
  auto state = joints.wait_take(10s);
  ASSERT_TRUE(state.has_value()) << arm.output();
  const std::array<double, 6> start = state->positions_rad();

  // 1. Its own documents: the writer is refused.
  dds::Participant monitor(secure("monitor", "monitor", domain));
  EXPECT_THROW(monitor.writer(topics::kTrajectory), vantage::ConfigError);

  // 2. Self-signed permissions: a writer, which the arm never matches; what it writes moves nothing.
  dds::Participant impostor(dds::ParticipantOptions().with_name("impostor").with_domain(domain).with_security_dir(forged.string()));
  auto forged_trajectories = impostor.writer(topics::kTrajectory);
  EXPECT_FALSE(forged_trajectories.wait_for_matched(1, 5s));
  for (std::uint64_t id = 100; id < 105; ++id) EXPECT_TRUE(forged_trajectories.write(move_joint0(start, 0.2, id)));

  // 3. The coordinator's trajectory, written after the forged ones, on the same arm: executed, and
  // the first and only one answered. Its answer, not a fixed wait, marks the arm as past them.
  ASSERT_TRUE(trajectories.write(move_joint0(start, 0.1, 7)));
  auto result = results.wait_take(15s);
  ASSERT_TRUE(result.has_value()) << arm.output();
  EXPECT_EQ(result->request_id(), 7u);
  EXPECT_EQ(result->outcome(), msg::kMotionReached) << result->reason();
  EXPECT_NEAR(result->final_positions_rad()[0], start[0] + 0.1, 1e-6);
  while (auto r = results.take()) ADD_FAILURE() << "the arm answered trajectory " << r->request_id() << ": " << r->reason();
  // The latest joint states (the reader keeps 8): joint 1 at most where the coordinator's 0.1 rad
  // took it, never on the way to a forged 0.2, and the other joints where they started.
  int states = 0;
  while (auto s = joints.take()) {
    ++states;
    EXPECT_LE(s->positions_rad()[0], start[0] + 0.1 + 1e-6) << "joint 1 moved by a forged trajectory";
    for (int j = 1; j < 6; ++j) EXPECT_EQ(s->positions_rad()[j], start[j]) << "joint " << j + 1 << " moved";
  }
  EXPECT_GT(states, 0);
  EXPECT_EQ(arm.output().find("trajectory 10"), std::string::npos) << arm.output();
  arm.signal(SIGTERM);
  EXPECT_EQ(arm.wait(15s), 0) << arm.output();
}

// Captures the UDP payloads on lo to one DDS domain's ports (7400 + 250 x domain + 0..249) on a
// raw AF_PACKET socket (root, or CAP_NET_RAW).
class LoopbackCapture {
 public:
  explicit LoopbackCapture(int domain) : min_port_(7400 + 250 * domain), max_port_(min_port_ + 249) {
    fd_ = ::socket(AF_PACKET, SOCK_RAW, htons(ETH_P_ALL));
    if (fd_ < 0) return;
    sockaddr_ll addr{};
    addr.sll_family = AF_PACKET;
    addr.sll_protocol = htons(ETH_P_ALL);
    addr.sll_ifindex = static_cast<int>(::if_nametoindex("lo"));
    const int buffer = 64 << 20;
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &buffer, sizeof buffer);
    timeval tv{0, 100000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      ::close(fd_);
      fd_ = -1;
      return;
    }
    thread_ = std::thread([this] { loop(); });
  }
  ~LoopbackCapture() { stop(); }
  bool ok() const { return fd_ >= 0; }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    if (fd_ >= 0) {
      tpacket_stats stats{};
      socklen_t len = sizeof stats;
      if (::getsockopt(fd_, SOL_PACKET, PACKET_STATISTICS, &stats, &len) == 0) dropped_ = stats.tp_drops;
      ::close(fd_);
      fd_ = -1;
    }
  }
  const std::string& payloads() const { return payloads_; }
  std::size_t packets() const { return packets_; }
  unsigned dropped() const { return dropped_; }

 private:
  // Once stopped it reads on without blocking until the socket's queue is empty: every packet that
  // crossed lo before stop() (the kernel queues it for this socket as it is sent) is kept.
  void loop() {
    std::vector<unsigned char> frame(1 << 17);
    for (;;) {
      const bool draining = stop_;
      sockaddr_ll from{};
      socklen_t len = sizeof from;
      const ssize_t n = ::recvfrom(fd_, frame.data(), frame.size(), draining ? MSG_DONTWAIT : 0,
                                   reinterpret_cast<sockaddr*>(&from), &len);
      if (n <= 0) {
        if (draining) return;
        continue;
      }
      if (from.sll_pkttype == PACKET_OUTGOING) continue;  // lo shows each packet going out and coming in
      const auto size = static_cast<std::size_t>(n);
      if (size < sizeof(ether_header) + sizeof(iphdr) + sizeof(udphdr)) continue;
      const auto* eth = reinterpret_cast<const ether_header*>(frame.data());
      if (ntohs(eth->ether_type) != ETHERTYPE_IP) continue;
      const auto* ip = reinterpret_cast<const iphdr*>(frame.data() + sizeof(ether_header));
      if (ip->protocol != IPPROTO_UDP) continue;
      const std::size_t udp_at = sizeof(ether_header) + ip->ihl * 4u;
      if (size < udp_at + sizeof(udphdr)) continue;
      const auto* udp = reinterpret_cast<const udphdr*>(frame.data() + udp_at);
      const int port = ntohs(udp->dest);
      if (port < min_port_ || port > max_port_) continue;
      payloads_.append(reinterpret_cast<const char*>(frame.data() + udp_at + sizeof(udphdr)), size - udp_at - sizeof(udphdr));
      payloads_.append(16, '\0');  // packets never join into a match
      ++packets_;
    }
  }

  int min_port_, max_port_;
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::string payloads_;
  std::size_t packets_ = 0;
  unsigned dropped_ = 0;
};

struct SearchResult {
  int runs = 0;           ///< runs of consecutive ranges searched for
  int found = 0;          ///< of them found in the capture
  std::size_t packets = 0;
  std::size_t bytes = 0;
  unsigned dropped = 0;
  bool captured = false;
};

// vantage_arm_sim and vantage_sensor_sim over UDP (vantage.udp), secure or not; the test asks for a
// scan, takes the image, and searches the capture for 16 runs of 8 consecutive range values
// (32 bytes of float32 LE, as CDR carries them) spread over the image.
SearchResult scan_under_capture(bool secured, int domain, std::string& log) {
  SearchResult result;
  ::setenv("VANTAGE_DDS_PARTICIPANT", "vantage.udp", 1);  // for the service processes: no shared memory
  LoopbackCapture capture(domain);
  if (!capture.ok()) return result;
  result.captured = true;
  const auto identity = [&](const std::string& id) {
    return secured ? std::vector<std::string>{"--security-dir", ids()(id)} : std::vector<std::string>{};
  };
  auto with = [](std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  ChildProcess arm(VANTAGE_BIN_DIR "/vantage_arm_sim",
                   with({"--scene", kBunny.string(), "--domain", std::to_string(domain), "--time-scale", "0"}, identity("arm_sim")));
  ChildProcess sensor(VANTAGE_BIN_DIR "/vantage_sensor_sim",
                      with({"--scene", kBunny.string(), "--domain", std::to_string(domain)}, identity("sensor_sim")));
  dds::ParticipantOptions options = dds::ParticipantOptions().with_name("capture").with_domain(domain).with_profile("vantage.udp");
  if (secured) options.with_security_dir(ids()("coordinator"));
  else options.without_security();
  dds::Participant coordinator(options);
  auto requests = coordinator.writer(topics::kScanRequest);
  auto images = coordinator.reader(topics::kRangeImage);
  auto statuses = coordinator.reader(topics::kStatus);
  if (!requests.wait_for_matched(1, kMatch) || !images.wait_for_matched(1, kMatch)) {
    log = "the sensor did not match:\n" + sensor.output();
    return result;
  }
  // The sensor's heartbeat says when each of its inputs (the requests, the arm's joint states) is
  // connected: only then is a request sure to be served.
  const bool connected = vantage::test::wait_until(
      [&] {
        while (auto s = statuses.take()) {
          if (s->service().to_string() == dds::status_names::kSensor && s->unmatched_inputs() == 0) return true;
        }
        return false;
      },
      kMatch);
  if (!connected) {
    log = "the sensor's inputs never all matched:\n" + sensor.output() + arm.output();
    return result;
  }
  msg::ScanRequest request;
  request.header(dds::make_header("capture", 1, "world"));
  request.request_id(1);
  std::optional<msg::RangeImage> image;
  for (int attempt = 0; attempt < 5 && !image; ++attempt) {
    if (!requests.write(request)) break;
    image = images.wait_take(10s);
  }
  if (!image) {
    log = "no image:\n" + sensor.output() + arm.output();
    return result;
  }
  capture.stop();  // keeps what is queued: the image's packets crossed lo before it was taken
  sensor.signal(SIGTERM);
  arm.signal(SIGTERM);
  sensor.wait(15s);
  arm.wait(15s);

  const auto& r = image->ranges_m();
  const std::string& bytes = capture.payloads();
  constexpr std::size_t kRun = 8;
  for (int k = 0; k < 16; ++k) {
    // The first run of kRun finite values from this sixteenth of the image on.
    for (std::size_t i = r.size() * static_cast<std::size_t>(k) / 16; i + kRun <= r.size(); ++i) {
      bool finite = true;
      for (std::size_t j = 0; j < kRun && finite; ++j) finite = std::isfinite(r[i + j]);
      if (!finite) continue;
      std::string needle(kRun * sizeof(float), '\0');
      std::memcpy(needle.data(), &r[i], needle.size());  // float32 little endian, as CDR LE writes them
      ++result.runs;
      if (bytes.find(needle) != std::string::npos) ++result.found;
      break;
    }
  }
  result.packets = capture.packets();
  result.bytes = bytes.size();
  result.dropped = capture.dropped();
  return result;
}

TEST(Security, ACapturedSecureScanHoldsNoPlaintextRangesWhereAPlainOneDoes) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root (a raw AF_PACKET socket on lo); CI runs as root";
  std::string log;
  // The control first: the same search finds the ranges in a plain run's packets.
  const SearchResult plain = scan_under_capture(false, dds::test_domain_id(), log);
  ASSERT_TRUE(plain.captured) << "cannot open a raw socket on lo: " << std::strerror(errno);
  ASSERT_EQ(plain.runs, 16) << log;
  std::printf("plain:  %zu packets, %zu bytes, %u dropped, %d of %d runs of 8 ranges found\n", plain.packets,
              plain.bytes, plain.dropped, plain.found, plain.runs);
  // A run may straddle two fragments of the sample (64 KB each): a few of 16 may be missed.
  EXPECT_GE(plain.found, 14);

  const SearchResult secured = scan_under_capture(true, dds::reserve_domain_id(100, 130), log);
  ASSERT_EQ(secured.runs, 16) << log;
  std::printf("secure: %zu packets, %zu bytes, %u dropped, %d of %d runs of 8 ranges found\n", secured.packets,
              secured.bytes, secured.dropped, secured.found, secured.runs);
  // The image went through (ciphertext at least its size), and none of its ranges in clear.
  EXPECT_GT(secured.bytes, 256u * 256u * sizeof(float));
  EXPECT_EQ(secured.dropped, 0u);
  EXPECT_EQ(secured.found, 0);
}

}  // namespace
