// toehold-bag: work with recordings (MCAP files written by toehold-recorder).
//   info FILE                       duration, counts, types, rates, size, metadata (the scenario,
//                                   what the recorder dropped)
//   play FILE [--topics] [--rate X | --fast]   publish back onto DDS
//   slice FILE OUT --from S --to S  copy a time window (and the metadata) to a new file
//   export FILE --topic T [-o CSV]  one topic as CSV, one column per field
//   view FILE [-o HTML] [--scenario S]  a self-contained three.js replay (bag_view.cpp; the
//                                   stairs of the recording's own scenario unless --scenario)
//   view --live [--port P] [--scenario S]  the running stack in the browser, Foxglove WebSocket (bag_live.cpp)
// A corrupt or truncated file gives an error naming the offset; a file cut
// off by a crash is read up to its last complete chunk.
#include <spdlog/spdlog.h>

#include <cinttypes>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <thread>

#include "../recorder/recorder.hpp"
#include "../recorder/scenario_record.hpp"
#include "bag.hpp"
#include "toehold/mcap/mcap.hpp"
#include "toehold/services/idl_schema.hpp"
#include "toehold/services/service.hpp"

using namespace toehold;
using namespace toehold::services;

namespace {

std::string HumanSize(uint64_t bytes) {
  char buf[64];
  if (bytes >= (1u << 20))
    std::snprintf(buf, sizeof buf, "%.1f MiB", static_cast<double>(bytes) / (1 << 20));
  else if (bytes >= 1024)
    std::snprintf(buf, sizeof buf, "%.1f KiB", static_cast<double>(bytes) / 1024);
  else
    std::snprintf(buf, sizeof buf, "%" PRIu64 " B", bytes);
  return buf;
}

std::string WallTime(uint64_t ns) {
  const std::time_t s = static_cast<std::time_t>(ns / 1000000000ull);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &tm);
  char out[96];
  std::snprintf(out, sizeof out, "%s.%03u UTC (%" PRIu64 ")", buf, static_cast<unsigned>((ns / 1000000) % 1000), ns);
  return out;
}

int Info(const std::string& path) {
  const mcap::Reader r(path);
  const mcap::Statistics& st = r.statistics();
  const double duration =
      st.message_count ? static_cast<double>(st.message_end_time - st.message_start_time) * 1e-9 : 0;
  std::printf("File:              %s\n", path.c_str());
  std::printf("Size:              %s\n", HumanSize(r.file_size()).c_str());
  std::printf("Storage:           mcap, library '%s', %u chunks, %s\n", r.library().c_str(), st.chunk_count,
              r.has_summary() ? "indexed summary" : "no summary");
  if (!r.recovery_note().empty()) std::printf("Recovered:         %s\n", r.recovery_note().c_str());
  std::printf("Duration:          %.3f s\n", duration);
  if (st.message_count) {
    std::printf("Start:             %s\n", WallTime(st.message_start_time).c_str());
    std::printf("End:               %s\n", WallTime(st.message_end_time).c_str());
  }
  std::printf("Messages:          %" PRIu64 "\n", st.message_count);
  std::string names;
  for (const mcap::Metadata& m : r.metadata()) names += (names.empty() ? "" : ", ") + m.name;
  std::printf("Metadata:          %s\n", names.empty() ? "none" : names.c_str());
  if (const mcap::Metadata* sc = r.FindMetadata(kScenarioMetadataName)) {
    const auto get = [&](const char* key) {
      const auto it = sc->values.find(key);
      return it == sc->values.end() ? std::string() : it->second;
    };
    const std::string name = get("name"), overrides = get("overrides");
    size_t n_overrides = 0;
    for (char c : overrides) n_overrides += c == '\n';
    std::printf("Scenario:          %s (from %s, YAML %zu bytes, %zu override%s)\n", name.empty() ? "?" : name.c_str(),
                get("path").empty() ? "?" : get("path").c_str(), get("yaml").size(), n_overrides,
                n_overrides == 1 ? "" : "s");
  } else {
    std::printf("Scenario:          not recorded (no %s metadata)\n", kScenarioMetadataName);
  }
  // What toehold-recorder says it could not record (recorder.hpp), when it wrote that.
  if (const mcap::Metadata* rec = r.FindMetadata(kRecorderMetadataName)) {
    const auto get = [&](const std::string& key) {
      const auto it = rec->values.find(key);
      return it == rec->values.end() ? std::string("?") : it->second;
    };
    std::printf("Recorder:          %s recorded, %s dropped; ended: %s\n", get("recorded").c_str(),
                get("dropped").c_str(), get("ended").c_str());
    std::string dropped;
    for (const auto& [key, value] : rec->values) {
      const size_t dot = key.rfind(".dropped");
      if (dot == std::string::npos || dot + 8 != key.size() || dot == 0 || value == "0") continue;
      dropped += (dropped.empty() ? "" : ", ") + key.substr(0, dot) + " " + value;
    }
    if (!dropped.empty()) std::printf("Dropped:           %s\n", dropped.c_str());
  }
  std::printf("Topic information:\n");
  for (const auto& [id, ch] : r.channels()) {
    const auto it = st.channel_message_counts.find(id);
    const uint64_t n = it == st.channel_message_counts.end() ? 0 : it->second;
    const auto sc = r.schemas().find(ch.schema_id);
    const std::string type = sc == r.schemas().end() ? "?" : sc->second.name;
    std::printf("  Topic: %-34s | Type: %-36s | Count: %8" PRIu64 " | Rate: %8.1f Hz | Encoding: %s\n",
                ch.topic.c_str(), type.c_str(), n, duration > 0 ? static_cast<double>(n) / duration : 0.0,
                ch.message_encoding.c_str());
  }
  return 0;
}

