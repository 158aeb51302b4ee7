// toehold-recorder over DDS: a publisher process writes every wire type,
// the recorder writes MCAP, and the file is checked three ways: by the
// project's reader (byte-identical CDR, counts, order), by the MCAP
// ecosystem's npm readers (CRCs, decoded field values), and through
// toehold-bag (info after a SIGKILL, play back, slice, export, corrupt files).
// With --scenario the file starts with the scenario's toehold.scenario
// metadata record, which every reader, and a file cut off by a SIGKILL, keep.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "../fixtures/cdr.hpp"
#include "../fixtures/sample_fill.hpp"
#include "child_process.hpp"
#include "toehold/mcap/mcap.hpp"
#include "toehold/services/idl_schema.hpp"
#include "wire_types.hpp"

using namespace toehold;
using testkit::BinaryPath;
using testkit::ChildProcess;

namespace {

constexpr int kCount = 40;

std::string TempPath(const std::string& stem) { return "/tmp/toehold-rec-" + std::to_string(getpid()) + "-" + stem; }

bool ExitedCleanly(const std::optional<int>& st) { return st && WIFEXITED(*st) && WEXITSTATUS(*st) == 0; }

// Starts the recorder and waits until it is up.
std::unique_ptr<ChildProcess> StartRecorder(const std::string& file, std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {BinaryPath("toehold-recorder"), "-o", file};
  args.insert(args.end(), extra.begin(), extra.end());
  auto rec = std::make_unique<ChildProcess>(args, std::map<std::string, std::string>{}, file + ".log");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (rec->ReadLog().find("recording") == std::string::npos && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return rec;
}

// Expected payload of sample `seed` of each type, by topic name.
std::map<std::string, std::vector<std::string>> ExpectedPayloads(int count) {
  std::map<std::string, std::vector<std::string>> out;
  testkit::ForEachWireType([&](auto tag) {
    using T = decltype(tag);
    const auto& info = services::TopicOf<T>::kInfo;
    for (int seed = 0; seed < count; ++seed) {
      T sample;
      testkit::FillSample(sample, static_cast<uint64_t>(seed));
      out[std::string(info.name)].push_back(testkit::CdrPayload(&sample, info.descriptor));
    }
  });
  return out;
}

// A recording of kCount samples of every type, made once for the tests that read it.
const std::string& Recording() {
  static const std::string path = [] {
    const std::string file = TempPath("all.mcap");
    auto rec = StartRecorder(file);
    ChildProcess peer({BinaryPath("idl_roundtrip_peer"), "--count", std::to_string(kCount)});
    EXPECT_TRUE(ExitedCleanly(peer.Wait(std::chrono::seconds(60)))) << peer.ReadLog();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    rec->Signal(SIGINT);
    EXPECT_TRUE(ExitedCleanly(rec->Wait(std::chrono::seconds(10)))) << rec->ReadLog();
    std::atexit([] { std::remove(TempPath("all.mcap").c_str()); });
    return file;
  }();
  return path;
}

bool IsTestStatus(const std::string& topic, std::string_view payload) {
  // The recorder records its own service_status too; the peer's keys start "svc-".
  return topic != "toehold/service_status" || payload.substr(4, 4) == "svc-";
}

TEST(Recorder, EverySampleIsRecordedByteIdenticalInOrder) {
  const mcap::Reader r(Recording());
  ASSERT_TRUE(r.has_summary()) << r.recovery_note();
  // No --scenario: no scenario record, only the recorder's own, written last: nothing dropped.
  ASSERT_EQ(r.metadata().size(), 1u);
  const mcap::Metadata& rec = r.metadata()[0];
  EXPECT_EQ(rec.name, "toehold.recorder");
  EXPECT_EQ(rec.values.at("ended"), "stopped");
  EXPECT_EQ(rec.values.at("recorded"), std::to_string(r.statistics().message_count));
  EXPECT_EQ(rec.values.at("dropped"), "0");
  for (const auto& [id, ch] : r.channels()) {
    EXPECT_EQ(rec.values.at(ch.topic + ".recorded"), std::to_string(r.statistics().channel_message_counts.at(id)))
        << ch.topic;
    EXPECT_EQ(rec.values.at(ch.topic + ".dropped"), "0") << ch.topic;
  }
  const auto expected = ExpectedPayloads(kCount);
  std::map<std::string, int> seen;
  r.ForEachMessage([&](const mcap::Message& m) {
    const std::string& topic = r.channels().at(m.channel_id).topic;
    const std::string_view payload = testkit::RecordedPayload(m.data);
    if (!IsTestStatus(topic, payload)) return true;
    int& n = seen[topic];
    EXPECT_LT(n, kCount) << topic;
    if (n < kCount) {
      EXPECT_TRUE(payload == expected.at(topic)[static_cast<size_t>(n)]) << topic << " sample " << n;
    }
    ++n;
    return true;
  });
  ASSERT_EQ(seen.size(), 9u);
  for (const auto& [topic, n] : seen) EXPECT_EQ(n, kCount) << topic;
  // One omgidl schema per type, one cdr channel per topic.
  EXPECT_EQ(r.schemas().size(), 9u);
  for (const auto& [id, ch] : r.channels()) {
    EXPECT_EQ(ch.message_encoding, "cdr");
    EXPECT_EQ(r.schemas().at(ch.schema_id).encoding, "omgidl");
    EXPECT_TRUE(services::IdlSchema::Parse(r.schemas().at(ch.schema_id).data).Has(r.schemas().at(ch.schema_id).name));
  }
}

void FlattenJson(const nlohmann::json& j, const std::string& prefix, std::map<std::string, std::string>& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      FlattenJson(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out);
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) FlattenJson(j[i], prefix + "[" + std::to_string(i) + "]", out);
  } else if (j.is_boolean()) {
    out[prefix] = j.get<bool>() ? "1" : "0";
  } else if (j.is_string()) {
    out[prefix] = j.get<std::string>();
  } else {
    out[prefix] = j.dump();
  }
}

