#include "recorder.hpp"

#include <dds/ddsi/ddsi_serdata.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <sstream>
#include <thread>

#include "scenario_record.hpp"
#include "toehold/services/recording.hpp"

namespace toehold::services {

std::vector<std::string> ParseTopicList(const std::string& csv) {
  std::vector<std::string> out;
  std::stringstream ss(csv);
  std::string t;
  while (std::getline(ss, t, ',')) {
    if (t.empty()) continue;
    if (!FindTopic(t)) {
      std::string known;
      for (const auto& info : kAllTopics) known += (known.empty() ? "" : ", ") + std::string(info.name);
      throw std::invalid_argument("--topics: no topic '" + t + "' in the wire contract (known: " + known + ")");
    }
    out.push_back(t);
  }
  return out;
}

namespace {
// A jump in one writer's numbering larger than this is not a count of lost
// samples (4.6 h at 1 kHz) but a forged or restarted number: not counted.
constexpr uint64_t kMaxSeqGap = uint64_t{1} << 24;

uint64_t NowNs() {
  return static_cast<uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
}

// "toehold/robot_state" -> "robot_state": the status detail has 128 characters.
std::string_view ShortName(std::string_view topic) {
  const size_t slash = topic.find('/');
  return slash == std::string_view::npos ? topic : topic.substr(slash + 1);
}
}  // namespace

Recorder::Recorder(ServiceNode& node, const RecorderOptions& options)
    : node_(node),
      output_(options.output),
      history_depth_(options.history_depth),
      fsync_interval_(std::chrono::nanoseconds(static_cast<int64_t>(options.fsync_interval_s * 1e9))),
      write_delay_(options.write_delay) {
  if (options.fsync_interval_s < 0) {
    throw std::invalid_argument("fsync interval: expected >= 0 s, got " + std::to_string(options.fsync_interval_s));
  }
  writer_.Open(options.output, options.mcap);
  if (!options.scenario_metadata.empty()) writer_.AddMetadata(kScenarioMetadataName, options.scenario_metadata);
  for (const TopicInfo& info : kAllTopics) {
    if (!options.topics.empty() &&
        std::find(options.topics.begin(), options.topics.end(), info.name) == options.topics.end()) {
      continue;
    }
    Stream s;
    s.info = &info;
    s.topic = std::make_unique<dds::Topic>(MakeTopic(node.participant(), info, node.mode()));
    s.reader = std::make_unique<dds::RawReader>(node.participant(), *s.topic,
                                                dds::Qos::RecorderReader(s.topic->profile(), history_depth_));
    s.channel = channels_.Add(writer_, info, node.mode());
    if (info.kind == TopicKind::kStream) s.source.emplace();
    streams_.push_back(std::move(s));
  }
  for (size_t i = 0; i < streams_.size(); ++i) node_.Attach(*streams_[i].reader, static_cast<dds_attach_t>(i + 1));
  next_sync_ = std::chrono::steady_clock::now() + fsync_interval_;
  spdlog::info(
      "recording {} topics to {} (readers keep {} unread samples; chunks close after {:.3g} s, fsync every {})",
      streams_.size(), options.output, history_depth_, static_cast<double>(options.mcap.chunk_duration_ns) * 1e-9,
      fsync_interval_.count() > 0 ? fmt::format("{:.3g} s", options.fsync_interval_s) : std::string("close"));
}

Recorder::~Recorder() {
  try {
    Close();
  } catch (const std::exception& e) {
    spdlog::error("recorder: closing {} failed: {}", output_, e.what());
  }
}

void Recorder::NoteSeq(Stream& s, dds_instance_handle_t writer, std::string_view cdr) {
  const std::optional<uint64_t> seq = HeaderSeq(*s.info, cdr);
  if (!seq) return;
  auto [it, first] = s.last_seq.try_emplace(writer, *seq);
  if (first || *seq <= it->second) return;  // a writer's first sample, a repeat or a replay
  const uint64_t gap = *seq - it->second - 1;
  if (gap <= kMaxSeqGap) s.dropped += gap;
  it->second = *seq;
}

size_t Recorder::Drain(dds_attach_t token) {
  Stream& s = streams_.at(static_cast<size_t>(token - 1));
  ddsi_serdata* batch[64];
  dds_sample_info_t infos[64];
  // One batch per call: a topic that keeps its reader full does not starve the others (the waitset wakes again).
  const dds_return_t n =
      dds::Check(dds_takecdr(s.reader->handle(), batch, 64, infos, DDS_ANY_STATE), "dds_takecdr", s.info->name);
  const uint64_t now = NowNs();
  for (dds_return_t k = 0; k < n; ++k) {
    if (infos[k].valid_data) {
      const uint32_t size = ddsi_serdata_size(batch[k]);
      buffer_.resize(size);
      ddsi_serdata_to_ser(batch[k], 0, size, buffer_.data());  // the CDR as received
      const dds_instance_handle_t from = infos[k].publication_handle;
      const bool admitted = !s.source || s.source->Admit(from, [&](uint64_t w) { return s.reader->IsMatched(w); });
      // A second writer's numbering says nothing of what the source's lost.
      if (admitted) NoteSeq(s, from, std::string_view(reinterpret_cast<const char*>(buffer_.data()), buffer_.size()));
      if (!writer_.is_open()) {
        ++s.unwritten;  // the recording ended on a write error
      } else {
        if (write_delay_.count() > 0) std::this_thread::sleep_for(write_delay_);
        uint16_t channel = s.channel;
        uint64_t& count = admitted ? s.count : s.second_writer;
        ++count;
        ++recorded_;
        try {
          if (!admitted) {
            if (s.second_writer_channel == 0)
              s.second_writer_channel = channels_.AddSecondWriter(writer_, *s.info, node_.mode());
            channel = s.second_writer_channel;
          }
          writer_.Write(channel, static_cast<uint32_t>(count), now, static_cast<uint64_t>(infos[k].source_timestamp),
                        buffer_.data(), size);
        } catch (const mcap::WriteError& e) {
          OnWriteError(e, false);  // the sample was in the chunk that failed: taken out of the counts again
        }
      }
    }
    ddsi_serdata_unref(batch[k]);
  }
  return n > 0 ? static_cast<size_t>(n) : 0;
}

uint64_t Recorder::lost() const {
  uint64_t n = 0;
  for (const Stream& s : streams_) n += s.reader->SamplesLost();
  return n;
}

uint64_t Recorder::not_recorded() const {
  uint64_t n = 0;
  for (const Stream& s : streams_) n += s.dropped + s.unwritten;
  return n;
}

std::chrono::nanoseconds Recorder::UntilNextTimer() const {
  std::chrono::nanoseconds wait = std::chrono::hours(1);  // the heartbeat bounds it
  if (!writer_.is_open()) return wait;
  if (const std::optional<uint64_t> due = writer_.ChunkDueAt()) {
    const uint64_t now = NowNs();
    wait = std::min(wait, std::chrono::nanoseconds(*due > now ? static_cast<int64_t>(*due - now) : 0));
  }
  if (fsync_interval_.count() > 0 && writer_.bytes_written() > synced_bytes_) {
    wait = std::min(wait, std::max(std::chrono::nanoseconds(0), std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                                    next_sync_ - std::chrono::steady_clock::now())));
  }
  return wait;
}

