#include "vantage/dds/participant.hpp"

#include <arpa/inet.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>
#include <typeinfo>

#include <fastdds/dds/core/status/LivelinessChangedStatus.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fmt/format.h>

#include "vantage/core/drop_counter.hpp"
#include "vantage/dds/security.hpp"
#include "vantage/logging/log.hpp"

#ifndef VANTAGE_DDS_DEFAULT_PROFILES
#define VANTAGE_DDS_DEFAULT_PROFILES "config/dds/profiles.xml"
#endif

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace vantage::dds {
namespace {

std::string env_or(const char* name, std::string fallback) {
  const char* value = std::getenv(name);
  return (value != nullptr && *value != '\0') ? std::string(value) : std::move(fallback);
}

// Fast DDS keeps loaded profiles in a process-wide manager and complains when a file is loaded
// twice: load each file once.
void load_profiles_once(const std::string& file) {
  static std::mutex mutex;
  static std::set<std::string> loaded;
  std::lock_guard lock(mutex);
  if (loaded.contains(file)) return;
  if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(file) != ReturnCode_t::RETCODE_OK) {
    throw ConfigError(fmt::format("{}: cannot load the Fast DDS XML profiles (set VANTAGE_DDS_PROFILES)", file));
  }
  loaded.insert(file);
}

// One IPv4 address of $VANTAGE_DDS_PEERS / $VANTAGE_DDS_ADDRESS as a UDPv4 locator without a port
// (Fast DDS gives it the domain's discovery ports).
eprosima::fastrtps::rtps::Locator_t udp_locator(const std::string& address, const char* variable) {
  in_addr parsed{};
  if (::inet_pton(AF_INET, address.c_str(), &parsed) != 1) {
    throw ConfigError(fmt::format("{}: '{}' is not an IPv4 address (dotted, like 10.231.0.1)", variable, address));
  }
  eprosima::fastrtps::rtps::Locator_t locator;
  locator.kind = LOCATOR_KIND_UDPv4;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(locator, address);
  return locator;
}

// Discovery by unicast to a fixed list of hosts instead of multicast or a discovery server.
// $VANTAGE_DDS_PEERS lists every host's address (this one's too), comma-separated;
// $VANTAGE_DDS_ADDRESS is this host's. The participant receives all its discovery and handshake
// traffic on one UDP port at that address (no multicast port, no shared-memory one), and announces
// itself to the discovery ports of participant ids 0..kPeerIdsPerHost-1 at each address (Fast DDS
// gives each participant of a host the next free id).
//
// A secure participant always discovers so, on 127.0.0.1 alone when the variables are not set:
// - several hosts: Fast DDS 2.9.1's discovery server does not work with DDS Security
//   (docs/security.md, "Several hosts"), so vantage_launch --secure --host-plan sets the plan's
//   addresses;
// - one port, so one receiving thread: Fast DDS 2.9.1 matches a newly discovered participant's
//   handshake endpoints (SecurityManager::match_builtin_endpoints) through one shared temporary
//   proxy without a lock, and participants announced on two ports at once (multicast and unicast,
//   UDP and shared memory) were matched on two threads at once: one of them then never got the
//   other's handshake request, and the pair never authenticated, silently (docs/security.md,
//   "A pair that never authenticated"; fixed upstream after 2.9.1, eProsima/Fast-DDS#3362).
constexpr std::uint32_t kPeerIdsPerHost = 32;

void apply_peer_discovery(fdds::DomainParticipantQos& qos, const std::string& profile, bool secure) {
  std::string peers = env_or("VANTAGE_DDS_PEERS", "");
  std::string own = env_or("VANTAGE_DDS_ADDRESS", "");
  if (peers.empty() && own.empty()) {
    if (!secure) return;
    if (!env_or("ROS_DISCOVERY_SERVER", "").empty())
      throw ConfigError("ROS_DISCOVERY_SERVER is set for a DDS Security participant: Fast DDS 2.9.1's discovery server "
                        "does not work with DDS Security (unset it; several hosts: VANTAGE_DDS_PEERS, docs/security.md)");
    peers = own = "127.0.0.1";
  }
  if (peers.empty() || own.empty()) {
    throw ConfigError(fmt::format("{} is set without {}: unicast discovery needs both (every host's address, and this "
                                  "host's)", peers.empty() ? "VANTAGE_DDS_ADDRESS" : "VANTAGE_DDS_PEERS",
                                  peers.empty() ? "VANTAGE_DDS_PEERS" : "VANTAGE_DDS_ADDRESS"));
  }
  // Fast DDS would turn the participant into that server's client and ignore the peers.
  if (!env_or("ROS_DISCOVERY_SERVER", "").empty())
    throw ConfigError("VANTAGE_DDS_PEERS and ROS_DISCOVERY_SERVER are both set: discover by unicast to the peers or "
                      "through the server, not both");
  auto& builtin = qos.wire_protocol().builtin;
  builtin.initialPeersList.clear();
  for (std::size_t start = 0; start <= peers.size();) {
    const std::size_t comma = std::min(peers.find(',', start), peers.size());
    builtin.initialPeersList.push_back(udp_locator(peers.substr(start, comma - start), "VANTAGE_DDS_PEERS"));
    start = comma + 1;
  }
  builtin.metatrafficMulticastLocatorList.clear();
  builtin.metatrafficUnicastLocatorList.clear();
  builtin.metatrafficUnicastLocatorList.push_back(udp_locator(own, "VANTAGE_DDS_ADDRESS"));
  // A copy of each UDPv4 transport with the wider peer range: the profile's own descriptors are
  // shared by every participant created from it.
  bool udp = false;
  for (auto& transport : qos.transport().user_transports) {
    if (auto descriptor = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(transport)) {
      auto wider = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(*descriptor);
      wider->maxInitialPeersRange = kPeerIdsPerHost;
      transport = wider;
      udp = true;
    }
  }
  if (!udp) {
    throw ConfigError(fmt::format("VANTAGE_DDS_PEERS: participant profile '{}' has no UDPv4 transport to discover the "
                                  "peers over (use vantage.udp)", profile));
  }
}

// Fast DDS's log, as its default consumer prints it (to stdout, the service's log), but with DDS
// Security's warnings too: its authentication plugin reports a handshake it rejects (a bad
// signature, a stale or foreign message) as a warning only, and Fast DDS drops warnings by default,
// so a pair that failed to authenticate left nothing in any log. Other categories' warnings stay out,
// and so does the cryptography plugin's "No key material yet": every message that arrives from a
// peer before its keys do, thousands in a normal start-up. Anyone who reaches the ports can send
// bad handshakes: the 1st to 10th warning is printed, then the 100th, 1000th, ... (docs/bounds.md).
class FastDdsLog : public eprosima::fastdds::dds::LogConsumer {
 public:
  void Consume(const eprosima::fastdds::dds::Log::Entry& entry) override {
    using Kind = eprosima::fastdds::dds::Log::Kind;
    const std::string_view category = entry.context.category != nullptr ? entry.context.category : "";
    if (entry.kind != Kind::Error && !(entry.kind == Kind::Warning && category.starts_with("SECURITY"))) return;
    std::string count;
    if (entry.kind == Kind::Warning) {
      if (entry.message == "No key material yet") return;
      if (!warnings_.count()) return;  // Fast DDS calls its consumers from its one logging thread
      if (warnings_.total() > 10) count = fmt::format(" ({} security warnings so far)", warnings_.total());
    }
    std::printf("%s [%.*s %s] %s%s\n", entry.timestamp.c_str(), static_cast<int>(category.size()), category.data(),
                entry.kind == Kind::Error ? "Error" : "Warning", entry.message.c_str(), count.c_str());
    std::fflush(stdout);
  }

 private:
  DropCounter warnings_;
};

void route_fastdds_log_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    namespace fl = eprosima::fastdds::dds;
    fl::Log::ClearConsumers();
    fl::Log::RegisterConsumer(std::make_unique<FastDdsLog>());
    fl::Log::SetVerbosity(fl::Log::Kind::Warning);
  });
}