TEST(Recorder, TheMcapEcosystemsReadersDecodeEveryMessage) {
  if (std::system("command -v npm >/dev/null 2>&1") != 0) GTEST_SKIP() << "SKIP: npm not found";
  const std::string script = std::string(std::getenv("TOEHOLD_SOURCE_DIR")) + "/deploy/tools/mcap-decode.mjs";
  const std::string out = TempPath("decoded.jsonl");
  const std::string cmd = "node '" + script + "' '" + Recording() + "' > '" + out + "' 2> '" + out + ".err'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << std::ifstream(out + ".err").rdbuf();
  const auto& idl = services::IdlSchema::Builtin();
  const auto expected = ExpectedPayloads(kCount);
  std::ifstream in(out);
  std::map<std::string, int> seen;
  size_t fields = 0;
  for (std::string line; std::getline(in, line);) {
    const nlohmann::json j = nlohmann::json::parse(line);
    const std::string topic = j["topic"];
    const services::TopicInfo* info = services::FindTopic(topic);
    ASSERT_NE(info, nullptr) << topic;
    if (topic == "toehold/service_status" && j["message"]["service"].get<std::string>().rfind("svc-", 0) != 0) continue;
    std::map<std::string, std::string> got;
    FlattenJson(j["message"], "", got);
    const int n = seen[topic]++;
    ASSERT_LT(n, kCount);
    const std::string type(info->type_name);
    const auto cols = idl.Columns(type);
    const auto vals =
        idl.Decode(type, std::string("\x00\x01\x00\x00", 4) + expected.at(topic)[static_cast<size_t>(n)], false);
    for (size_t c = 0; c < cols.size(); ++c) {
      ASSERT_TRUE(got.count(cols[c])) << topic << ": npm reader lacks field " << cols[c];
      std::string want = vals[c];
      const bool text = want.size() >= 2 && want.front() == '"';
      if (text) want = want.substr(1, want.size() - 2);
      const std::string& have = got[cols[c]];
      if (!text && want.find_first_of(".e") != std::string::npos) {
        EXPECT_EQ(std::stod(have), std::stod(want)) << topic << " " << cols[c];
      } else {
        EXPECT_EQ(have, want) << topic << " " << cols[c];
      }
      ++fields;
    }
  }
  ASSERT_EQ(seen.size(), 9u);
  for (const auto& [topic, n] : seen) EXPECT_EQ(n, kCount) << topic;
  std::printf("npm readers decoded %zu fields, all equal to what was published\n", fields);
}

