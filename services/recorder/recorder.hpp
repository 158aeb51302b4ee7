// Records DDS traffic into MCAP: every chosen topic as received serialized
// CDR (no re-encoding), one omgidl schema per type, one cdr channel per
// topic, log_time = receive time, publish_time = the writer's source
// timestamp.
//
// The recorder never holds the stack back (issue 13):
// - its readers keep at most `history_depth` unread samples per topic (and
//   key): one that falls behind, or stops, loses its oldest samples, and no
//   writer of the control chain waits on it (Qos::RecorderReader);
// - what it lost is counted per topic from each writer's header.seq (a gap
//   in a writer's numbering between two samples it got is that many samples
//   dropped: what went before a writer's first sample it got, or after its
//   last, it cannot see; a source that skips numbers itself, like
//   toehold-bridge-mock --drop-every, shows as dropped too), reported in its
//   service_status (overruns: samples not recorded; detail: by topic) and
//   written into the recording when it closes, as the metadata record below;
// - a write that fails (a full disk) ends the recording, not the recorder:
//   the file is closed with that record and its summary if they still fit,
//   else it ends at its last complete chunk (toehold-bag reads it by
//   scanning); the recorder reports FAULT and takes (and counts) samples
//   without writing until it is stopped;
// - the open chunk closes on a timer (mcap.chunk_duration_ns after its first
//   message) even when no later message comes to close it, and the file is
//   fsynced every `fsync_interval_s` and when it is closed.
//
// The "toehold.recorder" metadata record (kRecorderMetadataName), written
// last: `ended` ("stopped", or "write error: ..."), `recorded` and `dropped`
// (totals), `history_depth`, and `<topic>.recorded`, `<topic>.dropped` for
// every recorded topic.
#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "toehold/mcap/mcap.hpp"
#include "toehold/services/recording.hpp"
#include "toehold/services/service.hpp"
#include "toehold/services/tick.hpp"

namespace toehold::services {

inline constexpr const char* kRecorderMetadataName = "toehold.recorder";

struct RecorderOptions {
  std::string output;
  std::vector<std::string> topics;  // empty: every topic of the wire contract
  mcap::Writer::Options mcap;       // its chunk_duration_ns closes a chunk on a timer too
  // The "toehold.scenario" metadata record's values (ScenarioMetadata), written
  // first in the file; empty: no scenario record.
  std::map<std::string, std::string> scenario_metadata;
  // Unread samples a reader keeps per topic (and key): 10 s at 1 kHz. With
  // 1 s (1000) a recorder starved of CPU beside a live viewer and Chromium in a
  // clean-clone CI run dropped robot_state samples of a normal climb.
  int32_t history_depth = 10000;
  double fsync_interval_s = 1.0;             // 0: fsync only when the file is closed
  std::chrono::microseconds write_delay{0};  // testing only: a pause before each message is written (a slow disk)
};

class Recorder {
 public:
  Recorder(ServiceNode& node, const RecorderOptions& options);
  ~Recorder();
  void Run();
  // Takes a batch (up to 64 samples) of what the token's reader holds and
  // writes it; returns how many it took (also called by Run()).
  size_t Drain(dds_attach_t token);
  // Closes the chunk or syncs the file when its time has come (also called by Run()).
  void Housekeep();
  // Ends the file: the metadata record, the summary, fsync.
  void Close();
  uint64_t recorded() const { return recorded_; }
  // Samples missing from the recording: by the writers' seq, and those taken after a write error.
  uint64_t not_recorded() const;
  uint64_t lost() const;  // as the middleware reports them (SAMPLE_LOST)
  // What ended the recording early; empty while it goes on (or ended normally).
  const std::string& write_error() const { return write_error_; }

 private:
  struct Stream {
    const TopicInfo* info;
    std::unique_ptr<dds::Topic> topic;
    std::unique_ptr<dds::RawReader> reader;
    uint16_t channel = 0;
    uint64_t count = 0;                                  // in the file
    uint64_t dropped = 0;                                // missing by seq
    uint64_t unwritten = 0;                              // taken but not in the file (a write error)
    std::map<dds_instance_handle_t, uint64_t> last_seq;  // per writer
    // A per-tick stream has one source (StreamSource, as the services take
    // it): another writer's samples (a forger, a replay, a second stack, a
    // restarted writer while the dead one's lease lasts) go to
    // "<topic>/second_writer", kept but apart, so that what the recording
    // says the robot did is what the services took.
    std::optional<StreamSource> source;
    uint16_t second_writer_channel = 0;  // 0: not yet made
    uint64_t second_writer = 0;          // samples recorded there
  };
  void NoteSeq(Stream& s, dds_instance_handle_t writer, std::string_view cdr);
  void OnWriteError(const mcap::WriteError& e, bool record_written);
  std::map<std::string, std::string> Record(const std::string& ended) const;
  void UpdateStatus();
  std::chrono::nanoseconds UntilNextTimer() const;

  ServiceNode& node_;
  mcap::Writer writer_;
  RecordingChannels channels_;
  std::vector<Stream> streams_;
  std::vector<uint8_t> buffer_;
  uint64_t recorded_ = 0;
  std::string output_;
  int32_t history_depth_;
  std::chrono::nanoseconds fsync_interval_;
  std::chrono::microseconds write_delay_;
  std::chrono::steady_clock::time_point next_sync_;
  uint64_t synced_bytes_ = 0;
  uint64_t reported_not_recorded_ = 0;
  std::chrono::steady_clock::time_point last_drop_warning_{};
  std::string write_error_;
  bool closed_ = false;
};

// Topic names from a comma-separated list, checked against the wire contract.
std::vector<std::string> ParseTopicList(const std::string& csv);

}  // namespace toehold::services