void Recorder::Housekeep() {
  if (writer_.is_open()) {
    try {
      // A chunk closes after chunk_duration_ns even when no message comes to close it.
      if (const std::optional<uint64_t> due = writer_.ChunkDueAt(); due && NowNs() >= *due) writer_.FlushChunk();
      const auto now = std::chrono::steady_clock::now();
      if (fsync_interval_.count() > 0 && now >= next_sync_) {
        if (writer_.bytes_written() > synced_bytes_) {
          writer_.Sync();
          synced_bytes_ = writer_.bytes_written();
          spdlog::debug("recorder: synced {} bytes of {} to disk", synced_bytes_, output_);
        }
        next_sync_ = now + fsync_interval_;
      }
    } catch (const mcap::WriteError& e) {
      OnWriteError(e, false);
    }
  }
  UpdateStatus();
}

void Recorder::UpdateStatus() {
  const uint64_t missing = not_recorded();
  node_.NoteTick(recorded_);
  if (missing == reported_not_recorded_) return;
  reported_not_recorded_ = missing;
  node_.SetOverruns(missing);
  if (!write_error_.empty()) return;  // the detail says what ended the recording
  std::string detail = "dropped " + std::to_string(missing) + ":";
  for (const Stream& s : streams_) {
    if (s.dropped) detail += " " + std::string(ShortName(s.info->name)) + " " + std::to_string(s.dropped);
  }
  node_.SetState(toehold_msg_SERVICE_RUNNING, detail);
  const auto now = std::chrono::steady_clock::now();
  if (now - last_drop_warning_ >= std::chrono::seconds(1)) {
    spdlog::warn("recorder: fell behind, {} samples not recorded so far ({})", missing, detail);
    last_drop_warning_ = now;
  }
}

