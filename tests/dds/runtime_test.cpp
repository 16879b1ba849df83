// The DDS runtime in one process: the QoS each role profile gives, the shared-memory segment,
// durable snapshots for late joiners, the wait loop (handlers off the DDS threads, timers, a
// throwing handler), status heartbeats with liveliness, unicast discovery, how Fast DDS's log is
// printed, and test domain ids.

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/dds/log/Log.hpp>
#include <fastrtps/utils/IPLocator.h>
#include <gtest/gtest.h>

#include "support/test_images.hpp"
#include "support/wait.hpp"
#include "vantage/core/process.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/dds/status_publisher.hpp"
#include "vantage/dds/wait_loop.hpp"

namespace vantage::dds {
namespace {

using namespace std::chrono_literals;
namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

ParticipantOptions options(const std::string& name) { return ParticipantOptions().with_name(name).with_domain(test_domain_id()); }

TEST(Profiles, RolesGiveTheirQos) {
  Participant participant(options("qos"));
  fdds::Publisher* publisher = participant.native()->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  fdds::Subscriber* subscriber = participant.native()->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  ASSERT_NE(publisher, nullptr);
  ASSERT_NE(subscriber, nullptr);
  fdds::DataWriterQos w;
  fdds::DataReaderQos r;

  ASSERT_EQ(publisher->get_datawriter_qos_from_profile("sensor_data.writer", w), ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(w.history().kind, fdds::KEEP_ALL_HISTORY_QOS);
  EXPECT_EQ(w.durability().kind, fdds::VOLATILE_DURABILITY_QOS);
  EXPECT_EQ(w.endpoint().history_memory_policy, eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE);
  EXPECT_EQ(w.resource_limits().max_samples, 32);
  EXPECT_EQ(w.reliable_writer_qos().times.heartbeatPeriod, eprosima::fastrtps::Duration_t(0, 50000000));
  ASSERT_EQ(subscriber->get_datareader_qos_from_profile("sensor_data.reader", r), ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(r.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(r.history().kind, fdds::KEEP_ALL_HISTORY_QOS);

  for (const char* role : {"map_snapshot", "map_delta", "state", "status"}) {
    ASSERT_EQ(publisher->get_datawriter_qos_from_profile(std::string(role) + ".writer", w), ReturnCode_t::RETCODE_OK) << role;
    EXPECT_EQ(w.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS) << role;
    EXPECT_EQ(w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS) << role;
    ASSERT_EQ(subscriber->get_datareader_qos_from_profile(std::string(role) + ".reader", r), ReturnCode_t::RETCODE_OK) << role;
    EXPECT_EQ(r.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS) << role;
  }
  ASSERT_EQ(publisher->get_datawriter_qos_from_profile("map_snapshot.writer", w), ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(w.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(w.history().depth, 1);
  ASSERT_EQ(publisher->get_datawriter_qos_from_profile("map_delta.writer", w), ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(w.history().depth, 32);

  ASSERT_EQ(publisher->get_datawriter_qos_from_profile("status.writer", w), ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(w.liveliness().kind, fdds::AUTOMATIC_LIVELINESS_QOS);
  EXPECT_EQ(w.liveliness().lease_duration, eprosima::fastrtps::Duration_t(3, 0));
  EXPECT_EQ(w.liveliness().announcement_period, eprosima::fastrtps::Duration_t(1, 0));
  ASSERT_EQ(subscriber->get_datareader_qos_from_profile("status.reader", r), ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(r.liveliness().lease_duration, eprosima::fastrtps::Duration_t(3, 0));

  for (const char* role : {"event", "command"}) {
    ASSERT_EQ(publisher->get_datawriter_qos_from_profile(std::string(role) + ".writer", w), ReturnCode_t::RETCODE_OK) << role;
    EXPECT_EQ(w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS) << role;
    EXPECT_EQ(w.durability().kind, fdds::VOLATILE_DURABILITY_QOS) << role;
  }
  participant.native()->delete_publisher(publisher);
  participant.native()->delete_subscriber(subscriber);
}

TEST(Profiles, LocalParticipantHasA32MbSharedMemorySegmentAndUdpFallback) {
  Participant participant(options("transports"));
  EXPECT_EQ(participant.profile(), "vantage.local");
  fdds::DomainParticipantQos qos;
  ASSERT_EQ(participant.native()->get_qos(qos), ReturnCode_t::RETCODE_OK);
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  bool shm = false, udp = false;
  for (const auto& t : qos.transport().user_transports) {
    if (auto* d = dynamic_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor*>(t.get())) {
      shm = true;
      EXPECT_EQ(d->segment_size(), 32u << 20);
    }
    if (auto* d = dynamic_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(t.get())) {
      udp = true;
      EXPECT_EQ(d->receiveBufferSize, 4u << 20);
    }
  }
  EXPECT_TRUE(shm);
  EXPECT_TRUE(udp);
}

TEST(Profiles, BadProfileNameIsAConfigError) {
  EXPECT_THROW(Participant(ParticipantOptions().with_domain(test_domain_id()).with_profile("no.such.profile")), ConfigError);
  EXPECT_THROW(Participant(ParticipantOptions().with_domain(test_domain_id()).with_profiles_file("/nonexistent/profiles.xml")), ConfigError);
}

// Fast DDS refusing a topic or its type is a start-up failure (exit code 5, like the participant),
// not a bug (1). Both are provoked through the native participant, behind the wrapper's back: a
// topic name another type holds, and a type name another type support holds.
TEST(Profiles, ATopicOrTypeFastDdsRefusesIsAStartupError) {
  Participant participant(options("refused"));
  fdds::TypeSupport other(new msg::StageTimingPubSubType());
  ASSERT_EQ(other.register_type(participant.native()), ReturnCode_t::RETCODE_OK);
  ASSERT_NE(participant.native()->create_topic("vantage/test/taken", other.get_type_name(), fdds::TOPIC_QOS_DEFAULT), nullptr);
  const Topic<msg::ServiceStatus> taken{"vantage/test/taken", role::kStatus};
  const auto message = [&](const auto& topic) -> std::string {
    try {
      auto writer = participant.writer(topic);
    } catch (const StartupError& e) {
      return e.what();
    }
    return "no StartupError";
  };
  EXPECT_NE(message(taken).find("cannot create topic vantage/test/taken of type vantage::msg::ServiceStatus"), std::string::npos)
      << message(taken);
  EXPECT_EQ(run_main("test", [&] { auto writer = participant.writer(taken); return 0; }), kExitDdsStartup);

  auto* impostor = new msg::StageTimingPubSubType();
  impostor->setName("vantage::msg::MapDelta");
  fdds::TypeSupport impostor_support(impostor);
  ASSERT_EQ(impostor_support.register_type(participant.native()), ReturnCode_t::RETCODE_OK);
  EXPECT_NE(message(topics::kMapDelta).find("cannot register type vantage::msg::MapDelta"), std::string::npos)
      << message(topics::kMapDelta);
}

// Unicast discovery ($VANTAGE_DDS_PEERS, $VANTAGE_DDS_ADDRESS; what secure participants use):
// discovery on one UDP port at the address, no multicast, the peers asked at 32 participant ids.
struct PeerEnv {
  PeerEnv(const char* peers, const char* address) {
    if (peers != nullptr) ::setenv("VANTAGE_DDS_PEERS", peers, 1);
    if (address != nullptr) ::setenv("VANTAGE_DDS_ADDRESS", address, 1);
  }
  ~PeerEnv() {
    ::unsetenv("VANTAGE_DDS_PEERS");
    ::unsetenv("VANTAGE_DDS_ADDRESS");
  }
};

TEST(PeerDiscovery, TwoParticipantsMeetByUnicastAloneOnOnePortEach) {
  const int domain = test_domain_id();
  PeerEnv env("127.0.0.1", "127.0.0.1");
  Participant a(ParticipantOptions().with_name("a").with_domain(domain));
  Participant b(ParticipantOptions().with_name("b").with_domain(domain));
  for (const Participant* p : {&a, &b}) {
    const auto qos = p->native()->get_qos();
    const auto& builtin = qos.wire_protocol().builtin;
    EXPECT_TRUE(builtin.metatrafficMulticastLocatorList.empty());
    ASSERT_EQ(builtin.metatrafficUnicastLocatorList.size(), 1u);
    const auto& locator = *builtin.metatrafficUnicastLocatorList.begin();
    EXPECT_EQ(locator.kind, LOCATOR_KIND_UDPv4);
    EXPECT_EQ(eprosima::fastrtps::rtps::IPLocator::toIPv4string(locator), "127.0.0.1");
    EXPECT_EQ(builtin.initialPeersList.size(), 1u);
    bool wider = false;
    for (const auto& t : qos.transport().user_transports)
      if (auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t))
        wider = udp->maxInitialPeersRange == 32;
    EXPECT_TRUE(wider);
  }
  auto images = a.writer(topics::kRangeImage);
  auto received = b.reader(topics::kRangeImage);
  ASSERT_TRUE(images.wait_for_matched(1, 10s));
  const msg::RangeImage sent = testing::pattern_image(4, 1);
  ASSERT_TRUE(images.write(sent));
  const auto got = received.wait_take(10s);
  ASSERT_TRUE(got.has_value());
  ASSERT_EQ(got->ranges_m().size(), sent.ranges_m().size());
  EXPECT_EQ(std::memcmp(got->ranges_m().data(), sent.ranges_m().data(), sent.ranges_m().size() * sizeof(float)), 0);
}

TEST(PeerDiscovery, AMissingOrBadAddressIsAConfigErrorNamingTheVariable) {
  const auto message = [](const char* peers, const char* address) {
    PeerEnv env(peers, address);
    try {
      Participant p(ParticipantOptions().with_domain(test_domain_id()));
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("127.0.0.1", nullptr).find("VANTAGE_DDS_PEERS is set without VANTAGE_DDS_ADDRESS"), std::string::npos);
  EXPECT_NE(message("10.0.0.1,10.0.0.300", "10.0.0.1").find("VANTAGE_DDS_PEERS: '10.0.0.300' is not an IPv4 address"),
            std::string::npos);
  EXPECT_NE(message("127.0.0.1", "localhost").find("VANTAGE_DDS_ADDRESS: 'localhost'"), std::string::npos);
  EXPECT_NE(message("127.0.0.1,", "127.0.0.1").find("VANTAGE_DDS_PEERS: ''"), std::string::npos);
}

// Fast DDS's log as every process prints it (participant.cpp): errors, and DDS Security's warnings
// sparingly (1..10, 100, ...); not its other warnings, nor the crypto plugin's start-up noise.
TEST(FastDdsLog, SecurityWarningsArePrintedSparinglyOtherWarningsNot) {
  Participant participant(options("log"));  // installs the log consumer
  ::testing::internal::CaptureStdout();
  for (int i = 0; i < 150; ++i) EPROSIMA_LOG_WARNING(SECURITY, "a handshake rejected for the test");
  for (int i = 0; i < 5; ++i) EPROSIMA_LOG_WARNING(SECURITY_CRYPTO, "No key material yet");
  for (int i = 0; i < 5; ++i) EPROSIMA_LOG_WARNING(RTPS_MSG_IN, "another category's warning");
  EPROSIMA_LOG_ERROR(RTPS_PDP, "an error for the test");
  fdds::Log::Flush();
  const std::string out = ::testing::internal::GetCapturedStdout();
  const auto count = [&](const std::string& what) {
    std::size_t n = 0;
    for (auto at = out.find(what); at != std::string::npos; at = out.find(what, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("[SECURITY Warning] a handshake rejected for the test"), 11u) << out;
  EXPECT_EQ(count("(100 security warnings so far)"), 1u) << out;
  EXPECT_EQ(count("No key material yet"), 0u);
  EXPECT_EQ(count("another category's warning"), 0u);
  EXPECT_EQ(count("[RTPS_PDP Error] an error for the test"), 1u) << out;
}

TEST(Domain, TestDomainIdIsUsable) {
  const int id = test_domain_id();
  EXPECT_GE(id, 0);
  EXPECT_LE(id, 232);
  EXPECT_EQ(id, test_domain_id());
}

// Two test processes (or a run and a test) that shared a domain would see each other's samples.
TEST(Domain, AReservedIdIsLockedAndNotHandedOutAgain) {
  auto held_elsewhere = [](int id) {  // a second open file description cannot take the lock
    const auto path = std::filesystem::temp_directory_path() / ("vantage-dds-domain-" + std::to_string(id) + ".lock");
    const int fd = ::open(path.c_str(), O_RDONLY);
    if (fd < 0) return false;
    const bool locked = ::flock(fd, LOCK_EX | LOCK_NB) != 0;
    ::close(fd);
    return locked;
  };
  const int a = reserve_domain_id(100, 130), b = reserve_domain_id(100, 130);
  EXPECT_NE(a, b);
  for (int id : {a, b, test_domain_id()}) {
    EXPECT_GE(id, 100);
    EXPECT_LT(id, 230);
    EXPECT_TRUE(held_elsewhere(id)) << id;
  }
  const int clamped = reserve_domain_id(230, 50);  // Fast DDS's ports overflow above 232
  EXPECT_GE(clamped, 230);
  EXPECT_LE(clamped, 232);
}

TEST(Durability, LateReaderGetsTheLatestSnapshot) {
  Participant mapping(options("mapping"));
  auto writer = mapping.writer(topics::kMapSnapshot);
  for (std::uint64_t version = 1; version <= 3; ++version) {
    msg::MapSnapshot s;
    s.header(make_header("run", version, "world"));
    s.version(version);
    s.grid().voxel_m(0.01);
    s.grid().dims({8, 8, 8});
    s.payload({1, 2, 3});
    ASSERT_TRUE(writer.write(s));
  }
  Participant late(options("late"));
  auto reader = late.reader(topics::kMapSnapshot);
  auto snapshot = reader.wait_take(10s);
  ASSERT_TRUE(snapshot.has_value());
  EXPECT_EQ(snapshot->version(), 3u);  // KEEP_LAST 1: only the latest
  EXPECT_FALSE(reader.wait_take(300ms).has_value());
}

TEST(WaitLoop, HandlersRunOnTheLoopThreadAndSurviveExceptions) {
  Participant a(options("a"));
  Participant b(options("b"));
  auto writer = a.writer(topics::kScanRequest);
  auto reader = b.reader(topics::kScanRequest);
  ASSERT_TRUE(writer.wait_for_matched(1, 10s));
  WaitLoop loop(b);
  std::vector<std::uint64_t> seen;
  const auto loop_thread = std::this_thread::get_id();
  bool off_thread = false;
  loop.on(reader, [&](msg::ScanRequest&& request) {
    off_thread |= std::this_thread::get_id() != loop_thread;
    if (request.request_id() == 2) throw std::runtime_error("handler failure on purpose");
    seen.push_back(request.request_id());
    if (request.request_id() == 4) loop.stop();
  });
  for (std::uint64_t id = 1; id <= 4; ++id) {
    msg::ScanRequest r;
    r.header(make_header("run", id, "world"));
    r.request_id(id);
    ASSERT_TRUE(writer.write(r));
  }
  const auto start = std::chrono::steady_clock::now();
  while (!loop.stopped() && std::chrono::steady_clock::now() - start < 10s) loop.spin_once(100ms);
  EXPECT_EQ(seen, (std::vector<std::uint64_t>{1, 3, 4}));
  EXPECT_EQ(loop.handler_failures(), 1u);
  EXPECT_FALSE(off_thread);
}

TEST(WaitLoop, TimersRunUntilStopped) {
  Participant p(options("timers"));
  WaitLoop loop(p);
  int ticks = 0;
  loop.every(5ms, [&] {
    if (++ticks == 3) loop.stop();
  });
  loop.every(1ms, [] { throw std::runtime_error("a failing task does not stop the others"); });
  const auto start = std::chrono::steady_clock::now();
  while (!loop.stopped() && std::chrono::steady_clock::now() - start < 10s) loop.spin_once(100ms);
  EXPECT_EQ(ticks, 3);
  EXPECT_GE(loop.handler_failures(), 1u);
}

TEST(WaitLoop, StopRequestEndsRun) {
  Participant p(options("stop"));
  WaitLoop loop(p);
  clear_stop();
  // The stop comes from another thread once run() is under way (its first tick), as a signal would.
  std::atomic<bool> running{false};
  loop.every(1ms, [&] { running = true; });
  std::thread stopper([&] {
    vantage::test::wait_until([&] { return running.load(); }, 10s);
    request_stop();  // even if it never ticked (then the check below fails), so run() returns
  });
  loop.run();  // returns only because of request_stop (what SIGINT/SIGTERM do)
  stopper.join();
  EXPECT_TRUE(running);
  EXPECT_TRUE(stop_requested());
  clear_stop();
}

// The run id is the constructor's: the very first heartbeat (published as the service starts)
// already names the run, so a recorder or monitor never sees the service outside it.
TEST(Status, FirstHeartbeatCarriesTheRunId) {
  Participant monitor(options("monitor"));
  auto reader = monitor.reader(topics::kStatus);
  Participant service(options("service"));
  StatusPublisher status(service, "mapping", "run-7");
  const auto first = reader.wait_take(10s);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->service().to_string(), "mapping");
  EXPECT_EQ(first->header().run_id().to_string(), "run-7");
}

TEST(Status, HeartbeatCarriesStateTimingAndLiveliness) {
  Participant monitor(options("monitor"));
  auto reader = monitor.reader(topics::kStatus);
  {
    Participant service(options("service"));
    StatusPublisher status(service, "mapping", "");
    status.set_versions(5, 2);
    status.set_last_sequence(9);
    status.record("integrate", 0.020);
    status.record("integrate", 0.040);
    status.set_state(msg::kStateReady, "waiting");
    std::optional<msg::ServiceStatus> ready;
    const auto start = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - start < 10s) {
      auto s = reader.wait_take(1s);
      if (s && s->state() == msg::kStateReady) {
        ready = s;
        break;
      }
    }
    ASSERT_TRUE(ready.has_value());
    EXPECT_EQ(ready->service().to_string(), "mapping");
    EXPECT_EQ(ready->map_version(), 5u);
    EXPECT_EQ(ready->model_version(), 2u);
    EXPECT_EQ(ready->last_sequence(), 9u);
    ASSERT_EQ(ready->stages().size(), 1u);
    EXPECT_EQ(ready->stages()[0].count(), 2u);
    EXPECT_DOUBLE_EQ(ready->stages()[0].mean_s(), 0.030);
    EXPECT_DOUBLE_EQ(ready->stages()[0].max_s(), 0.040);
    // Liveliness is its own notification: it may come after the data.
    EXPECT_TRUE(test::wait_until([&] { return reader.alive_writers() == 1u; }, 10s)) << reader.alive_writers();
  }
  // The service is gone: its last word was kStateStopping, and no writer is alive any more.
  std::optional<msg::ServiceStatus> last;
  while (auto s = reader.wait_take(1s)) last = s;
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(last->state(), msg::kStateStopping);
  EXPECT_TRUE(test::wait_until([&] { return reader.alive_writers() == 0u; }, 10s)) << reader.alive_writers();
}

TEST(Status, CountsInputsNoWriterIsMatchedToUntilOneIs) {
  Participant monitor(options("monitor"));
  auto statuses = monitor.reader(topics::kStatus);
  Participant service(options("service"));
  auto input = service.reader(topics::kRangeImage);
  StatusPublisher status(service, "mapping", "");
  status.watch(input);
  WaitLoop loop(service);
  status.attach(loop);
  // Spins the service's loop until the monitor's latest status counts `unmatched` (10 s at most).
  std::optional<msg::ServiceStatus> latest;
  const auto spin_until = [&](std::uint32_t unmatched) {
    const auto start = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - start < 10s) {
      loop.spin_once(20ms);
      while (auto s = statuses.take()) latest = s;
      if (latest && latest->unmatched_inputs() == unmatched) return true;
    }
    return false;
  };
  ASSERT_TRUE(spin_until(1u));
  Participant sensor(options("sensor"));
  auto writer = sensor.writer(topics::kRangeImage);
  EXPECT_TRUE(spin_until(0u));  // published on the change, not a heartbeat later
  EXPECT_EQ(input.matched(), 1u);
}

// The readers each output's writer has matched, by topic in the order watched: what a peer waits
// for before it expects every sample (a reader's own match is one-sided).
TEST(Status, ListsTheReadersEachOutputHasMatched) {
  Participant monitor(options("monitor"));
  auto statuses = monitor.reader(topics::kStatus);
  Participant service(options("service"));
  auto deltas = service.writer(topics::kMapDelta);
  auto snapshots = service.writer(topics::kMapSnapshot);
  StatusPublisher status(service, "mapping", "");
  status.watch_output(deltas);
  status.watch_output(snapshots);
  WaitLoop loop(service);
  status.attach(loop);
  std::optional<msg::ServiceStatus> latest;
  const auto spin_until = [&](std::uint32_t delta_readers, std::uint32_t snapshot_readers) {
    const auto start = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - start < 10s) {
      loop.spin_once(20ms);
      while (auto s = statuses.take()) latest = s;
      if (latest && latest->outputs().size() == 2 && latest->outputs()[0].matched_readers() == delta_readers &&
          latest->outputs()[1].matched_readers() == snapshot_readers)
        return true;
    }
    return false;
  };
  ASSERT_TRUE(spin_until(0, 0));
  EXPECT_EQ(latest->outputs()[0].topic().to_string(), topics::kMapDelta.name);
  EXPECT_EQ(latest->outputs()[1].topic().to_string(), topics::kMapSnapshot.name);
  Participant nbv(options("nbv"));
  auto a = nbv.reader(topics::kMapDelta);
  {
    Participant motion(options("motion"));
    auto b = motion.reader(topics::kMapDelta);
    auto c = motion.reader(topics::kMapSnapshot);
    EXPECT_TRUE(spin_until(2, 1));  // published on the change, not a heartbeat later
  }
  EXPECT_TRUE(spin_until(1, 0));  // a reader gone is unmatched too
}

}  // namespace
}  // namespace vantage::dds