// Bounded wait on a predicate over counters updated by DDS listeners.
template <typename Predicate>
bool wait_until(std::mutex& mutex, std::condition_variable& cv, std::chrono::nanoseconds timeout, Predicate predicate) {
  std::unique_lock lock(mutex);
  return cv.wait_for(lock, timeout, predicate);
}

}  // namespace

std::string resolve_profiles_file(const ParticipantOptions& options) {
  if (!options.profiles_file.empty()) return options.profiles_file;
  return env_or("VANTAGE_DDS_PROFILES", VANTAGE_DDS_DEFAULT_PROFILES);
}

void Notifier::notify() {
  {
    std::lock_guard lock(mutex_);
    ++count_;
  }
  cv_.notify_all();
}

std::uint64_t Notifier::count() const {
  std::lock_guard lock(mutex_);
  return count_;
}

std::uint64_t Notifier::wait_for(std::uint64_t seen, std::chrono::nanoseconds timeout) const {
  std::unique_lock lock(mutex_);
  cv_.wait_for(lock, timeout, [&] { return count_ != seen; });
  return count_;
}

namespace detail {

// What discovery and DDS Security did with each remote participant, in this process's log: which
// participants were seen, authenticated, refused or lost (debug level for the normal course, warn
// for a refusal or a lost lease). Fast DDS's own info messages are compiled out of Debian's build.
struct ParticipantEvents : fdds::DomainParticipantListener {
  std::shared_ptr<spdlog::logger> log = logging::get("dds");
  std::mutex mutex;
  // guid -> name of each participant discovered and not yet gone: no larger than Fast DDS's own table
  std::map<eprosima::fastrtps::rtps::GUID_t, std::string> names;