std::map<std::string, std::string> Recorder::Record(const std::string& ended) const {
  std::map<std::string, std::string> r;
  uint64_t dropped = 0;
  for (const Stream& s : streams_) {
    const std::string topic(s.info->name);
    r[topic + ".recorded"] = std::to_string(s.count);
    r[topic + ".dropped"] = std::to_string(s.dropped);
    if (s.second_writer) r[topic + std::string(kSecondWriterSuffix) + ".recorded"] = std::to_string(s.second_writer);
    dropped += s.dropped;
  }
  r["recorded"] = std::to_string(recorded_);
  r["dropped"] = std::to_string(dropped);
  r["history_depth"] = std::to_string(history_depth_);
  r["ended"] = ended;
  return r;
}

void Recorder::OnWriteError(const mcap::WriteError& e, bool record_written) {
  write_error_ = e.what();
  // The chunk that did not fit leaves the file: its samples are not recorded.
  for (const auto& [channel, n] : writer_.DiscardOpenChunk()) {
    for (Stream& s : streams_) {
      if (channel != s.channel && channel != s.second_writer_channel) continue;  // channel ids start at 1
      (s.channel == channel ? s.count : s.second_writer) -= n;
      s.unwritten += n;
      recorded_ -= n;
    }
  }
  std::vector<mcap::Metadata> record;
  if (!record_written) record.push_back({kRecorderMetadataName, Record("write error: " + write_error_)});
  const bool summary = writer_.FinishAfterError(record);
  const std::string how = summary ? "closed with its summary" : "ends at its last complete chunk";
  spdlog::error(
      "recorder: {}: the recording stops here and the file {} ({} samples in it); "
      "going on without writing until stopped",
      write_error_, how, recorded_);
  node_.SetOverruns(not_recorded());
  node_.SetState(toehold_msg_SERVICE_FAULT, "write error (" + std::string(std::strerror(e.code())) + "): file " + how);
  node_.PublishStatus();
}

void Recorder::Run() {
  node_.SetState(toehold_msg_SERVICE_RUNNING, "recording to " + output_);
  node_.Run(
      [&](dds_attach_t token) {
        Drain(token);
        node_.NoteTick(recorded_);
      },
      [&] { Housekeep(); }, [&] { return UntilNextTimer(); });
  // Whatever arrived during shutdown goes in too.
  for (size_t i = 0; i < streams_.size(); ++i) {
    while (Drain(static_cast<dds_attach_t>(i + 1)) > 0) {
    }
  }
  UpdateStatus();  // the last status (the node's STOPPING) carries the final counts
}

void Recorder::Close() {
  if (closed_) return;
  closed_ = true;
  const uint64_t lost_samples = lost();
  if (writer_.is_open()) {
    bool record_written = false;
    try {
      writer_.AddMetadata(kRecorderMetadataName, Record("stopped"));
      record_written = true;
      writer_.Close();
    } catch (const mcap::WriteError& e) {
      OnWriteError(e, record_written);
    }
  }
  for (const Stream& s : streams_) {
    if (s.count || s.dropped || s.unwritten) {
      spdlog::info("  {:<34} {:>8} samples, {} dropped{}{}", s.info->name, s.count, s.dropped,
                   s.unwritten ? fmt::format(", {} not written", s.unwritten) : std::string(),
                   s.second_writer ? fmt::format(", {} of a second writer (on {}{})", s.second_writer, s.info->name,
                                                 kSecondWriterSuffix)
                                   : std::string());
    }
  }
  spdlog::info("recorded {} samples to {} ({} not recorded, {} lost in transport){}", recorded_, output_,
               not_recorded(), lost_samples,
               write_error_.empty() ? "" : "; the recording ended early: " + write_error_);
}

}  // namespace toehold::services
