// A topic's samples as bytes: a type support under the topic's own type name whose samples
// are the serialized payload as it crossed the wire (CDR, encapsulation first). A recorder
// reads every fleet topic through it and copies each sample once, never decoding it on the
// fleet's time (docs/recording.md); Fast DDS 2.9 matches endpoints by type name.
#pragma once
#include <cstdint>
#include <vector>

#include "uavcov/dds/topics.h"

namespace uavcov::dds {

struct RawSample {
  std::vector<std::uint8_t> cdr;
};

// The raw type support of topic `t` (its samples are RawSample).
fdds::TypeSupport raw_type(const TopicSpec& t);

// Decodes a raw sample of `t` into `out` (a sample of t's generated type, from
// t.make_type()->createData()); false when it does not decode.
bool decode(fdds::TypeSupport& type, const std::uint8_t* cdr, std::size_t size, void* out);

}  // namespace uavcov::dds