  static std::string str(const eprosima::fastrtps::rtps::GUID_t& guid) {
    std::ostringstream out;
    out << guid.guidPrefix;
    return out.str();
  }
  std::string name_of(const eprosima::fastrtps::rtps::GUID_t& guid) {
    std::lock_guard lock(mutex);
    const auto it = names.find(guid);
    return it == names.end() ? std::string("?") : it->second;
  }

  void on_participant_discovery(fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
    const auto& guid = info.info.m_guid;
    const std::string name = info.info.m_participantName.to_string();
    if (info.status == Status::DISCOVERED_PARTICIPANT) {
      {
        std::lock_guard lock(mutex);
        names[guid] = name;
      }
      log->debug("participant {} ({}) discovered", name, str(guid));
      return;
    }
    if (info.status != Status::REMOVED_PARTICIPANT && info.status != Status::DROPPED_PARTICIPANT) return;
    if (info.status == Status::REMOVED_PARTICIPANT) {
      log->debug("participant {} ({}) left", name, str(guid));
    } else {
      log->warn("participant {} ({}) dropped: nothing heard from it within its lease", name, str(guid));
    }
    std::lock_guard lock(mutex);
    names.erase(guid);
  }

  void onParticipantAuthentication(fdds::DomainParticipant*,
                                   eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHENTICATION_STATUS;
    if (info.status == Status::AUTHORIZED_PARTICIPANT) {
      log->debug("participant {} ({}) authenticated", name_of(info.guid), str(info.guid));
    } else {
      log->warn("participant {} ({}) refused by DDS Security (not authenticated)", name_of(info.guid), str(info.guid));
    }
  }
};

struct ParticipantImpl {
  fdds::DomainParticipant* participant = nullptr;
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  int domain_id = 0;
  std::string profile;
  std::string security_dir;
  std::shared_ptr<Notifier> notifier = std::make_shared<Notifier>();
  std::mutex mutex;                                   // guards the two maps
  std::map<std::string, fdds::TypeSupport> types;     // by type name
  std::map<std::string, fdds::Topic*> topics;         // by topic name
  std::shared_ptr<spdlog::logger> log = logging::get("dds");
  ParticipantEvents events;  // destroyed after the destructor has deleted the participant