std::string Shell(const std::string& cmd, int* status = nullptr) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  char buf[4096];
  while (size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int st = pclose(p);
  if (status) *status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

TEST(Recorder, AfterSigkillTheFileIsReadableUpToTheLastChunk) {
  const std::string file = TempPath("killed.mcap");
  // Chunks close by size only: on a loaded machine the peer's samples can
  // span a second, and a time-closed last chunk would leave nothing open to lose.
  auto rec = StartRecorder(file, {"--chunk-size", "8192", "--chunk-seconds", "600", "--scenario", "stand"});
  ChildProcess peer({BinaryPath("idl_roundtrip_peer"), "--count", "60"});
  EXPECT_TRUE(ExitedCleanly(peer.Wait(std::chrono::seconds(60)))) << peer.ReadLog();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  rec->Signal(SIGKILL);
  rec->Wait(std::chrono::seconds(5));
  int status = 0;
  const std::string info = Shell(BinaryPath("toehold-bag") + " info " + file, &status);
  EXPECT_EQ(status, 0) << info;
  EXPECT_NE(info.find("Recovered:"), std::string::npos) << info;
  EXPECT_NE(info.find("toehold/robot_state"), std::string::npos) << info;
  const mcap::Reader r(file);
  EXPECT_FALSE(r.has_summary());
  // The scenario record, written and flushed before the first chunk, survives.
  ASSERT_NE(r.FindMetadata("toehold.scenario"), nullptr);
  EXPECT_EQ(r.FindMetadata("toehold.scenario")->values.at("name"), "stand");
  EXPECT_NE(info.find("Scenario:          stand"), std::string::npos) << info;
  uint64_t n = 0;
  const auto expected = ExpectedPayloads(60);
  std::map<std::string, int> seen;
  r.ForEachMessage([&](const mcap::Message& m) {
    const std::string& topic = r.channels().at(m.channel_id).topic;
    const std::string_view payload = testkit::RecordedPayload(m.data);
    if (!IsTestStatus(topic, payload)) return true;
    const int k = seen[topic]++;
    EXPECT_TRUE(payload == expected.at(topic)[static_cast<size_t>(k)]) << topic << " " << k;
    ++n;
    return true;
  });
  // Most of 9 x 60 samples made it into complete chunks; the open one is lost.
  EXPECT_GT(n, 200u);
  EXPECT_LT(n, 9u * 60u);
  EXPECT_NE(info.find("Messages:          " + std::to_string(r.statistics().message_count)), std::string::npos) << info;
  std::remove(file.c_str());
}

std::string FileText(const std::string& path);

// A recorder that gets few messages (here robot_state only, five samples
// from this process, then nothing) still closes its chunk on the timer, so a reader of the
// growing file sees them before the recorder stops (or is killed), and it
// syncs the file on its interval (fdatasync, seen by strace when there is one).
TEST(Recorder, ClosesChunksOnATimerAndSyncsTheFile) {
  const std::string file = TempPath("timer.mcap");
  auto rec = StartRecorder(file, {"--topics", "toehold/robot_state", "--chunk-seconds", "0.3", "--fsync-seconds", "0.2",
                                  "--log-level", "debug"});
  const std::string strace_log = TempPath("timer.strace");
  std::unique_ptr<ChildProcess> strace;
  if (access("/usr/bin/strace", X_OK) == 0) {
    strace =
        std::make_unique<ChildProcess>(std::vector<std::string>{"/usr/bin/strace", "-f", "-e", "trace=fdatasync,fsync",
                                                                "-o", strace_log, "-p", std::to_string(rec->pid())},
                                       std::map<std::string, std::string>{}, strace_log + ".out");
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // attached
    if (!strace->Running()) {
      std::printf("SKIP (the fdatasync check): strace could not attach: %s\n", strace->ReadLog().c_str());
      strace.reset();
    }
  } else {
    std::printf("SKIP (the fdatasync check): /usr/bin/strace not found\n");
  }
  dds::Participant participant(dds::ResolveDomainConfig(std::nullopt));
  auto topic = services::MakeTopic<toehold_msg_RobotState>(participant, services::TimeMode::kLockstep);
  dds::Writer<toehold_msg_RobotState> writer(participant, topic);
  ASSERT_TRUE(writer.WaitForSubscribers(1, std::chrono::seconds(20)));
  const auto t0 = std::chrono::steady_clock::now();
  for (uint64_t seed = 0; seed < 5; ++seed) {
    toehold_msg_RobotState sample;
    testkit::FillSample(sample, seed);
    writer.Write(sample);
  }
  ASSERT_TRUE(writer.WaitForAcks(std::chrono::seconds(10)));
  // No message comes after the fifth to close its chunk: the timer does, within 0.3 s (and a wake-up).
  std::string info;
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (std::chrono::steady_clock::now() < deadline) {
    info = Shell(BinaryPath("toehold-bag") + " info " + file, &status);
    if (status == 0 && info.find("Messages:          5\n") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const double seen_after = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_NE(info.find("Messages:          5\n"), std::string::npos) << info;
  EXPECT_NE(info.find("Recovered:"), std::string::npos) << "read while the recorder runs: no summary yet\n" << info;
  std::printf("the five samples were readable from the growing file %.2f s after they were written\n", seen_after);
  std::this_thread::sleep_for(std::chrono::milliseconds(600));  // a sync interval or two after the chunk
  if (strace) {
    strace->Signal(SIGINT);  // detaches
    strace->Wait(std::chrono::seconds(10));
    const std::string calls = FileText(strace_log);
    EXPECT_NE(calls.find("fdatasync("), std::string::npos) << "no fdatasync while recording:\n" << calls;
    size_t syncs = 0;
    for (size_t at = calls.find("fdatasync("); at != std::string::npos; at = calls.find("fdatasync(", at + 1)) ++syncs;
    std::printf("strace saw %zu fdatasync calls while the recorder ran\n", syncs);
  }
  EXPECT_NE(rec->ReadLog().find("synced"), std::string::npos) << rec->ReadLog();
  rec->Signal(SIGKILL);
  rec->Wait(std::chrono::seconds(5));
  const mcap::Reader r(file);
  EXPECT_EQ(r.statistics().message_count, 5u) << "what the timer closed survives a SIGKILL";
  std::remove(file.c_str());
  std::remove(strace_log.c_str());
  std::remove((strace_log + ".out").c_str());
}

std::string FileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Recorder, StoresTheScenarioItIsGivenAsMetadata) {
  const std::string file = TempPath("scenario.mcap");
  auto rec = StartRecorder(file, {"--scenario", "stairs_paper"});
  ChildProcess peer({BinaryPath("idl_roundtrip_peer"), "--count", "5"});
  EXPECT_TRUE(ExitedCleanly(peer.Wait(std::chrono::seconds(60)))) << peer.ReadLog();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  rec->Signal(SIGINT);
  EXPECT_TRUE(ExitedCleanly(rec->Wait(std::chrono::seconds(10)))) << rec->ReadLog();
  const std::string scenario_file =
      std::string(std::getenv("TOEHOLD_SOURCE_DIR")) + "/deploy/scenarios/stairs_paper.yaml";
  // The project's reader: the scenario's record first (its name and its file's full
  // text), the recorder's own last.
  const mcap::Reader r(file);
  ASSERT_TRUE(r.has_summary()) << r.recovery_note();
  ASSERT_EQ(r.metadata().size(), 2u);
  EXPECT_EQ(r.metadata()[1].name, "toehold.recorder");
  const mcap::Metadata& m = r.metadata()[0];
  EXPECT_EQ(m.name, "toehold.scenario");
  EXPECT_EQ(m.values.at("name"), "stairs_paper");
  EXPECT_EQ(m.values.at("source"), "stairs_paper");
  EXPECT_EQ(m.values.at("yaml"), FileText(scenario_file));
  EXPECT_EQ(m.values.at("overrides"), "");
  EXPECT_EQ(m.values.at("urdf_sha256").size(), 64u);
  EXPECT_EQ(r.statistics().metadata_count, 2u);
  uint64_t states = 0;
  r.ForEachMessage([&](const mcap::Message& msg) {
    states += r.channels().at(msg.channel_id).topic == "toehold/robot_state";
    return true;
  });
  EXPECT_EQ(states, 5u) << "the samples are recorded as without --scenario";
  // toehold-bag info names it.
  int status = 0;
  const std::string info = Shell(BinaryPath("toehold-bag") + " info " + file, &status);
  EXPECT_EQ(status, 0) << info;
  EXPECT_NE(info.find("Metadata:          toehold.scenario, toehold.recorder\n"), std::string::npos) << info;
  EXPECT_NE(info.find("Recorder:          " + std::to_string(r.statistics().message_count) +
                      " recorded, 0 dropped; ended: stopped\n"),
            std::string::npos)
      << info;
  EXPECT_NE(info.find("Scenario:          stairs_paper (from "), std::string::npos) << info;
  // The MCAP ecosystem's indexed reader finds it through the summary's Metadata Index.
  if (std::system("command -v npm >/dev/null 2>&1") == 0) {
    const std::string script = std::string(std::getenv("TOEHOLD_SOURCE_DIR")) + "/deploy/tools/mcap-decode.mjs";
    const std::string json = TempPath("metadata.json");
    const std::string out =
        Shell("(node '" + script + "' '" + file + "' --metadata '" + json + "' > /dev/null)", &status);
    ASSERT_EQ(status, 0) << out;
    EXPECT_NE(out.find("2 metadata records"), std::string::npos) << out;
    const nlohmann::json j = nlohmann::json::parse(FileText(json));
    ASSERT_EQ(j.size(), 2u) << j.dump();
    EXPECT_EQ(j[1]["name"], "toehold.recorder");
    EXPECT_EQ(j[0]["name"], "toehold.scenario");
    EXPECT_EQ(j[0]["metadata"]["name"], "stairs_paper");
    EXPECT_EQ(j[0]["metadata"]["yaml"], FileText(scenario_file));
    std::remove(json.c_str());
  } else {
    std::printf("SKIP (npm reader part): npm not found\n");
  }
  std::remove(file.c_str());
  // A scenario that does not load: the recorder refuses to start, saying which.
  ChildProcess bad(
      {BinaryPath("toehold-recorder"), "-o", TempPath("bad-scenario.mcap"), "--scenario", "no_such_scenario"},
      std::map<std::string, std::string>{}, TempPath("bad-scenario.log"));
  const auto st = bad.Wait(std::chrono::seconds(20));
  EXPECT_TRUE(st && WIFEXITED(*st) && WEXITSTATUS(*st) != 0) << bad.ReadLog();
  EXPECT_NE(bad.ReadLog().find("no_such_scenario"), std::string::npos) << bad.ReadLog();
  std::remove(TempPath("bad-scenario.mcap").c_str());
  std::remove(TempPath("bad-scenario.log").c_str());
}

TEST(Bag, PlaysARecordingBackWithItsSourceTimestamps) {
  const mcap::Reader r(Recording());
  std::map<std::string, std::vector<std::pair<std::string, uint64_t>>> recorded;
  r.ForEachMessage([&](const mcap::Message& m) {
    recorded[r.channels().at(m.channel_id).topic].emplace_back(std::string(testkit::RecordedPayload(m.data)),
                                                               m.publish_time);
    return true;
  });
  dds::Participant participant(dds::ResolveDomainConfig(std::nullopt));
  auto topic = services::MakeTopic<toehold_msg_JointCommand>(participant, services::TimeMode::kLockstep);
  dds::Reader<toehold_msg_JointCommand> reader(participant, topic);
  ChildProcess play({BinaryPath("toehold-bag"), "play", Recording(), "--topics", "toehold/joint_command", "--fast"});
  std::vector<std::pair<std::string, uint64_t>> got;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (got.size() < static_cast<size_t>(kCount) && std::chrono::steady_clock::now() < deadline) {
    toehold_msg_JointCommand c;
    dds_sample_info_t info;
    std::memset(&c, 0, sizeof c);
    while (reader.Take(c, &info)) {
      got.emplace_back(testkit::CdrPayload(&c, &toehold_msg_JointCommand_desc),
                       static_cast<uint64_t>(info.source_timestamp));
      std::memset(&c, 0, sizeof c);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(ExitedCleanly(play.Wait(std::chrono::seconds(20)))) << play.ReadLog();
  ASSERT_EQ(got.size(), recorded["toehold/joint_command"].size());
  EXPECT_EQ(got, recorded["toehold/joint_command"]);
}

TEST(Bag, SlicesAndExports) {
  const std::string sliced = TempPath("slice.mcap");
  int status = 0;
  std::string out =
      Shell(BinaryPath("toehold-bag") + " slice " + Recording() + " " + sliced + " --from 0 --to 1000", &status);
  ASSERT_EQ(status, 0) << out;
  const mcap::Reader a(Recording()), b(sliced);
  EXPECT_EQ(a.statistics().message_count, b.statistics().message_count);
  const std::string csv = TempPath("rs.csv");
  out = Shell(BinaryPath("toehold-bag") + " export " + Recording() + " --topic toehold/robot_state -o " + csv, &status);
  ASSERT_EQ(status, 0) << out;
  std::ifstream in(csv);
  std::string header, row;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("log_time_ns,publish_time_ns,header.tick,header.stamp_ns,header.seq,joint_name_hash,q[0],", 0),
            0u);
  int rows = 0;
  while (std::getline(in, row)) ++rows;
  EXPECT_EQ(rows, kCount);
  std::remove(sliced.c_str());
  std::remove(csv.c_str());
}

TEST(Bag, CorruptOrTruncatedFilesGiveAClearErrorWithTheOffset) {
  std::ifstream in(Recording(), std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string d = ss.str();
  const std::string bad = TempPath("bad.mcap");
  // Damage the last 100 bytes (summary, footer): the summary CRC no longer holds.
  std::string damaged = d;
  for (size_t i = damaged.size() - 200; i < damaged.size() - 100; ++i)
    damaged[i] = static_cast<char>(damaged[i] ^ 0xff);
  std::ofstream(bad, std::ios::binary) << damaged;
  int status = 0;
  std::string out = Shell(BinaryPath("toehold-bag") + " info " + bad, &status);
  EXPECT_EQ(status, 2) << out;
  EXPECT_NE(out.find("offset "), std::string::npos) << out;
  // Garbage.
  std::ofstream(bad, std::ios::binary) << "not an mcap file";
  out = Shell(BinaryPath("toehold-bag") + " info " + bad, &status);
  EXPECT_EQ(status, 2) << out;
  EXPECT_NE(out.find("offset 0: not an MCAP file"), std::string::npos) << out;
  // A chunk's bytes damaged: export names the chunk's offset.
  damaged = d;
  damaged[d.size() / 3] = static_cast<char>(damaged[d.size() / 3] ^ 0x55);
  std::ofstream(bad, std::ios::binary) << damaged;
  out = Shell(BinaryPath("toehold-bag") + " export " + bad + " --topic toehold/robot_state -o /dev/null", &status);
  EXPECT_EQ(status, 2) << out;
  EXPECT_NE(out.find("offset "), std::string::npos) << out;
  std::remove(bad.c_str());
}

}  // namespace
