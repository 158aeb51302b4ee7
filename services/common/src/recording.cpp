#include "toehold/services/recording.hpp"

#include <dds/ddsi/ddsi_cdrstream.h>

#include <cstring>
#include <stdexcept>
#include <string>

#include "toehold/services/idl_schema.hpp"

namespace toehold::services {

uint16_t RecordingChannels::Schema(mcap::Writer& writer, const TopicInfo& info) {
  auto it = schema_of_.find(info.type_name);
  if (it == schema_of_.end()) {
    const std::string name(info.type_name);
    it = schema_of_.emplace(info.type_name, writer.AddSchema(name, "omgidl", IdlSchema::Builtin().Flattened(name)))
             .first;
  }
  return it->second;
}

uint16_t RecordingChannels::Add(mcap::Writer& writer, const TopicInfo& info, TimeMode mode) {
  return writer.AddChannel(Schema(writer, info), std::string(info.name), "cdr",
                           {{"qos_profile", dds::ToString(ProfileFor(info.kind, mode))}});
}

uint16_t RecordingChannels::AddSecondWriter(mcap::Writer& writer, const TopicInfo& info, TimeMode mode) {
  return writer.AddChannel(
      Schema(writer, info), std::string(info.name) + std::string(kSecondWriterSuffix), "cdr",
      {{"qos_profile", dds::ToString(ProfileFor(info.kind, mode))},
       {"toehold.second_writer", "samples of a writer other than the stream's source, refused by the services"}});
}

std::optional<uint64_t> HeaderSeq(const TopicInfo& info, std::string_view cdr) {
  // Encapsulation identifier (big-endian on the wire): 0x0000 CDR_BE, 0x0001 CDR_LE.
  if (cdr.size() < 4 || cdr[0] != 0 || (cdr[1] != 0 && cdr[1] != 1)) return std::nullopt;
  const bool little = cdr[1] == 1;
  const std::string_view body = cdr.substr(4);  // XCDR1 aligns relative to here
  auto u = [&](size_t at, int bytes) -> std::optional<uint64_t> {
    if (at + static_cast<size_t>(bytes) > body.size()) return std::nullopt;
    uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) {
      const uint64_t b = static_cast<uint8_t>(body[at + static_cast<size_t>(i)]);
      v |= b << (8 * (little ? i : bytes - 1 - i));
    }
    return v;
  };
  size_t header = 0;
  if (info.descriptor == &toehold_msg_ServiceStatus_desc) {
    const auto length = u(0, 4);  // string<32> service: uint32 length (with its NUL), the bytes
    if (!length || *length > body.size()) return std::nullopt;
    header = (4 + static_cast<size_t>(*length) + 7) / 8 * 8;  // Header starts with a uint64: 8-aligned
  }
  return u(header + 16, 8);  // Header { uint64 tick; int64 stamp_ns; uint64 seq; }
}

namespace {
constexpr uint32_t kXcdr1 = 1;                         // CDR_ENC_VERSION_1 (q_protocol.h)
constexpr uint8_t kCdrLittleEndian[2] = {0x00, 0x01};  // encapsulation identifier CDR_LE, big-endian on the wire
}  // namespace

CdrEncoder::CdrEncoder(const dds_topic_descriptor_t& descriptor) : descriptor_(descriptor) {
  if (dds_stream_minimum_xcdr_version(descriptor.m_ops) != kXcdr1) {
    throw std::invalid_argument(std::string("CdrEncoder: ") + descriptor.m_typename +
                                ": expected a type XCDR1 can encode (final, no optional members)");
  }
}

CdrEncoder::~CdrEncoder() = default;

const std::vector<uint8_t>& CdrEncoder::Encode(const void* sample) {
  dds_ostreamLE_t os;
  dds_ostreamLE_init(&os, descriptor_.m_size + 64, kXcdr1);
  dds_stream_writeLE(&os, static_cast<const char*>(sample), descriptor_.m_ops);
  const uint32_t body = os.x.m_index;
  // Cyclone pads the serialized body to a multiple of 4 and says how many
  // bytes it added in the low bits of the encapsulation options.
  const uint32_t pad = (4 - body % 4) % 4;
  bytes_.assign(4 + body + pad, 0);
  bytes_[0] = kCdrLittleEndian[0];
  bytes_[1] = kCdrLittleEndian[1];
  bytes_[3] = static_cast<uint8_t>(pad);
  std::memcpy(bytes_.data() + 4, os.x.m_buffer, body);
  dds_ostreamLE_fini(&os);
  return bytes_;
}

}  // namespace toehold::services