  fdds::Topic* topic(std::string_view name, std::unique_ptr<fdds::TopicDataType> type) {
    std::lock_guard lock(mutex);
    const std::string type_name = type->getName();
    if (const auto known = types.find(type_name); known == types.end()) {
      fdds::TypeSupport support(type.release());
      if (support.register_type(participant) != ReturnCode_t::RETCODE_OK) {
        throw StartupError(fmt::format("cannot register type {} in the participant on domain {}", type_name, domain_id));
      }
      types.emplace(type_name, support);
    } else if (typeid(*known->second) != typeid(*type)) {
      // A raw and a typed endpoint of one type name: the registered type would (de)serialise the
      // other's samples as its own.
      throw std::logic_error(fmt::format("type {} is already registered in this participant as another kind (raw or "
                                         "typed): use a second participant", type_name));
    }
    const std::string topic_name(name);
    auto it = topics.find(topic_name);
    if (it != topics.end()) {
      if (it->second->get_type_name() != type_name) {
        throw std::logic_error(fmt::format("topic {} already has type {}, not {}", topic_name,
                                           it->second->get_type_name(), type_name));
      }
      return it->second;
    }
    fdds::Topic* created = participant->create_topic(topic_name, type_name, fdds::TOPIC_QOS_DEFAULT);
    if (created == nullptr) {
      throw StartupError(fmt::format("cannot create topic {} of type {} in the participant on domain {}", topic_name,
                                     type_name, domain_id));
    }
    topics.emplace(topic_name, created);
    return created;
  }

  ~ParticipantImpl() {
    if (participant == nullptr) return;
    participant->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }
};

struct WriterImpl : fdds::DataWriterListener {
  std::shared_ptr<ParticipantImpl> owner;
  fdds::DataWriter* writer = nullptr;
  std::string topic;
  mutable std::mutex mutex;
  mutable std::condition_variable cv;
  std::size_t matched = 0;

  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& info) override {
    {
      std::lock_guard lock(mutex);
      matched = static_cast<std::size_t>(std::max(0, info.current_count));
    }
    cv.notify_all();
  }

  ~WriterImpl() override {
    if (writer == nullptr) return;
    writer->set_listener(nullptr);
    owner->publisher->delete_datawriter(writer);
  }
};

struct ReaderImpl : fdds::DataReaderListener {
  std::shared_ptr<ParticipantImpl> owner;
  fdds::DataReader* reader = nullptr;
  std::string topic;
  mutable std::mutex mutex;
  mutable std::condition_variable cv;
  std::size_t matched = 0;
  std::size_t alive = 0;
  std::atomic<std::uint64_t> rejected{0};
  std::atomic<std::uint64_t> accepted{0};

  void on_data_available(fdds::DataReader*) override { owner->notifier->notify(); }

  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& info) override {
    {
      std::lock_guard lock(mutex);
      matched = static_cast<std::size_t>(std::max(0, info.current_count));
    }
    cv.notify_all();
    owner->notifier->notify();
  }

  void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& status) override {
    {
      std::lock_guard lock(mutex);
      alive = static_cast<std::size_t>(std::max(0, status.alive_count));
    }
    cv.notify_all();
    owner->notifier->notify();
  }

  ~ReaderImpl() override {
    if (reader == nullptr) return;
    reader->set_listener(nullptr);
    owner->subscriber->delete_datareader(reader);
  }
};

std::shared_ptr<WriterImpl> make_writer(const std::shared_ptr<ParticipantImpl>& participant, std::string_view topic,
                                        std::string_view role, std::unique_ptr<fdds::TopicDataType> type,
                                        std::optional<std::chrono::nanoseconds> heartbeat_period) {
  fdds::Topic* t = participant->topic(topic, std::move(type));
  auto impl = std::make_shared<WriterImpl>();
  impl->owner = participant;
  impl->topic = std::string(topic);
  const std::string profile = fmt::format("{}.writer", role);
  if (heartbeat_period) {
    fdds::DataWriterQos qos;
    if (participant->publisher->get_datawriter_qos_from_profile(profile, qos) == ReturnCode_t::RETCODE_OK) {
      const auto s = std::chrono::duration_cast<std::chrono::seconds>(*heartbeat_period);
      qos.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(
          static_cast<std::int32_t>(s.count()), static_cast<std::uint32_t>((*heartbeat_period - s).count()));
      impl->writer = participant->publisher->create_datawriter(t, qos, impl.get());
    }
  } else {
    impl->writer = participant->publisher->create_datawriter_with_profile(t, profile, impl.get());
  }
  if (impl->writer == nullptr) {
    if (!participant->security_dir.empty()) {
      throw ConfigError(fmt::format("cannot create a DataWriter for {}: the permissions of identity {} do not let it publish "
                                    "that topic (docs/security.md), or profile {} is bad", topic,
                                    participant->security_dir, profile));
    }
    throw ConfigError(fmt::format("cannot create a DataWriter for {} with profile {} (check config/dds/profiles.xml)",
                                  topic, profile));
  }
  return impl;
}

