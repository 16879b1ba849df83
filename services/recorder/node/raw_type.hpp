#pragma once
// A Fast DDS type that carries a topic's serialized CDR payload as bytes, untouched: registered
// under the real type's name (so it matches the pipeline's writers), with the real type's size
// bound and key handling, its deserialize() is a copy. What the recorder reads, a replayer writes.

#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include <fastdds/dds/topic/TopicDataType.hpp>

namespace vantage::recorder::node {

/// One sample as it travelled: the CDR encapsulation header (4 bytes) and the body.
struct RawSample {
  std::vector<std::uint8_t> bytes;
};

class RawPubSubType : public eprosima::fastdds::dds::TopicDataType {
 public:
  /// Takes the name, the maximum serialized size and the key handling of `real` (a generated
  /// PubSubType), which it keeps to compute keys.
  explicit RawPubSubType(std::unique_ptr<eprosima::fastdds::dds::TopicDataType> real);

  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override;
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5 = false) override;
  void* createData() override;
  void deleteData(void* data) override;

 private:
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> real_;
  std::mutex key_mutex_;  // the real type's key buffer is shared state
};

}  // namespace vantage::recorder::node
