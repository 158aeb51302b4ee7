// Records DDS traffic into MCAP: every chosen topic as received serialized
// CDR (no re-encoding), one omgidl schema per type, one cdr channel per
// topic, log_time = receive time, publish_time = the writer's source
// timestamp.
#pragma once

#include "toehold/mcap/mcap.hpp"
#include "toehold/services/service.hpp"

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace toehold::services {

struct RecorderOptions {
  std::string output;
  std::vector<std::string> topics;  // empty: every topic of the wire contract
  mcap::Writer::Options mcap;
  // The "toehold.scenario" metadata record's values (ScenarioMetadata), written
  // first in the file; empty: no scenario record.
  std::map<std::string, std::string> scenario_metadata;
};

class Recorder {
 public:
  Recorder(ServiceNode& node, const RecorderOptions& options);
  ~Recorder();
  void Run();
  // Takes whatever the readers hold and writes it (also called by Run()).
  void Drain(dds_attach_t token);
  void Close();
  uint64_t recorded() const { return recorded_; }
  uint64_t lost() const;

 private:
  struct Stream {
    const TopicInfo* info;
    std::unique_ptr<dds::Topic> topic;
    std::unique_ptr<dds::RawReader> reader;
    uint16_t channel = 0;
    uint64_t count = 0;
  };
  ServiceNode& node_;
  mcap::Writer writer_;
  std::vector<Stream> streams_;
  std::vector<uint8_t> buffer_;
  uint64_t recorded_ = 0;
  std::string output_;
};

// Topic names from a comma-separated list, checked against the wire contract.
std::vector<std::string> ParseTopicList(const std::string& csv);

}  // namespace toehold::services
