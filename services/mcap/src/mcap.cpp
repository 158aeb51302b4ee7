#include "toehold/mcap/mcap.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>
#include <zstd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace toehold::mcap {

uint32_t Crc32(const void* data, size_t size, uint32_t crc) {
  return static_cast<uint32_t>(crc32_z(crc, static_cast<const Bytef*>(data), size));
}

namespace {

// Little-endian record building.
void PutU8(std::string& b, uint8_t v) { b.push_back(static_cast<char>(v)); }
void PutU16(std::string& b, uint16_t v) {
  for (int i = 0; i < 2; ++i) b.push_back(static_cast<char>(v >> (8 * i)));
}
void PutU32(std::string& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<char>(v >> (8 * i)));
}
void PutU64(std::string& b, uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<char>(v >> (8 * i)));
}
void PutString(std::string& b, std::string_view s) {
  if (s.size() > std::numeric_limits<uint32_t>::max()) {
    throw std::invalid_argument("MCAP string of " + std::to_string(s.size()) +
                                " bytes: at most 2^32 - 1 fit its length prefix");
  }
  PutU32(b, static_cast<uint32_t>(s.size()));
  b.append(s);
}
// Map<string, string>: <uint32 byte length><key><value>...
void PutStringMap(std::string& b, const std::map<std::string, std::string>& map) {
  std::string entries;
  for (const auto& [k, v] : map) {
    PutString(entries, k);
    PutString(entries, v);
  }
  PutString(b, entries);  // the same layout: a uint32 byte length, then the bytes
}
// <opcode><uint64 length><content>
void PutRecord(std::string& out, uint8_t op, const std::string& content) {
  PutU8(out, op);
  PutU64(out, content.size());
  out += content;
}

std::string SchemaContent(const Schema& s) {
  std::string c;
  PutU16(c, s.id);
  PutString(c, s.name);
  PutString(c, s.encoding);
  PutString(c, s.data);  // uint32 length-prefixed bytes
  return c;
}

std::string ChannelContent(const Channel& ch) {
  std::string c;
  PutU16(c, ch.id);
  PutU16(c, ch.schema_id);
  PutString(c, ch.topic);
  PutString(c, ch.message_encoding);
  PutStringMap(c, ch.metadata);
  return c;
}

// Metadata (op 0x0C): <name string><map<string, string>>.
std::string MetadataContent(const std::string& name, const std::map<std::string, std::string>& values) {
  std::string c;
  PutString(c, name);
  PutStringMap(c, values);
  return c;
}

// Bounds-checked little-endian reading; errors name the absolute offset.
class Cursor {
 public:
  Cursor(std::string_view data, uint64_t begin, uint64_t end, uint64_t base = 0)
      : d_(data), pos_(begin), end_(end), base_(base) {}
  uint64_t pos() const { return pos_; }
  uint64_t left() const { return end_ - pos_; }
  void Need(uint64_t n, const char* what) const {
    if (n > left()) {
      throw McapError(base_ + pos_, std::string("truncated ") + what + ": need " + std::to_string(n) + " bytes, " +
                                        std::to_string(left()) + " left");
    }
  }
  uint64_t Uint(int bytes, const char* what) {
    Need(static_cast<uint64_t>(bytes), what);
    uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= static_cast<uint64_t>(static_cast<uint8_t>(d_[pos_ + i])) << (8 * i);
    pos_ += static_cast<uint64_t>(bytes);
    return v;
  }
  uint8_t U8(const char* w) { return static_cast<uint8_t>(Uint(1, w)); }
  uint16_t U16(const char* w) { return static_cast<uint16_t>(Uint(2, w)); }
  uint32_t U32(const char* w) { return static_cast<uint32_t>(Uint(4, w)); }
  uint64_t U64(const char* w) { return Uint(8, w); }
  std::string_view Bytes(uint64_t n, const char* w) {
    Need(n, w);
    std::string_view v(d_.data() + pos_, n);
    pos_ += n;
    return v;
  }
  std::string String(const char* w) { return std::string(Bytes(U32(w), w)); }
  std::string_view data() const { return d_; }
  uint64_t base() const { return base_; }

