// A minimal MCAP writer and reader (https://mcap.dev/spec, format version 0),
// written from the specification because no C++ MCAP library is packaged in
// Debian. Chunks are zstd-compressed (or uncompressed) with CRC32s on every
// chunk and on the summary; each chunk is followed by its message indexes and
// written to the OS in one piece, so a writer killed mid-run leaves a file
// readable up to its last complete chunk. A write that fails (a full disk)
// is cut back off, so the file always ends at a complete record, and
// the writer can still end it with its summary if that fits (FinishAfterError).
// Metadata records (named string maps) go into the data section between
// chunks, each with a Metadata Index in the summary. No DDS here.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace toehold::mcap {

inline constexpr uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

enum Opcode : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// A malformed, truncated or corrupt file: `offset` is where reading failed.
class McapError : public std::runtime_error {
 public:
  McapError(uint64_t offset, const std::string& what)
      : std::runtime_error("offset " + std::to_string(offset) + ": " + what), offset_(offset) {}
  uint64_t offset() const { return offset_; }

 private:
  uint64_t offset_;
};

// A write to the file failed (ENOSPC, EFBIG, EIO, ...): `code()` is the errno.
// The file still ends at its last complete record.
class WriteError : public std::runtime_error {
 public:
  WriteError(int code, const std::string& what) : std::runtime_error(what), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

// CRC-32 (IEEE 802.3), as MCAP uses it.
uint32_t Crc32(const void* data, size_t size, uint32_t crc = 0);

struct Schema {
  uint16_t id = 0;
  std::string name, encoding, data;
};

struct Channel {
  uint16_t id = 0;
  uint16_t schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};

struct Message {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time = 0, publish_time = 0;
  std::string_view data;  // valid until the next message is read
};

// A Metadata record (op 0x0C): a name and a map<string, string>.
struct Metadata {
  std::string name;
  std::map<std::string, std::string> values;
};

// A Metadata Index record (op 0x0D) in the summary: where its Metadata record is.
struct MetadataIndex {
  uint64_t offset = 0;  // of the Metadata record's opcode, from the start of the file
  uint64_t length = 0;  // of the whole record: opcode, length prefix and content
  std::string name;
};

struct Statistics {
  uint64_t message_count = 0;
  uint16_t schema_count = 0;
  uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  uint64_t message_start_time = 0, message_end_time = 0;
  std::map<uint16_t, uint64_t> channel_message_counts;
};

struct ChunkIndex {
  uint64_t message_start_time = 0, message_end_time = 0;
  uint64_t chunk_start_offset = 0, chunk_length = 0;
  std::map<uint16_t, uint64_t> message_index_offsets;
  uint64_t message_index_length = 0;
  std::string compression;
  uint64_t compressed_size = 0, uncompressed_size = 0;
};

class Writer {
 public:
  struct Options {
    std::string compression = "zstd";  // "zstd" or "" (none)
    int zstd_level = 1;
    size_t chunk_size = 512 * 1024;           // uncompressed bytes that close a chunk
    uint64_t chunk_duration_ns = 1000000000;  // ... or this much log time (bounds what a crash loses)
    std::string profile;                      // "" (no well-known profile)
    std::string library = "toehold";
  };

