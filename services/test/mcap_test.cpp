// The MCAP writer against the specification's byte layout (parsed here by
// hand, independently of mcap::Reader), the reader's round trip, recovery
// of a file cut off mid-write, and clear errors for corrupt files; the same
// for Metadata records and their Metadata Indexes.
#include "toehold/mcap/mcap.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zstd.h>

#include <csignal>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

namespace toehold::mcap {
namespace {

std::string Tmp(const std::string& stem) { return "/tmp/toehold-mcap-" + std::to_string(getpid()) + "-" + stem; }

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void Spit(const std::string& path, const std::string& data) { std::ofstream(path, std::ios::binary) << data; }

uint64_t U(const std::string& d, size_t at, int n) {
  uint64_t v = 0;
  for (int i = 0; i < n; ++i)
    v |= static_cast<uint64_t>(static_cast<uint8_t>(d[at + static_cast<size_t>(i)])) << (8 * i);
  return v;
}

// Two channels on one schema, 300 messages over a few small chunks.
std::string WriteSample(const std::string& path, const std::string& compression, size_t chunk_size = 4096) {
  Writer w;
  Writer::Options opt;
  opt.compression = compression;
  opt.chunk_size = chunk_size;
  opt.library = "mcap_test";
  w.Open(path, opt);
  const uint16_t s = w.AddSchema("test::Msg", "omgidl", "module test { struct Msg { double x; }; };");
  const uint16_t a = w.AddChannel(s, "a", "cdr", {{"k", "v"}});
  const uint16_t b = w.AddChannel(s, "b", "cdr");
  for (uint32_t i = 0; i < 300; ++i) {
    std::string payload = std::string("\x00\x01\x00\x00payload-", 12) + std::to_string(i);
    w.Write(i % 3 ? a : b, i, 1000 + i, 500 + i, payload.data(), payload.size());
  }
  w.Close();
  return Slurp(path);
}

TEST(McapLayout, FileFollowsTheSpecification) {
  const std::string path = Tmp("layout.mcap");
  const std::string d = WriteSample(path, "zstd");
  std::remove(path.c_str());
  const std::string magic("\x89MCAP0\r\n", 8);
  ASSERT_GT(d.size(), 16u);
  EXPECT_EQ(d.substr(0, 8), magic);
  EXPECT_EQ(d.substr(d.size() - 8), magic);
  // Footer: opcode 0x02, length 20, then summary_start, summary_offset_start, crc.
  const size_t footer = d.size() - 8 - 29;
  ASSERT_EQ(static_cast<uint8_t>(d[footer]), 0x02);
  ASSERT_EQ(U(d, footer + 1, 8), 20u);
  const uint64_t summary_start = U(d, footer + 9, 8), summary_offset_start = U(d, footer + 17, 8);
  const uint32_t summary_crc = static_cast<uint32_t>(U(d, footer + 25, 4));
  EXPECT_EQ(summary_crc, Crc32(d.data() + summary_start, footer + 25 - summary_start));
  // Walk the data section record by record.
  size_t at = 8;
  ASSERT_EQ(static_cast<uint8_t>(d[at]), 0x01) << "Header must follow the magic";
  std::vector<size_t> chunks, indexes;
  size_t data_end = 0;
  while (at < summary_start) {
    const uint8_t op = static_cast<uint8_t>(d[at]);
    const uint64_t len = U(d, at + 1, 8);
    ASSERT_LE(at + 9 + len, d.size()) << "record at " << at << " runs past the file";
    if (op == 0x06) chunks.push_back(at);
    if (op == 0x07) indexes.push_back(at);
    if (op == 0x0F) data_end = at;
    at += 9 + len;
  }
  EXPECT_EQ(at, summary_start) << "records must tile the data section up to the summary";
  ASSERT_GT(data_end, 0u);
  EXPECT_EQ(data_end + 9 + 4, summary_start) << "Data End is the last data-section record";
  EXPECT_EQ(static_cast<uint32_t>(U(d, data_end + 9, 4)), Crc32(d.data(), data_end)) << "data section CRC";
  ASSERT_GE(chunks.size(), 3u);
  // Each chunk: CRC of its decompressed records, message indexes right after it.
  uint64_t messages = 0;
  for (size_t c : chunks) {
    size_t p = c + 9;
    const uint64_t usize = U(d, p + 16, 8);
    const uint32_t ucrc = static_cast<uint32_t>(U(d, p + 24, 4));
    const uint32_t clen = static_cast<uint32_t>(U(d, p + 28, 4));
    EXPECT_EQ(d.substr(p + 32, clen), "zstd");
    p += 32 + clen;
    const uint64_t rlen = U(d, p, 8);
    std::string plain(usize, '\0');
    ASSERT_EQ(ZSTD_decompress(plain.data(), usize, d.data() + p + 8, rlen), usize);
    EXPECT_EQ(ucrc, Crc32(plain.data(), plain.size()));
    // Records inside tile the uncompressed data; messages are opcode 0x05.
    size_t q = 0;
    while (q < plain.size()) {
      const uint8_t op = static_cast<uint8_t>(plain[q]);
      EXPECT_TRUE(op == 0x03 || op == 0x04 || op == 0x05) << "opcode " << int(op) << " in a chunk";
      messages += op == 0x05;
      q += 9 + U(plain, q + 1, 8);
    }
    EXPECT_EQ(q, plain.size());
    const size_t after = p + 8 + rlen;
    EXPECT_EQ(static_cast<uint8_t>(d[after]), 0x07) << "a Message Index follows each chunk";
  }
  EXPECT_EQ(messages, 300u);
  // Summary: grouped by opcode; chunk indexes point at chunks and message indexes.
  at = summary_start;
  std::vector<uint8_t> order;
  size_t chunk_index_seen = 0;
  while (at < summary_offset_start) {
    const uint8_t op = static_cast<uint8_t>(d[at]);
    if (order.empty() || order.back() != op) order.push_back(op);
    if (op == 0x08) {
      const uint64_t chunk_start = U(d, at + 9 + 16, 8);
      EXPECT_EQ(static_cast<uint8_t>(d[chunk_start]), 0x06);
      EXPECT_EQ(chunk_start, chunks[chunk_index_seen]);
      const uint32_t mlen = static_cast<uint32_t>(U(d, at + 9 + 32, 4));
      for (size_t k = 0; k < mlen; k += 10) {
        EXPECT_EQ(static_cast<uint8_t>(d[U(d, at + 9 + 36 + k + 2, 8)]), 0x07);
      }
      ++chunk_index_seen;
    }
    if (op == 0x0B) {
      EXPECT_EQ(U(d, at + 9, 8), 300u) << "statistics message_count";
    }
    at += 9 + U(d, at + 1, 8);
  }
  EXPECT_EQ(chunk_index_seen, chunks.size());
  EXPECT_EQ(order, (std::vector<uint8_t>{0x03, 0x04, 0x08, 0x0B}));
  // Summary offsets: one per group, each pointing at its group's first record.
  while (at < footer) {
    EXPECT_EQ(static_cast<uint8_t>(d[at]), 0x0E);
    const uint8_t group = static_cast<uint8_t>(d[at + 9]);
    EXPECT_EQ(static_cast<uint8_t>(d[U(d, at + 10, 8)]), group);
    at += 9 + U(d, at + 1, 8);
  }
  EXPECT_EQ(at, footer);
}

TEST(McapReader, RoundTripsEveryMessageInOrder) {
  for (const std::string compression : {"zstd", ""}) {
    const std::string path = Tmp("rt.mcap");
    WriteSample(path, compression);
    const Reader r(path);
    EXPECT_TRUE(r.has_summary());
    EXPECT_EQ(r.statistics().message_count, 300u);
    EXPECT_EQ(r.channels().size(), 2u);
    EXPECT_EQ(r.channels().at(1).metadata.at("k"), "v");
    EXPECT_EQ(r.schemas().at(1).name, "test::Msg");
    uint32_t i = 0;
    r.ForEachMessage([&](const Message& m) {
      EXPECT_EQ(m.sequence, i);
      EXPECT_EQ(m.log_time, 1000 + i);
      EXPECT_EQ(m.publish_time, 500 + i);
      EXPECT_EQ(std::string(m.data), std::string("\x00\x01\x00\x00payload-", 12) + std::to_string(i));
      ++i;
      return true;
    });
    EXPECT_EQ(i, 300u);
    std::remove(path.c_str());
  }
}

TEST(McapReader, ReadsAFileCutOffMidChunkUpToTheLastCompleteChunk) {
  const std::string path = Tmp("cut.mcap");
  const std::string d = WriteSample(path, "zstd", 2048);
  // Cut in the middle of the data section, inside some chunk.
  const std::string cut = d.substr(0, d.size() / 2);
  Spit(path, cut);
  const Reader r(path);
  EXPECT_FALSE(r.has_summary());
  EXPECT_NE(r.recovery_note().find("not closed"), std::string::npos);
  uint64_t n = 0, last = 0;
  r.ForEachMessage([&](const Message& m) {
    EXPECT_EQ(m.sequence, n);
    last = m.sequence;
    ++n;
    return true;
  });
  EXPECT_GT(n, 0u);
  EXPECT_LT(n, 300u);
  EXPECT_EQ(r.statistics().message_count, n);
  EXPECT_EQ(last + 1, n);
  std::remove(path.c_str());
}

TEST(McapReader, CorruptFilesGiveErrorsNamingTheOffset) {
  const std::string path = Tmp("bad.mcap");
  const std::string d = WriteSample(path, "zstd");
  // Not MCAP at all.
  Spit(path, "hello world, not a recording");
  try {
    Reader r(path);
    FAIL();
  } catch (const McapError& e) {
    EXPECT_EQ(e.offset(), 0u);
    EXPECT_NE(std::string(e.what()).find("magic"), std::string::npos);
  }
  // A flipped byte inside the first chunk's compressed records: CRC or zstd error at that chunk.
  std::string bad = d;
  size_t chunk = 8;
  while (static_cast<uint8_t>(bad[chunk]) != 0x06) chunk += 9 + U(bad, chunk + 1, 8);
  bad[chunk + 9 + 60] = static_cast<char>(bad[chunk + 9 + 60] ^ 0x5a);
  Spit(path, bad);
  try {
    Reader r(path);
    r.ForEachMessage([](const Message&) { return true; });
    FAIL() << "corrupt chunk accepted";
  } catch (const McapError& e) {
    EXPECT_EQ(e.offset(), chunk);
  }
  // A flipped byte in the summary: summary CRC mismatch at summary_start.
  bad = d;
  const size_t footer = bad.size() - 8 - 29;
  const uint64_t summary_start = U(bad, footer + 9, 8);
  bad[summary_start + 12] = static_cast<char>(bad[summary_start + 12] ^ 1);
  Spit(path, bad);
  try {
    Reader r(path);
    FAIL();
  } catch (const McapError& e) {
    EXPECT_EQ(e.offset(), summary_start);
    EXPECT_NE(std::string(e.what()).find("summary CRC mismatch"), std::string::npos);
  }
  // Only the header survived.
  Spit(path, d.substr(0, 12));
  EXPECT_THROW(Reader{path}, McapError);
  std::remove(path.c_str());
}

// A file with two Metadata records: one before any message, one between
// chunks (the writer ends the open chunk for it), around 100 messages.
const std::map<std::string, std::string> kScenarioValues = {{"name", "stairs"},
                                                            {"yaml", "name: stairs\nworld: {ground: stairs}\n"},
                                                            {"overrides", ""},
                                                            {"utf8",
                                                             "tr\xc3\xa9"
                                                             "ad \xe2\x86\x91"}};
std::string WriteWithMetadata(const std::string& path, const std::string& compression) {
  Writer w;
  Writer::Options opt;
  opt.compression = compression;
  w.Open(path, opt);
  w.AddMetadata("first", kScenarioValues);
  const uint16_t s = w.AddSchema("test::Msg", "omgidl", "module test { struct Msg { double x; }; };");
  const uint16_t a = w.AddChannel(s, "a", "cdr");
  for (uint32_t i = 0; i < 100; ++i) {
    const std::string payload = "p" + std::to_string(i);
    w.Write(a, i, 1000 + i, 1000 + i, payload.data(), payload.size());
    if (i == 49) w.AddMetadata("m", {{"k", "v"}});
  }
  w.Close();
  return Slurp(path);
}

TEST(McapLayout, MetadataRecordsAndTheirIndexesFollowTheSpecification) {
  const std::string path = Tmp("meta-layout.mcap");
  const std::string d = WriteWithMetadata(path, "zstd");
  std::remove(path.c_str());
  const size_t footer = d.size() - 8 - 29;
  const uint64_t summary_start = U(d, footer + 9, 8), summary_offset_start = U(d, footer + 17, 8);
  EXPECT_EQ(static_cast<uint32_t>(U(d, footer + 25, 4)), Crc32(d.data() + summary_start, footer + 25 - summary_start));
  // The data section: Metadata records (0x0C) stand between records, never inside a chunk.
  std::vector<size_t> metadata;
  std::vector<uint8_t> ops;
  size_t at = 8, data_end = 0;
  while (at < summary_start) {
    const uint8_t op = static_cast<uint8_t>(d[at]);
    ops.push_back(op);
    if (op == 0x0C) metadata.push_back(at);
    if (op == 0x0F) data_end = at;
    at += 9 + U(d, at + 1, 8);
  }
  ASSERT_EQ(at, summary_start);
  ASSERT_EQ(metadata.size(), 2u);
  EXPECT_EQ(static_cast<uint32_t>(U(d, data_end + 9, 4)), Crc32(d.data(), data_end)) << "the data CRC covers them";
  // Header, the first record, a chunk with its index, the second, a chunk with its index, data end.
  EXPECT_EQ(ops, (std::vector<uint8_t>{0x01, 0x0C, 0x06, 0x07, 0x0C, 0x06, 0x07, 0x0F}));
  // The second record byte for byte: <0x0C><uint64 length><string name><map<string, string>>,
  // strings and the map's byte length as uint32 little-endian.
  const std::string expected(
      "\x0C"
      "\x13\0\0\0\0\0\0\0"  // opcode, content length 19
      "\x01\0\0\0"
      "m"           // name
      "\x0A\0\0\0"  // map: 10 bytes of entries
      "\x01\0\0\0"
      "k"
      "\x01\0\0\0"
      "v",
      9 + 19);
  EXPECT_EQ(d.substr(metadata[1], expected.size()), expected);
  // The first: its name, then every key and value, in key order, tiling the map.
  {
    size_t p = metadata[0] + 9;
    const uint64_t end = p + U(d, metadata[0] + 1, 8);
    ASSERT_EQ(U(d, p, 4), 5u);
    EXPECT_EQ(d.substr(p + 4, 5), "first");
    p += 9;
    const uint64_t map_end = p + 4 + U(d, p, 4);
    EXPECT_EQ(map_end, end) << "the map is the record's last field";
    p += 4;
    std::map<std::string, std::string> got;
    while (p < map_end) {
      const std::string k = d.substr(p + 4, U(d, p, 4));
      p += 4 + k.size();
      got[k] = d.substr(p + 4, U(d, p, 4));
      p += 4 + got[k].size();
    }
    EXPECT_EQ(p, map_end);
    EXPECT_EQ(got, kScenarioValues);
  }
  // The summary: one Metadata Index (0x0D) per record, <uint64 offset><uint64 length><string name>,
  // the length the whole record's (opcode and length prefix too); statistics count them.
  at = summary_start;
  std::vector<uint8_t> order;
  std::vector<std::tuple<uint64_t, uint64_t, std::string>> indexes;
  while (at < summary_offset_start) {
    const uint8_t op = static_cast<uint8_t>(d[at]);
    const uint64_t len = U(d, at + 1, 8);
    if (order.empty() || order.back() != op) order.push_back(op);
    if (op == 0x0D) {
      const uint32_t n = static_cast<uint32_t>(U(d, at + 25, 4));
      EXPECT_EQ(len, 8u + 8u + 4u + n);
      indexes.emplace_back(U(d, at + 9, 8), U(d, at + 17, 8), d.substr(at + 29, n));
    }
    if (op == 0x0B) {
      EXPECT_EQ(U(d, at + 9 + 8 + 2 + 4 + 4, 4), 2u) << "statistics metadata_count";
    }
    at += 9 + len;
  }
  EXPECT_EQ(order, (std::vector<uint8_t>{0x03, 0x04, 0x08, 0x0D, 0x0B}));
  ASSERT_EQ(indexes.size(), 2u);
  const char* names[] = {"first", "m"};
  for (size_t i = 0; i < 2; ++i) {
    const auto& [offset, length, name] = indexes[i];
    EXPECT_EQ(offset, metadata[i]);
    EXPECT_EQ(static_cast<uint8_t>(d[offset]), 0x0C);
    EXPECT_EQ(length, 9 + U(d, offset + 1, 8));
    EXPECT_EQ(name, names[i]);
  }
  // A Summary Offset for the Metadata Index group, pointing at its first record.
  bool group = false;
  while (at < footer) {
    if (static_cast<uint8_t>(d[at + 9]) == 0x0D) {
      group = true;
      EXPECT_EQ(static_cast<uint8_t>(d[U(d, at + 10, 8)]), 0x0D);
      EXPECT_EQ(U(d, at + 18, 8), 2 * (9 + 8 + 8 + 4) + 5 + 1) << "the group's length: both index records";
    }
    at += 9 + U(d, at + 1, 8);
  }
  EXPECT_TRUE(group);
}

TEST(McapReader, RoundTripsMetadataWithAndWithoutTheSummary) {
  for (const std::string compression : {"zstd", ""}) {
    const std::string path = Tmp("meta-rt.mcap");
    const std::string d = WriteWithMetadata(path, compression);
    {
      const Reader r(path);
      ASSERT_TRUE(r.has_summary());
      ASSERT_EQ(r.metadata().size(), 2u);
      EXPECT_EQ(r.metadata()[0].name, "first");
      EXPECT_EQ(r.metadata()[0].values, kScenarioValues);
      EXPECT_EQ(r.metadata()[1].name, "m");
      EXPECT_EQ(r.metadata()[1].values, (std::map<std::string, std::string>{{"k", "v"}}));
      ASSERT_EQ(r.metadata_indexes().size(), 2u);
      EXPECT_EQ(r.metadata_indexes()[1].length, 9u + 19u);
      EXPECT_EQ(r.statistics().metadata_count, 2u);
      ASSERT_NE(r.FindMetadata("first"), nullptr);
      EXPECT_EQ(r.FindMetadata("first")->values.at("utf8"), kScenarioValues.at("utf8"));
      EXPECT_EQ(r.FindMetadata("absent"), nullptr);
      uint64_t n = 0;
      r.ForEachMessage([&](const Message&) { return ++n > 0; });
      EXPECT_EQ(n, 100u) << "messages around the records all read";
    }
    // Cut off after the second record's chunk: found by scanning.
    Spit(path, d.substr(0, d.size() - 200));
    {
      const Reader r(path);
      EXPECT_FALSE(r.has_summary());
      ASSERT_EQ(r.metadata().size(), 2u);
      EXPECT_EQ(r.metadata()[0].values, kScenarioValues);
      EXPECT_EQ(r.metadata()[1].name, "m");
      EXPECT_EQ(r.statistics().metadata_count, 2u);
      EXPECT_TRUE(r.metadata_indexes().empty());
    }
    std::remove(path.c_str());
  }
  // No records: none read, statistics say 0.
  const std::string path = Tmp("meta-none.mcap");
  WriteSample(path, "zstd");
  const Reader r(path);
  EXPECT_TRUE(r.metadata().empty());
  EXPECT_EQ(r.statistics().metadata_count, 0u);
  std::remove(path.c_str());
}

TEST(McapWriter, RefusesMetadataWithoutANameOrAnOpenFile) {
  Writer w;
  EXPECT_THROW(w.AddMetadata("x", {}), std::logic_error);
  const std::string path = Tmp("meta-refused.mcap");
  w.Open(path);
  try {
    w.AddMetadata("", {{"k", "v"}});
    FAIL() << "an empty name accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected a record name"), std::string::npos) << e.what();
  }
  w.AddMetadata("empty map", {});
  w.Close();
  const Reader r(path);
  ASSERT_EQ(r.metadata().size(), 1u);
  EXPECT_TRUE(r.metadata()[0].values.empty());
  std::remove(path.c_str());
}