 private:
  std::string_view d_;
  uint64_t pos_, end_, base_;
};

void ParseSchema(Cursor c, Schema& s) {
  s.id = c.U16("schema id");
  s.name = c.String("schema name");
  s.encoding = c.String("schema encoding");
  s.data = c.String("schema data");
}

// A Map<string, string>, every key and value within the map's byte length.
std::map<std::string, std::string> ParseStringMap(Cursor& c, const std::string& what) {
  const uint32_t n = c.U32((what + " length").c_str());
  c.Need(n, what.c_str());
  Cursor m(c.data(), c.pos(), c.pos() + n, c.base());
  c.Bytes(n, what.c_str());
  std::map<std::string, std::string> out;
  while (m.left() > 0) {
    std::string k = m.String((what + " key").c_str());
    out[k] = m.String((what + " value of '" + k + "'").c_str());
  }
  return out;
}

void ParseChannel(Cursor c, Channel& ch) {
  ch.id = c.U16("channel id");
  ch.schema_id = c.U16("channel schema id");
  ch.topic = c.String("channel topic");
  ch.message_encoding = c.String("channel message encoding");
  ch.metadata = ParseStringMap(c, "channel metadata");
}

void ParseMetadata(Cursor c, Metadata& m) {
  m.name = c.String("metadata name");
  m.values = ParseStringMap(c, "metadata map of '" + m.name + "'");
}

// A Schema or Channel record (in the summary, the data section or a chunk)
// goes into the reader's tables; false for any other opcode.
bool ParseDefinition(uint8_t op, Cursor c, std::map<uint16_t, Schema>& schemas, std::map<uint16_t, Channel>& channels) {
  if (op == kSchema) {
    Schema sc;
    ParseSchema(c, sc);
    schemas[sc.id] = sc;
    return true;
  }
  if (op == kChannel) {
    Channel ch;
    ParseChannel(c, ch);
    channels[ch.id] = ch;
    return true;
  }
  return false;
}

}  // namespace

// ------------------------------------------------------------------ Writer

Writer::~Writer() {
  if (fd_ >= 0) {
    try {
      Close();
    } catch (...) {
      CloseFile();
    }
  }
}

void Writer::Raw(const void* data, size_t size) {
  const char* p = static_cast<const char*>(data);
  size_t done = 0;
  while (done < size) {
    const ssize_t n = ::pwrite(fd_, p + done, size - done, static_cast<off_t>(offset_ + done));
    if (n > 0) {
      done += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    const int code = n < 0 ? errno : ENOSPC;  // a write of 0 bytes: no room
    // The part that made it goes again, so the file ends at its last complete record.
    if (done > 0 && ::ftruncate(fd_, static_cast<off_t>(offset_)) != 0) {
      throw WriteError(code, "MCAP write to '" + path_ + "' failed at byte " + std::to_string(offset_ + done) + ": " +
                                 std::strerror(code) +
                                 " (and cutting the partial record off failed: " + std::strerror(errno) + ")");
    }
    throw WriteError(code, "MCAP write to '" + path_ + "' failed at byte " + std::to_string(offset_ + done) + ": " +
                               std::strerror(code));
  }
  offset_ += size;
}

void Writer::Sync() {
  if (fd_ < 0) return;
  if (::fdatasync(fd_) != 0) {
    const int code = errno;
    throw WriteError(code, "MCAP sync of '" + path_ + "' failed: " + std::strerror(code));
  }
}

void Writer::CloseFile() {
  if (fd_ < 0) return;
  ::close(fd_);
  fd_ = -1;
}

void Writer::Open(const std::string& path, const Options& options) {
  if (options.compression != "zstd" && !options.compression.empty()) {
    throw std::invalid_argument("MCAP compression: expected 'zstd' or '', got '" + options.compression + "'");
  }
  if (fd_ >= 0) throw std::logic_error("MCAP writer is already open on '" + path_ + "'");
  opt_ = options;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd_ < 0) throw std::runtime_error("cannot create '" + path + "': " + std::strerror(errno));
  path_ = path;
  std::string head(reinterpret_cast<const char*>(kMagic), 8);
  std::string h;
  PutString(h, opt_.profile);
  PutString(h, opt_.library);
  PutRecord(head, kHeader, h);
  try {
    Raw(head.data(), head.size());
  } catch (...) {
    CloseFile();
    throw;
  }
  data_crc_ = Crc32(head.data(), head.size());
}