std::shared_ptr<ReaderImpl> make_reader(const std::shared_ptr<ParticipantImpl>& participant, std::string_view topic,
                                        std::string_view role, std::unique_ptr<fdds::TopicDataType> type) {
  fdds::Topic* t = participant->topic(topic, std::move(type));
  auto impl = std::make_shared<ReaderImpl>();
  impl->owner = participant;
  impl->topic = std::string(topic);
  const std::string profile = fmt::format("{}.reader", role);
  impl->reader = participant->subscriber->create_datareader_with_profile(t, profile, impl.get());
  if (impl->reader == nullptr) {
    if (!participant->security_dir.empty()) {
      throw ConfigError(fmt::format("cannot create a DataReader for {}: the permissions of identity {} do not let it subscribe to "
                                    "that topic (docs/security.md), or profile {} is bad", topic,
                                    participant->security_dir, profile));
    }
    throw ConfigError(fmt::format("cannot create a DataReader for {} with profile {} (check config/dds/profiles.xml)",
                                  topic, profile));
  }
  return impl;
}

bool write(WriterImpl& writer, const void* sample) {
  // Fast DDS 2.x takes a non-const pointer but does not modify the sample.
  return writer.writer->write(const_cast<void*>(sample));
}

std::size_t writer_matched(const WriterImpl& writer) {
  std::lock_guard lock(writer.mutex);
  return writer.matched;
}

bool writer_wait_matched(const WriterImpl& writer, std::size_t count, std::chrono::nanoseconds timeout) {
  return wait_until(writer.mutex, writer.cv, timeout, [&] { return writer.matched >= count; });
}

bool writer_wait_acknowledged(const WriterImpl& writer, std::chrono::nanoseconds timeout) {
  const auto seconds = std::chrono::duration_cast<std::chrono::seconds>(timeout);
  const eprosima::fastrtps::Duration_t duration(static_cast<std::int32_t>(seconds.count()),
                                                static_cast<std::uint32_t>((timeout - seconds).count()));
  return writer.writer->wait_for_acknowledgments(duration) == ReturnCode_t::RETCODE_OK;
}

const std::string& writer_topic(const WriterImpl& writer) { return writer.topic; }

bool reader_take(ReaderImpl& reader, void* sample) {
  fdds::SampleInfo info;
  while (reader.reader->take_next_sample(sample, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data) return true;  // others are disposal/unregistration notices
  }
  return false;
}

void reader_rejected(ReaderImpl& reader, const Error& error) {
  const auto n = ++reader.rejected;
  // A flood of bad samples must not fill the disk with one line each: the 1st to 10th, then the
  // 100th, 1000th, ... are logged (docs/bounds.md); all are counted (ServiceStatus.rejected_count).
  bool log = n <= 10;
  for (std::uint64_t p = 100; !log && p <= n && p <= UINT64_MAX / 10; p *= 10) log = p == n;
  if (log) reader.owner->log->warn("rejected a sample on {} ({} so far): {}", reader.topic, n, error.message);
}

void reader_accepted(ReaderImpl& reader) { ++reader.accepted; }
std::uint64_t reader_rejected_count(const ReaderImpl& reader) { return reader.rejected.load(); }
std::uint64_t reader_accepted_count(const ReaderImpl& reader) { return reader.accepted.load(); }

std::size_t reader_matched(const ReaderImpl& reader) {
  std::lock_guard lock(reader.mutex);
  return reader.matched;
}

std::size_t reader_alive_writers(const ReaderImpl& reader) {
  std::lock_guard lock(reader.mutex);
  return reader.alive;
}