int Play(const std::string& path, const std::vector<std::string>& topics, double rate, bool fast, double wait_s,
         const CommonOptions& common) {
  const mcap::Reader r(path);
  const dds::Participant participant(dds::ResolveDomainConfig(common.domain, "recorder"));
  const TimeMode mode = common.realtime ? TimeMode::kRealtime : TimeMode::kLockstep;
  struct Out {
    std::unique_ptr<dds::Topic> topic;
    std::unique_ptr<dds::RawWriter> writer;
    std::unique_ptr<bag::SampleDecoder> decoder;
    uint64_t sent = 0, refused = 0;
  };
  std::map<uint16_t, Out> outs;
  for (const auto& [id, ch] : r.channels()) {
    if (!topics.empty() && std::find(topics.begin(), topics.end(), ch.topic) == topics.end()) continue;
    const TopicInfo* info = FindTopic(ch.topic);
    if (!info) {
      spdlog::warn("skipping channel '{}': not a topic of this build's wire contract", ch.topic);
      continue;
    }
    Out o;
    o.topic = std::make_unique<dds::Topic>(MakeTopic(participant, *info, mode));
    o.writer = std::make_unique<dds::RawWriter>(participant, *o.topic);
    o.decoder = std::make_unique<bag::SampleDecoder>(info->descriptor);
    outs.emplace(id, std::move(o));
  }
  if (outs.empty()) throw std::invalid_argument("nothing to play: no recorded topic matches");
  for (auto& [id, o] : outs) o.writer->WaitForSubscribers(1, std::chrono::milliseconds(static_cast<int>(wait_s * 1e3)));
  dds::InstallShutdownSignals();
  const auto wall0 = std::chrono::steady_clock::now();
  uint64_t t0 = 0;
  bool first = true;
  std::string why;
  r.ForEachMessage([&](const mcap::Message& m) {
    if (dds::ShutdownRequested()) return false;
    auto it = outs.find(m.channel_id);
    if (it == outs.end()) return true;
    if (first) {
      t0 = m.log_time;
      first = false;
    }
    if (!fast) {
      const auto due =
          wall0 + std::chrono::nanoseconds(static_cast<int64_t>(static_cast<double>(m.log_time - t0) / rate));
      std::this_thread::sleep_until(due);  // paced playback of a recording: the recording is the clock
    }
    Out& o = it->second;
    if (!o.decoder->Decode(m.data, why)) {
      ++o.refused;
      spdlog::warn("{}: message {} not played: {}", r.channels().at(m.channel_id).topic, m.sequence, why);
      return true;
    }
    o.writer->WriteSample(o.decoder->sample(), static_cast<dds_time_t>(m.publish_time));  // keeps the source timestamp
    ++o.sent;
    return true;
  });
  for (auto& [id, o] : outs) {
    if (!o.writer->WaitForAcks(std::chrono::seconds(5)))
      spdlog::warn("{}: not every sample acknowledged within 5 s", o.topic->name());
    spdlog::info("played {:>8} samples on {}{}", o.sent, o.topic->name(),
                 o.refused ? " (" + std::to_string(o.refused) + " refused)" : "");
  }
  return 0;
}

