#include "uavcov/dds/raw.h"

#include <cstring>

namespace uavcov::dds {
namespace {
using eprosima::fastrtps::rtps::InstanceHandle_t;
using eprosima::fastrtps::rtps::SerializedPayload_t;

class RawType final : public fdds::TopicDataType {
 public:
  explicit RawType(const TopicSpec& t) {
    const fdds::TypeSupport real = t.make_type();
    setName(t.type);
    m_typeSize = real->m_typeSize;  // what the typed endpoints reserve
    m_isGetKeyDefined = false;      // the fleet's types have no key
  }
  bool serialize(void* data, SerializedPayload_t* payload) override {
    const auto& s = static_cast<RawSample*>(data)->cdr;
    if (payload->max_size < s.size()) payload->reserve(static_cast<std::uint32_t>(s.size()));
    std::memcpy(payload->data, s.data(), s.size());
    payload->length = static_cast<std::uint32_t>(s.size());
    return true;
  }
  bool deserialize(SerializedPayload_t* payload, void* data) override {
    static_cast<RawSample*>(data)->cdr.assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<RawSample*>(data)->cdr.size()); };
  }
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  bool getKey(void*, InstanceHandle_t*, bool) override { return false; }
};
}  // namespace

fdds::TypeSupport raw_type(const TopicSpec& t) { return fdds::TypeSupport(new RawType(t)); }

bool decode(fdds::TypeSupport& type, const std::uint8_t* cdr, std::size_t size, void* out) {
  SerializedPayload_t p(static_cast<std::uint32_t>(size));
  std::memcpy(p.data, cdr, size);
  p.length = static_cast<std::uint32_t>(size);
  try {
    return type->deserialize(&p, out);
  } catch (...) {  // Fast CDR throws on a short buffer
    return false;
  }
}

}  // namespace uavcov::dds