TEST(McapWriter, SaysWhenTheOpenChunkIsDueToCloseOnATimer) {
  const std::string path = Tmp("due.mcap");
  Writer w;
  Writer::Options opt;
  opt.chunk_duration_ns = 500;
  w.Open(path, opt);
  const uint16_t ch =
      w.AddChannel(w.AddSchema("test::Msg", "omgidl", "module test { struct Msg { double x; }; };"), "a", "cdr");
  EXPECT_EQ(w.ChunkDueAt(), std::nullopt) << "no chunk open";
  w.Write(ch, 0, 1000, 1000, "x", 1);
  w.Write(ch, 1, 1200, 1200, "y", 1);
  EXPECT_EQ(w.ChunkDueAt(), std::optional<uint64_t>(1500)) << "first message's log time + chunk_duration_ns";
  w.FlushChunk();  // what a caller's timer does when no message comes to close it
  EXPECT_EQ(w.ChunkDueAt(), std::nullopt);
  EXPECT_EQ(w.statistics().chunk_count, 1u);
  w.Close();
  std::remove(path.c_str());
}

// 400 messages of a deterministic payload in uncompressed chunks of ~2 KiB,
// then (if anything failed) FinishAfterError with a record saying what.
// Returns 0: written and closed; 1: a write failed and the summary was
// written after it; 2: a write failed and the file was left as it was.
int WriteUntilFull(const std::string& path) {
  Writer w;
  Writer::Options opt;
  opt.compression = "";
  opt.chunk_size = 2048;
  w.Open(path, opt);
  const uint16_t ch =
      w.AddChannel(w.AddSchema("test::Msg", "omgidl", "module test { struct Msg { double x; }; };"), "a", "cdr");
  try {
    for (uint32_t i = 0; i < 400; ++i) {
      const std::string payload = "payload-" + std::to_string(i) + std::string(40, static_cast<char>('a' + i % 26));
      w.Write(ch, i, 1000 + i, 1000 + i, payload.data(), payload.size());
    }
    w.Close();
    return 0;
  } catch (const WriteError& e) {
    if (e.code() != EFBIG) return 3;
    return w.FinishAfterError({{"why", {{"error", e.what()}}}}) ? 1 : 2;
  }
}