int Slice(const std::string& in, const std::string& out, double from, double to) {
  const mcap::Reader r(in);
  if (to < from) throw std::invalid_argument("slice: --to must not be before --from");
  mcap::Writer w;
  mcap::Writer::Options opt;
  opt.library = "toehold-bag slice";
  w.Open(out, opt);
  std::map<uint16_t, uint16_t> schema_map, channel_map;
  for (const auto& [id, s] : r.schemas()) schema_map[id] = w.AddSchema(s.name, s.encoding, s.data);
  for (const auto& [id, c] : r.channels()) {
    channel_map[id] = w.AddChannel(schema_map.at(c.schema_id), c.topic, c.message_encoding, c.metadata);
  }
  for (const mcap::Metadata& m : r.metadata()) w.AddMetadata(m.name, m.values);  // the scenario stays with the data
  const uint64_t t0 = r.statistics().message_start_time;
  const uint64_t lo = t0 + static_cast<uint64_t>(from * 1e9), hi = t0 + static_cast<uint64_t>(to * 1e9);
  uint64_t n = 0;
  r.ForEachMessage([&](const mcap::Message& m) {
    if (m.log_time >= lo && m.log_time <= hi) {
      w.Write(channel_map.at(m.channel_id), m.sequence, m.log_time, m.publish_time, m.data.data(), m.data.size());
      ++n;
    }
    return true;
  });
  w.Close();
  std::printf("%" PRIu64 " messages from %.3f s to %.3f s written to %s\n", n, from, to, out.c_str());
  return 0;
}