uint16_t Writer::AddSchema(const std::string& name, const std::string& encoding, const std::string& data) {
  Schema s{static_cast<uint16_t>(schemas_.size() + 1), name, encoding, data};
  schemas_.push_back(s);
  schema_in_file_.push_back(false);
  return s.id;
}

uint16_t Writer::AddChannel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata) {
  if (schema_id == 0 || schema_id > schemas_.size()) throw std::invalid_argument("AddChannel: unknown schema id");
  Channel ch{static_cast<uint16_t>(channels_.size() + 1), schema_id, topic, message_encoding, metadata};
  channels_.push_back(ch);
  channel_in_file_.push_back(false);
  stats_.channel_message_counts[ch.id] = 0;
  return ch.id;
}

void Writer::Write(uint16_t channel_id, uint32_t sequence, uint64_t log_time, uint64_t publish_time, const void* data,
                   size_t size) {
  if (fd_ < 0) throw std::logic_error("MCAP writer is not open");
  if (channel_id == 0 || channel_id > channels_.size()) throw std::invalid_argument("Write: unknown channel id");
  const Channel& ch = channels_[channel_id - 1];
  // Schema and channel go into the chunk that first needs them, so every
  // chunk a crash leaves behind can be decoded on its own terms.
  if (!schema_in_file_[ch.schema_id - 1]) {
    PutRecord(chunk_, kSchema, SchemaContent(schemas_[ch.schema_id - 1]));
    schema_in_file_[ch.schema_id - 1] = true;
    chunk_new_schemas_.push_back(ch.schema_id);
  }
  if (!channel_in_file_[channel_id - 1]) {
    PutRecord(chunk_, kChannel, ChannelContent(ch));
    channel_in_file_[channel_id - 1] = true;
    chunk_new_channels_.push_back(channel_id);
  }
  chunk_index_entries_[channel_id].emplace_back(log_time, chunk_.size());
  PutU8(chunk_, kMessage);
  PutU64(chunk_, 2 + 4 + 8 + 8 + size);
  PutU16(chunk_, channel_id);
  PutU32(chunk_, sequence);
  PutU64(chunk_, log_time);
  PutU64(chunk_, publish_time);
  chunk_.append(static_cast<const char*>(data), size);
  if (!chunk_has_messages_ || log_time < chunk_start_) chunk_start_ = log_time;
  if (!chunk_has_messages_ || log_time > chunk_end_) chunk_end_ = log_time;
  chunk_has_messages_ = true;
  if (stats_.message_count == 0 || log_time < stats_.message_start_time) stats_.message_start_time = log_time;
  if (stats_.message_count == 0 || log_time > stats_.message_end_time) stats_.message_end_time = log_time;
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];
  if (chunk_.size() >= opt_.chunk_size || chunk_end_ - chunk_start_ >= opt_.chunk_duration_ns) FlushChunk();
}

void Writer::AddMetadata(const std::string& name, const std::map<std::string, std::string>& values) {
  if (fd_ < 0) throw std::logic_error("MCAP writer is not open");
  if (name.empty()) throw std::invalid_argument("AddMetadata: expected a record name, got an empty one");
  FlushChunk();  // Metadata records stand between chunks, never in one
  std::string out;
  PutRecord(out, kMetadata, MetadataContent(name, values));
  const uint64_t at = offset_;
  Raw(out.data(), out.size());  // in the OS at once: survives a SIGKILL, as a complete chunk does
  metadata_indexes_.push_back({at, out.size(), name});
  data_crc_ = Crc32(out.data(), out.size(), data_crc_);
  ++stats_.metadata_count;
}

