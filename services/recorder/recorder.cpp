#include "recorder.hpp"

#include "scenario_record.hpp"
#include "toehold/services/recording.hpp"

#include <dds/ddsi/ddsi_serdata.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <sstream>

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

Recorder::Recorder(ServiceNode& node, const RecorderOptions& options) : node_(node), output_(options.output) {
  writer_.Open(options.output, options.mcap);
  if (!options.scenario_metadata.empty()) writer_.AddMetadata(kScenarioMetadataName, options.scenario_metadata);
  RecordingChannels channels;
  for (const TopicInfo& info : kAllTopics) {
    if (!options.topics.empty() &&
        std::find(options.topics.begin(), options.topics.end(), info.name) == options.topics.end()) {
      continue;
    }
    Stream s;
    s.info = &info;
    s.topic = std::make_unique<dds::Topic>(MakeTopic(node.participant(), info, node.mode()));
    s.reader = std::make_unique<dds::RawReader>(node.participant(), *s.topic,
                                                dds::Qos::LosslessReader(s.topic->profile()));
    s.channel = channels.Add(writer_, info, node.mode());
    streams_.push_back(std::move(s));
  }
  for (size_t i = 0; i < streams_.size(); ++i) node_.Attach(*streams_[i].reader, static_cast<dds_attach_t>(i + 1));
  spdlog::info("recording {} topics to {}", streams_.size(), options.output);
}

Recorder::~Recorder() {
  try {
    Close();
  } catch (const std::exception& e) {
    spdlog::error("recorder: closing {} failed: {}", output_, e.what());
  }
}

void Recorder::Drain(dds_attach_t token) {
  Stream& s = streams_.at(static_cast<size_t>(token - 1));
  ddsi_serdata* batch[64];
  dds_sample_info_t infos[64];
  for (;;) {
    const dds_return_t n =
        dds::Check(dds_takecdr(s.reader->handle(), batch, 64, infos, DDS_ANY_STATE), "dds_takecdr", s.info->name);
    if (n <= 0) break;
    const uint64_t now = static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
            .count());
    for (dds_return_t k = 0; k < n; ++k) {
      if (infos[k].valid_data) {
        const uint32_t size = ddsi_serdata_size(batch[k]);
        buffer_.resize(size);
        ddsi_serdata_to_ser(batch[k], 0, size, buffer_.data());  // the CDR as received
        ++s.count;
        writer_.Write(s.channel, static_cast<uint32_t>(s.count), now,
                      static_cast<uint64_t>(infos[k].source_timestamp), buffer_.data(), size);
        ++recorded_;
      }
      ddsi_serdata_unref(batch[k]);
    }
  }
}

uint64_t Recorder::lost() const {
  uint64_t n = 0;
  for (const Stream& s : streams_) n += s.reader->SamplesLost();
  return n;
}

void Recorder::Run() {
  node_.SetState(toehold_msg_SERVICE_RUNNING, "recording to " + output_);
  node_.Run([&](dds_attach_t token) {
    Drain(token);
    node_.NoteTick(recorded_);
  });
  // Whatever arrived during shutdown goes in too.
  for (size_t i = 0; i < streams_.size(); ++i) Drain(static_cast<dds_attach_t>(i + 1));
}

void Recorder::Close() {
  if (!writer_.is_open()) return;
  const uint64_t lost_samples = lost();
  writer_.Close();
  for (const Stream& s : streams_) {
    if (s.count) spdlog::info("  {:<34} {:>8} samples", s.info->name, s.count);
  }
  spdlog::info("recorded {} samples to {} ({} lost in transport)", recorded_, output_, lost_samples);
}

}  // namespace toehold::services
