// What a Toehold recording is, independent of where the samples come from:
// one omgidl schema per IDL type (the IDL text, flattened), one cdr channel
// per topic with its QoS profile as metadata. toehold-recorder fills it with
// the CDR it receives over DDS; toehold-sim with the CDR it encodes itself
// (CdrEncoder), so every analysis and viewer reads both alike.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string_view>
#include <vector>

#include "toehold/mcap/mcap.hpp"
#include "toehold/services/topics.hpp"

namespace toehold::services {

// A per-tick stream's second writers are recorded on "<topic>" this suffix.
inline constexpr std::string_view kSecondWriterSuffix = "/second_writer";

class RecordingChannels {
 public:
  // Adds the topic's schema (once per type) and its channel to `writer`.
  uint16_t Add(mcap::Writer& writer, const TopicInfo& info, TimeMode mode);
  // The channel "<topic>/second_writer" of the same schema: the samples of a
  // writer other than the stream's source (the recorder's StreamSource).
  uint16_t AddSecondWriter(mcap::Writer& writer, const TopicInfo& info, TimeMode mode);

 private:
  uint16_t Schema(mcap::Writer& writer, const TopicInfo& info);
  std::map<std::string_view, uint16_t> schema_of_;
};

// The header.seq of a sample as a writer put it on the wire (`cdr`: the
// encapsulation header and the XCDR1 body, either byte order): every type
// starts with its Header but ServiceStatus, whose key string comes first.
// nullopt when the bytes are too short for it or not plain CDR.
std::optional<uint64_t> HeaderSeq(const TopicInfo& info, std::string_view cdr);

// A sample of an IDL type -> the CDR a Cyclone DDS writer puts on the wire
// for it (encapsulation header, little-endian body, XCDR1 as for these
// final types), without DDS: for recordings written outside a DDS stack.
class CdrEncoder {
 public:
  explicit CdrEncoder(const dds_topic_descriptor_t& descriptor);
  ~CdrEncoder();
  CdrEncoder(const CdrEncoder&) = delete;
  CdrEncoder& operator=(const CdrEncoder&) = delete;
  // The encoding of `sample` (a pointer to the type's C struct); valid until the next call.
  const std::vector<uint8_t>& Encode(const void* sample);

 private:
  const dds_topic_descriptor_t& descriptor_;
  std::vector<uint8_t> bytes_;
};

}  // namespace toehold::services