  Writer() = default;
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Throws std::runtime_error when the file cannot be created.
  void Open(const std::string& path, const Options& options);
  void Open(const std::string& path) { Open(path, Options{}); }
  bool is_open() const { return fd_ >= 0; }
  uint16_t AddSchema(const std::string& name, const std::string& encoding, const std::string& data);
  uint16_t AddChannel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                      const std::map<std::string, std::string>& metadata = {});
  void Write(uint16_t channel_id, uint32_t sequence, uint64_t log_time, uint64_t publish_time, const void* data,
             size_t size);
  // A Metadata record, written to the data section now (outside chunks, as
  // the specification wants: the open chunk is ended first) and flushed to
  // the OS; its Metadata Index goes into the summary. Throws
  // std::invalid_argument for an empty name.
  void AddMetadata(const std::string& name, const std::map<std::string, std::string>& values);
  // Ends the current chunk now (and writes it to the OS).
  void FlushChunk();
  // The log time at which the open chunk is due to close (its first
  // message's log time + chunk_duration_ns); nullopt when no chunk is open.
  // Write() closes a chunk when a message arrives that late; a caller that
  // gets few messages closes it on a timer with FlushChunk().
  std::optional<uint64_t> ChunkDueAt() const;
  // fdatasync: what was written so far reaches the disk.
  void Sync();
  // Writes the last chunk, data end, summary, summary offsets and footer,
  // then fsyncs and closes the file.
  void Close();
  // Drops the open chunk unwritten (after a WriteError: the chunk that did
  // not fit); its messages leave the statistics. Returns their counts by channel.
  std::map<uint16_t, uint64_t> DiscardOpenChunk();
  // After a WriteError: drops the open chunk and tries to end the file with
  // `metadata` records (e.g. what went wrong) and the summary. When that does
  // not fit either, the file is closed as it is, ending at its last complete
  // record, which a reader recovers by scanning. Returns whether the summary
  // was written.
  bool FinishAfterError(const std::vector<Metadata>& metadata = {});
  const Statistics& statistics() const { return stats_; }
  uint64_t bytes_written() const { return offset_; }

 private:
  // Writes one whole record (or several) at offset_; on failure cuts the
  // bytes that made it back off and throws WriteError.
  void Raw(const void* data, size_t size);
  void CloseFile();  // close(2) without writing more
  int fd_ = -1;
  std::string path_;
  Options opt_;
  uint64_t offset_ = 0;
  uint32_t data_crc_ = 0;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<bool> schema_in_file_, channel_in_file_;
  Statistics stats_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
  // The open chunk.
  std::string chunk_;
  uint64_t chunk_start_ = 0, chunk_end_ = 0;
  bool chunk_has_messages_ = false;
  std::vector<uint16_t> chunk_new_schemas_, chunk_new_channels_;  // first defined in the open chunk
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_entries_;
  std::string compressed_;
};

// Reads an MCAP file: the summary when the file has a valid one, else a
// linear scan of the data section that stops, without error, at the last
// complete chunk (a file cut off by a crash). Every chunk's CRC is checked.
class Reader {
 public:
  explicit Reader(const std::string& path);
  const std::string& path() const { return path_; }
  uint64_t file_size() const { return data_.size(); }
  bool has_summary() const { return has_summary_; }
  // Why the file was read by scanning (no footer, bad summary CRC, ...); empty otherwise.
  const std::string& recovery_note() const { return recovery_note_; }
  const std::string& profile() const { return profile_; }
  const std::string& library() const { return library_; }
  const std::map<uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<uint16_t, Channel>& channels() const { return channels_; }
  // From the file's Statistics record, or counted while scanning.
  const Statistics& statistics() const { return stats_; }
  const std::vector<ChunkIndex>& chunk_indexes() const { return chunk_indexes_; }
  // Every Metadata record, in file order: found through the summary's
  // Metadata Indexes (each checked against the record it points at), or
  // while scanning a file without a summary.
  const std::vector<Metadata>& metadata() const { return metadata_; }
  // The summary's Metadata Index records (empty for a file read by scanning).
  const std::vector<MetadataIndex>& metadata_indexes() const { return metadata_indexes_; }
  // The first Metadata record named `name`, or nullptr.
  const Metadata* FindMetadata(std::string_view name) const;

  // Calls `f` for every message in file order; return false to stop early.
  void ForEachMessage(const std::function<bool(const Message&)>& f) const;

 private:
  void ScanDataSection(const std::function<bool(const Message&)>* f, bool count) const;
  bool ReadSummary();
  std::string path_;
  std::string data_;
  bool has_summary_ = false;
  std::string recovery_note_;
  std::string profile_, library_;
  mutable std::map<uint16_t, Schema> schemas_;
  mutable std::map<uint16_t, Channel> channels_;
  mutable Statistics stats_;
  std::vector<ChunkIndex> chunk_indexes_;
  mutable std::vector<Metadata> metadata_;
  std::vector<MetadataIndex> metadata_indexes_;
};

}  // namespace toehold::mcap
