// The MCAP writer against the specification's byte layout (parsed here by
// hand, independently of mcap::Reader), the reader's round trip, recovery
// of a file cut off mid-write, and clear errors for corrupt files.
#include "toehold/mcap/mcap.hpp"

#include <gtest/gtest.h>
#include <zstd.h>

#include <cstring>
#include <fstream>
#include <sstream>
#include <unistd.h>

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
  for (int i = 0; i < n; ++i) v |= static_cast<uint64_t>(static_cast<uint8_t>(d[at + static_cast<size_t>(i)])) << (8 * i);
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

}  // namespace
}  // namespace toehold::mcap