// WriteUntilFull in a child process whose files may not grow past `limit`
// bytes (RLIMIT_FSIZE: a write beyond it fails with EFBIG, as one on a full
// disk fails with ENOSPC, partly written first). Returns its exit code.
int WriteUntilFullInAChild(const std::string& path, uint64_t limit) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit rl{limit, limit};
    setrlimit(RLIMIT_FSIZE, &rl);
    _exit(WriteUntilFull(path));
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A disk that fills mid-recording: the write that does not fit is cut back
// off, so the file ends at its last complete chunk; then the summary (and a
// record saying what happened) goes in when it fits, else the file stays as
// it is and reads by scanning. Either way every message in it reads back,
// in order, counted right.
TEST(McapWriter, AFailedWriteLeavesAFileEndingAtItsLastCompleteChunk) {
  const std::string path = Tmp("full.mcap");
  ASSERT_EQ(WriteUntilFull(path), 0);
  const Reader whole(path);
  ASSERT_GE(whole.chunk_indexes().size(), 6u);
  // Where the fourth chunk starts: the first three with their message indexes end there.
  const uint64_t three_chunks = whole.chunk_indexes()[3].chunk_start_offset;
  uint64_t in_three = 0;
  whole.ForEachMessage([&](const Message& m) {
    in_three += m.log_time <= whole.chunk_indexes()[2].message_end_time;
    return true;
  });
  for (const auto& [room, code] : {std::pair<uint64_t, int>{1500, 1}, {10, 2}}) {
    SCOPED_TRACE("room after three chunks: " + std::to_string(room));
    ASSERT_EQ(WriteUntilFullInAChild(path, three_chunks + room), code);
    const std::string d = Slurp(path);
    const Reader r(path);
    uint32_t n = 0;
    r.ForEachMessage([&](const Message& m) {
      EXPECT_EQ(m.sequence, n);
      ++n;
      return true;
    });
    EXPECT_EQ(n, in_three) << "the fourth chunk did not fit and is not in the file";
    EXPECT_EQ(r.statistics().message_count, n);
    EXPECT_EQ(r.statistics().chunk_count, 3u);
    if (code == 1) {
      EXPECT_TRUE(r.has_summary()) << r.recovery_note();
      ASSERT_NE(r.FindMetadata("why"), nullptr);
      EXPECT_NE(r.FindMetadata("why")->values.at("error").find("File too large"), std::string::npos);
      EXPECT_LE(d.size(), three_chunks + room);
    } else {
      EXPECT_FALSE(r.has_summary());
      EXPECT_EQ(d.size(), three_chunks) << "cut back to the end of the last complete chunk";
    }
  }
  std::remove(path.c_str());
}

