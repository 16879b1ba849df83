#pragma once
// The DDS runtime of every Vantage process: a DomainParticipant built from the XML profiles in
// config/dds/, and typed writers and readers whose QoS comes from the topic's role profile.
//
//   vantage::dds::Participant participant(vantage::dds::ParticipantOptions().with_name("mapping"));
//   auto images = participant.reader(vantage::dds::topics::kRangeImage);
//   auto deltas = participant.writer(vantage::dds::topics::kMapDelta);
//
// Readers never run user code on DDS threads: the listener only wakes the participant's
// Notifier; samples are taken (and validated) on the caller's thread, see wait_loop.hpp.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include "vantage/core/error.hpp"
#include "vantage/dds/topics.hpp"
#include "vantage/dds/types.hpp"
#include "vantage/dds/validate.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipant;
class DataWriter;
class DataReader;
class SampleInfo;
class TopicDataType;
}  // namespace eprosima::fastdds::dds

namespace vantage::dds {

struct RawSample;  // raw.hpp

/// Where the participant's settings come from. Empty / negative fields fall back to the
/// environment, then to the defaults. Chain the setters (GCC 12 warns about designated
/// initialisers that leave fields out):  ParticipantOptions().with_name("mapping")
struct ParticipantOptions {
  std::string name;            ///< participant name shown by tools; default "vantage"
  int domain_id = -1;          ///< < 0: $VANTAGE_DDS_DOMAIN, else $VANTAGE_DOMAIN, else 0
  std::string profile;         ///< "": $VANTAGE_DDS_PARTICIPANT, else "vantage.local" (SHM + UDP)
  std::string profiles_file;   ///< "": $VANTAGE_DDS_PROFILES, else <source>/config/dds/profiles.xml
  /// DDS Security identity folder (security.hpp, docs/security.md); "": $VANTAGE_DDS_SECURITY_DIR,
  /// else none (plain DDS). Set, the participant authenticates, is access-controlled and encrypts.
  std::string security_dir;
  bool plain = false;          ///< true: no security even if $VANTAGE_DDS_SECURITY_DIR is set (tests)

  ParticipantOptions& with_name(std::string value) { name = std::move(value); return *this; }
  ParticipantOptions& with_domain(int value) { domain_id = value; return *this; }
  ParticipantOptions& with_profile(std::string value) { profile = std::move(value); return *this; }
  ParticipantOptions& with_profiles_file(std::string value) { profiles_file = std::move(value); return *this; }
  ParticipantOptions& with_security_dir(std::string value) { security_dir = std::move(value); return *this; }
  ParticipantOptions& without_security() { plain = true; return *this; }
};

/// The XML profiles file the options resolve to (for logs and tests).
std::string resolve_profiles_file(const ParticipantOptions& options);

/// A counter with a condition variable: DDS listeners bump it, consumer threads wait on it.
class Notifier {
 public:
  void notify();
  /// The current count; pass it to wait_for to wait for anything newer.
  std::uint64_t count() const;
  /// Waits until the count differs from `seen` or `timeout` passes; returns the new count.
  std::uint64_t wait_for(std::uint64_t seen, std::chrono::nanoseconds timeout) const;

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::uint64_t count_ = 0;
};

/// The longest a wait goes without polling its readers again.
inline constexpr std::chrono::milliseconds kPollSlice{50};

namespace detail {
struct ParticipantImpl;
struct WriterImpl;
struct ReaderImpl;

/// `heartbeat_period` replaces the profile's (a replayer waiting for each acknowledgement).
std::shared_ptr<WriterImpl> make_writer(const std::shared_ptr<ParticipantImpl>& participant, std::string_view topic,
                                        std::string_view role, std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type,
                                        std::optional<std::chrono::nanoseconds> heartbeat_period = std::nullopt);
std::shared_ptr<ReaderImpl> make_reader(const std::shared_ptr<ParticipantImpl>& participant, std::string_view topic,
                                        std::string_view role, std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type);
bool write(WriterImpl& writer, const void* sample);
std::size_t writer_matched(const WriterImpl& writer);
bool writer_wait_matched(const WriterImpl& writer, std::size_t count, std::chrono::nanoseconds timeout);
bool writer_wait_acknowledged(const WriterImpl& writer, std::chrono::nanoseconds timeout);
const std::string& writer_topic(const WriterImpl& writer);

/// Takes the next sample into `sample`; false when there is none. Skips samples without data.
bool reader_take(ReaderImpl& reader, void* sample);
void reader_rejected(ReaderImpl& reader, const Error& error);
void reader_accepted(ReaderImpl& reader);
std::uint64_t reader_rejected_count(const ReaderImpl& reader);
std::uint64_t reader_accepted_count(const ReaderImpl& reader);
std::size_t reader_matched(const ReaderImpl& reader);
std::size_t reader_alive_writers(const ReaderImpl& reader);
bool reader_wait_matched(const ReaderImpl& reader, std::size_t count, std::chrono::nanoseconds timeout);
const std::string& reader_topic(const ReaderImpl& reader);
const std::shared_ptr<Notifier>& reader_notifier(const ReaderImpl& reader);
}  // namespace detail

/// Publishes T on one topic with the QoS of the topic's role ("<role>.writer").
template <typename T>
class Writer {
 public:
  Writer() = default;
  /// Publishes a sample. Fails (kFailed) when Fast DDS refuses it, e.g. a reliable KEEP_ALL
  /// history still full after max_blocking_time.
  Expected<void> write(const T& sample) {
    if (!impl_) return fail(ErrorCode::kFailed, "write on an empty Writer");
    if (!detail::write(*impl_, &sample)) {
      return fail(ErrorCode::kFailed, "DataWriter::write failed on " + detail::writer_topic(*impl_));
    }
    return {};
  }
  std::size_t matched() const { return impl_ ? detail::writer_matched(*impl_) : 0; }
  /// Bounded wait until at least `count` readers are matched.
  bool wait_for_matched(std::size_t count, std::chrono::nanoseconds timeout) const {
    return impl_ && detail::writer_wait_matched(*impl_, count, timeout);
  }
  /// Bounded wait until every matched reliable reader has acknowledged all samples written (call
  /// it before a process that has just published ends).
  bool wait_for_acknowledgments(std::chrono::nanoseconds timeout) const {
    return impl_ && detail::writer_wait_acknowledged(*impl_, timeout);
  }
  const std::string& topic_name() const { return detail::writer_topic(*impl_); }
  explicit operator bool() const { return static_cast<bool>(impl_); }