std::optional<uint64_t> Writer::ChunkDueAt() const {
  if (fd_ < 0 || !chunk_has_messages_) return std::nullopt;
  return chunk_start_ + opt_.chunk_duration_ns;
}

void Writer::FlushChunk() {
  if (fd_ < 0 || chunk_.empty()) return;
  const uint32_t crc = Crc32(chunk_.data(), chunk_.size());
  const std::string_view records = [&]() -> std::string_view {
    if (opt_.compression.empty()) return chunk_;
    compressed_.resize(ZSTD_compressBound(chunk_.size()));
    const size_t n =
        ZSTD_compress(compressed_.data(), compressed_.size(), chunk_.data(), chunk_.size(), opt_.zstd_level);
    if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n));
    compressed_.resize(n);
    return compressed_;
  }();
  std::string out, c;
  PutU64(c, chunk_has_messages_ ? chunk_start_ : 0);
  PutU64(c, chunk_has_messages_ ? chunk_end_ : 0);
  PutU64(c, chunk_.size());
  PutU32(c, crc);
  PutString(c, opt_.compression);
  PutU64(c, records.size());
  c.append(records);
  ChunkIndex idx;
  idx.message_start_time = chunk_has_messages_ ? chunk_start_ : 0;
  idx.message_end_time = chunk_has_messages_ ? chunk_end_ : 0;
  idx.chunk_start_offset = offset_;
  PutRecord(out, kChunk, c);
  idx.chunk_length = out.size();
  idx.compression = opt_.compression;
  idx.compressed_size = records.size();
  idx.uncompressed_size = chunk_.size();
  const uint64_t index_start = offset_ + out.size();
  for (const auto& [channel, entries] : chunk_index_entries_) {
    idx.message_index_offsets[channel] = offset_ + out.size();
    std::string mi;
    PutU16(mi, channel);
    PutU32(mi, static_cast<uint32_t>(entries.size() * 16));
    for (const auto& [t, off] : entries) {
      PutU64(mi, t);
      PutU64(mi, off);
    }
    PutRecord(out, kMessageIndex, mi);
  }
  idx.message_index_length = offset_ + out.size() - index_start;
  Raw(out.data(), out.size());  // a complete chunk reaches the OS in one piece: it survives a SIGKILL
  data_crc_ = Crc32(out.data(), out.size(), data_crc_);
  chunk_indexes_.push_back(std::move(idx));
  ++stats_.chunk_count;
  chunk_.clear();
  chunk_new_schemas_.clear();
  chunk_new_channels_.clear();
  chunk_index_entries_.clear();
  chunk_has_messages_ = false;
}

std::map<uint16_t, uint64_t> Writer::DiscardOpenChunk() {
  std::map<uint16_t, uint64_t> discarded;
  if (!chunk_has_messages_) return discarded;
  // The summary counts what the file holds.
  for (const auto& [channel, entries] : chunk_index_entries_) {
    stats_.message_count -= entries.size();
    stats_.channel_message_counts[channel] -= entries.size();
    discarded[channel] += entries.size();
  }
  stats_.message_start_time = stats_.message_end_time = 0;
  for (size_t i = 0; i < chunk_indexes_.size(); ++i) {
    const ChunkIndex& idx = chunk_indexes_[i];
    if (i == 0 || idx.message_start_time < stats_.message_start_time)
      stats_.message_start_time = idx.message_start_time;
    if (i == 0 || idx.message_end_time > stats_.message_end_time) stats_.message_end_time = idx.message_end_time;
  }
  // A schema or channel first defined in the dropped chunk is not in the file.
  for (uint16_t id : chunk_new_schemas_) schema_in_file_[id - 1] = false;
  for (uint16_t id : chunk_new_channels_) channel_in_file_[id - 1] = false;
  chunk_new_schemas_.clear();
  chunk_new_channels_.clear();
  chunk_.clear();
  chunk_index_entries_.clear();
  chunk_has_messages_ = false;
  return discarded;
}

bool Writer::FinishAfterError(const std::vector<Metadata>& metadata) {
  if (fd_ < 0) return false;
  DiscardOpenChunk();
  try {
    for (const Metadata& m : metadata) AddMetadata(m.name, m.values);
    Close();
    return true;
  } catch (const WriteError&) {
    CloseFile();  // the file ends at its last complete record
    return false;
  }
}