// The message of the McapError reading `data` gives, "" when it reads.
std::string ReadError(const std::string& path, const std::string& data, uint64_t* offset = nullptr) {
  Spit(path, data);
  try {
    Reader r(path);
  } catch (const McapError& e) {
    if (offset) *offset = e.offset();
    return e.what();
  }
  return "";
}

TEST(McapReader, MalformedMetadataGivesAnErrorSayingWhatWasExpected) {
  const std::string path = Tmp("meta-bad.mcap");
  const std::string d = WriteWithMetadata(path, "zstd");
  const size_t footer = d.size() - 8 - 29;
  const uint64_t summary_start = U(d, footer + 9, 8);
  std::vector<size_t> indexes;  // the Metadata Index records
  for (size_t at = summary_start; at < footer; at += 9 + U(d, at + 1, 8)) {
    if (static_cast<uint8_t>(d[at]) == 0x0D) indexes.push_back(at);
  }
  ASSERT_EQ(indexes.size(), 2u);
  const size_t index = indexes[1];  // record "m", {"k": "v"}
  const uint64_t record = U(d, index + 9, 8);
  ASSERT_EQ(static_cast<uint8_t>(d[record]), 0x0C);
  auto put64 = [](std::string& s, size_t at, uint64_t v) {
    for (int i = 0; i < 8; ++i) s[at + static_cast<size_t>(i)] = static_cast<char>(v >> (8 * i));
  };
  auto no_summary_crc = [&](std::string s) {  // a summary CRC of 0: not checked (the index is damaged on purpose)
    for (int i = 0; i < 4; ++i) s[footer + 25 + static_cast<size_t>(i)] = 0;
    return s;
  };
  uint64_t offset = 0;
  // The index points at the chunk before the record.
  std::string bad = d;
  size_t chunk = 8;
  while (static_cast<uint8_t>(bad[chunk]) != 0x06) chunk += 9 + U(bad, chunk + 1, 8);
  put64(bad, index + 9, chunk);
  std::string e = ReadError(path, no_summary_crc(bad), &offset);
  EXPECT_NE(e.find("metadata index 'm': expected a Metadata record (opcode 0x0C) here, got opcode 0x06"),
            std::string::npos)
      << e;
  EXPECT_EQ(offset, chunk);
  // ... past the data section.
  bad = d;
  put64(bad, index + 9, summary_start + 3);
  e = ReadError(path, no_summary_crc(bad), &offset);
  EXPECT_NE(e.find("expected a record within the data section"), std::string::npos) << e;
  // ... with a length that is not the record's.
  bad = d;
  put64(bad, index + 17, 9 + 18);
  e = ReadError(path, no_summary_crc(bad));
  EXPECT_NE(e.find("expected a record of 27 bytes (the index's length), the record says 19 + 9"), std::string::npos)
      << e;
  // The record's name is not the index's.
  bad = d;
  bad[record + 13] = 'n';
  e = ReadError(path, bad, &offset);
  EXPECT_NE(e.find("expected the record to be named 'm', got 'n'"), std::string::npos) << e;
  EXPECT_EQ(offset, record);
  // The record's map runs past the record: in the summary's reading and in a scan.
  bad = d;
  bad[record + 14] = 0x0B;
  e = ReadError(path, bad, &offset);
  EXPECT_NE(e.find("bad Metadata record"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated metadata map of 'm'"), std::string::npos) << e;
  EXPECT_EQ(offset, record);
  e = ReadError(path, bad.substr(0, summary_start - 50), &offset);
  EXPECT_NE(e.find("bad Metadata record"), std::string::npos) << e;
  EXPECT_EQ(offset, record);
  // A value cut short inside the map.
  bad = d;
  bad[record + 9 + 5 + 4 + 5] = 0x02;  // the value "v" said to be 2 bytes
  e = ReadError(path, bad);
  EXPECT_NE(e.find("truncated metadata map of 'm' value of 'k'"), std::string::npos) << e;
  std::remove(path.c_str());
}

}  // namespace
}  // namespace toehold::mcap