 private:
  friend class Participant;
  explicit Writer(std::shared_ptr<detail::WriterImpl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<detail::WriterImpl> impl_;
};

/// Receives T on one topic with the QoS of the topic's role ("<role>.reader"). Every sample is
/// validated (validate.hpp) as it is taken: invalid ones are logged with the reason, counted in
/// rejected_count() and dropped; the caller only ever sees valid samples.
template <typename T>
class Reader {
 public:
  Reader() = default;
  /// The next valid sample, without waiting.
  std::optional<T> take() {
    if (!impl_) return std::nullopt;
    T sample;
    while (detail::reader_take(*impl_, &sample)) {
      if (auto ok = validate(sample); !ok) {
        detail::reader_rejected(*impl_, ok.error());
        continue;
      }
      detail::reader_accepted(*impl_);
      return sample;
    }
    return std::nullopt;
  }
  /// The next valid sample, waiting at most `timeout` for it.
  std::optional<T> wait_take(std::chrono::nanoseconds timeout) {
    if (!impl_) return std::nullopt;
    const auto& notifier = detail::reader_notifier(*impl_);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const std::uint64_t seen = notifier->count();
      if (auto sample = take()) return sample;
      const auto now = std::chrono::steady_clock::now();
      if (now >= deadline) return std::nullopt;
      // Sliced: a take() every kPollSlice even if a listener notification were missed.
      notifier->wait_for(seen, std::min<std::chrono::nanoseconds>(deadline - now, kPollSlice));
    }
  }
  std::size_t matched() const { return impl_ ? detail::reader_matched(*impl_) : 0; }
  /// Writers whose liveliness is currently asserted (status topics: services alive).
  std::size_t alive_writers() const { return impl_ ? detail::reader_alive_writers(*impl_) : 0; }
  bool wait_for_matched(std::size_t count, std::chrono::nanoseconds timeout) const {
    return impl_ && detail::reader_wait_matched(*impl_, count, timeout);
  }
  std::uint64_t rejected_count() const { return impl_ ? detail::reader_rejected_count(*impl_) : 0; }
  std::uint64_t accepted_count() const { return impl_ ? detail::reader_accepted_count(*impl_) : 0; }
  const std::string& topic_name() const { return detail::reader_topic(*impl_); }
  explicit operator bool() const { return static_cast<bool>(impl_); }

 private:
  friend class Participant;
  explicit Reader(std::shared_ptr<detail::ReaderImpl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<detail::ReaderImpl> impl_;
};

/// One DomainParticipant with a publisher and a subscriber. Writers and readers keep it alive,
/// so they may outlive this handle. Throws ConfigError when the profiles file or the profile
/// cannot be loaded (the message names both) or DDS Security refuses the identity, StartupError
/// when the participant, its publisher or subscriber cannot be created with them; writer() and
/// reader() throw StartupError when Fast DDS refuses the topic or its type.
class Participant {
 public:
  explicit Participant(const ParticipantOptions& options = {});
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  Participant(Participant&&) noexcept;
  Participant& operator=(Participant&&) noexcept;

  template <typename T>
  Writer<T> writer(const Topic<T>& topic) {
    return Writer<T>(detail::make_writer(impl_, topic.name, topic.role,
                                         std::make_unique<typename TypeSupportOf<T>::PubSub>()));
  }
  template <typename T>
  Reader<T> reader(const Topic<T>& topic) {
    return Reader<T>(detail::make_reader(impl_, topic.name, topic.role,
                                         std::make_unique<typename TypeSupportOf<T>::PubSub>()));
  }

  /// A writer / reader of T's serialized bytes, registered under T's type name (defined in
  /// raw.hpp: include it to use these). Throws std::logic_error when this participant already has
  /// the typed T (one type per name per participant). `heartbeat_period` replaces the profile's:
  /// readers acknowledge in reply to heartbeats, so a writer that waits for every acknowledgement
  /// waits for one (50 ms in the profiles) unless it sends them sooner.
  template <typename T>
  Writer<RawSample> raw_writer(const Topic<T>& topic,
                               std::optional<std::chrono::nanoseconds> heartbeat_period = std::nullopt);
  template <typename T>
  Reader<RawSample> raw_reader(const Topic<T>& topic);

  int domain_id() const;
  const std::string& profile() const;
  /// The identity folder this participant was secured with; empty for plain DDS.
  const std::string& security_dir() const;
  /// Woken by every reader of this participant when data arrives.
  const std::shared_ptr<Notifier>& notifier() const;
  eprosima::fastdds::dds::DomainParticipant* native() const;

 private:
  std::shared_ptr<detail::ParticipantImpl> impl_;
};

}  // namespace vantage::dds