void Writer::Close() {
  if (fd_ < 0) return;
  FlushChunk();
  std::string out;
  {
    std::string de;
    PutU32(de, data_crc_);
    PutRecord(out, kDataEnd, de);
  }
  const uint64_t summary_start = offset_ + out.size();
  // Summary, grouped by opcode: schemas, channels, chunk indexes, metadata indexes, statistics.
  struct Group {
    uint8_t op;
    uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](uint8_t op, const std::function<void()>& body) {
    const uint64_t start = offset_ + out.size();
    body();
    const uint64_t end = offset_ + out.size();
    if (end > start) groups.push_back({op, start, end - start});
  };
  group(kSchema, [&] {
    for (size_t i = 0; i < schemas_.size(); ++i)
      if (schema_in_file_[i]) PutRecord(out, kSchema, SchemaContent(schemas_[i]));
  });
  group(kChannel, [&] {
    for (size_t i = 0; i < channels_.size(); ++i)
      if (channel_in_file_[i]) PutRecord(out, kChannel, ChannelContent(channels_[i]));
  });
  group(kChunkIndex, [&] {
    for (const ChunkIndex& idx : chunk_indexes_) {
      std::string c, offsets;
      PutU64(c, idx.message_start_time);
      PutU64(c, idx.message_end_time);
      PutU64(c, idx.chunk_start_offset);
      PutU64(c, idx.chunk_length);
      for (const auto& [ch, off] : idx.message_index_offsets) {
        PutU16(offsets, ch);
        PutU64(offsets, off);
      }
      PutU32(c, static_cast<uint32_t>(offsets.size()));
      c += offsets;
      PutU64(c, idx.message_index_length);
      PutString(c, idx.compression);
      PutU64(c, idx.compressed_size);
      PutU64(c, idx.uncompressed_size);
      PutRecord(out, kChunkIndex, c);
    }
  });
  // Metadata Index (op 0x0D): <uint64 offset><uint64 length><name string>.
  group(kMetadataIndex, [&] {
    for (const MetadataIndex& idx : metadata_indexes_) {
      std::string c;
      PutU64(c, idx.offset);
      PutU64(c, idx.length);
      PutString(c, idx.name);
      PutRecord(out, kMetadataIndex, c);
    }
  });
  group(kStatistics, [&] {
    std::string c, counts;
    uint16_t schema_count = 0;
    uint32_t channel_count = 0;
    for (bool b : schema_in_file_) schema_count = static_cast<uint16_t>(schema_count + b);
    for (bool b : channel_in_file_) channel_count += b;
    PutU64(c, stats_.message_count);
    PutU16(c, schema_count);
    PutU32(c, channel_count);
    PutU32(c, 0);  // attachments
    PutU32(c, stats_.metadata_count);
    PutU32(c, stats_.chunk_count);
    PutU64(c, stats_.message_start_time);
    PutU64(c, stats_.message_end_time);
    for (const auto& [ch, n] : stats_.channel_message_counts) {
      if (!channel_in_file_[ch - 1]) continue;
      PutU16(counts, ch);
      PutU64(counts, n);
    }
    PutU32(c, static_cast<uint32_t>(counts.size()));
    c += counts;
    PutRecord(out, kStatistics, c);
  });
  const uint64_t summary_offset_start = offset_ + out.size();
  for (const Group& g : groups) {
    std::string c;
    PutU8(c, g.op);
    PutU64(c, g.start);
    PutU64(c, g.length);
    PutRecord(out, kSummaryOffset, c);
  }
  // Footer: the summary CRC covers the summary start through summary_offset_start.
  const uint64_t footer_start = offset_ + out.size();
  PutU8(out, kFooter);
  PutU64(out, 8 + 8 + 4);
  PutU64(out, summary_start);
  PutU64(out, summary_offset_start);
  const size_t crc_from = static_cast<size_t>(summary_start - offset_);
  const size_t crc_to = static_cast<size_t>(footer_start - offset_) + 1 + 8 + 8 + 8;
  PutU32(out, Crc32(out.data() + crc_from, crc_to - crc_from));
  out.append(reinterpret_cast<const char*>(kMagic), 8);
  Raw(out.data(), out.size());
  if (::fsync(fd_) != 0) {
    const int code = errno;
    throw WriteError(code, "MCAP fsync of '" + path_ + "' failed: " + std::strerror(code));
  }
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    const int code = errno;
    throw WriteError(code, "MCAP close of '" + path_ + "' failed: " + std::strerror(code));
  }
}