int Export(const std::string& path, const std::string& topic, const std::string& out_path) {
  const mcap::Reader r(path);
  uint16_t channel = 0;
  std::string type;
  for (const auto& [id, c] : r.channels()) {
    if (c.topic == topic) {
      channel = id;
      type = r.schemas().at(c.schema_id).name;
    }
  }
  if (!channel) throw std::invalid_argument("export: the recording has no topic '" + topic + "'");
  // Decode with the schema stored in the file, not this build's IDL.
  const IdlSchema schema = IdlSchema::Parse(r.schemas().at(r.channels().at(channel).schema_id).data, "schema " + type);
  std::ofstream file;
  if (!out_path.empty()) {
    file.open(out_path);
    if (!file) throw std::runtime_error("cannot create '" + out_path + "'");
  }
  std::ostream& os = out_path.empty() ? std::cout : file;
  os << "log_time_ns,publish_time_ns";
  for (const auto& c : schema.Columns(type)) os << "," << c;
  os << "\n";
  uint64_t n = 0;
  r.ForEachMessage([&](const mcap::Message& m) {
    if (m.channel_id != channel) return true;
    const std::vector<std::string> values = schema.Decode(type, m.data);
    os << m.log_time << "," << m.publish_time;
    for (const auto& v : values) os << "," << v;
    os << "\n";
    ++n;
    return true;
  });
  if (!out_path.empty())
    std::fprintf(stderr, "%" PRIu64 " rows of %s written to %s\n", n, topic.c_str(), out_path.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"toehold-bag: inspect, play, slice and export Toehold recordings (MCAP)"};
  app.require_subcommand(1);
  CommonOptions common;
  std::string file, out, topic, topics_csv;
  double rate = 1.0, from = 0, to = 1e9, wait_s = 2.0;
  bool fast = false;

  auto* info = app.add_subcommand("info", "duration, message counts, types, rates, file size");
  info->add_option("file", file, "recording")->required();

  auto* play = app.add_subcommand("play", "publish a recording back onto DDS");
  play->add_option("file", file, "recording")->required();
  play->add_option("--topics", topics_csv, "comma-separated topics (default: all)");
  play->add_option("--rate", rate, "playback speed factor")->check(CLI::PositiveNumber);
  play->add_flag("--fast", fast, "as fast as possible");
  play->add_option("--wait-for-subscribers", wait_s, "seconds to wait for readers before playing");
  play->add_option("--domain", common.domain, "DDS domain id")->check(CLI::Range(0, 232));
  play->add_flag("--realtime", common.realtime, "use the realtime QoS profile for per-tick topics");

  auto* slice = app.add_subcommand("slice", "copy a time window (seconds from the first message) to a new file");
  slice->add_option("file", file, "recording")->required();
  slice->add_option("output", out, "new recording")->required();
  slice->add_option("--from", from, "start, s");
  slice->add_option("--to", to, "end, s");

  auto* exp = app.add_subcommand("export", "one topic as CSV (one column per field)");
  exp->add_option("file", file, "recording")->required();
  exp->add_option("--topic", topic, "topic name")->required();
  exp->add_option("-o,--output", out, "CSV file (default: stdout)");

  bag::ViewOptions view_opt;
  view_opt.urdf = TOEHOLD_URDF_PATH;
  view_opt.tools_dir = TOEHOLD_TOOLS_DIR;
  if (const char* d = std::getenv("TOEHOLD_TOOLS_DIR")) view_opt.tools_dir = d;
  bag::LiveOptions live_opt;
  bool live = false;
  auto* view = app.add_subcommand("view",
                                  "a self-contained HTML replay of the robot (three.js; opens from the file system), "
                                  "or with --live the running stack in the browser");
  view->add_option("file", view_opt.recording, "recording (not with --live)");
  view->add_flag("--live", live,
                 "serve the page on localhost and stream the running stack (Foxglove WebSocket protocol)");
  view->add_option("--port", live_opt.port, "--live: TCP port on 127.0.0.1 (0: any free one; the URL is printed)")
      ->check(CLI::Range(0, 65535));
  view->add_option("--domain", live_opt.domain, "--live: DDS domain id")->check(CLI::Range(0, 232));
  view->add_flag("--realtime", live_opt.realtime, "--live: the stack runs with the realtime QoS profile");
  view->add_option("-o,--output", view_opt.output, "HTML file (default: view.html next to the recording)");
  view->add_option("--scenario", view_opt.scenario,
                   "scenario name or path, for the stairs (default: the one the recording stores, else flat ground)");
  view->add_option("--set", view_opt.scenario_overrides,
                   "scenario value, key.path=value (repeatable), as toehold-sim --set, on the scenario drawn");
  view->add_option("--urdf", view_opt.urdf, "robot description the recording was made with");
  view->add_option("--rate", view_opt.rate, "display frames per second of recording")->check(CLI::Range(1.0, 1000.0));

  CLI11_PARSE(app, argc, argv);
  SetUpLogging("bag", "info");
  try {
    if (*info) return Info(file);
    if (*play) {
      std::vector<std::string> topics;
      std::stringstream ss(topics_csv);
      for (std::string t; std::getline(ss, t, ',');)
        if (!t.empty()) topics.push_back(t);
      return Play(file, topics, rate, fast, wait_s, common);
    }
    if (*slice) return Slice(file, out, from, to);
    if (*exp) return Export(file, topic, out);
    if (*view) {
      file = view_opt.recording;
      if (live) {
        if (!file.empty() || !view_opt.output.empty())
          throw std::invalid_argument("view --live takes no recording and no -o");
        live_opt.view = view_opt;
        return bag::Live(live_opt);
      }
      if (file.empty()) throw std::invalid_argument("view: give a recording (or --live)");
      return bag::View(view_opt);
    }
  } catch (const mcap::McapError& e) {
    std::fprintf(stderr, "toehold-bag: %s: %s\n", file.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "toehold-bag: %s\n", e.what());
    return 2;
  }
  return 0;
}