bool reader_wait_matched(const ReaderImpl& reader, std::size_t count, std::chrono::nanoseconds timeout) {
  return wait_until(reader.mutex, reader.cv, timeout, [&] { return reader.matched >= count; });
}

const std::string& reader_topic(const ReaderImpl& reader) { return reader.topic; }
const std::shared_ptr<Notifier>& reader_notifier(const ReaderImpl& reader) { return reader.owner->notifier; }

}  // namespace detail

Participant::Participant(const ParticipantOptions& options) : impl_(std::make_shared<detail::ParticipantImpl>()) {
  route_fastdds_log_once();
  const std::string file = resolve_profiles_file(options);
  load_profiles_once(file);
  impl_->profile = !options.profile.empty() ? options.profile : env_or("VANTAGE_DDS_PARTICIPANT", "vantage.local");
  if (options.domain_id >= 0) {
    impl_->domain_id = options.domain_id;
  } else {
    // VANTAGE_DOMAIN is the name docs/contracts.md gives the nodes' --domain default.
    const std::string env = env_or("VANTAGE_DDS_DOMAIN", env_or("VANTAGE_DOMAIN", "0"));
    char* end = nullptr;
    const long id = std::strtol(env.c_str(), &end, 10);
    if (end == env.c_str() || *end != '\0' || id < 0 || id > 232) {
      throw ConfigError(fmt::format("VANTAGE_DDS_DOMAIN: '{}' is not a domain id in 0..232", env));
    }
    impl_->domain_id = static_cast<int>(id);
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(impl_->profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw ConfigError(fmt::format("{}: no participant profile '{}' (VANTAGE_DDS_PARTICIPANT)", file, impl_->profile));
  }
  qos.name(options.name.empty() ? std::string("vantage") : options.name);
  if (!options.plain) impl_->security_dir = !options.security_dir.empty() ? options.security_dir : env_or(security::kSecurityDirEnv, "");
  if (!impl_->security_dir.empty()) {
    for (auto& [name, value] : security::participant_properties(impl_->security_dir)) {
      qos.properties().properties().emplace_back(std::move(name), std::move(value));
    }
  }
  apply_peer_discovery(qos, impl_->profile, !impl_->security_dir.empty());
  // The listener gets no entity statuses (StatusMask::none): readers and writers have their own;
  // participant discovery and authentication reach it regardless of the mask.
  impl_->participant = factory->create_participant(static_cast<fdds::DomainId_t>(impl_->domain_id), qos,
                                                   &impl_->events, fdds::StatusMask::none());
  if (impl_->participant == nullptr) {
    if (!impl_->security_dir.empty()) {
      // Fast DDS logs the plugin's own reason (a bad signature, an expired or foreign certificate,
      // a subject its permissions do not name) just before.
      throw ConfigError(fmt::format("{}: DDS Security refused this participant on domain {} (identity folder {}: its "
                                    "certificate, key, governance or permissions; Fast DDS's error above says which)",
                                    impl_->security_dir, impl_->domain_id, impl_->security_dir));
    }
    // The profile loaded: what is left is the machine (ports, shared memory), not the input.
    throw StartupError(fmt::format("{}: cannot create a participant on domain {} with profile '{}' (Fast DDS's error "
                                   "above says why)",
                                   file, impl_->domain_id, impl_->profile));
  }
  impl_->publisher = impl_->participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  impl_->subscriber = impl_->participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (impl_->publisher == nullptr || impl_->subscriber == nullptr) {
    throw StartupError(fmt::format("cannot create the DDS publisher and subscriber of the participant on domain {}",
                                   impl_->domain_id));
  }
}

Participant::~Participant() = default;
Participant::Participant(Participant&&) noexcept = default;
Participant& Participant::operator=(Participant&&) noexcept = default;

int Participant::domain_id() const { return impl_->domain_id; }
const std::string& Participant::profile() const { return impl_->profile; }
const std::string& Participant::security_dir() const { return impl_->security_dir; }
const std::shared_ptr<Notifier>& Participant::notifier() const { return impl_->notifier; }
fdds::DomainParticipant* Participant::native() const { return impl_->participant; }

}  // namespace vantage::dds