// ------------------------------------------------------------------ Reader

Reader::Reader(const std::string& path) : path_(path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw McapError(0, "cannot open '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  data_ = ss.str();
  if (data_.size() < 8 || std::memcmp(data_.data(), kMagic, 8) != 0) {
    throw McapError(0, "not an MCAP file: the leading magic bytes are missing");
  }
  Cursor c(data_, 8, data_.size());
  if (c.U8("header opcode") != kHeader) throw McapError(8, "expected a Header record after the magic");
  const uint64_t len = c.U64("header length");
  c.Need(len, "header");
  Cursor h(data_, c.pos(), c.pos() + len);
  profile_ = h.String("header profile");
  library_ = h.String("header library");
  if (!ReadSummary()) ScanDataSection(nullptr, true);
}

bool Reader::ReadSummary() {
  const uint64_t n = data_.size();
  const uint64_t footer_size = 1 + 8 + 20;
  if (n < 8 + footer_size + 8 || std::memcmp(data_.data() + n - 8, kMagic, 8) != 0) {
    recovery_note_ = "no trailing magic: the file was not closed (read by scanning up to the last complete chunk)";
    return false;
  }
  const uint64_t footer = n - 8 - footer_size;
  Cursor f(data_, footer, n - 8);
  if (f.U8("footer opcode") != kFooter || f.U64("footer length") != 20) {
    recovery_note_ = "no valid Footer record before the trailing magic (read by scanning)";
    return false;
  }
  const uint64_t summary_start = f.U64("summary_start");
  const uint64_t summary_offset_start = f.U64("summary_offset_start");
  const uint32_t summary_crc = f.U32("summary_crc");
  if (summary_start == 0) {
    recovery_note_ = "the file has no summary section (read by scanning)";
    return false;
  }
  if (summary_start > footer || (summary_offset_start != 0 && summary_offset_start > footer)) {
    throw McapError(footer, "footer points outside the file (summary_start " + std::to_string(summary_start) + ")");
  }
  if (summary_crc != 0) {
    const uint32_t crc = Crc32(data_.data() + summary_start, footer + 1 + 8 + 8 + 8 - summary_start);
    if (crc != summary_crc) {
      throw McapError(summary_start, "summary CRC mismatch: footer says " + std::to_string(summary_crc) +
                                         ", the bytes give " + std::to_string(crc));
    }
  }
  const uint64_t end = summary_offset_start ? summary_offset_start : footer;
  Cursor s(data_, summary_start, end);
  while (s.left() > 0) {
    const uint64_t at = s.pos();
    const uint8_t op = s.U8("record opcode");
    const uint64_t len = s.U64("record length");
    s.Need(len, "summary record");
    Cursor r(data_, s.pos(), s.pos() + len);
    s.Bytes(len, "summary record");
    try {
      if (ParseDefinition(op, r, schemas_, channels_)) continue;
      if (op == kChunkIndex) {
        ChunkIndex ci;
        ci.message_start_time = r.U64("chunk index");
        ci.message_end_time = r.U64("chunk index");
        ci.chunk_start_offset = r.U64("chunk index");
        ci.chunk_length = r.U64("chunk index");
        const uint32_t mlen = r.U32("chunk index");
        Cursor m(data_, r.pos(), r.pos() + mlen);
        r.Bytes(mlen, "chunk index offsets");
        while (m.left() > 0) {
          const uint16_t ch = m.U16("chunk index");
          ci.message_index_offsets[ch] = m.U64("chunk index");
        }
        ci.message_index_length = r.U64("chunk index");
        ci.compression = r.String("chunk index");
        ci.compressed_size = r.U64("chunk index");
        ci.uncompressed_size = r.U64("chunk index");
        chunk_indexes_.push_back(ci);
      } else if (op == kMetadataIndex) {
        MetadataIndex mi;
        mi.offset = r.U64("metadata index offset");
        mi.length = r.U64("metadata index length");
        mi.name = r.String("metadata index name");
        metadata_indexes_.push_back(mi);
      } else if (op == kStatistics) {
        stats_.message_count = r.U64("statistics");
        stats_.schema_count = r.U16("statistics");
        stats_.channel_count = r.U32("statistics");
        stats_.attachment_count = r.U32("statistics");
        stats_.metadata_count = r.U32("statistics");
        stats_.chunk_count = r.U32("statistics");
        stats_.message_start_time = r.U64("statistics");
        stats_.message_end_time = r.U64("statistics");
        const uint32_t clen = r.U32("statistics");
        Cursor m(data_, r.pos(), r.pos() + clen);
        r.Bytes(clen, "statistics counts");
        while (m.left() > 0) {
          const uint16_t ch = m.U16("statistics");
          stats_.channel_message_counts[ch] = m.U64("statistics");
        }
      }
    } catch (const McapError& e) {
      throw McapError(at, std::string("bad summary record: ") + e.what());
    }
  }
  // Each index against the record it points at: in the data section, a
  // Metadata record of the index's length and name.
  for (const MetadataIndex& mi : metadata_indexes_) {
    const std::string what = "metadata index '" + mi.name + "'";
    if (mi.offset < 8 || mi.offset >= summary_start || mi.length < 9 || mi.length > summary_start - mi.offset) {
      throw McapError(mi.offset, what + ": expected a record within the data section (offsets 8 to " +
                                     std::to_string(summary_start) + "), got " + std::to_string(mi.length) +
                                     " bytes at offset " + std::to_string(mi.offset));
    }
    Cursor c(data_, mi.offset, mi.offset + mi.length);
    const uint8_t op = c.U8("metadata opcode");
    if (op != kMetadata) {
      char got[8];
      std::snprintf(got, sizeof got, "0x%02X", op);
      throw McapError(mi.offset, what + ": expected a Metadata record (opcode 0x0C) here, got opcode " + got);
    }
    const uint64_t len = c.U64("metadata record length");
    if (len != mi.length - 9) {
      throw McapError(mi.offset, what + ": expected a record of " + std::to_string(mi.length) +
                                     " bytes (the index's length), the record says " + std::to_string(len) + " + 9");
    }
    Metadata m;
    try {
      ParseMetadata(c, m);
    } catch (const McapError& e) {
      throw McapError(mi.offset, "bad Metadata record: " + std::string(e.what()));
    }
    if (m.name != mi.name) {
      throw McapError(mi.offset, what + ": expected the record to be named '" + mi.name + "', got '" + m.name + "'");
    }
    metadata_.push_back(std::move(m));
  }
  has_summary_ = true;
  return true;
}

const Metadata* Reader::FindMetadata(std::string_view name) const {
  for (const Metadata& m : metadata_) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

void Reader::ScanDataSection(const std::function<bool(const Message&)>* f, bool count) const {
  if (count) {
    stats_ = Statistics{};
    metadata_.clear();
  }
  Cursor c(data_, 8, data_.size());
  c.U8("header");
  c.Bytes(c.U64("header length"), "header");
  std::string chunk_buf;
  bool first = true;
  while (c.left() > 0) {
    const uint64_t at = c.pos();
    if (c.left() < 9) {
      if (has_summary_) throw McapError(at, "truncated record header");
      break;  // cut off: stop at the last complete record
    }
    const uint8_t op = c.U8("record opcode");
    const uint64_t len = c.U64("record length");
    if (len > c.left()) {
      if (has_summary_)
        throw McapError(at, "record of " + std::to_string(len) + " bytes runs past the end of the file");
      break;  // a chunk the crash cut off: everything before it stands
    }
    Cursor r(data_, c.pos(), c.pos() + len);
    c.Bytes(len, "record");
    if (op == kDataEnd || op == kFooter) break;
    if (ParseDefinition(op, r, schemas_, channels_)) continue;
    if (op == kMetadata) {
      if (!count) continue;  // read once, when the reader is made
      Metadata m;
      try {
        ParseMetadata(r, m);
      } catch (const McapError& e) {
        throw McapError(at, "bad Metadata record: " + std::string(e.what()));
      }
      metadata_.push_back(std::move(m));
      continue;
    }
    if (op != kChunk) continue;  // message indexes etc.
    const uint64_t start = r.U64("chunk start time");
    const uint64_t end = r.U64("chunk end time");
    const uint64_t usize = r.U64("chunk uncompressed size");
    const uint32_t ucrc = r.U32("chunk crc");
    const std::string compression = r.String("chunk compression");
    const uint64_t csize = r.U64("chunk records length");
    const std::string_view records = r.Bytes(csize, "chunk records");
    std::string_view plain;
    if (compression.empty()) {
      plain = records;
    } else if (compression == "zstd") {
      chunk_buf.resize(usize);
      const size_t n = ZSTD_decompress(chunk_buf.data(), chunk_buf.size(), records.data(), records.size());
      if (ZSTD_isError(n) || n != usize) {
        throw McapError(at, std::string("chunk does not decompress: ") +
                                (ZSTD_isError(n) ? ZSTD_getErrorName(n) : "size mismatch"));
      }
      plain = chunk_buf;
    } else {
      throw McapError(at, "chunk compression '" + compression + "' is not supported (zstd or none)");
    }
    if (plain.size() != usize) throw McapError(at, "chunk uncompressed size mismatch");
    if (ucrc != 0) {
      const uint32_t crc = Crc32(plain.data(), plain.size());
      if (crc != ucrc) {
        throw McapError(at, "chunk CRC mismatch: expected " + std::to_string(ucrc) + ", got " + std::to_string(crc));
      }
    }
    if (count) {
      ++stats_.chunk_count;
      if (first || start < stats_.message_start_time) stats_.message_start_time = start;
      if (first || end > stats_.message_end_time) stats_.message_end_time = end;
      first = false;
    }
    // Records inside the chunk: offsets in messages are within the chunk's
    // uncompressed records, so errors name the chunk's file offset and that.
    Cursor in(plain, 0, plain.size());
    while (in.left() > 0) {
      const uint64_t rat = in.pos();
      uint8_t rop = 0;
      uint64_t rlen = 0;
      try {
        rop = in.U8("chunk record opcode");
        rlen = in.U64("chunk record length");
        in.Need(rlen, "chunk record");
      } catch (const McapError& e) {
        throw McapError(at, "in chunk, at record offset " + std::to_string(rat) + ": " + e.what());
      }
      Cursor rr(plain, in.pos(), in.pos() + rlen);
      in.Bytes(rlen, "chunk record");
      if (ParseDefinition(rop, rr, schemas_, channels_)) continue;
      if (rop == kMessage) {
        Message m;
        m.channel_id = rr.U16("message channel");
        m.sequence = rr.U32("message sequence");
        m.log_time = rr.U64("message log time");
        m.publish_time = rr.U64("message publish time");
        m.data = rr.Bytes(rr.left(), "message data");
        if (!channels_.count(m.channel_id))
          throw McapError(at, "message on unknown channel " + std::to_string(m.channel_id));
        if (count) {
          ++stats_.message_count;
          ++stats_.channel_message_counts[m.channel_id];
        }
        if (f && !(*f)(m)) return;
      }
    }
  }
  if (count) {
    stats_.schema_count = static_cast<uint16_t>(schemas_.size());
    stats_.channel_count = static_cast<uint32_t>(channels_.size());
    stats_.metadata_count = static_cast<uint32_t>(metadata_.size());
  }
}

void Reader::ForEachMessage(const std::function<bool(const Message&)>& f) const { ScanDataSection(&f, false); }

}  // namespace toehold::mcap
